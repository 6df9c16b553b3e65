//! Aravas-type implicit return map of the GTN model (theory A.5).
//!
//! Two instantiations, chosen at compile time by the laws of the behaviour:
//!
//! * **reduced** (no hardening, no nucleation — the seed case and the MPM hot loop): f is an
//!   explicit function of Δε_v (exponential `f = 1 − (1−f_n) e^{−Δε_v}` or backward Euler
//!   `f = (f_n + Δε_v)/(1 + Δε_v)`) and σ_y is constant, so the system is 2×2 in
//!   (Δε_v, Δε_q); ε_M follows from R3 afterwards. In tension (0 ≤ x_tr ≤ 30) R2 is first
//!   solved for q exactly, which leaves one scalar equation in Δε_v on the yield surface,
//!   solved by Halley's method (`Reduced::normal_root`); the 2×2 Newton is its fallback;
//! * **full** (hardening and/or nucleation): R4 makes f explicit in (Δε_v, ε_M), so the
//!   system is 3×3 in (Δε_v, Δε_q, ε_M) (theory A.5's 4×4 with f eliminated).
//!
//! ```text
//! σ_m = σ_m,tr − K Δε_v,   q = q_tr − 3G Δε_q,   σ_y = σ_y(ε_M),   f* = f*(f)
//! R1 = σ_y (Δε_v Φ_q − Δε_q Φ_m)/S = 2 Δε_v p − (3/2) q2 Δε_q ŝ
//! R2 = ln S − ln(1 + q3 f*²)                                         (⇔ Φ = 0)
//! R3 = (1 − f)(ε_M − ε_M,n) − (σ_m Δε_v + q Δε_q)/σ_y
//! R4 = f − f_n + (1 − f_n) expm1(−Δε_v) − [F(ε_M) − F(ε_M,n)]      (exponential)
//!    = f − f_n − (1 − f) Δε_v − A(ε_M)(ε_M − ε_M,n)                  (backward Euler)
//! ```
//!
//! R1 and R2 are theory A.5's residuals divided by S (see `yield_function`), which has the same
//! zero set and the same solution sensitivities, but stays finite for any trial state.
//! The Newton iterations are the shared safeguarded Newton (`solvers::newton`): a backtracking
//! line search on a merit of R, and bounds
//! 0 ≤ Δε_q ≤ q_tr/(3G), f ≥ 0 (approached geometrically), f* ≤ 0.985 f_u, ε_M ≥ ε_M,n and
//! σ_y ≥ 10⁻³ σ_0. A step whose solution lies beyond f* = 0.985 f_u (or beyond the softening
//! bound) fails the point instead of returning a stress.
//!
//! One branch per file: [`reduced`] (the 2×2 system and its Newton iteration), [`normal_root`]
//! (its scalar route on the yield surface), [`multiplier_bracket`] (its robust start), [`full`]
//! (the 3×3 system), [`picard`] (the scalar fallback on ε_M), [`closed_voids`],
//! [`dilute_voids`] and [`von_mises`] (the closed forms); shared by them: [`trial`] (the input
//! and result of a step), [`residuals`] (R1, R2) and [`porosity_update`] (f of Δε_v).

mod closed_voids;
mod dilute_voids;
mod full;
mod multiplier_bracket;
mod normal_root;
mod picard;
mod porosity_update;
mod reduced;
mod residuals;
mod trial;
mod von_mises;

pub(crate) use closed_voids::CLOSED_POROSITY;
pub(crate) use trial::{ExpPair, Plastic, Return, Trial};

use super::behaviour::Gtn;
use super::hardening::HardeningLaw;
use super::porosity::{CoalescenceLaw, NucleationLaw};
use crate::error::MaterialError;
use crate::solvers::NewtonSettings;

