//! Axis ticks a reader can read: plain numbers at "nice" steps, decades on log axes.
//!
//! ```text
//! linear: step = m · 10^k with m ∈ {1, 2, 2.5, 5}, the smallest ≥ (hi − lo) / target;
//!         ticks at the multiples of step in [lo, hi]; minor ticks at step/5 (step/4 for m = 2);
//!         labels with just the decimals the step needs, −0 written 0; when the largest tick
//!         magnitude is ≥ 1e4 or < 1e-2 the labels are scaled by 10^(−e) with e a multiple of
//!         3 and the axis title says "× 10^e"
//! log:    (the axis holds log10 of the data) majors at the decades 10^k in range (every j-th
//!         one when there are more than 8), minors at d·10^k, d = 2 … 9; a range without two
//!         decades falls back to the mantissas 1, 2, 5, then 1 … 9; labels 0.01 … 10000 in
//!         plain form, other decades as 10⁻⁵, 10⁶ (superscript exponents)
//! ```
//! This follows the usual choice of plotting libraries (matplotlib's `MaxNLocator` steps
//! 1, 2, 2.5, 5, 10 and `LogLocator` decades); the code is voidlab's own.

/// The ticks of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Major tick positions (in axis coordinates: log10 of the value on a log axis).
    pub major: Vec<f64>,
    /// Minor tick positions, without the majors.
    pub minor: Vec<f64>,
    /// One label per major tick.
    pub labels: Vec<String>,
    /// The power of ten the linear labels are scaled by (0: none); the axis title shows it.
    pub exponent: i32,
}

impl Ticks {
    /// The label of a major tick at `v` (axis coordinates), or "" if `v` is not one.
    pub fn label_of(&self, v: f64) -> String {
        let tol = 1e-9 * self.major.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
        self.major
            .iter()
            .position(|m| (m - v).abs() <= tol)
            .map(|i| self.labels[i].clone())
            .unwrap_or_default()
    }

    /// `title` with the scale factor appended when the labels are scaled ("f (× 10⁻³)").
    pub fn axis_title(&self, title: &str) -> String {
        if self.exponent == 0 {
            title.to_string()
        } else {
            format!("{title}  (× 10{})", superscript(self.exponent))
        }
    }
}

/// `n` in Unicode superscript digits (−3 → "⁻³").
pub fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// The nice step for `span` split into about `target` intervals.
pub fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span.abs() / target.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * mag)
}

/// Decimals needed to write multiples of `step` exactly (step 0.25 → 2, 50 → 0).
fn decimals(step: f64) -> usize {
    for d in 0..12 {
        let s = step * 10f64.powi(d);
        if (s - s.round()).abs() <= 1e-6 * s.abs().max(1.0) {
            return d as usize;
        }
    }
    12
}

