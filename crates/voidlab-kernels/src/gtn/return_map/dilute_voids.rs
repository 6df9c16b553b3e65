//! The dilute-void branch: voids too small to change the yield function leave the stress at
//! von Mises radial return, and normality makes their growth linear in f (theory A.5).

use super::reduced::Reduced;
use super::trial::{Plastic, Return};
use crate::gtn::porosity::CoalescenceLaw;

/// Largest 2 q1 f cosh x for which the voids are dilute (see [`dilute_voids`]).
const DILUTE_VOIDS: f64 = 1e-18;
/// Largest growth factor c handled by [`dilute_voids`]; beyond it f_{n+1} = f_n/(1 − c) is
/// near the fold at c = 1 and the general solve decides.
const DILUTE_GROWTH: f64 = 0.5;

/// What [`dilute_voids`] found.
pub(super) enum Dilute {
    /// The dilute closed form.
    Solved(Return),
    /// Dilute voids with c ≥ 1: backward Euler has no root near f_n (its growth f_n/(1 − c)
    /// has passed the fold), so Newton from the trial state cannot converge.
    PastFold,
    /// Not dilute, or near the fold: the general solve decides.
    No,
}

/// The dilute-void branch (no hardening, no nucleation): voids so small that they change the
/// yield function below rounding, 2 q1 f cosh x ≤ 1e-18, leave the stress at von Mises radial
/// return, and normality then makes their growth linear in f (backward Euler in time):
///
/// ```text
/// Δε_q = (q_tr − σ_y)/(3G),   q = σ_y,   c = (3/2) q1 q2 sinh(x_tr) Δε_q
/// Δε_v = c f_{n+1},   f_{n+1} = f_n/(1 − c)      (|c| ≤ ½, f_{n+1} still dilute)
/// ```
///
/// This is the root of the 2×2 system to rounding (its R1 and R4 at S = (q/σ_y)² + O(1e-18)),
/// without the Newton iterations that the compacted voids of a flyer-plate target (f ~ 1e-35,
/// every plastic step of the compressive pulse) would cost; it also resolves Δε_v relative
/// to f, which an absolute tolerance could not.
pub(super) fn dilute_voids<C: CoalescenceLaw>(sys: &Reduced<'_, C>) -> Dilute {
    let trial = &sys.trial;
    let [q1, q2, _] = sys.q;
    let sy = sys.sy;
    // cosh x ≥ 1: the cheap test first, so that porous points pay one comparison
    if 2.0 * q1 * trial.f > DILUTE_VOIDS || sys.pinned || trial.q <= sy {
        return Dilute::No;
    }
    let x = 1.5 * q2 * trial.sm / sy;
    // |x| ≤ 40 keeps cosh finite and is far beyond any dilute plastic state
    if x.abs() > 40.0 {
        return Dilute::No;
    }
    let cosh = x.cosh();
    if 2.0 * q1 * trial.f * cosh > DILUTE_VOIDS {
        return Dilute::No;
    }
    let three_g = 3.0 * sys.g;
    let deq = (trial.q - sy) / three_g;
    let growth = 1.5 * q1 * q2 * x.sinh();
    let c = growth * deq;
    if c >= 1.0 {
        return Dilute::PastFold;
    }
    if c.abs() > DILUTE_GROWTH {
        return Dilute::No;
    }
    let f = trial.f / (1.0 - c);
    if 2.0 * q1 * f * cosh > DILUTE_VOIDS {
        return Dilute::No;
    }
    let dev = c * f;
    let sm = trial.sm - sys.k * dev;
    let q = sy;
    let (fs, kappa) = sys.coalescence.effective(f);
    // dΔε_v = f_n/(1 − c)² dc,  dc/dσ_m,tr = (3 q2/(2σ_y)) coth(x) c,  dc/dq_tr = growth/(3G)
    let dev_dc = trial.f / ((1.0 - c) * (1.0 - c));
    let dc_dsm = 1.5 * q2 / sy * 1.5 * q1 * q2 * cosh * deq;
    Dilute::Solved(Return::Plastic(Plastic {
        dev,
        deq,
        em: trial.em + (sm * dev + q * deq) / ((1.0 - f) * sy),
        f,
        sm,
        q,
        sy,
        fs,
        kappa,
        nucleating: false,
        stress_rate: 0.0,
        sensitivity: Some([
            [dev_dc * dc_dsm, dev_dc * growth / three_g],
            [0.0, 1.0 / three_g],
        ]),
    }))
}
