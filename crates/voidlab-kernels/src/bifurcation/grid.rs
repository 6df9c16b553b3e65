//! Latitude–longitude sampling of `det A(n)/det A^e`: the fixed-grid baseline that public MPM
//! codes use (theory C.6, "Decisions": 1° grid, 32,400 determinants) and data for a
//! hemisphere plot.

use super::{det_ratio, is_finite, Localization};
use crate::elasticity::IsotropicElasticity;
use crate::tensor::Mandel4;
use nalgebra::Vector3;

/// Unit normal of polar angle θ (from e3) and azimuth φ (from e1 towards e2).
///
/// ```text
/// n = (sin θ cos φ, sin θ sin φ, cos θ)
/// ```
pub fn spherical_normal(polar: f64, azimuth: f64) -> Vector3<f64> {
    let (sp, cp) = polar.sin_cos();
    let (sa, ca) = azimuth.sin_cos();
    Vector3::new(sp * ca, sp * sa, cp)
}

/// Brute-force minimum over a latitude–longitude grid of the hemisphere, with no refinement.
///
/// ```text
/// θ_i = i·Δ (i = 1..round(90°/Δ)),  φ_j = j·Δ (j = 0..round(360°/Δ)−1),  min_ij det A(n_ij)/det A^e
/// ```
///
/// With `Δ = 1°` this evaluates 90 × 360 = 32,400 determinants (the pole, where every φ gives
/// the same normal, is left out and the equator is included). A step that is not in
/// (0°, 90°] or not finite gives a NaN result.
pub fn grid_search(
    tangent: &Mandel4,
    elasticity: &IsotropicElasticity,
    step_deg: f64,
) -> Localization {
    let valid_step = step_deg.is_finite() && step_deg > 0.0 && step_deg <= 90.0;
    if !valid_step || !is_finite(tangent) {
        return Localization::undefined(0);
    }
    let n_polar = (90.0 / step_deg).round().max(1.0) as usize;
    let n_azimuth = (360.0 / step_deg).round().max(1.0) as usize;
    let step = step_deg.to_radians();
    let mut best = (f64::INFINITY, Vector3::x());
    for i in 1..=n_polar {
        let polar = (i as f64 * step).min(std::f64::consts::FRAC_PI_2);
        for j in 0..n_azimuth {
            let n = spherical_normal(polar, j as f64 * step);
            let g = det_ratio(tangent, elasticity, &n);
            if g < best.0 {
                best = (g, n);
            }
        }
    }
    Localization::at_normal(tangent, elasticity, &best.1, n_polar * n_azimuth + 1)
}

/// `det A(n)/det A^e` on a polar × azimuth grid of the closed hemisphere, for plots.
///
/// ```text
/// θ_i = (π/2) i/(n_polar − 1),  φ_j = 2π j/n_azimuth,   rows (θ_i, φ_j, g(n(θ_i, φ_j))), θ-major
/// ```
///
/// Returns an empty vector if either count is zero.
pub fn hemisphere_field(
    tangent: &Mandel4,
    elasticity: &IsotropicElasticity,
    n_polar: usize,
    n_azimuth: usize,
) -> Vec<(f64, f64, f64)> {
    let mut field = Vec::with_capacity(n_polar * n_azimuth);
    for i in 0..n_polar {
        let polar = if n_polar > 1 {
            std::f64::consts::FRAC_PI_2 * i as f64 / (n_polar - 1) as f64
        } else {
            0.0
        };
        for j in 0..n_azimuth {
            let azimuth = std::f64::consts::TAU * j as f64 / n_azimuth as f64;
            let n = spherical_normal(polar, azimuth);
            field.push((polar, azimuth, det_ratio(tangent, elasticity, &n)));
        }
    }
    field
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn grid_search_works() {
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        let loc = grid_search(&el.stiffness(), &el, 1.0);
        assert_eq!(loc.evaluations, 32_401);
        assert_relative_eq!(loc.det_ratio, 1.0, epsilon = 1e-13);
        // Softened D_1111 by δ with ν < 0: the minimum is n = e1 (θ = 90°, φ = 0, on the grid),
        // g = 1 − δ/M (see sphere_search tests).
        let auxetic = IsotropicElasticity::new(1.0, -0.3).unwrap();
        let mut d = auxetic.stiffness();
        d[(0, 0)] -= 0.25 * auxetic.p_wave();
        let loc = grid_search(&d, &auxetic, 2.0);
        assert_relative_eq!(loc.normal, Vector3::x(), epsilon = 1e-12);
        assert_relative_eq!(loc.det_ratio, 0.75, epsilon = 1e-12);
    }

    #[test]
    fn grid_search_handles_errors() {
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        assert!(grid_search(&el.stiffness(), &el, 0.0).det_ratio.is_nan());
        assert!(grid_search(&el.stiffness(), &el, f64::NAN)
            .det_ratio
            .is_nan());
        assert!(grid_search(&el.stiffness(), &el, 120.0).det_ratio.is_nan());
    }

    #[test]
    fn hemisphere_field_works() {
        let auxetic = IsotropicElasticity::new(1.0, -0.3).unwrap();
        let mut d = auxetic.stiffness();
        d[(2, 2)] -= 0.5 * auxetic.p_wave();
        let field = hemisphere_field(&d, &auxetic, 10, 8);
        assert_eq!(field.len(), 80);
        // Pole row: n = e3, the softened direction.
        assert_relative_eq!(field[0].2, 0.5, epsilon = 1e-12);
        assert_relative_eq!(field[79].0, std::f64::consts::FRAC_PI_2, epsilon = 1e-15);
        assert!(field
            .iter()
            .all(|&(_, _, g)| (0.5 - 1e-12..=1.0 + 1e-12).contains(&g)));
    }

    #[test]
    fn hemisphere_field_handles_errors() {
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        assert!(hemisphere_field(&el.stiffness(), &el, 0, 5).is_empty());
        assert_eq!(hemisphere_field(&el.stiffness(), &el, 1, 3).len(), 3);
    }
}
