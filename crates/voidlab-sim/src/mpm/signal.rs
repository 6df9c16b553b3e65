//! Free-surface velocity analysis (theory E.4): the first maximum, the spall pullback after
//! it, the acoustic spall strength, and the velocity the free surface settles at.
//!
//! ```text
//! ũ(t)        u_fs averaged over a centred window of w = 1 % of the record's duration
//! final window the last 25 % of the record: ū = mean u_fs, n = RMS(u_fs − ū)  (ringing noise)
//! settled     ⇔ |ū₂ − ū₁| ≤ 5 % |ū|      (ū₁, ū₂: the means of the window's two halves)
//! θ           = max(3 n, 10⁻³ max ũ)                              (ringing threshold)
//! t_a         first ũ ≥ ½ max ũ                                   (arrival)
//! u_max       first maximum: the running maximum of ũ from t_a, once ũ falls below it by > θ
//! minimum     after t_max, a local minimum u_m of ũ confirmed by a re-acceleration of ũ above
//!             u_m + θ_r,  θ_r = max(3 σ_w, Δu/10, 10⁻³ max ũ),  Δu = u_max − u_m,
//!             σ_w = RMS(u_fs − ũ) after t_a; confirmed before t_echo
//! pullback    the first confirmed minimum with  Δu > θ,  u_m > θ  and  ũ ≥ u_m − θ for all
//!             t > t_m
//! σ_spall     = ½ ρ0 c Δu                                         (Novikov / Kanel estimate)
//! ```
//! A spall strength is reported only for a pullback; without one it is absent (`null` in
//! summary.json). Why these choices:
//! - the window w removes the step-to-step noise of the single free-surface particle and the
//!   0.01–0.05 µs overshoot of a shock front, which would otherwise set u_max;
//! - the ringing noise is measured where nothing but ringing is left, at the end of the run: a
//!   scab that has flown off rings about its velocity, and a pullback must be deeper than that
//!   ringing (θ = 3 n, about the peak-to-peak of a sinusoidal ringing of RMS n). A record that
//!   has not settled, such as the echoes of an elastic pulse bouncing in the target, has a
//!   large n and shows no pullback;
//! - a minimum is a minimum only if the surface re-accelerates after it by more than its own
//!   noise and by a tenth of the pullback (the spall pulse; a plateau wobble is none);
//! - the re-acceleration of a spall comes from the spall plane, inside the target, so it
//!   arrives before t_echo = 3 h_t/c_L, the earliest return to the free surface of a wave
//!   reflected at the target's impact face (the precursor arrives at h_t/c_L and needs
//!   2 h_t/c_L more). A target that does not spall keeps moving after the release (it carries
//!   the flyer's momentum) and re-accelerates only with that echo;
//! - a spalled scab keeps moving: its velocity never returns to rest (u_m > θ), and the
//!   pullback minimum is the floor of its later ringing. A dip in the first plateau after
//!   which the surface falls back to rest is therefore no pullback, and neither is the rest
//!   between two elastic echoes (theory E.4: without spall u_fs returns to ≈ 0 with no
//!   pullback signal). Such a rejected minimum does not end the search; the next one is tried.
//!
//! The wave speed c of the estimate is the caller's: the bulk speed c_B = sqrt(K/ρ0) for a
//! matrix that yields (the release from the peak and the tension up to the spall strength run
//! on the plastic branch of the uniaxial-strain curve, whose slope is K for a non-hardening
//! matrix; Kanel's form of the estimate), c_L = sqrt(M/ρ0) for an elastic bulk.

/// Fraction of the record's duration over which ũ is averaged.
pub const SMOOTHING_FRACTION: f64 = 0.01;

/// Fraction of the record's duration that forms the final (settling) window.
pub const FINAL_FRACTION: f64 = 0.25;

/// Largest relative difference of the two half-window means of a settled velocity.
pub const SETTLING_TOLERANCE: f64 = 0.05;

/// The ringing threshold θ in units of the ringing noise n (RMS), and the re-acceleration
/// threshold in units of the window noise σ_w.
pub const NOISE_FACTOR: f64 = 3.0;

