//! The yield residuals R1 (normality) and R2 (consistency) of theory A.5, divided by S.

use crate::gtn::yield_function::YieldTerms;

/// Below this |Φ/(1 + q3 f*²)| the reduced iteration takes R2 = Φ/(1 + q3 f*²) itself.
///
/// It has the same root as the logarithmic R2 = ln(1 + Φ/(1 + q3 f*²)), the same value to
/// second order and the same Jacobian row up to the factor 1 + Φ/(1 + q3 f*²), and needs no
/// logarithm: every iterate of a typical step is below it, which saved five `ln` per plastic
/// update. Far outside, R2 stays the overflow-free logarithm that makes Newton global.
pub(super) const LINEAR_YIELD_RESIDUAL: f64 = 0.5;

/// Residuals R1, R2, their magnitudes and their partials in (σ_m, q, σ_y, f*).
pub(super) struct YieldResiduals {
    pub(super) r1: f64,
    pub(super) m1: f64,
    pub(super) d1: [f64; 4],
    pub(super) d2: [f64; 4],
    pub(super) terms: YieldTerms,
}

#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn yield_residuals(
    q1: f64,
    q2: f64,
    q3: f64,
    dev: f64,
    deq: f64,
    sm: f64,
    q: f64,
    sy: f64,
    fs: f64,
) -> YieldResiduals {
    let t = YieldTerms::new(q1, q2, q3, sm, q, sy, fs);
    let dl = t.d_ln_s(q2);
    let ds = t.d_s_hat(q2, &dl);
    let dp = t.d_p(&dl);
    let r1 = 2.0 * dev * t.p - 1.5 * q2 * deq * t.s_hat;
    // The last term is a floor for pure shear, where R1 = 2Δε_v p alone and its relative
    // size cannot shrink below rounding. It is ŝ's cosh twin, so it resolves Δε_v to 1e-16 of
    // the growth scale f* Δε_q, not of Δε_q: an absolute floor accepted Δε_v = 0 for every
    // f ≲ 1e-16 sinh x, and voids that small never grew (docs/notes/gtn.md, "Tiny porosity").
    let m1 = (2.0 * dev * t.p).abs()
        + (1.5 * q2 * deq * t.s_hat).abs()
        + 1e-3 * (1.5 * q2 * deq * t.c_hat).abs();
    let mut d1 = [0.0; 4];
    for k in 0..4 {
        d1[k] = 2.0 * dev * dp[k] - 1.5 * q2 * deq * ds[k];
    }
    let d2 = [
        dl[0],
        dl[1],
        dl[2],
        dl[3] - 2.0 * q3 * fs / (1.0 + q3 * fs * fs),
    ];
    YieldResiduals {
        r1,
        m1,
        d1,
        d2,
        terms: t,
    }
}

impl YieldResiduals {
    /// R2 in the logarithmic form, ln S − ln(1 + q3 f*²) (theory A.5's R2 over S).
    #[inline]
    pub(super) fn r2_log(&self) -> f64 {
        self.terms.r_phi()
    }
}
