//! Isotropic linear elastic behaviour (`model = "elastic"`).
//!
//! ```text
//! σ_{n+1} = σ_n + C : Δε,   D = C,   no dissipation
//! ```

use crate::elasticity::IsotropicElasticity;
use crate::error::MaterialError;
use crate::material::{AsIncrement, Behaviour, Tangents, Update};
use crate::tensor::Mandel;

/// Linear elastic behaviour; its state is the stress alone.
///
/// # Examples
/// Uniaxial strain ε11: σ11 = (λ + 2G) ε11 and σ22 = σ33 = λ ε11 (Hooke's law), with no
/// dissipation and the tangent C.
/// ```
/// use voidlab_kernels::elastic::Elastic;
/// use voidlab_kernels::elasticity::IsotropicElasticity;
/// use voidlab_kernels::material::{Behaviour, Tangents};
/// use voidlab_kernels::tensor::{from_components, Mandel4};
///
/// let c = IsotropicElasticity::new(200e9, 0.25).unwrap();
/// let law = Elastic::new(c);
/// let mut d = Mandel4::zeros();
/// let strain = from_components([1e-3, 0.0, 0.0, 0.0, 0.0, 0.0]);
/// let up = law.update(&law.initial_state(), &strain, Tangents::consistent(&mut d)).unwrap();
/// let (lambda, g) = (c.lame(), c.shear());
/// assert!((up.state[0] - (lambda + 2.0 * g) * 1e-3).abs() < 1e-3);
/// assert!((up.state[1] - lambda * 1e-3).abs() < 1e-3);
/// assert_eq!(up.plastic_dissipation, 0.0);
/// assert_eq!(d, c.stiffness());
/// ```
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
        increment: &impl AsIncrement,
        mut tangents: Tangents<'_>,
    ) -> Result<Update<Mandel>, MaterialError> {
        let strain_increment = &increment.as_increment().strain;
        if !crate::tensor::is_finite(strain_increment) {
            return Err(MaterialError::NonFinite("strain increment"));
        }
        if tangents.consistent.is_some() || tangents.continuum.is_some() {
            tangents.fill(&self.elasticity.stiffness());
        }
        Ok(Update::elastic(
            state + self.elasticity.stress(strain_increment),
        ))
    }

    fn stress(&self, state: &Mandel) -> Mandel {
        *state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::{self, Mandel4};
    use approx::assert_relative_eq;

    #[test]
    fn update_works() {
        let m = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
        let de = tensor::from_components([1e-3, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let (mut c, mut d) = (Mandel4::zeros(), Mandel4::zeros());
        let u = m
            .update(&m.initial_state(), &de, Tangents::both(&mut c, &mut d))
            .unwrap();
        assert_relative_eq!(
            u.state[0],
            m.elasticity.p_wave() * 1e-3,
            max_relative = 1e-14
        );
        assert_relative_eq!(c, m.elasticity.stiffness());
        assert_relative_eq!(d, m.elasticity.stiffness());
        assert_eq!(u.plastic_dissipation, 0.0);
        let none = m.update(&m.initial_state(), &de, Tangents::NONE).unwrap();
        assert_eq!(none.state, u.state);
    }

    #[test]
    fn update_handles_errors() {
        let m = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
        let de = tensor::from_components([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(m.update(&m.initial_state(), &de, Tangents::NONE).is_err());
    }
}
