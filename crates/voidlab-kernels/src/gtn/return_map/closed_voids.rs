//! The closed-void branches of compaction: the voids close within the step, and the rest of
//! the step is von Mises (theory A.5, B.7).

use super::porosity_update::volumetric_of_porosity;
use super::reduced::Reduced;
use super::trial::{Plastic, Return, Trial};
use crate::error::MaterialError;
use crate::gtn::behaviour::Gtn;
use crate::gtn::hardening::{HardeningLaw, MIN_FLOW_STRESS_FRACTION};
use crate::gtn::porosity::{CoalescenceLaw, NucleationLaw};
use crate::gtn::yield_function::YieldTerms;

/// Porosity below which compacted voids count as closed (f is then set to 0 exactly).
///
/// The exact compressive solution has f > 0 for any finite step, but f decays like
/// exp(−3 q2 |σ_m|/(2σ_y)); at 1e-100 the voids hold less than a googolth of the volume and the
/// hydrostatic limit (≈ 150 σ_y) would soon underflow f.
pub(crate) const CLOSED_POROSITY: f64 = 1e-100;

/// The closed-void branch of compaction (no hardening, no nucleation): when even f = 1e-100
/// cannot bring the trial mean stress onto the surface, the voids close completely within the
/// step and the rest of the step is von Mises.
///
/// ```text
/// |σ_m,tr − K Δε_v,c| > σ_m,lim(1e-100),  Δε_v,c = Δε_v(f = 0)  ⇒  f = 0, σ_m = σ_m,tr − K Δε_v,c,
/// Δε_q = max(0, (q_tr − σ_y)/(3G)),   Δε_M = (σ_m Δε_v,c + q Δε_q)/σ_y
/// ```
///
/// `force` skips the test (used when the bracketing solve finds no root in compression).
/// `sy` and `nucleated` are the frozen flow stress and nucleated fraction of the reduced solve.
pub(super) fn closed_voids<C: CoalescenceLaw>(sys: &Reduced<'_, C>, force: bool) -> Option<Return> {
    let trial = &sys.trial;
    if trial.sm >= 0.0 {
        return None;
    }
    let [q1, q2, q3] = sys.q;
    let update = sys.update;
    let sy = sys.sy;
    if !force {
        let dev_limit = volumetric_of_porosity(update, trial.f, sys.nucleated, CLOSED_POROSITY);
        let (fs_limit, _) = sys.coalescence.effective(CLOSED_POROSITY);
        let sm_limit = trial.sm - sys.k * dev_limit;
        // removing (almost) all voids must leave the point in compression, outside the
        // porous surface of f = 1e-100; otherwise the root lies at a larger f
        if sm_limit >= 0.0 {
            return None;
        }
        let t = YieldTerms::new(q1, q2, q3, sm_limit, 0.0, sy, fs_limit);
        if t.phi_ratio <= 0.0 {
            return None;
        }
    }
    let model_bulk = sys.k;
    let model_shear = sys.g;
    let dev = volumetric_of_porosity(update, trial.f, sys.nucleated, 0.0);
    let sm = trial.sm - model_bulk * dev;
    if sm >= 0.0 {
        return None;
    }
    let three_g = 3.0 * model_shear;
    let deq = ((trial.q - sy) / three_g).max(0.0);
    let q = trial.q - three_g * deq;
    let (fs, kappa) = sys.coalescence.effective(0.0);
    Some(Return::Plastic(Plastic {
        dev,
        deq,
        em: trial.em + (sm * dev + q * deq) / sy,
        f: 0.0,
        sm,
        q,
        sy,
        fs,
        kappa,
        nucleating: false,
        stress_rate: 0.0,
        sensitivity: Some([
            [0.0, 0.0],
            [0.0, if deq > 0.0 { 1.0 / three_g } else { 0.0 }],
        ]),
    }))
}

