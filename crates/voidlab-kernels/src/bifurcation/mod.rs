//! Localization (discontinuous bifurcation) analysis: the acoustic tensor `A(n)` of a tangent,
//! the global minimum of `det A(n) / det A^e` over all normals, the failure mode, and the
//! closed forms that verify them (theory C).
//!
//! ```text
//! A_ik(n) = n_j D_ijkl n_l,   g(n) = det A(n) / det A^e,   det A^e = G²(λ+2G)
//! loss of ellipticity:  min_{|n|=1} g(n) ≤ 0,   jump  [∇v] ∝ m ⊗ n,  A(n) m = 0
//! ```
//!
//! Methods:
//! - [`search`]: global minimum over the unit hemisphere (Fibonacci sampling, then Newton on
//!   the sphere with the exact sextic of `det A(n)`; theory C.6);
//! - [`search_plane`]: exact minimum over in-plane normals `n = (cos t, sin t, 0)` from the
//!   trigonometric polynomial of `det A(t)` (theory C.6, 2-D closed form);
//! - [`evaluate_normal`]: one prescribed normal (the 1-D MPM trigger uses `n = e1`);
//! - [`grid_search`], [`hemisphere_field`]: latitude–longitude baseline and plot data.
//!
//! [`closed_form`] holds the J2, Rudnicki–Rice and rank-one results of theory C.2–C.4 that the
//! tests compare against.

pub mod acoustic;
pub mod closed_form;
pub mod grid;
pub mod plane;
mod polynomial;
pub mod sphere_search;

pub use acoustic::{acoustic_tensor, canonical_sign, det_gradient, det_ratio, null_vector};
pub use grid::{grid_search, hemisphere_field};
pub use plane::search_plane;
pub use sphere_search::{evaluate_normal, search};

use crate::elasticity::IsotropicElasticity;
use crate::tensor::Mandel4;
use nalgebra::Vector3;

/// Result of a localization analysis at one state (theory C.1, C.6).
///
/// ```text
/// det_ratio = min_n det A(n) / det A^e,   A(normal) mode ≈ 0,   |normal| = |mode| = 1
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Localization {
    /// `min_n det A(n) / det A^e(n)`: 1 for the elastic tangent, ≤ 0 at loss of ellipticity.
    pub det_ratio: f64,
    /// Critical normal, unit, with its first non-negligible component positive.
    pub normal: Vector3<f64>,
    /// Failure mode `m`: unit right null vector of `A(normal)` (smallest singular value), `m·n ≥ 0`.
    pub mode: Vector3<f64>,
    /// Number of points at which `det A` (with its derivatives, during refinement) was evaluated.
    pub evaluations: usize,
}

impl Localization {
    /// Opening fraction of the mode (theory C.1): 1 for pure opening (spall), 0 for a shear band.
    ///
    /// ```text
    /// |m · n|
    /// ```
    pub fn opening_fraction(&self) -> f64 {
        self.mode.dot(&self.normal).abs()
    }

    /// True if the mode is closer to opening than to shear.
    ///
    /// ```text
    /// |m · n| ≥ 1/√2   (jump within 45° of the normal)
    /// ```
    pub fn is_opening(&self) -> bool {
        self.opening_fraction() >= std::f64::consts::FRAC_1_SQRT_2
    }

    /// Angle in degrees, in [0°, 90°], between the critical plane's normal and `axis`
    /// (n and −n are the same plane).
    ///
    /// ```text
    /// θ = acos( |n · a| / |a| )
    /// ```
    pub fn normal_angle_deg(&self, axis: &Vector3<f64>) -> f64 {
        let c = (self.normal.dot(axis).abs() / axis.norm()).min(1.0);
        c.acos().to_degrees()
    }

    /// The result for a given unit normal: the ratio from the direct 3×3 determinant and the
    /// mode from the singular value decomposition of `A(n)`.
    pub(crate) fn at_normal(
        tangent: &Mandel4,
        elasticity: &IsotropicElasticity,
        normal: &Vector3<f64>,
        evaluations: usize,
    ) -> Self {
        let normal = canonical_sign(normal);
        let a = acoustic_tensor(tangent, &normal);
        match null_vector(&a, &normal) {
            Some(mode) => Self {
                det_ratio: a.determinant() / elasticity.acoustic_determinant(),
                normal,
                mode,
                evaluations,
            },
            None => Self::undefined(evaluations),
        }
    }

    /// The result for a tangent that is not finite: NaN ratio, `n = m = e1`.
    pub(crate) fn undefined(evaluations: usize) -> Self {
        Self {
            det_ratio: f64::NAN,
            normal: Vector3::x(),
            mode: Vector3::x(),
            evaluations,
        }
    }
}

/// True if every entry of the tangent is finite.
pub(crate) fn is_finite(tangent: &Mandel4) -> bool {
    tangent.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn localization_works() {
        let loc = Localization {
            det_ratio: 0.0,
            normal: Vector3::new(0.6, 0.8, 0.0),
            mode: Vector3::new(0.6, 0.8, 0.0),
            evaluations: 1,
        };
        assert!(loc.is_opening());
        assert_relative_eq!(loc.opening_fraction(), 1.0, epsilon = 1e-15);
        assert_relative_eq!(
            loc.normal_angle_deg(&Vector3::x()),
            0.6_f64.acos().to_degrees(),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            loc.normal_angle_deg(&-Vector3::x()),
            0.6_f64.acos().to_degrees(),
            epsilon = 1e-12
        );
        let shear = Localization {
            mode: Vector3::new(-0.8, 0.6, 0.0),
            ..loc
        };
        assert!(!shear.is_opening());
        assert_relative_eq!(shear.opening_fraction(), 0.0, epsilon = 1e-15);
    }

    #[test]
    fn localization_handles_errors() {
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        let nan = Mandel4::from_element(f64::NAN);
        let loc = Localization::at_normal(&nan, &el, &Vector3::x(), 1);
        assert!(loc.det_ratio.is_nan());
        assert_eq!(loc.normal, Vector3::x());
        assert!(!is_finite(&nan));
    }
}
