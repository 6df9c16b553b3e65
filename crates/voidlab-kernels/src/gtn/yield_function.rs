//! The GTN yield function in an overflow-free logarithmic form, with its derivatives
//! (theory A.2).
//!
//! Φ itself overflows: at σ_m = 100 GPa on a σ_y = 207 MPa matrix, x = 3 q2 σ_m/(2 σ_y) ≈ 725
//! and cosh x > f64::MAX. The return map therefore works with
//!
//! ```text
//! S   = (q/σ_y)² + 2 q1 f* cosh x          (> 0, evaluated through ln S by log-sum-exp)
//! R_Φ = ln S − ln(1 + q3 f*²)              (zero exactly where Φ = 0, ≈ |x| far outside)
//! ```
//!
//! and with ratios to S (â = (q/σ_y)²/S, ĉ = 2q1f* cosh x/S, ŝ = 2q1f* sinh x/S ∈ [−1, 1]),
//! which stay bounded for any input. Φ = (1 + q3 f*²) expm1(R_Φ).

/// Largest exponent passed to `exp` (e^700 ≈ 1e304 is still finite).
const MAX_EXPONENT: f64 = 700.0;
/// |x| up to which cosh x, sinh x and S are formed directly (e^300 ≈ 2e130, squares finite).
const FAST_LIMIT: f64 = 300.0;

/// The GTN yield terms at (σ_m, q, σ_y, f*) in ratio-to-S form, with their partial
/// derivatives (theory A.2, scaled as described in the module documentation).
#[derive(Debug, Clone, Copy)]
pub(crate) struct YieldTerms {
    /// x = 3 q2 σ_m/(2 σ_y).
    pub x: f64,
    /// 1/σ_y (every derivative carries it; one division per evaluation).
    pub inv_sy: f64,
    /// 1/S.
    pub inv_s: f64,
    /// â = (q/σ_y)²/S.
    pub a_hat: f64,
    /// ŝ = 2 q1 f* sinh x / S.
    pub s_hat: f64,
    /// ĉ = 2 q1 f* cosh x / S.
    pub c_hat: f64,
    /// ĉ_f = 2 q1 cosh x / S = ∂ln S/∂f* (bounded by e^700).
    pub c_f: f64,
    /// p = (q/σ_y)/S.
    pub p: f64,
    /// tanh x.
    pub tanh_x: f64,
    /// Φ/(1 + q3 f*²) = S/(1 + q3 f*²) − 1 (+∞ far outside in the log form).
    pub phi_ratio: f64,
    /// R_Φ when the log-sum-exp form was used (NaN in the direct form: see [`Self::r_phi`]).
    r_phi_log: f64,
}

impl YieldTerms {
    /// Evaluates the terms. `fs` is f* ≥ 0, `sy` > 0, `q` ≥ 0.
    ///
    /// For |x| ≤ 300 (no overflow possible) the ratios are formed directly from one `exp`
    /// (R_Φ then costs an `ln_1p` on demand); beyond, the log-sum-exp form below is used.
    /// Both are the same formulas.
    #[inline]
    pub fn new(q1: f64, q2: f64, q3: f64, sm: f64, q: f64, sy: f64, fs: f64) -> Self {
        let inv_sy = 1.0 / sy;
        let x = 1.5 * q2 * sm * inv_sy;
        let u = q * inv_sy;
        if x.abs() <= FAST_LIMIT && (u > 1e-150 || fs > 1e-300) {
            let e = x.exp();
            let ei = 1.0 / e;
            let ch = 0.5 * (e + ei);
            let sh = 0.5 * (e - ei);
            let a = u * u;
            let c = 2.0 * q1 * fs * ch;
            let s = a + c;
            let inv_s = 1.0 / s;
            let shift = 1.0 + q3 * fs * fs;
            return Self {
                x,
                inv_sy,
                inv_s,
                a_hat: a * inv_s,
                s_hat: 2.0 * q1 * fs * sh * inv_s,
                c_hat: c * inv_s,
                c_f: 2.0 * q1 * ch * inv_s,
                p: u * inv_s,
                tanh_x: sh / ch,
                phi_ratio: (s - shift) / shift,
                r_phi_log: f64::NAN,
            };
        }
        Self::new_log(q1, q3, x, u, fs, inv_sy)
    }

