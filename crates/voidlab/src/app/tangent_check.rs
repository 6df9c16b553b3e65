//! `[solver] check_tangent = true`: the model's consistent tangent at every step against
//! central differences of the model itself.
//!
//! After each converged (sub-)step, the behaviour is called again from a copy of the step's
//! start state with the converged strain increment perturbed in each Mandel component:
//!
//! ```text
//! D^fd_:j = (σ(s_n, Δε + h e_j) − σ(s_n, Δε − h e_j)) / (2h),   j = 1 … 6
//! h = 1e-6 · σ_scale / E      (σ_scale: the behaviour's stress scale, e.g. σ0; E its elastic reference)
//! tangent_error = max_ij |D_ij − D^fd_ij| / max_ij |D^fd_ij|     (max-norm relative error)
//! ```
//! The error of the differences is O(h²) in the smooth parts of the response plus rounding
//! O(ε_mach σ/(h E)); both are ≈ 1e-9 for the bundled models. A step whose trial state lies
//! within h of a yield surface has a kink inside the stencil and shows an O(1) error, as
//! does a wrong tangent. A perturbed update that fails gives NaN, which fails any check.
//! The first history row checks the tangent of a zero increment at the initial state.

use voidlab_kernels::material::{Behaviour, Increment, TangentStore, Tangents, Update};
use voidlab_kernels::tensor::{self, Mandel, Mandel4};
use voidlab_sim::driver::{ProbeStep, StepProbe};

use voidlab_kernels::material::TangentRequest;

/// The perturbation relative to the yield strain σ_scale/E.
pub const RELATIVE_PERTURBATION: f64 = 1e-6;

/// The strain perturbation `h = 1e-6 σ_scale / E` of `behaviour`.
pub fn perturbation<B: Behaviour>(behaviour: &B) -> f64 {
    RELATIVE_PERTURBATION * behaviour.stress_scale() / behaviour.elasticity().young()
}

/// The max-norm relative error of `tangent` against central differences of `behaviour`
/// from `start` over `increment` (NaN if a perturbed update fails).
pub fn tangent_error<B: Behaviour>(
    behaviour: &B,
    start: &B::State,
    increment: &Increment,
    tangent: &Mandel4,
) -> f64 {
    let h = perturbation(behaviour);
    let fd = tensor::central_differences(
        |de: &Mandel| {
            behaviour
                .update(
                    start,
                    &Increment::new(*de, increment.time, increment.dt),
                    Tangents::NONE,
                )
                .map(|u| behaviour.stress(&u.state))
        },
        &increment.strain,
        h,
    );
    let Ok(fd) = fd else {
        return f64::NAN;
    };
    let scale = fd.amax();
    let diff = (tangent - fd).amax();
    if scale > 0.0 {
        diff / scale
    } else if diff == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// The tangent error at the initial state for a zero increment at time `t0` (the first
/// history row).
pub fn initial_tangent_error<B: Behaviour>(behaviour: &B, t0: f64) -> f64 {
    let start = behaviour.initial_state();
    let inc = Increment::new(Mandel::zeros(), t0, 0.0);
    let mut d = Mandel4::zeros();
    match behaviour.update(&start, &inc, Tangents::consistent(&mut d)) {
        Ok(_) => tangent_error(behaviour, &start, &inc, &d),
        Err(_) => f64::NAN,
    }
}

/// A probe that adds the tangent error to the samples of `inner`.
#[derive(Debug, Clone, Copy, Default)]
pub struct TangentCheck<P>(pub P);

/// A sample with its step's tangent error.
#[derive(Debug, Clone, Copy)]
pub struct Checked<S> {
    /// The inner probe's sample.
    pub inner: S,
    /// The max-norm relative error of the consistent tangent.
    pub tangent_error: f64,
}

impl<B: Behaviour, P: StepProbe<B>> StepProbe<B> for TangentCheck<P> {
    type Sample = Checked<P::Sample>;
    const REQUEST: TangentRequest = TangentRequest {
        consistent: true,
        continuum: P::REQUEST.continuum,
    };
    const TRACKS_ONSET: bool = P::TRACKS_ONSET;

    fn sample(
        &self,
        behaviour: &B,
        step: &ProbeStep<'_, B::State>,
        update: &Update<B::State>,
        tangents: &TangentStore,
    ) -> Self::Sample {
        let inner = self.0.sample(behaviour, step, update, tangents);
        let tangent_error = tangents.consistent.map_or(f64::NAN, |d| {
            tangent_error(behaviour, step.start, &step.increment, &d)
        });
        Checked {
            inner,
            tangent_error,
        }
    }

    fn indicator(sample: &Self::Sample) -> Option<f64> {
        P::indicator(&sample.inner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use voidlab_kernels::elastic::Elastic;
    use voidlab_kernels::elasticity::IsotropicElasticity;

    #[test]
    fn tangent_error_works() {
        let b = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
        let inc = Increment::new(Mandel::new(1e-3, 0.0, 0.0, 0.0, 0.0, 2e-4), 0.0, 1.0);
        let s = b.initial_state();
        let right = b.elasticity().stiffness();
        assert!(tangent_error(&b, &s, &inc, &right) < 1e-8);
        // a tangent 1 % off in one entry shows a 1 % error relative to the largest entry
        let mut wrong = right;
        wrong[(0, 0)] *= 1.01;
        let e = tangent_error(&b, &s, &inc, &wrong);
        assert!((e - 0.01).abs() < 1e-6, "{e}");
        assert!(initial_tangent_error(&b, 0.0) < 1e-8);
    }
}