/// Newton iteration limit.
pub(super) const MAX_ITERATIONS: usize = 100;
/// Relative residual tolerance (relative to the magnitude of the terms of each residual).
pub(super) const TOLERANCE: f64 = 1e-13;
/// Relative residual accepted when the line search can no longer reduce |R| (rounding floor).
pub(super) const STALL_TOLERANCE: f64 = 1e-9;
/// Relative residual below which the Newton iteration is in its quadratic regime.
pub(super) const QUADRATIC_REGIME: f64 = 1e-7;
/// Geometric approach factor towards the bound f ≥ 0.
pub(super) const POROSITY_FLOOR_FRACTION: f64 = 0.1;
/// Below this fraction of f_n the Newton iteration switches to ln f (strong compaction); above
/// it Δε_v is the better-conditioned unknown and costs fewer transcendental functions.
///
/// The gate is also what keeps R1's relative test attainable. In ln f, Δε_v is recovered from
/// f (and from ΔF(ε_M) with nucleation), so it carries an absolute rounding of about
/// ε (f + |ΔF| + A |ε_M|). In a growth step, Δε_v ≪ f: for the MPM reproducer (f = 4.7e-6,
/// Δε_v = 3.9e-13) that is a relative error of 1e-6 in Δε_v. R1 then stalls at 4e-9 of its
/// magnitude, against a 1e-13 tolerance. That was the `NotConverged` at residual 2e-16 of the
/// kernel of d8db63f. Below ½ f_n, |Δε_v| ≳ ½ f_n ≥ f and the recovery is exact to rounding.
/// Nucleation acts only in tensile steps, where f ≥ f_n, so it never meets the ln f branch.
pub(super) const LOG_POROSITY_FRACTION: f64 = 0.5;

/// Stress-controlled nucleation below this porosity in a step is deferred (see [`solve`]):
/// the Gaussian tail of F_σ is resolved only to ~f_N ε there, and a point at f = 0 would
/// otherwise carry voids of 1e-18 whose growth is pure rounding.
pub(crate) const NEGLIGIBLE_NUCLEATION: f64 = 1e-15;

/// A stalled iteration whose f* is within this fraction of the cap is a failure, not an error.
pub(super) const FAILED_FS_FRACTION: f64 = 1.0 - 1e-9;

/// The shared Newton iteration's settings for both systems (40 halvings of the step).
pub(super) const NEWTON: NewtonSettings = NewtonSettings {
    tolerance: TOLERANCE,
    stall_tolerance: STALL_TOLERANCE,
    max_iterations: MAX_ITERATIONS,
    max_backtracks: 40,
};

/// Solves the return map from a trial state known to be outside the yield surface.
///
/// `pinned` (q_tr = 0): Δε_q is fixed at 0 and R1 is replaced by Δε_q = 0 (theory A.5 special case).
pub(crate) fn solve<H, C, N>(
    model: &Gtn<H, C, N>,
    trial: &Trial,
    want_sensitivity: bool,
) -> Result<Return, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    // Nucleation acts in tensile steps only (σ_m,tr > 0, theory A.4's documented option):
    // voids nucleated under compression would be closed by the same step.
    // Stress control: the nucleation a step can bring is about F_σ(Σ_tr) − F_σ(Σ*), with
    // Σ_tr = σ_y(ε_M,n) + σ_m,tr (Σ_{n+1} ≤ Σ_tr without hardening, since Δε_v ≥ 0 in
    // tension). Below NEGLIGIBLE_NUCLEATION the step is solved without it; Σ* then stays, so
    // the fraction is deferred to a later step, not lost.
    let negligible = N::ACTIVE && model.nucleation.stress_controlled() && {
        let sy = model
            .hardening
            .flow_stress(model.params.yield_stress, trial.em);
        model.nucleation.stress_primitive(sy + trial.sm)
            - model.nucleation.stress_primitive(trial.sigma_max)
            <= NEGLIGIBLE_NUCLEATION
    };
    let nucleating = N::ACTIVE && trial.sm > 0.0 && !negligible;
    if !nucleating && trial.f == 0.0 {
        // Without nucleation f ≡ 0 solves the growth ODE exactly; the implicit system also
        // admits a spurious f > 0 root for large steps, so take the von Mises branch directly.
        von_mises::radial_return(model, trial)
    } else if H::ACTIVE || nucleating {
        full::solve_full(model, trial, nucleating, want_sensitivity)
    } else {
        reduced::solve_reduced(
            model,
            trial,
            model.params.yield_stress,
            0.0,
            want_sensitivity,
        )
    }
}
