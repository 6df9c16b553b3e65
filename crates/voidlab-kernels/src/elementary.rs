//! Elementary functions on the return map's critical path.
//!
//! The GTN return map is latency-bound: each Newton iterate waits for the porosity
//! f(Δε_v) = f_n − (1 − f_n) expm1(−Δε_v), and glibc's `expm1` (a division and a long chain)
//! was 15 % of a plastic update's cycles. Volumetric increments of a step are small, so a
//! short polynomial evaluated in parallel (Estrin) serves them; anything else goes to `std`.

/// |x| up to which [`exp_m1`] uses its polynomial.
const SMALL: f64 = 1.0 / 16.0;

/// eˣ − 1, accurate to about one ulp for every x, fast for |x| ≤ 1/16.
///
/// ```text
/// x = ±0:      ±0
/// |x| ≤ 1/16:  eˣ − 1 = x + x² Σ_{k=0}^{8} x^k/(k + 2)!    (truncation ≤ |x|¹⁰/11! < 3e-20 |x|)
/// otherwise:   f64::exp_m1
/// ```
/// The polynomial is evaluated by Estrin's scheme (depth 4 instead of Horner's 9); its
/// rounding error is below 0.1 ulp of x, so the result is the final sum's rounding.
#[inline]
pub fn exp_m1(x: f64) -> f64 {
    // expm1(±0) = ±0 exactly (the polynomial's sum would turn −0 into +0); NaN takes std
    if x == 0.0 {
        return x;
    }
    if x.is_nan() || x.abs() > SMALL {
        return x.exp_m1();
    }
    const C: [f64; 9] = [
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
    ];
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let a0 = C[0] + C[1] * x;
    let a1 = C[2] + C[3] * x;
    let a2 = C[4] + C[5] * x;
    let a3 = C[6] + C[7] * x;
    let b0 = a0 + a1 * x2;
    let b1 = a2 + a3 * x2;
    let p = (b0 + b1 * x4) + C[8] * x8;
    x + x2 * p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let spacing = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
        (a - b).abs() / spacing
    }

    #[test]
    fn exp_m1_works() {
        // against std over the polynomial's range, at both ends and across decades
        let mut worst: f64 = 0.0;
        for i in 0..=20_000 {
            let x = SMALL * (2.0 * f64::from(i) / 20_000.0 - 1.0);
            worst = worst.max(ulps(exp_m1(x), x.exp_m1()));
        }
        for e in 1..300 {
            let x = 10f64.powi(-e);
            worst = worst.max(ulps(exp_m1(x), x.exp_m1()));
            worst = worst.max(ulps(exp_m1(-x), (-x).exp_m1()));
        }
        assert!(worst <= 1.0, "worst {worst} ulp");
        // signed zero and subnormals pass through exactly
        assert_eq!(exp_m1(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(exp_m1(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(exp_m1(5e-324), 5e-324);
        // outside the polynomial: std itself
        for x in [SMALL * 1.000001, -0.5, 3.0, 700.0, -745.0] {
            assert_eq!(exp_m1(x), x.exp_m1());
        }
    }

    #[test]
    fn exp_m1_handles_errors() {
        assert!(exp_m1(f64::NAN).is_nan());
        assert_eq!(exp_m1(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp_m1(f64::NEG_INFINITY), -1.0);
        assert_eq!(exp_m1(1e6), f64::INFINITY);
    }
}
