//! The von Mises branch: f ≡ 0 without nucleation, solved by radial return (theory B.7).

use super::trial::{Plastic, Return, Trial};
use crate::error::MaterialError;
use crate::gtn::behaviour::Gtn;
use crate::gtn::hardening::{HardeningLaw, MIN_FLOW_STRESS_FRACTION};
use crate::gtn::porosity::{CoalescenceLaw, NucleationLaw};

/// Von Mises radial return, the exact f ≡ 0 branch (theory B.7).
///
/// ```text
/// Δε_q = (q_tr − σ_y(ε_M,n))/(3G + H),  Δε_v = 0,  Δε_M = Δε_q,
/// dΔε_q/dq_tr = 1/(3G + H),  dΔε_q/dσ_m,tr = 0
/// ```
pub(super) fn radial_return<H, C, N>(
    model: &Gtn<H, C, N>,
    trial: &Trial,
) -> Result<Return, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    let p = &model.params;
    let h = model.hardening.modulus();
    let stiffness = 3.0 * model.shear + h;
    if stiffness <= 0.0 {
        // H ≤ −3G: the local problem has no unique solution (snap-back of the matrix)
        return Ok(Return::Failed { em: trial.em });
    }
    let sy_n = model.hardening.flow_stress(p.yield_stress, trial.em);
    let deq = (trial.q - sy_n) / stiffness;
    let em = trial.em + deq;
    let sy = model.hardening.flow_stress(p.yield_stress, em);
    if sy < MIN_FLOW_STRESS_FRACTION * p.yield_stress {
        return Ok(Return::Failed { em });
    }
    let (fs, kappa) = model.coalescence.effective(0.0);
    Ok(Return::Plastic(Plastic {
        dev: 0.0,
        deq,
        em,
        f: 0.0,
        sm: trial.sm,
        q: sy,
        sy,
        fs,
        kappa,
        nucleating: false,
        stress_rate: 0.0,
        sensitivity: Some([[0.0, 0.0], [0.0, 1.0 / stiffness]]),
    }))
}