    /// The overflow-free log-sum-exp evaluation (any x).
    #[cold]
    fn new_log(q1: f64, q3: f64, x: f64, u: f64, fs: f64, inv_sy: f64) -> Self {
        let ax = x.abs();
        // ln cosh|x| = |x| + ln(1 + e^{−2|x|}) − ln 2, exact and overflow-free
        let ln_cosh = ax + (-2.0 * ax).exp().ln_1p() - std::f64::consts::LN_2;
        let ln_a = if u > 0.0 {
            2.0 * u.ln()
        } else {
            f64::NEG_INFINITY
        };
        let ln_c = if fs > 0.0 {
            (2.0 * q1 * fs).ln() + ln_cosh
        } else {
            f64::NEG_INFINITY
        };
        let hi = ln_a.max(ln_c);
        let ln_s = if hi == f64::NEG_INFINITY {
            // q = 0 and f* = 0: the von Mises origin; floor keeps R_Φ finite and negative
            -MAX_EXPONENT
        } else {
            (hi + ((ln_a - hi).exp() + (ln_c - hi).exp()).ln()).max(-MAX_EXPONENT)
        };
        let inv_s = (-ln_s).min(MAX_EXPONENT).exp();
        let a_hat = (ln_a - ln_s).exp();
        let c_hat = (ln_c - ln_s).exp();
        let tanh_x = x.tanh();
        let s_hat = c_hat * tanh_x;
        let c_f = ((2.0 * q1).ln() + ln_cosh - ln_s).min(MAX_EXPONENT).exp();
        let p = u * inv_s;
        let r_phi = ln_s - (q3 * fs * fs).ln_1p();
        Self {
            x,
            inv_sy,
            inv_s,
            a_hat,
            s_hat,
            c_hat,
            c_f,
            p,
            tanh_x,
            phi_ratio: r_phi.exp_m1(),
            r_phi_log: r_phi,
        }
    }

    /// The residual R_Φ = ln S − ln(1 + q3 f*²) (zero where Φ = 0, ≈ |x| far outside).
    #[inline]
    pub fn r_phi(&self) -> f64 {
        if self.r_phi_log.is_nan() {
            self.phi_ratio.ln_1p()
        } else {
            self.r_phi_log
        }
    }

    /// ln S = R_Φ + ln(1 + q3 f*²) (the return map needs only R_Φ).
    #[cfg(test)]
    pub fn ln_s(&self, q3: f64, fs: f64) -> f64 {
        self.r_phi() + (q3 * fs * fs).ln_1p()
    }

    /// Φ = (1 + q3 f*²) expm1(R_Φ), the plain yield function of theory A.2 (may be +∞ far outside).
    pub fn phi(&self, q3: f64, fs: f64) -> f64 {
        (1.0 + q3 * fs * fs) * self.phi_ratio
    }

    /// ∂ln S/∂(σ_m, q, σ_y, f*).
    ///
    /// ```text
    /// ∂lnS/∂σ_m = (3q2/(2σ_y)) ŝ,  ∂lnS/∂q = 2p/σ_y,  ∂lnS/∂σ_y = −(2â + x ŝ)/σ_y,  ∂lnS/∂f* = ĉ_f
    /// ```
    #[inline]
    pub fn d_ln_s(&self, q2: f64) -> [f64; 4] {
        let w = self.inv_sy;
        [
            1.5 * q2 * w * self.s_hat,
            2.0 * self.p * w,
            -(2.0 * self.a_hat + self.x * self.s_hat) * w,
            self.c_f,
        ]
    }

    /// ∂ŝ/∂(σ_m, q, σ_y, f*), given `dl` = ∂ln S.
    ///
    /// ```text
    /// ∂ŝ/∂σ_m = (3q2/(2σ_y))(ĉ − ŝ²),  ∂ŝ/∂q = −ŝ ∂lnS/∂q,
    /// ∂ŝ/∂σ_y = −ĉ x/σ_y − ŝ ∂lnS/∂σ_y,  ∂ŝ/∂f* = ĉ_f (tanh x − ŝ)
    /// ```
    #[inline]
    pub fn d_s_hat(&self, q2: f64, dl: &[f64; 4]) -> [f64; 4] {
        let w = self.inv_sy;
        [
            1.5 * q2 * w * (self.c_hat - self.s_hat * self.s_hat),
            -self.s_hat * dl[1],
            -self.c_hat * self.x * w - self.s_hat * dl[2],
            self.c_f * (self.tanh_x - self.s_hat),
        ]
    }

