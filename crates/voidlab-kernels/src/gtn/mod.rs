//! Gurson–Tvergaard–Needleman porous plasticity (theory sections 0, A and B).
//!
//! ```text
//! Φ(σ, σ_y, f*) = (q/σ_y)² + 2 q1 f* cosh(3 q2 σ_m/(2 σ_y)) − 1 − q3 f*² ≤ 0
//! dε_p = Δλ ∂Φ/∂σ,   (1 − f) σ_y dε_M = σ : dε_p,   df = (1 − f) dε_v + A(ε_M) dε_M
//! ```
//!
//! * [`parameters`]: [`GtnParameters`] and validation;
//! * [`porosity`]: f_u, f* (Tvergaard–Needleman) and Chu–Needleman nucleation as laws;
//! * [`hardening`]: the matrix flow stress law;
//! * `yield_function`: Φ and its derivatives in an overflow-free logarithmic form;
//! * `return_map`: the safeguarded Aravas return map (reduced 2×2, or full 3×3: theory A.5's
//!   4×4 with f eliminated), one branch per file;
//! * `tangent`: consistent (A.6) and continuum (A.7) tangents;
//! * [`behaviour`]: [`Gtn`], [`GtnState`] and the [`Behaviour`](crate::material::Behaviour) impl;
//! * [`closed_form`]: the analytic references of theory B.
//!
//! Effects are compile-time: [`dispatch`] picks one of eight instantiations of [`Gtn`] from
//! the parameters, with zero-sized `NoHardening`, `NoCoalescence`, `NoNucleation` for absent
//! effects. Their law methods are constants and their `ACTIVE` flags are associated
//! constants, so an absent effect leaves no code in the hot loop; without hardening and
//! nucleation the return map is the reduced 2×2 system.

pub mod behaviour;
pub mod closed_form;
pub mod hardening;
pub mod parameters;
pub mod porosity;
mod return_map;
mod tangent;
#[cfg(test)]
pub(crate) mod test_support;
mod yield_function;

pub use behaviour::{FromParameters, Gtn, GtnState};
pub use hardening::{HardeningLaw, LinearHardening, NoHardening};
pub use parameters::{Coalescence, GtnParameters, Nucleation, PorosityUpdate, StressNucleation};
pub use porosity::{
    effective_porosity, ultimate_porosity, ChuNeedleman, CoalescenceLaw, NoCoalescence,
    NoNucleation, NucleationLaw, TvergaardNeedleman, FAILURE_FRACTION,
};

use crate::error::ParameterError;
use crate::material::BehaviourVisitor;

/// Validates `params` and calls `visitor.visit` with the instantiation of [`Gtn`] that has
/// exactly the effects the parameters ask for (hardening when H ≠ 0, coalescence and
/// nucleation when their tables are present).
///
/// ```text
/// hardening: H ≠ 0 ? LinearHardening : NoHardening
///   → coalescence: table ? TvergaardNeedleman : NoCoalescence
///     → nucleation: table ? ChuNeedleman : NoNucleation   → Gtn<H, C, N>
/// ```
/// The choice is a chain with one step per effect, so an effect adds one step with one arm
/// per law, not a doubling of the instantiations written out.
///
/// # Examples
/// ```
/// use voidlab_kernels::elasticity::IsotropicElasticity;
/// use voidlab_kernels::gtn::{dispatch, GtnParameters};
/// use voidlab_kernels::material::{Behaviour, BehaviourVisitor};
///
/// struct Effects;
/// impl BehaviourVisitor for Effects {
///     type Output = Vec<&'static str>;
///     fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Self::Output {
///         b.effects()
///     }
/// }
/// let mut p = GtnParameters::gurson(IsotropicElasticity::new(207e9, 0.3).unwrap(), 207e6, 0.01);
/// assert!(dispatch(p, Effects).unwrap().is_empty());
/// p.hardening_modulus = 1e9;
/// assert_eq!(dispatch(p, Effects).unwrap(), vec!["hardening"]);
/// ```
pub fn dispatch<V: BehaviourVisitor>(
    params: GtnParameters,
    visitor: V,
) -> Result<V::Output, ParameterError> {
    params.validate()?;
    if params.hardening_modulus != 0.0 {
        with_hardening::<LinearHardening, V>(params, visitor)
    } else {
        with_hardening::<NoHardening, V>(params, visitor)
    }
}

