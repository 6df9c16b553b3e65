//! Per-step observers of a point run, chosen at compile time.
//!
//! A probe samples each converged step (e.g. the localization analysis). [`NoProbe`] is a
//! zero-sized type whose sampling inlines to nothing, so a case without `[bifurcation]`
//! runs the same machine code as a loop that only calls the kernel and the mixed solve.

use voidlab_kernels::material::{Behaviour, Increment, TangentRequest, TangentStore, Update};

/// Where a sampled update started: the state at the start of the (sub-)step and the
/// increment the update integrated (probes that re-evaluate the behaviour, such as a
/// finite-difference tangent check, start from here).
#[derive(Debug, Clone, Copy)]
pub struct ProbeStep<'a, S> {
    /// The behaviour state at the start of the step (the update's input).
    pub start: &'a S,
    /// The converged increment (strain and times).
    pub increment: Increment,
}

/// Something evaluated at the end of every converged step.
pub trait StepProbe<B: Behaviour>: Sync {
    /// What one sample holds.
    type Sample: Clone + std::fmt::Debug + Send + Sync;
    /// Extra tangents the probe needs from each update.
    const REQUEST: TangentRequest;
    /// Whether [`StepProbe::indicator`] can mark an onset (then the driver keeps each step's
    /// start state so that it can re-solve inside the step).
    const TRACKS_ONSET: bool;
    /// Samples a converged update of `step` and the tangents it was asked for.
    fn sample(
        &self,
        behaviour: &B,
        step: &ProbeStep<'_, B::State>,
        update: &Update<B::State>,
        tangents: &TangentStore,
    ) -> Self::Sample;
    /// A scalar whose sign change from positive to ≤ 0 marks an onset (None: no onset tracking).
    fn indicator(sample: &Self::Sample) -> Option<f64>;
}

/// The absent probe.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProbe;

impl<B: Behaviour> StepProbe<B> for NoProbe {
    type Sample = ();
    const REQUEST: TangentRequest = TangentRequest::NONE;
    const TRACKS_ONSET: bool = false;
    #[inline(always)]
    fn sample(&self, _: &B, _: &ProbeStep<'_, B::State>, _: &Update<B::State>, _: &TangentStore) {}
    #[inline(always)]
    fn indicator(_: &()) -> Option<f64> {
        None
    }
}

/// The localization analysis of `[bifurcation]`: `min_n det A(n)/det A^e` on the chosen tangent.
///
/// ```text
/// CONSISTENT = false: A from the continuum tangent D_ep (theory A.7, the default)
/// CONSISTENT = true:  A from the consistent tangent dσ_{n+1}/dε_{n+1} (theory A.6)
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct LocalizationProbe<const CONSISTENT: bool>;

/// One localization sample: the analysis and the tangent it was made on (for plots).
#[derive(Debug, Clone, Copy)]
pub struct LocalizationSample {
    /// The search result.
    pub localization: voidlab_kernels::bifurcation::Localization,
    /// The tangent analysed.
    pub tangent: voidlab_kernels::tensor::Mandel4,
}

impl LocalizationSample {
    /// The sample of a tangent (the virgin state uses the elastic stiffness).
    pub fn of(
        tangent: voidlab_kernels::tensor::Mandel4,
        elasticity: &voidlab_kernels::elasticity::IsotropicElasticity,
    ) -> Self {
        Self {
            localization: voidlab_kernels::bifurcation::search(&tangent, elasticity),
            tangent,
        }
    }
}

impl<B: Behaviour, const CONSISTENT: bool> StepProbe<B> for LocalizationProbe<CONSISTENT> {
    type Sample = LocalizationSample;
    const REQUEST: TangentRequest = if CONSISTENT {
        TangentRequest::CONSISTENT
    } else {
        TangentRequest::CONTINUUM
    };
    const TRACKS_ONSET: bool = true;
    fn sample(
        &self,
        behaviour: &B,
        _: &ProbeStep<'_, B::State>,
        _: &Update<B::State>,
        tangents: &TangentStore,
    ) -> LocalizationSample {
        let tangent = if CONSISTENT {
            tangents.consistent
        } else {
            tangents.continuum
        };
        // A behaviour that cannot provide the tangent gives a NaN ratio rather than a guess.
        let tangent =
            tangent.unwrap_or_else(|| voidlab_kernels::tensor::Mandel4::from_element(f64::NAN));
        LocalizationSample::of(tangent, behaviour.elasticity())
    }
    fn indicator(sample: &LocalizationSample) -> Option<f64> {
        Some(sample.localization.det_ratio)
    }
}
