//! The concrete GTN instantiation of a parameter set, chosen once per call.
//!
//! ```text
//! hardening: H ≠ 0 ? LinearHardening : NoHardening
//!   → coalescence: f_c, f_F given ? TvergaardNeedleman : NoCoalescence
//!     → nucleation: f_N ≠ 0 ? ChuNeedleman : NoNucleation     → Gtn<H, C, N>
//! ```
//! The same choice as the kernel's `gtn::dispatch`, but handing the task the concrete
//! [`Gtn`] (whose state type is [`GtnState`](voidlab_kernels::gtn::GtnState)), which the
//! interface needs to build the state from STATEV.

use voidlab_kernels::error::ParameterError;
use voidlab_kernels::gtn::{
    ChuNeedleman, CoalescenceLaw, FromParameters, Gtn, GtnParameters, HardeningLaw,
    LinearHardening, NoCoalescence, NoHardening, NoNucleation, NucleationLaw, TvergaardNeedleman,
};

/// Work done with one concrete GTN behaviour.
pub trait GtnTask {
    /// What the task returns.
    type Output;
    /// Runs the task with the behaviour.
    fn run<H: HardeningLaw, C: CoalescenceLaw, N: NucleationLaw>(
        self,
        gtn: &Gtn<H, C, N>,
    ) -> Self::Output;
}

/// Builds the [`Gtn`] instantiation that has exactly the effects `params` ask for and runs
/// `task` with it.
///
/// # Errors
/// The kernel's parameter error.
pub fn with_gtn<T: GtnTask>(params: GtnParameters, task: T) -> Result<T::Output, ParameterError> {
    if params.hardening_modulus != 0.0 {
        with_hardening::<LinearHardening, T>(params, task)
    } else {
        with_hardening::<NoHardening, T>(params, task)
    }
}

fn with_hardening<H, T>(params: GtnParameters, task: T) -> Result<T::Output, ParameterError>
where
    H: HardeningLaw + FromParameters,
    T: GtnTask,
{
    if params.coalescence.is_some() {
        with_coalescence::<H, TvergaardNeedleman, T>(params, task)
    } else {
        with_coalescence::<H, NoCoalescence, T>(params, task)
    }
}

fn with_coalescence<H, C, T>(params: GtnParameters, task: T) -> Result<T::Output, ParameterError>
where
    H: HardeningLaw + FromParameters,
    C: CoalescenceLaw + FromParameters,
    T: GtnTask,
{
    if params.nucleation.is_some() {
        Ok(task.run(&Gtn::<H, C, ChuNeedleman>::new(params)?))
    } else {
        Ok(task.run(&Gtn::<H, C, NoNucleation>::new(params)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use voidlab_kernels::elasticity::IsotropicElasticity;
    use voidlab_kernels::gtn::{Coalescence, Nucleation};
    use voidlab_kernels::material::Behaviour;

    struct Effects;
    impl GtnTask for Effects {
        type Output = Vec<&'static str>;
        fn run<H: HardeningLaw, C: CoalescenceLaw, N: NucleationLaw>(
            self,
            gtn: &Gtn<H, C, N>,
        ) -> Self::Output {
            gtn.effects()
        }
    }

    #[test]
    fn with_gtn_works() {
        let el = IsotropicElasticity::new(210e9, 0.3).unwrap();
        let mut p = GtnParameters::tvergaard(el, 300e6, 0.01);
        assert!(with_gtn(p, Effects).unwrap().is_empty());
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
        assert_eq!(
            with_gtn(p, Effects).unwrap(),
            vec!["coalescence", "nucleation", "hardening"]
        );
        p.yield_stress = 0.0;
        assert_eq!(with_gtn(p, Effects).unwrap_err().name, "yield_stress");
    }
}