/// The coalescence step of [`dispatch`].
fn with_hardening<H, V>(params: GtnParameters, visitor: V) -> Result<V::Output, ParameterError>
where
    H: HardeningLaw + FromParameters + 'static,
    V: BehaviourVisitor,
{
    if params.coalescence.is_some() {
        with_coalescence::<H, TvergaardNeedleman, V>(params, visitor)
    } else {
        with_coalescence::<H, NoCoalescence, V>(params, visitor)
    }
}

/// The nucleation step of [`dispatch`].
fn with_coalescence<H, C, V>(params: GtnParameters, visitor: V) -> Result<V::Output, ParameterError>
where
    H: HardeningLaw + FromParameters + 'static,
    C: CoalescenceLaw + FromParameters + 'static,
    V: BehaviourVisitor,
{
    if params.nucleation.is_some() || params.stress_nucleation.is_some() {
        build::<H, C, ChuNeedleman, V>(params, visitor)
    } else {
        build::<H, C, NoNucleation, V>(params, visitor)
    }
}

/// The last step of [`dispatch`]: the behaviour itself.
fn build<H, C, N, V>(params: GtnParameters, visitor: V) -> Result<V::Output, ParameterError>
where
    H: HardeningLaw + FromParameters + 'static,
    C: CoalescenceLaw + FromParameters + 'static,
    N: NucleationLaw + FromParameters + 'static,
    V: BehaviourVisitor,
{
    Ok(visitor.visit(Gtn::<H, C, N>::new(params)?))
}

/// The yield function Φ at a state (theory A.2), dimensionless as written there.
///
/// ```text
/// Φ = (q/σ_y)² + 2 q1 f* cosh(3 q2 σ_m/(2 σ_y)) − 1 − q3 f*²,   σ_y = σ_0 + H ε_M,  f* = f*(f)
/// ```
/// Evaluated as (1 + q3 f*²) expm1(ln S − ln(1 + q3 f*²)), so it is accurate near 0 and
/// returns +∞ (not NaN) far outside the surface.
pub fn yield_function(params: &GtnParameters, state: &GtnState) -> f64 {
    let sy = params.yield_stress + params.hardening_modulus * state.matrix_plastic_strain;
    let fs = effective_porosity(params, state.porosity);
    let sm = crate::tensor::mean(&state.stress);
    let q = crate::tensor::von_mises(&state.stress);
    yield_function::YieldTerms::new(params.q1, params.q2, params.q3, sm, q, sy, fs)
        .phi(params.q3, fs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elasticity::IsotropicElasticity;
    use crate::material::Behaviour;

    struct Effects;
    impl BehaviourVisitor for Effects {
        type Output = (Vec<&'static str>, usize);
        fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Self::Output {
            (b.effects(), std::mem::size_of::<B>())
        }
    }

    fn params() -> GtnParameters {
        GtnParameters::gurson(
            IsotropicElasticity::new(2.07e11, 0.3).unwrap(),
            2.07e8,
            0.01,
        )
    }

    #[test]
    fn dispatch_works() {
        let (e, size_plain) = dispatch(params(), Effects).unwrap();
        assert!(e.is_empty());
        let mut p = params();
        p.hardening_modulus = 1e9;
        p.coalescence = Some(Coalescence {
            critical_porosity: 0.15,
            failure_porosity: 0.25,
        });
        p.nucleation = Some(Nucleation {
            volume_fraction: 0.04,
            mean_strain: 0.3,
            deviation: 0.1,
        });
        let (e, size_all) = dispatch(p, Effects).unwrap();
        assert_eq!(e, vec!["coalescence", "nucleation", "hardening"]);
        // absent effects are zero-sized: the plain model is smaller by exactly the law data
        assert_eq!(std::mem::size_of::<NoHardening>(), 0);
        assert_eq!(std::mem::size_of::<NoCoalescence>(), 0);
        assert_eq!(std::mem::size_of::<NoNucleation>(), 0);
        assert!(size_plain < size_all);
        let yf = yield_function(
            &params(),
            &GtnState {
                stress: crate::tensor::identity() * 0.0,
                matrix_plastic_strain: 0.0,
                porosity: 0.01,
                failed: false,
                nucleation_stress: 2.07e8,
            },
        );
        assert!((yf - (2.0 * 0.01 - 1.0 - 1e-4)).abs() < 1e-15);
    }

    #[test]
    fn dispatch_handles_errors() {
        let mut p = params();
        p.yield_stress = -1.0;
        assert_eq!(dispatch(p, Effects).unwrap_err().name, "yield_stress");
        // a mismatched hand-built instantiation is refused
        let mut p = params();
        p.hardening_modulus = 1e9;
        assert_eq!(
            Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(p)
                .unwrap_err()
                .name,
            "hardening_modulus"
        );
    }
}
