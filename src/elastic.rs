//! Isotropic linear elastic behaviour (`model = "elastic"`).
//!
//! ```text
//! σ_{n+1} = σ_n + C : Δε,   D = C,   no dissipation
//! ```

use crate::elasticity::IsotropicElasticity;
use crate::error::MaterialError;
use crate::material::{Behaviour, TangentRequest, Update};
use crate::tensor::Mandel;

/// Linear elastic behaviour; its state is the stress alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elastic {
    /// Elastic constants.
    pub elasticity: IsotropicElasticity,
}

impl Elastic {
    /// Builds the behaviour from validated constants.
    pub fn new(elasticity: IsotropicElasticity) -> Self {
        Self { elasticity }
    }
}

impl Behaviour for Elastic {
    type State = Mandel;

    fn elasticity(&self) -> &IsotropicElasticity {
        &self.elasticity
    }

    fn stress_scale(&self) -> f64 {
        1e-3 * self.elasticity.young()
    }

    fn initial_state(&self) -> Mandel {
        Mandel::zeros()
    }

    fn update(
        &self,
        state: &Mandel,
        strain_increment: &Mandel,
        request: TangentRequest,
    ) -> Result<Update<Mandel>, MaterialError> {
        if !strain_increment.iter().all(|v| v.is_finite()) {
            return Err(MaterialError::NonFinite("strain increment"));
        }
        let c = self.elasticity.stiffness();
        Ok(Update {
            state: state + c * strain_increment,
            consistent_tangent: request.consistent.then_some(c),
            continuum_tangent: request.continuum.then_some(c),
            plastic_dissipation: 0.0,
            decohesion_dissipation: 0.0,
        })
    }

    fn stress(&self, state: &Mandel) -> Mandel {
        *state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor;
    use approx::assert_relative_eq;

    #[test]
    fn update_works() {
        let m = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
        let de = tensor::from_components([1e-3, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let u = m
            .update(&m.initial_state(), &de, TangentRequest::BOTH)
            .unwrap();
        assert_relative_eq!(
            u.state[0],
            m.elasticity.p_wave() * 1e-3,
            max_relative = 1e-14
        );
        assert_relative_eq!(u.consistent_tangent.unwrap(), m.elasticity.stiffness());
        assert_eq!(u.plastic_dissipation, 0.0);
        let none = m
            .update(&m.initial_state(), &de, TangentRequest::NONE)
            .unwrap();
        assert!(none.consistent_tangent.is_none() && none.continuum_tangent.is_none());
    }

    #[test]
    fn update_handles_errors() {
        let m = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
        let de = tensor::from_components([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(m
            .update(&m.initial_state(), &de, TangentRequest::NONE)
            .is_err());
    }
}