/// Smallest re-acceleration after a minimum, as a fraction of its pullback Δu.
pub const REACCELERATION_FRACTION: f64 = 0.1;

/// The floor of both thresholds, as a fraction of max ũ.
pub const THRESHOLD_FLOOR: f64 = 1e-3;

/// Fraction of the record's duration averaged for the final velocity (`final_velocity`).
pub const FINAL_WINDOW: f64 = 0.05;

/// Characteristic values of a free-surface velocity record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpallSignal {
    /// First maximum u_max of ũ (m/s); the maximum of ũ when ũ never falls below it by θ.
    pub max_velocity: f64,
    /// Time of u_max (s).
    pub time_of_max: f64,
    /// Pullback minimum u_min of ũ (m/s), if the record shows a pullback.
    pub pullback_velocity: Option<f64>,
    /// Time of the pullback minimum (s).
    pub time_of_pullback: Option<f64>,
    /// Acoustic spall strength ½ ρ0 c (u_max − u_min) (Pa), with a pullback only.
    pub spall_strength: Option<f64>,
    /// Wave speed c of the acoustic estimate (m/s).
    pub wave_speed: f64,
    /// Mean u_fs over the last [`FINAL_WINDOW`] of the record (m/s).
    pub final_velocity: f64,
    /// Mean u_fs over the final window, if it has settled (m/s).
    pub settled_velocity: Option<f64>,
    /// Relative drift (ū₂ − ū₁)/|ū| of the final window (the settling measure).
    pub drift: f64,
    /// Ringing noise n: the RMS of u_fs about its mean over the final window (m/s).
    pub noise: f64,
    /// Ringing threshold θ (m/s).
    pub threshold: f64,
}

/// Centred moving average of the velocities of `record` over a window of `width` (s), by
/// prefix sums (one-sided where the window leaves the record).
pub fn smooth(record: &[(f64, f64)], width: f64) -> Vec<f64> {
    let mut prefix = Vec::with_capacity(record.len() + 1);
    prefix.push(0.0);
    for &(_, u) in record {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + u);
    }
    let (mut lo, mut hi) = (0, 0);
    record
        .iter()
        .map(|&(t, _)| {
            while record[lo].0 < t - 0.5 * width {
                lo += 1;
            }
            while hi < record.len() && record[hi].0 <= t + 0.5 * width {
                hi += 1;
            }
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}

/// Mean of the velocities of `record` with `from ≤ t < to`, or NaN when there are none.
fn mean_between(record: &[(f64, f64)], from: f64, to: f64) -> f64 {
    let (sum, count) = record
        .iter()
        .filter(|(t, _)| *t >= from && *t < to)
        .fold((0.0, 0usize), |(s, c), (_, u)| (s + u, c + 1));
    sum / count as f64
}

/// RMS of `deviations`, 0 when empty.
fn rms(deviations: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = deviations.fold((0.0, 0usize), |(s, c), d| (s + d * d, c + 1));
    if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt()
    }
}

