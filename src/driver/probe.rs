//! Per-step observers of a point run, chosen at compile time.
//!
//! A probe samples each converged step (e.g. the localization analysis). [`NoProbe`] is a
//! zero-sized type whose sampling inlines to nothing, so a case without `[bifurcation]`
//! runs the same machine code as a loop that only calls the kernel and the mixed solve.

use crate::material::{Behaviour, TangentRequest, Update};

/// Something evaluated at the end of every converged step.
pub trait StepProbe<B: Behaviour>: Sync {
    /// What one sample holds.
    type Sample: Clone + std::fmt::Debug + Send + Sync;
    /// Extra tangents the probe needs from each update.
    const REQUEST: TangentRequest;
    /// Samples a converged update.
    fn sample(&self, behaviour: &B, update: &Update<B::State>) -> Self::Sample;
    /// A scalar whose sign change from positive to ≤ 0 marks an onset (None: no onset tracking).
    fn indicator(sample: &Self::Sample) -> Option<f64>;
}

/// The absent probe.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProbe;

impl<B: Behaviour> StepProbe<B> for NoProbe {
    type Sample = ();
    const REQUEST: TangentRequest = TangentRequest::NONE;
    #[inline(always)]
    fn sample(&self, _: &B, _: &Update<B::State>) {}
    #[inline(always)]
    fn indicator(_: &()) -> Option<f64> {
        None
    }
}