/// `v` with `decimals` decimals, never "-0".
pub fn plain(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Linear ticks over `[lo, hi]`, about `target` intervals.
pub fn linear(lo: f64, hi: f64, target: usize) -> Ticks {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let step = nice_step(hi - lo, target);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let major: Vec<f64> = (first..=last.max(first))
        .map(|k| k as f64 * step)
        .filter(|v| *v >= lo - 1e-9 * step && *v <= hi + 1e-9 * step)
        .collect();
    let mantissa = step / 10f64.powf(step.log10().floor());
    let per = if (mantissa - 2.0).abs() < 1e-9 { 4 } else { 5 };
    let minor_step = step / per as f64;
    let mfirst = (lo / minor_step).ceil() as i64;
    let mlast = (hi / minor_step).floor() as i64;
    let minor: Vec<f64> = (mfirst..=mlast.max(mfirst))
        .filter(|k| k.rem_euclid(per) != 0)
        .map(|k| k as f64 * minor_step)
        .filter(|v| *v >= lo && *v <= hi)
        .collect();
    let biggest = major.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let exponent = if biggest >= 1e4 || (biggest > 0.0 && biggest < 1e-2) {
        3 * (biggest.log10() / 3.0).floor() as i32
    } else {
        0
    };
    let scale = 10f64.powi(-exponent);
    let d = decimals(step * scale);
    let labels = major.iter().map(|v| plain(v * scale, d)).collect();
    Ticks {
        major,
        minor,
        labels,
        exponent,
    }
}

/// Ticks of an angle axis in degrees over `[lo, hi]`: steps of 5, 10, 15, 30, 45 or 90°.
pub fn degrees(lo: f64, hi: f64, target: usize) -> Ticks {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let raw = (hi - lo) / target.max(1) as f64;
    let Some(step) = [5.0, 10.0, 15.0, 30.0, 45.0, 90.0]
        .into_iter()
        .find(|s| *s >= raw)
        .filter(|_| raw >= 2.0)
    else {
        return linear(lo, hi, target);
    };
    let (k0, k1) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
    let major: Vec<f64> = (k0..=k1).map(|k| k as f64 * step).collect();
    let minor_step = step
        / if step == 45.0 || step == 15.0 {
            3.0
        } else {
            2.0
        };
    let minor = ((lo / minor_step).ceil() as i64..=(hi / minor_step).floor() as i64)
        .map(|k| k as f64 * minor_step)
        .filter(|v| !major.iter().any(|m| (m - v).abs() < 1e-9))
        .collect();
    let labels = major.iter().map(|v| plain(*v, 0)).collect();
    Ticks {
        major,
        minor,
        labels,
        exponent: 0,
    }
}

/// The label of the value 10^k on a log axis.
pub fn decade_label(k: i32) -> String {
    if (-2..=4).contains(&k) {
        plain(10f64.powi(k), k.min(0).unsigned_abs() as usize)
    } else {
        format!("10{}", superscript(k))
    }
}

/// The label of the value m·10^k (m an integer mantissa) on a log axis.
fn mantissa_label(m: u32, k: i32) -> String {
    if m == 1 {
        return decade_label(k);
    }
    let v = m as f64 * 10f64.powi(k);
    if (-2..=4).contains(&k) {
        plain(v, (-k).max(0) as usize)
    } else {
        format!("{m}·10{}", superscript(k))
    }
}

/// Log ticks over `[lo, hi]`, given as log10 of the values.
pub fn log(lo: f64, hi: f64) -> Ticks {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let (k0, k1) = ((lo - 1e-9).ceil() as i32, (hi + 1e-9).floor() as i32);
    let decades = (k1 - k0 + 1).max(0);
    let at = |m: u32, k: i32| (m as f64).log10() + k as f64;
    let inside = |v: f64| v >= lo - 1e-9 && v <= hi + 1e-9;
    let (kl, kh) = (lo.floor() as i32, hi.ceil() as i32);
    if decades >= 2 {
        let every = ((decades + 7) / 8).max(1);
        let mut major = Vec::new();
        let mut labels = Vec::new();
        for k in k0..=k1 {
            if (k - k0) % every == 0 {
                major.push(k as f64);
                labels.push(decade_label(k));
            }
        }
        let minor = if every == 1 {
            (kl..=kh)
                .flat_map(|k| (2..10).map(move |m| at(m, k)))
                .filter(|v| inside(*v))
                .collect()
        } else {
            (k0..=k1)
                .filter(|k| (k - k0) % every != 0)
                .map(|k| k as f64)
                .collect()
        };
        return Ticks {
            major,
            minor,
            labels,
            exponent: 0,
        };
    }
    // less than two decades in range: mantissas 1, 2, 5, then every integer mantissa
    for set in [&[1u32, 2, 5][..], &[1, 2, 3, 4, 5, 6, 7, 8, 9][..]] {
        let mut major = Vec::new();
        let mut labels = Vec::new();
        for k in kl..=kh {
            for &m in set {
                let v = at(m, k);
                if inside(v) {
                    major.push(v);
                    labels.push(mantissa_label(m, k));
                }
            }
        }
        if major.len() >= 2 {
            let minor = (kl..=kh)
                .flat_map(|k| (1..10).map(move |m| (m, k)))
                .filter(|(m, _)| !set.contains(m))
                .map(|(m, k)| at(m, k))
                .filter(|v| inside(*v))
                .collect();
            return Ticks {
                major,
                minor,
                labels,
                exponent: 0,
            };
        }
    }
    // narrower than one mantissa step: linear ticks in the values, placed on the log axis
    let lin = linear(10f64.powf(lo), 10f64.powf(hi), 4);
    let keep: Vec<usize> = (0..lin.major.len())
        .filter(|&i| lin.major[i] > 0.0)
        .collect();
    Ticks {
        major: keep.iter().map(|&i| lin.major[i].log10()).collect(),
        minor: Vec::new(),
        labels: keep
            .iter()
            .map(|&i| {
                if lin.exponent == 0 {
                    lin.labels[i].clone()
                } else {
                    format!("{}·10{}", lin.labels[i], superscript(lin.exponent))
                }
            })
            .collect(),
        exponent: 0,
    }
}

/// A number for a table or a note: plain with 4 significant digits between 1e-2 and 1e4,
/// else in scientific form.
pub fn number(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-2..1e4).contains(&a) {
        let d = (3 - a.log10().floor() as i32).max(0) as usize;
        plain(v, d)
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether a label is written in scientific form.
    fn scientific(s: &str) -> bool {
        s.contains('e') || s.contains('E') || s.contains("10⁻") || s.contains('·')
    }

    #[test]
    fn linear_ticks_are_plain_in_range() {
        // every magnitude between 1e-2 and 1e4, over many spans: plain labels, no -0
        for lo_exp in -2..4 {
            for frac in [1.0, 1.7, 3.3, 7.9] {
                let hi = frac * 10f64.powi(lo_exp);
                for lo in [0.0, -hi, 0.5 * hi, -0.3 * hi] {
                    let t = linear(lo, hi, 6);
                    assert!(t.major.len() >= 2, "{lo}..{hi}: {t:?}");
                    assert_eq!(t.exponent, 0, "{lo}..{hi}: {t:?}");
                    for l in &t.labels {
                        assert!(!scientific(l), "{lo}..{hi}: {l}");
                        let zero = l.parse::<f64>().unwrap() == 0.0;
                        assert!(!(zero && l.starts_with('-')), "{lo}..{hi}: {l}");
                    }
                    // labels are distinct and parse back to the ticks
                    for (v, l) in t.major.iter().zip(&t.labels) {
                        let back: f64 = l.parse().unwrap();
                        assert!((back - v).abs() <= 1e-9 * hi, "{v} {l}");
                    }
                }
            }
        }
    }

    #[test]
    fn linear_ticks_have_nice_steps() {
        let t = linear(-1.0, 1.0, 8);
        assert_eq!(
            t.labels,
            ["-1.00", "-0.75", "-0.50", "-0.25", "0.00", "0.25", "0.50", "0.75", "1.00"]
        );
        assert!(t.labels.iter().all(|l| l != "-0.00"));
        let t = linear(0.0, 600.0, 6);
        assert_eq!(t.labels, ["0", "100", "200", "300", "400", "500", "600"]);
        assert_eq!(t.minor.len(), 24);
        let t = linear(0.0, 0.5, 5);
        assert_eq!(t.labels, ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5"]);
        // the Lode axis from -1 to 1: the middle tick is "0"
        let t = linear(-1.05, 1.05, 4);
        assert!(t.labels.contains(&"0.0".to_string()) || t.labels.contains(&"0".to_string()));
        assert!(!t
            .labels
            .iter()
            .any(|l| l.starts_with("-0") && l.parse::<f64>().unwrap() == 0.0));
    }

    #[test]
    fn linear_ticks_scale_outside_the_plain_range() {
        let t = linear(0.0, 6e8, 6);
        assert_eq!(t.exponent, 6);
        assert_eq!(t.labels, ["0", "100", "200", "300", "400", "500", "600"]);
        assert_eq!(t.axis_title("stress"), "stress  (× 10⁶)");
        let t = linear(1e-3, 4e-3, 3);
        assert_eq!(t.exponent, -3);
        assert_eq!(t.labels, ["1", "2", "3", "4"]);
        // a constant-size tiny range
        let t = linear(-5e-31, 5e-31, 4);
        assert!(t.labels.iter().all(|l| !scientific(l)), "{t:?}");
    }

    #[test]
    fn log_ticks_are_decades() {
        let t = log(-1.2, 3.4);
        assert_eq!(t.major, [-1.0, 0.0, 1.0, 2.0, 3.0]);
        assert_eq!(t.labels, ["0.1", "1", "10", "100", "1000"]);
        assert!(t.minor.contains(&2f64.log10()));
        // 7, 8, 9 × 0.01; 2 … 9 × 0.1, 1, 10, 100; 2000
        assert_eq!(t.minor.len(), 3 + 4 * 8 + 1);
        let t = log(-9.0, -3.0);
        assert_eq!(t.labels[0], "10⁻⁹");
        assert_eq!(t.labels.last().unwrap(), "10⁻³");
        // many decades: every second one, unlabelled decades as minors
        let t = log(-16.0, 2.0);
        assert!(t.major.len() <= 10);
        assert!(t.major.iter().all(|v| v.fract() == 0.0));
        // under two decades: 1-2-5
        let t = log(-1.3, -0.1);
        assert_eq!(t.labels, ["0.1", "0.2", "0.5"]);
    }

    #[test]
    fn log_ticks_handle_narrow_ranges() {
        let t = log(0.31, 0.36);
        assert!(t.major.len() >= 2, "{t:?}");
        assert!(t.labels.iter().all(|l| !scientific(l)), "{t:?}");
    }

    #[test]
    fn degree_ticks_step_by_common_angles() {
        let t = degrees(-2.0, 358.0, 8);
        assert_eq!(
            t.labels,
            ["0", "45", "90", "135", "180", "225", "270", "315"]
        );
        let t = degrees(-1.0, 91.0, 6);
        assert_eq!(t.labels, ["0", "30", "60", "90"]);
    }

    #[test]
    fn numbers_are_plain_in_range() {
        assert_eq!(number(0.5), "0.5000");
        assert_eq!(number(123.456), "123.5");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(2e9), "2.000e9");
        assert_eq!(superscript(-12), "⁻¹²");
    }
}