    /// ∂p/∂(σ_m, q, σ_y, f*), given `dl` = ∂ln S.
    ///
    /// ```text
    /// ∂p/∂σ_m = −p ∂lnS/∂σ_m,  ∂p/∂q = (1/S − 2p²)/σ_y,  ∂p/∂σ_y = −p/σ_y − p ∂lnS/∂σ_y,  ∂p/∂f* = −p ĉ_f
    /// ```
    #[inline]
    pub fn d_p(&self, dl: &[f64; 4]) -> [f64; 4] {
        let w = self.inv_sy;
        [
            -self.p * dl[0],
            (self.inv_s - 2.0 * self.p * self.p) * w,
            -self.p * w - self.p * dl[2],
            -self.p * dl[3],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain_phi(q: [f64; 3], sm: f64, qv: f64, sy: f64, fs: f64) -> f64 {
        (qv / sy).powi(2) + 2.0 * q[0] * fs * (1.5 * q[1] * sm / sy).cosh() - 1.0 - q[2] * fs * fs
    }

    #[test]
    fn yield_terms_work() {
        let q = [1.5, 1.0, 2.25];
        let sy = 2.07e8;
        for &(sm, qv, fs) in &[
            (1.0e8, 1.5e8, 0.01),
            (-3.0e8, 0.5e8, 0.2),
            (4.0e8, 0.0, 0.05),
            (0.0, 2.1e8, 0.0),
        ] {
            let t = YieldTerms::new(q[0], q[1], q[2], sm, qv, sy, fs);
            let phi = plain_phi(q, sm, qv, sy, fs);
            assert!((t.phi(q[2], fs) - phi).abs() < 1e-14 * (1.0 + phi.abs()));
            // partial derivatives of ln S against central differences
            let dl = t.d_ln_s(q[1]);
            let ds = t.d_s_hat(q[1], &dl);
            let dp = t.d_p(&dl);
            let base = [sm, qv, sy, fs];
            let steps = [1e-6 * sy, 1e-6 * sy, 1e-6 * sy, 1e-7];
            for k in 0..4 {
                // q ≥ 0 and f* ≥ 0 are the domain: no central difference across 0
                if (k == 3 && fs == 0.0) || (k == 1 && qv == 0.0) {
                    continue;
                }
                let mut hi = base;
                let mut lo = base;
                hi[k] += steps[k];
                lo[k] -= steps[k];
                let th = YieldTerms::new(q[0], q[1], q[2], hi[0], hi[1], hi[2], hi[3]);
                let tl = YieldTerms::new(q[0], q[1], q[2], lo[0], lo[1], lo[2], lo[3]);
                let fd = |a: f64, b: f64| (a - b) / (2.0 * steps[k]);
                let scale = [1.0 / sy, 1.0 / sy, 1.0 / sy, 1.0][k];
                let tol = 1e-7 * scale.max(dl[k].abs());
                let (ln_s_hi, ln_s_lo) = (th.ln_s(q[2], hi[3]), tl.ln_s(q[2], lo[3]));
                assert!((fd(ln_s_hi, ln_s_lo) - dl[k]).abs() < tol, "lnS k={k}");
                assert!((fd(th.s_hat, tl.s_hat) - ds[k]).abs() < 1e-7 * scale.max(ds[k].abs()));
                if qv > 0.0 {
                    assert!(
                        (fd(th.p, tl.p) - dp[k]).abs() < 1e-6 * (scale * t.p).max(dp[k].abs()),
                        "p k={k}: {} vs {}",
                        fd(th.p, tl.p),
                        dp[k]
                    );
                }
            }
        }
    }

    #[test]
    fn fast_and_log_forms_agree_works() {
        // the direct form (|x| ≤ 300) and the log-sum-exp form are the same formulas
        let (q1, q2, q3, sy) = (1.5, 1.0, 2.25, 2.07e8);
        for &(sm, q, fs) in &[
            (1e8, 1.5e8, 0.01),
            (-4e9, 3e7, 1e-12),
            (4.1e10, 2e8, 0.3),
            (0.0, 2e8, 0.05),
        ] {
            let fast = YieldTerms::new(q1, q2, q3, sm, q, sy, fs);
            let slow = YieldTerms::new_log(q1, q3, 1.5 * q2 * sm / sy, q / sy, fs, 1.0 / sy);
            let pairs = [
                (fast.r_phi(), slow.r_phi()),
                (fast.phi_ratio, slow.phi_ratio),
                (fast.a_hat, slow.a_hat),
                (fast.s_hat, slow.s_hat),
                (fast.c_hat, slow.c_hat),
                (fast.c_f, slow.c_f),
                (fast.p, slow.p),
                (fast.tanh_x, slow.tanh_x),
                (fast.ln_s(q3, fs), slow.ln_s(q3, fs)),
            ];
            for (k, (a, b)) in pairs.iter().enumerate() {
                assert!(
                    (a - b).abs() <= 1e-13 * (a.abs() + 1e-300).max(1e-13),
                    "{k}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn yield_terms_handle_errors() {
        // 100 GPa mean stress on a 207 MPa matrix: plain cosh overflows, the log form does not
        let (sy, sm) = (2.07e8_f64, 1.0e11_f64);
        assert!((1.5 * sm / sy).cosh().is_infinite());
        let t = YieldTerms::new(1.5, 1.0, 2.25, sm, 1e9, sy, 0.01);
        assert!(t.r_phi().is_finite() && t.r_phi() > 700.0);
        assert!(t.s_hat.is_finite() && t.c_f.is_finite() && t.p.is_finite());
        assert_eq!(t.phi(2.25, 0.01), f64::INFINITY);
        let t = YieldTerms::new(1.5, 1.0, 2.25, -sm, 0.0, sy, 0.0);
        assert!(t.r_phi().is_finite() && t.r_phi() < 0.0);
        assert!(t.c_f.is_finite());
        assert_eq!(t.s_hat, 0.0);
    }
}
