//! The porosity of the step as an explicit function of Δε_v (theory A.4), and its inverse.

use crate::elementary;
use crate::gtn::parameters::PorosityUpdate;

/// Porosity as an explicit function of Δε_v at a fixed nucleated fraction ΔF, with df/dΔε_v.
///
/// ```text
/// exponential:    f = f_n − (1 − f_n) expm1(−Δε_v) + ΔF,   f' = (1 − f_n) e^{−Δε_v}
/// backward Euler: f = (f_n + Δε_v + ΔF)/(1 + Δε_v),        f' = (1 − f_n − ΔF)/(1 + Δε_v)²
/// ```
#[inline]
pub(super) fn explicit_porosity(
    update: PorosityUpdate,
    fn_: f64,
    nucleated: f64,
    dev: f64,
) -> (f64, f64) {
    match update {
        PorosityUpdate::Exponential => {
            let growth = (1.0 - fn_) * elementary::exp_m1(-dev);
            (fn_ - growth + nucleated, (1.0 - fn_) + growth)
        }
        PorosityUpdate::BackwardEuler => {
            let d = 1.0 + dev;
            (
                (fn_ + dev + nucleated) / d,
                (1.0 - fn_ - nucleated) / (d * d),
            )
        }
    }
}

/// d²f/dΔε_v² of [`explicit_porosity`], given f' = df/dΔε_v there.
///
/// ```text
/// exponential:    f'' = −f'
/// backward Euler: f'' = −2 f'/(1 + Δε_v)
/// ```
#[inline]
pub(super) fn porosity_curvature(update: PorosityUpdate, dev: f64, df: f64) -> f64 {
    match update {
        PorosityUpdate::Exponential => -df,
        PorosityUpdate::BackwardEuler => -2.0 * df / (1.0 + dev),
    }
}

/// Inverse of [`explicit_porosity`]: the Δε_v that gives porosity f.
#[inline]
pub(super) fn volumetric_of_porosity(
    update: PorosityUpdate,
    fn_: f64,
    nucleated: f64,
    f: f64,
) -> f64 {
    match update {
        // ln_1p keeps a small growth part accurate when f and ΔF nearly cancel
        PorosityUpdate::Exponential => (-fn_).ln_1p() - (nucleated - f).ln_1p(),
        PorosityUpdate::BackwardEuler => (f - fn_ - nucleated) / (1.0 - f),
    }
}

/// A Newton step in ln f: f_new = exp(ln f + Δ ln f).
///
/// Out of line on purpose: inlined, LLVM hoists the (speculatable) `ln` above the branch that
/// chooses the ln f iteration, and every Newton iteration paid for a logarithm it did not use.
#[cold]
#[inline(never)]
pub(super) fn log_step(f: f64, d_ln_f: f64) -> f64 {
    (f.ln() + d_ln_f).exp()
}