/// The closed-void branch with hardening (see [`closed_voids`]): the voids close within the
/// step (Δε_v,c fixed); nucleation is suppressed in such a step (its voids would be closed by
/// the same compression); the rest is von Mises with linear hardening, R3 at f = 0:
///
/// ```text
/// W_v = σ_m Δε_v,c,  Δε_M σ_y(ε_M,n + Δε_M) = W_v + q Δε_q,
/// plastic: q = σ_y,n + H Δε_M,  Δε_q = (q_tr − q)/(3G);   elastic deviator: Δε_q = 0
/// ```
/// `NoSolution` when a softening matrix has no root Δ of Δ(σ_y,n + HΔ) = W_v (the step must
/// be cut); `Failed` with a NaN ε_M when closing the voids would leave the point in tension
/// (not a closed-void step), and `Failed` at ε_M when σ_y falls below its floor.
pub(super) fn closed_full<H, C, N>(
    model: &Gtn<H, C, N>,
    trial: &Trial,
    dev: f64,
    want: bool,
) -> Result<Return, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    let p = &model.params;
    let h = model.hardening.modulus();
    let three_g = 3.0 * model.shear;
    let sy_n = model.hardening.flow_stress(p.yield_stress, trial.em);
    let sm = trial.sm - model.bulk * dev;
    if sm >= 0.0 {
        // closing every void would put the point in tension: not a closed-void step
        return Ok(Return::Failed { em: f64::NAN });
    }
    let wv = sm * dev;
    // deviator elastic: Δ (σ_y,n + H Δ) = W_v
    let disc = sy_n * sy_n + 4.0 * h * wv;
    if disc < 0.0 {
        // A softening matrix cannot absorb this step's compaction work: the implicit step has
        // no root, as in `picard`'s `NoneBelowSofteningBound`. Not a failure of the point:
        // smaller pieces close the voids at a lower |σ_m| and do less work. Cut finely enough,
        // the path either integrates (f = 0) or softens to the floor, where the point fails by
        // the test below (a 20,000-case property run found a step that failed the point here
        // while 2 pieces integrate it).
        return Err(MaterialError::NoSolution {
            solver: "gtn return map (closed voids)",
            reason: "the softening matrix cannot absorb the compaction work of this increment",
        });
    }
    let mut d = 2.0 * wv / (sy_n + disc.sqrt());
    let (mut deq, mut sens) = (0.0, [[0.0, 0.0], [0.0, 0.0]]);
    if trial.q > sy_n + h * d {
        // plastic deviator: g(Δ) = Δ − W_v/(σ_y,n + HΔ) − (q_tr − σ_y,n − HΔ)/(3G) = 0
        for _ in 0..50 {
            let q = sy_n + h * d;
            let g = d - wv / q - (trial.q - q) / three_g;
            let dg = 1.0 + wv * h / (q * q) + h / three_g;
            let step = g / dg;
            d -= step;
            if step.abs() <= 1e-15 * d.abs() {
                break;
            }
        }
        let q = sy_n + h * d;
        deq = (trial.q - q) / three_g;
        let dg = 1.0 + wv * h / (q * q) + h / three_g;
        let dd_dq = 1.0 / (three_g * dg);
        let dd_dsm = dev / (q * dg);
        sens = [
            [0.0, 0.0],
            [-h * dd_dsm / three_g, (1.0 - h * dd_dq) / three_g],
        ];
    }
    let em = trial.em + d;
    let sy = model.hardening.flow_stress(p.yield_stress, em);
    if !(sy >= MIN_FLOW_STRESS_FRACTION * p.yield_stress && deq >= 0.0 && d.is_finite()) {
        return Ok(Return::Failed { em });
    }
    let (fs, kappa) = model.coalescence.effective(0.0);
    Ok(Return::Plastic(Plastic {
        dev,
        deq,
        em,
        f: 0.0,
        sm,
        q: trial.q - three_g * deq,
        sy,
        fs,
        kappa,
        nucleating: false,
        stress_rate: 0.0,
        sensitivity: want.then_some(sens),
    }))
}
