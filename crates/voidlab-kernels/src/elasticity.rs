//! Isotropic linear elasticity (theory A.1).
//!
//! ```text
//! C = 3K P_vol + 2G P_dev = λ I⊗I + 2G I_s
//! K = E/(3(1−2ν)),  G = E/(2(1+ν)),  λ = K − 2G/3,  M = λ + 2G  (P-wave modulus)
//! ```

use crate::error::{check_range, ParameterError};
use crate::tensor::{self, Mandel, Mandel4};

/// Isotropic linear elastic constants, validated on construction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsotropicElasticity {
    young: f64,
    poisson: f64,
    // derived moduli, kept so the hot loops (stress of a strain, the GTN trial) divide nothing
    bulk: f64,
    shear: f64,
}

impl IsotropicElasticity {
    /// Validates `E > 0` and `−1 < ν < 0.5`.
    pub fn new(young: f64, poisson: f64) -> Result<Self, ParameterError> {
        check_range("young", young, 0.0, false, f64::INFINITY, false)?;
        check_range("poisson", poisson, -1.0, false, 0.5, false)?;
        Ok(Self {
            young,
            poisson,
            bulk: young / (3.0 * (1.0 - 2.0 * poisson)),
            shear: young / (2.0 * (1.0 + poisson)),
        })
    }

    /// Young's modulus E (Pa).
    #[inline]
    pub fn young(&self) -> f64 {
        self.young
    }

    /// Poisson's ratio ν.
    #[inline]
    pub fn poisson(&self) -> f64 {
        self.poisson
    }

    /// Bulk modulus `K = E/(3(1−2ν))`.
    #[inline]
    pub fn bulk(&self) -> f64 {
        self.bulk
    }

    /// Shear modulus `G = E/(2(1+ν))`.
    #[inline]
    pub fn shear(&self) -> f64 {
        self.shear
    }

    /// Lamé's first parameter `λ = K − 2G/3`.
    #[inline]
    pub fn lame(&self) -> f64 {
        self.bulk() - 2.0 * self.shear() / 3.0
    }

    /// Constrained (P-wave) modulus `M = λ + 2G = K + 4G/3`.
    #[inline]
    pub fn p_wave(&self) -> f64 {
        self.lame() + 2.0 * self.shear()
    }

    /// Stiffness `C = λ I⊗I + 2G I_s` in Mandel form.
    pub fn stiffness(&self) -> Mandel4 {
        let i = tensor::identity();
        self.lame() * tensor::dyad(&i, &i) + 2.0 * self.shear() * tensor::identity4()
    }

    /// Stress of a strain: `σ = λ tr(ε) I + 2G ε`.
    #[inline]
    pub fn stress(&self, strain: &Mandel) -> Mandel {
        self.lame() * tensor::trace(strain) * tensor::identity() + 2.0 * self.shear() * strain
    }

    /// Elastic strain of a stress: `ε = tr(σ)/(9K) I + dev(σ)/(2G)`.
    #[inline]
    pub fn strain(&self, stress: &Mandel) -> Mandel {
        tensor::trace(stress) / (9.0 * self.bulk()) * tensor::identity()
            + tensor::deviator(stress) / (2.0 * self.shear())
    }

    /// Stored elastic energy density of a stress: `½ σ : C⁻¹ : σ = (tr σ)²/(18K) + s:s/(4G)`.
    #[inline]
    pub fn stored_energy(&self, stress: &Mandel) -> f64 {
        let tr = tensor::trace(stress);
        let s = tensor::deviator(stress);
        tr * tr / (18.0 * self.bulk()) + s.norm_squared() / (4.0 * self.shear())
    }

    /// Longitudinal (dilatational) wave speed `c_L = sqrt(M/ρ)`.
    pub fn longitudinal_wave_speed(&self, density: f64) -> f64 {
        (self.p_wave() / density).sqrt()
    }

    /// Elastic acoustic-tensor determinant `det A^e(n) = G² (λ+2G)`, the same for every normal.
    pub fn acoustic_determinant(&self) -> f64 {
        let g = self.shear();
        g * g * self.p_wave()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn moduli_work() {
        // steel of theory section 0: E = 207 GPa, ν = 0.3
        let e = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
        assert_relative_eq!(e.bulk(), 1.725e11, max_relative = 1e-12);
        assert_relative_eq!(e.shear(), 7.961538461538e10, max_relative = 1e-12);
        assert_relative_eq!(e.p_wave(), 2.786538461538e11, max_relative = 1e-12);
        assert_relative_eq!(
            e.longitudinal_wave_speed(7850.0),
            5958.0,
            max_relative = 1e-3
        );
    }

    #[test]
    fn stiffness_and_compliance_work() {
        let e = IsotropicElasticity::new(200e9, 0.25).unwrap();
        let eps = tensor::from_components([1e-3, -2e-4, 5e-4, 3e-4, -1e-4, 2e-4]);
        let sig = e.stiffness() * eps;
        assert_relative_eq!(sig, e.stress(&eps), max_relative = 1e-12);
        assert_relative_eq!(e.strain(&sig), eps, max_relative = 1e-12);
        assert_relative_eq!(
            e.stored_energy(&sig),
            0.5 * sig.dot(&eps),
            max_relative = 1e-12
        );
        // uniaxial stress: σ11 = E ε11
        let s = tensor::from_components([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_relative_eq!(e.strain(&s)[0] * 200e9, 1.0, max_relative = 1e-12);
        assert_relative_eq!(e.strain(&s)[1] * 200e9, -0.25, max_relative = 1e-12);
    }

    #[test]
    fn new_handles_errors() {
        assert!(IsotropicElasticity::new(0.0, 0.3).is_err());
        assert!(IsotropicElasticity::new(1.0, 0.5).is_err());
        assert!(IsotropicElasticity::new(1.0, -1.0).is_err());
        assert!(IsotropicElasticity::new(f64::NAN, 0.3).is_err());
        assert_eq!(
            IsotropicElasticity::new(1.0, 0.7).unwrap_err().name,
            "poisson"
        );
    }
}
