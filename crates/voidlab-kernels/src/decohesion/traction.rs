//! Tractions on the crack plane and the effective traction (theory D.2).

use crate::tensor::{self, Mandel};
use nalgebra::Vector3;

/// The traction `τ = σ·n` split into its normal and tangential parts.
///
/// ```text
/// τ = σ·n,   τ_n = n·σ·n,   τ_t(vec) = τ − τ_n n,   τ_t = |τ_t(vec)|
/// ```
/// Source: theory D.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Traction {
    /// Normal traction τ_n (Pa, tension positive).
    pub normal: f64,
    /// Tangential traction vector τ_t(vec) (Pa), orthogonal to n.
    pub shear: Vector3<f64>,
}

impl Traction {
    /// Splits a traction vector `τ` on the plane with unit normal `n`.
    ///
    /// ```text
    /// τ_n = τ·n,   τ_t(vec) = τ − τ_n n
    /// ```
    pub fn from_vector(traction: &Vector3<f64>, normal: &Vector3<f64>) -> Self {
        let tn = traction.dot(normal);
        let mut shear = traction - tn * normal;
        // Project twice: with |τ_n| ≫ |τ_t| one projection leaves a round-off component along n
        // (ε |τ|) that would dominate a tiny shear and its direction.
        shear -= shear.dot(normal) * normal;
        Self { normal: tn, shear }
    }

    /// The traction vector `τ = τ_n n + τ_t(vec)`.
    pub fn vector(&self, normal: &Vector3<f64>) -> Vector3<f64> {
        self.normal * normal + self.shear
    }
}

/// Traction of a stress on the plane with unit normal `n`, split into τ_n and τ_t(vec).
///
/// ```text
/// τ = σ·n,   τ_n = n·σ·n,   τ_t(vec) = τ − τ_n n      (theory D.2)
/// ```
pub fn decompose(stress: &Mandel, normal: &Vector3<f64>) -> Traction {
    Traction::from_vector(&tensor::traction(stress, normal), normal)
}

/// Quadratic effective traction with a Macaulay bracket on the normal part.
///
/// ```text
/// τ_e = sqrt( (<τ_n>/τ_n0)² + (τ_t/τ_t0)² ),   <x> = max(x, 0)
/// ```
/// Source: theory D.2 (compression does not drive decohesion).
pub fn effective_traction(traction: &Traction, normal_strength: f64, shear_strength: f64) -> f64 {
    let x = traction.normal.max(0.0) / normal_strength;
    let y = traction.shear.norm() / shear_strength;
    x.hypot(y)
}

/// Gradient of the effective traction with respect to the traction vector, `v = ∂τ_e/∂τ`.
///
/// ```text
/// v = ( <τ_n> n / τ_n0² + τ_t(vec) / τ_t0² ) / τ_e      (0 when τ_e = 0)
/// ∂τ_e/∂σ = sym(v ⊗ n)
/// ```
/// Source: theory D.2 (derivative of the effective traction), used in the return map (D.4).
pub fn effective_traction_gradient(
    traction: &Traction,
    normal: &Vector3<f64>,
    normal_strength: f64,
    shear_strength: f64,
) -> Vector3<f64> {
    let te = effective_traction(traction, normal_strength, shear_strength);
    if te <= 0.0 {
        return Vector3::zeros();
    }
    (traction.normal.max(0.0) / (normal_strength * normal_strength) * normal
        + traction.shear / (shear_strength * shear_strength))
        / te
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn decompose_works() {
        let s = tensor::from_components([3.0, 1.0, 0.0, 0.0, 0.0, 2.0]);
        let t = decompose(&s, &Vector3::x());
        assert_eq!(t.normal, 3.0);
        assert_relative_eq!(t.shear, Vector3::new(0.0, 2.0, 0.0), epsilon = 1e-15);
        assert_relative_eq!(effective_traction(&t, 3.0, 4.0), 0.5f64.hypot(1.0));
        // The gradient matches central differences of τ_e.
        let v = effective_traction_gradient(&t, &Vector3::x(), 3.0, 4.0);
        let tau = t.vector(&Vector3::x());
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = 1e-6;
            let p = Traction::from_vector(&(tau + e), &Vector3::x());
            let m = Traction::from_vector(&(tau - e), &Vector3::x());
            let fd = (effective_traction(&p, 3.0, 4.0) - effective_traction(&m, 3.0, 4.0)) / 2e-6;
            assert_relative_eq!(v[k], fd, epsilon = 1e-9);
        }
    }

    #[test]
    fn decompose_handles_errors() {
        // Compression alone gives no effective traction and a zero gradient (Macaulay bracket).
        let s = tensor::from_components([-5.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let t = decompose(&s, &Vector3::x());
        assert_eq!(effective_traction(&t, 1.0, 1.0), 0.0);
        assert_eq!(
            effective_traction_gradient(&t, &Vector3::x(), 1.0, 1.0),
            Vector3::zeros()
        );
    }
}
