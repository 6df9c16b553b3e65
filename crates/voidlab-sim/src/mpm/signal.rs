//! Free-surface velocity analysis: peak, pullback minimum and the acoustic spall strength
//! (theory E.4).
//!
//! ```text
//! u_max   = max_t u_fs(t)                          (first time it is reached: t_max)
//! u_min   = min_{t > t_max} u_fs(t)                (t_min)
//! spall   ⇔ max_{t > t_min} u_fs(t) − u_min > r u_max   (re-acceleration; r = 0.05)
//! σ_spall = ½ ρ c_L (u_max − u_min)                (Novikov / Kanel acoustic estimate)
//! u_final = mean of u_fs over the last 5 % of the record's duration
//! ```
//! The final velocity is a short time average because a spalled scab rings: a single last
//! sample would pick an arbitrary phase of that ringing.
//! Without re-acceleration the record shows no pullback (no spall); then the pullback and
//! the spall strength are absent.

/// Fraction of the record's duration averaged for the final velocity.
pub const FINAL_WINDOW: f64 = 0.05;

/// Fraction of the peak velocity by which the free surface must re-accelerate after its
/// minimum to count as a spall pullback.
pub const REACCELERATION_FRACTION: f64 = 0.05;

/// Characteristic values of a free-surface velocity record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpallSignal {
    /// Peak velocity u_max (m/s).
    pub max_velocity: f64,
    /// Time of the peak (s).
    pub time_of_max: f64,
    /// Pullback minimum u_min (m/s), if the surface re-accelerates after it.
    pub pullback_velocity: Option<f64>,
    /// Time of the pullback minimum (s).
    pub time_of_pullback: Option<f64>,
    /// Acoustic spall strength ½ ρ c_L (u_max − u_min) (Pa).
    pub spall_strength: Option<f64>,
    /// Mean velocity over the last [`FINAL_WINDOW`] of the record (m/s).
    pub final_velocity: f64,
}

/// Analyses a record of `(time, velocity)` pairs in time order; `None` if it is empty.
pub fn analyse(record: &[(f64, f64)], density: f64, wave_speed: f64) -> Option<SpallSignal> {
    let (&(t_end, _), _) = record.split_last()?;
    let t_from = t_end - FINAL_WINDOW * (t_end - record[0].0);
    let tail: Vec<f64> = record
        .iter()
        .filter(|(t, _)| *t >= t_from)
        .map(|(_, u)| *u)
        .collect();
    let final_velocity = tail.iter().sum::<f64>() / tail.len() as f64;
    let mut imax = 0;
    for (i, &(_, u)) in record.iter().enumerate() {
        if u > record[imax].1 {
            imax = i;
        }
    }
    let (time_of_max, max_velocity) = record[imax];
    let mut imin = imax;
    for (i, &(_, u)) in record.iter().enumerate().skip(imax) {
        if u < record[imin].1 {
            imin = i;
        }
    }
    let (t_min, u_min) = record[imin];
    let rebound = record[imin..]
        .iter()
        .map(|&(_, u)| u - u_min)
        .fold(0.0, f64::max);
    let spall = imin > imax && rebound > REACCELERATION_FRACTION * max_velocity.abs();
    Some(SpallSignal {
        max_velocity,
        time_of_max,
        pullback_velocity: spall.then_some(u_min),
        time_of_pullback: spall.then_some(t_min),
        spall_strength: spall.then_some(0.5 * density * wave_speed * (max_velocity - u_min)),
        final_velocity,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn analyse_works() {
        // A synthetic pullback record: rise to 500, fall to 300, recover to 420.
        let knots = [
            (0.0, 0.0),
            (1.0, 0.0),
            (1.1, 500.0),
            (2.0, 500.0),
            (2.5, 300.0),
            (3.0, 420.0),
            (4.0, 400.0),
        ];
        let mut rec = Vec::new();
        for w in knots.windows(2) {
            for k in 0..10 {
                let s = k as f64 / 10.0;
                rec.push((
                    w[0].0 + s * (w[1].0 - w[0].0),
                    w[0].1 + s * (w[1].1 - w[0].1),
                ));
            }
        }
        rec.push(knots[6]);
        let s = analyse(&rec, 7850.0, 5958.0).unwrap();
        assert_relative_eq!(s.max_velocity, 500.0);
        assert_relative_eq!(s.pullback_velocity.unwrap(), 300.0);
        assert_relative_eq!(s.time_of_pullback.unwrap(), 2.5);
        assert_relative_eq!(s.spall_strength.unwrap(), 0.5 * 7850.0 * 5958.0 * 200.0);
        // The last 5 % of [0, 4] is [3.8, 4]: samples 3.8, 3.9 (on the 420 → 400 ramp) and 4.0.
        assert_relative_eq!(
            s.final_velocity,
            (404.0 + 402.0 + 400.0) / 3.0,
            max_relative = 1e-12
        );
        // A square pulse that returns to rest has no pullback.
        let square: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64, if (30..60).contains(&i) { 500.0 } else { 0.0 }))
            .collect();
        let s = analyse(&square, 7850.0, 5958.0).unwrap();
        assert!(s.pullback_velocity.is_none() && s.spall_strength.is_none());
        assert_relative_eq!(s.time_of_max, 30.0);
    }

    #[test]
    fn analyse_handles_errors() {
        assert!(analyse(&[], 7850.0, 5958.0).is_none());
        let s = analyse(&[(0.0, 0.0)], 7850.0, 5958.0).unwrap();
        assert!(s.spall_strength.is_none());
    }
}