/// Analyses a record of `(time, velocity)` pairs in time order with density ρ0, the wave
/// speed c of the acoustic estimate and the echo time t_echo (`f64::INFINITY` for none);
/// `None` if it is empty.
pub fn analyse(
    record: &[(f64, f64)],
    density: f64,
    wave_speed: f64,
    echo_time: f64,
) -> Option<SpallSignal> {
    let (&(t_end, _), _) = record.split_last()?;
    let duration = t_end - record[0].0;
    let final_velocity = mean_between(record, t_end - FINAL_WINDOW * duration, f64::INFINITY);
    // the final (settling) window, its halves and its ringing noise
    let t_final = t_end - FINAL_FRACTION * duration;
    let t_half = t_end - 0.5 * FINAL_FRACTION * duration;
    let mean = mean_between(record, t_final, f64::INFINITY);
    let (first, second) = (
        mean_between(record, t_final, t_half),
        mean_between(record, t_half, f64::INFINITY),
    );
    let drift = if first.is_nan() || second.is_nan() {
        0.0
    } else {
        (second - first) / mean.abs()
    };
    let settled = drift.abs() <= SETTLING_TOLERANCE;
    let noise = rms(record
        .iter()
        .filter(|(t, _)| *t >= t_final)
        .map(|(_, u)| u - mean));
    let smoothed = smooth(record, SMOOTHING_FRACTION * duration);
    let peak = smoothed.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let floor = THRESHOLD_FLOOR * peak.abs();
    let threshold = (NOISE_FACTOR * noise).max(floor);
    let arrival = smoothed.iter().position(|&u| u >= 0.5 * peak).unwrap_or(0);
    // the noise the window leaves, after the arrival
    let window_noise = rms(record[arrival..]
        .iter()
        .zip(&smoothed[arrival..])
        .map(|((_, u), s)| u - s));
    // the first maximum, confirmed by a fall of more than θ
    let mut imax = arrival;
    let mut confirmed_max = false;
    for (i, &u) in smoothed.iter().enumerate().skip(arrival) {
        if u > smoothed[imax] {
            imax = i;
        }
        if u < smoothed[imax] - threshold {
            confirmed_max = true;
            break;
        }
    }
    let u_max = smoothed[imax];
    // the minima after it, each confirmed by its re-acceleration before the echo; the first
    // that is a pullback
    let mut pullback = None;
    if confirmed_max {
        let mut low = imax;
        for i in imax..smoothed.len() {
            if record[i].0 > echo_time {
                break;
            }
            let u = smoothed[i];
            if u < smoothed[low] {
                low = i;
            }
            let u_m = smoothed[low];
            let depth = u_max - u_m;
            let rise = (NOISE_FACTOR * window_noise)
                .max(REACCELERATION_FRACTION * depth)
                .max(floor);
            if u > u_m + rise {
                let real = depth > threshold
                    && u_m > threshold
                    && smoothed[low..].iter().all(|&v| v >= u_m - threshold);
                if real {
                    pullback = Some(low);
                    break;
                }
                low = i;
            }
        }
    }
    let u_min = pullback.map(|i| smoothed[i]);
    Some(SpallSignal {
        max_velocity: u_max,
        time_of_max: record[imax].0,
        pullback_velocity: u_min,
        time_of_pullback: pullback.map(|i| record[i].0),
        spall_strength: u_min.map(|u| 0.5 * density * wave_speed * (u_max - u)),
        wave_speed,
        final_velocity,
        settled_velocity: settled.then_some(mean),
        drift,
        noise,
        threshold,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Piecewise-linear record through `knots` (s, m/s), sampled every `dt`, plus a sinusoidal
    /// `ringing` (amplitude, period) from `ring_from` on.
    fn record(
        knots: &[(f64, f64)],
        dt: f64,
        ringing: (f64, f64),
        ring_from: f64,
    ) -> Vec<(f64, f64)> {
        let t_end = knots.last().unwrap().0;
        let n = (t_end / dt).round() as usize;
        (0..=n)
            .map(|k| {
                let t = k as f64 * dt;
                let j = knots.windows(2).position(|w| t <= w[1].0).unwrap_or(0);
                let (a, b) = (knots[j], knots[j + 1]);
                let s = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
                let mut u = a.1 + s * (b.1 - a.1);
                if t >= ring_from {
                    u += ringing.0 * (2.0 * std::f64::consts::PI * t / ringing.1).sin();
                }
                (t, u)
            })
            .collect()
    }

    /// Micro-second knots to seconds.
    fn micro(knots: &[(f64, f64)]) -> Vec<(f64, f64)> {
        knots.iter().map(|&(t, u)| (t * 1e-6, u)).collect()
    }

    /// A spall record (µs, m/s): rise to 150, pull back to 100, re-accelerate by 20 m/s to 120
    /// and fly on, ringing with `ringing` m/s from 6 µs on.
    fn pullback(ringing: f64) -> Vec<(f64, f64)> {
        let knots = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.2, 150.0),
            (2.6, 150.0),
            (3.1, 100.0),
            (3.5, 120.0),
            (12.0, 120.0),
        ];
        record(&micro(&knots), 1e-9, (ringing, 0.4e-6), 6e-6)
    }

    /// A shallow pullback (µs, m/s): 150 → a flat trough at 120 → 135, ringing with `ringing`
    /// m/s (period 0.3 µs) in the final window only (from 9 µs on).
    fn shallow(ringing: f64) -> Vec<(f64, f64)> {
        let knots = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.2, 150.0),
            (2.6, 150.0),
            (2.9, 120.0),
            (3.3, 120.0),
            (3.6, 135.0),
            (12.0, 135.0),
        ];
        record(&micro(&knots), 1e-9, (ringing, 0.3e-6), 9e-6)
    }

    /// A ringing elastic pulse (µs, m/s): an overshoot and a dip on the plateau, back to rest
    /// with an undershoot, and (with `echo`) the echo of the pulse 3.4 µs later.
    fn elastic(echo: bool, ringing: f64) -> Vec<(f64, f64)> {
        let mut knots = vec![
            (0.0, 0.0),
            (1.7, 0.0),
            (1.8, 112.0),
            (2.1, 94.0),
            (2.4, 103.0),
            (3.4, 100.0),
            (3.6, -15.0),
            (3.9, 4.0),
            (4.2, 0.0),
            (5.0, 0.0),
        ];
        if echo {
            knots.extend([(5.1, 100.0), (6.7, 100.0), (6.9, 0.0), (8.0, 0.0)]);
        }
        record(&micro(&knots), 1e-9, (ringing, 0.2e-6), 1.8e-6)
    }

    #[test]
    fn analyse_works() {
        // A clean pullback: u_max 150, u_min 100 at 3.1 µs, settled at 120.
        let (rho, c) = (7850.0, 4688.0);
        let s = analyse(&pullback(0.0), rho, c, f64::INFINITY).unwrap();
        assert_relative_eq!(s.max_velocity, 150.0, max_relative = 1e-3);
        // the 1 % window rounds the V of the minimum by ~2 m/s
        assert_relative_eq!(s.pullback_velocity.unwrap(), 100.0, max_relative = 0.03);
        assert!((s.time_of_pullback.unwrap() - 3.1e-6).abs() < 0.1e-6);
        assert_relative_eq!(
            s.spall_strength.unwrap(),
            0.5 * rho * c * (150.0 - s.pullback_velocity.unwrap()),
            max_relative = 1e-12
        );
        assert_eq!(s.wave_speed, c);
        assert_relative_eq!(s.settled_velocity.unwrap(), 120.0, max_relative = 1e-9);
        assert!(s.drift.abs() < 1e-9 && s.noise < 1e-9);
        assert_relative_eq!(s.final_velocity, 120.0, max_relative = 1e-12);
        // Ringing of ±5 m/s on the flying scab: n = 5/√2, the settled velocity is its mean,
        // and the pullback is unchanged; a 4 µs echo time does not cut it.
        let s = analyse(&pullback(5.0), rho, c, 4e-6).unwrap();
        assert_relative_eq!(s.noise, 5.0 / 2f64.sqrt(), max_relative = 0.02);
        assert_relative_eq!(s.threshold, 3.0 * s.noise, max_relative = 1e-12);
        assert_relative_eq!(s.pullback_velocity.unwrap(), 100.0, max_relative = 0.03);
        assert_relative_eq!(s.settled_velocity.unwrap(), 120.0, max_relative = 0.01);
        // Ringing just below the threshold: a 30 m/s pullback, θ = 3 · 13.5/√2 = 28.6 m/s.
        let below = analyse(&shallow(13.5), rho, c, f64::INFINITY).unwrap();
        assert!(below.threshold < 30.0, "{below:?}");
        assert_relative_eq!(below.pullback_velocity.unwrap(), 120.0, max_relative = 1e-3);
    }

    #[test]
    fn analyse_rejects_shallow_ringing() {
        // Ringing just above the threshold: θ = 3 · 15/√2 = 31.8 m/s > the 30 m/s pullback,
        // which cannot be told from the ringing: none is reported.
        let s = analyse(&shallow(15.0), 7850.0, 4688.0, f64::INFINITY).unwrap();
        assert!(s.threshold > 30.0, "{s:?}");
        assert!(
            s.spall_strength.is_none() && s.pullback_velocity.is_none(),
            "{s:?}"
        );
    }

    #[test]
    fn analyse_rejects_elastic_pulses() {
        // The ringing elastic pulse, with and without its echo in the record and with extra
        // ringing: no spall. Without the echo the end is quiet (small θ): the plateau's dip
        // 112 → 94 → 103 is then a confirmed minimum, but the surface falls back to rest below
        // it, so it is no pullback; the rest between the pulse and its echo is none either.
        let (rho, c) = (7850.0, 5958.0);
        for echo in [false, true] {
            for ringing in [0.0, 1.0, 3.0] {
                let s = analyse(&elastic(echo, ringing), rho, c, f64::INFINITY).unwrap();
                assert!(
                    s.spall_strength.is_none(),
                    "echo {echo}, ringing {ringing}: {s:?}"
                );
                assert_relative_eq!(s.max_velocity, 112.0, max_relative = 0.05);
            }
        }
        // A plastic impact without spall: the target keeps moving at 23 m/s after the release
        // and re-accelerates only with the echo from its impact face (at 6 µs). Before the
        // echo time (5 µs) there is no re-acceleration: no pullback. Without the echo rule the
        // echo would pass for one.
        let knots = [
            (0.0, 0.0),
            (2.0, 0.0),
            (3.4, 70.0),
            (4.0, 23.0),
            (6.0, 23.0),
            (7.0, 48.0),
            (8.5, 28.0),
            (12.0, 28.0),
        ];
        let echoing = record(&micro(&knots), 1e-9, (0.0, 1.0), 0.0);
        let s = analyse(&echoing, rho, 4688.0, 5e-6).unwrap();
        assert!(s.spall_strength.is_none(), "{s:?}");
        let s = analyse(&echoing, rho, 4688.0, f64::INFINITY).unwrap();
        assert!(s.spall_strength.is_some(), "{s:?}");
        // A square pulse that returns to rest: no pullback.
        let square: Vec<(f64, f64)> = (0..1000)
            .map(|i| {
                (
                    i as f64 * 1e-8,
                    if (300..600).contains(&i) { 100.0 } else { 0.0 },
                )
            })
            .collect();
        let s = analyse(&square, rho, c, f64::INFINITY).unwrap();
        assert!(s.pullback_velocity.is_none() && s.spall_strength.is_none());
        assert_relative_eq!(s.max_velocity, 100.0, max_relative = 1e-12);
    }

    #[test]
    fn analyse_handles_errors() {
        let (rho, c) = (7850.0, 5958.0);
        assert!(analyse(&[], rho, c, f64::INFINITY).is_none());
        let s = analyse(&[(0.0, 0.0)], rho, c, f64::INFINITY).unwrap();
        assert!(s.spall_strength.is_none());
        // A surface that keeps decelerating (100 → 50 m/s) has not settled.
        let ramp: Vec<(f64, f64)> = (0..=1000)
            .map(|i| (i as f64 * 1e-8, 100.0 - 0.05 * i as f64))
            .collect();
        let s = analyse(&ramp, rho, c, f64::INFINITY).unwrap();
        assert!(
            s.settled_velocity.is_none() && s.drift < -SETTLING_TOLERANCE,
            "{s:?}"
        );
    }

    #[test]
    fn smooth_works() {
        let rec: Vec<(f64, f64)> = (0..11).map(|i| (i as f64, i as f64)).collect();
        let s = smooth(&rec, 2.0);
        // interior: mean of i−1, i, i+1; ends: one-sided
        assert_relative_eq!(s[5], 5.0);
        assert_relative_eq!(s[0], 0.5);
        assert_relative_eq!(s[10], 9.5);
    }
}
