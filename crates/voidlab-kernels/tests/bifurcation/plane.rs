//! Goal: the exact in-plane method (the trigonometric polynomial of det A(t) and the roots of
//! its derivative) finds the minimum over n = (cos t, sin t, 0).
//!
//! Reference: theory.md C.6, 2-D closed form ("agrees with brute force to 1e-7"): compared
//! with a 1e6-point brute-force sampling of t ∈ [0, π), and with the 3-D search where the
//! global minimum lies in the plane; exact minima from the rank-one closed form (C.2, C.3).

use approx::assert_relative_eq;
use nalgebra::{Rotation3, Vector3};
use voidlab_kernels::bifurcation::closed_form::{
    j2_critical_hardening, j2_tangent, rudnicki_rice_tangent,
};
use voidlab_kernels::bifurcation::{det_ratio, search, search_plane};
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::tensor::{from_components, rotate, Mandel4};

fn brute_force_plane(d: &Mandel4, el: &IsotropicElasticity, samples: usize) -> f64 {
    (0..samples)
        .map(|j| {
            let t = std::f64::consts::PI * j as f64 / samples as f64;
            det_ratio(d, el, &Vector3::new(t.cos(), t.sin(), 0.0))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Tangents whose critical normal lies in the (e1, e2) plane, and a generic non-symmetric one.
fn tangents(el: &IsotropicElasticity) -> Vec<(&'static str, Mandel4, Option<f64>)> {
    let about_z = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
    // Major and minor principal stresses in the plane, intermediate along e3.
    let j2_state = rotate(
        &from_components([1.0, -0.2, 0.3, 0.0, 0.0, 0.0]),
        about_z.matrix(),
    );
    let hc = j2_critical_hardening(el, &j2_state).unwrap();
    let g2 = 2.0 * el.shear();
    let h = hc + 0.01 * el.young();
    let rr_state = rotate(
        &from_components([1.0, -1.0, 0.0, 0.0, 0.0, 0.0]),
        about_z.matrix(),
    );
    let generic =
        Mandel4::from_fn(|i, j| ((i * 7 + j * 5) % 9) as f64 * 0.05 * el.young()) + el.stiffness();
    vec![
        (
            "J2 at H_crit",
            j2_tangent(el, &j2_state, hc).unwrap(),
            Some(0.0),
        ),
        (
            "J2 above H_crit",
            j2_tangent(el, &j2_state, h).unwrap(),
            Some((h - hc) / (h + g2)),
        ),
        (
            "Rudnicki-Rice",
            rudnicki_rice_tangent(el, &rr_state, 0.6, 0.2, -0.01 * el.shear()).unwrap(),
            None,
        ),
        ("generic non-symmetric", generic, None),
    ]
}

#[test]
fn plane_method_matches_brute_force_and_closed_form() {
    for nu in [0.25, 0.3] {
        let el = IsotropicElasticity::new(2.07e11, nu).unwrap();
        for (name, d, exact) in tangents(&el) {
            let plane = search_plane(&d, &el);
            let brute = brute_force_plane(&d, &el, 1_000_000);
            assert!(
                (plane.det_ratio - brute).abs() < 1e-7,
                "{name}: {} vs brute {brute}",
                plane.det_ratio
            );
            assert!(
                plane.det_ratio <= brute + 1e-14,
                "{name}: {} above brute {brute}",
                plane.det_ratio
            );
            assert_eq!(plane.normal.z, 0.0);
            assert_relative_eq!(
                plane.det_ratio,
                det_ratio(&d, &el, &plane.normal),
                epsilon = 1e-15
            );
            if let Some(exact) = exact {
                assert!(
                    (plane.det_ratio - exact).abs() < 1e-13,
                    "{name}: {} vs exact {exact}",
                    plane.det_ratio
                );
            }
            assert!(plane.evaluations <= 20);
        }
    }
}

#[test]
fn plane_method_matches_sphere_search_in_plane() {
    // Where the global minimum is in-plane, the 3-D search and the 2-D method agree.
    let el = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
    for (name, d, exact) in tangents(&el).into_iter().take(3) {
        let plane = search_plane(&d, &el);
        let sphere = search(&d, &el);
        assert!(
            (plane.det_ratio - sphere.det_ratio).abs() < 1e-13,
            "{name}: {} vs {}",
            plane.det_ratio,
            sphere.det_ratio
        );
        if exact.is_some() {
            assert!(
                sphere.normal.z.abs() < 1e-7,
                "{name}: sphere normal {:?}",
                sphere.normal
            );
        }
    }
}

#[test]
fn plane_method_handles_errors() {
    let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
    let mut d = el.stiffness();
    d[(0, 5)] = f64::NAN;
    let loc = search_plane(&d, &el);
    assert!(loc.det_ratio.is_nan());
    assert!(loc.normal.iter().all(|v| v.is_finite()));
    // Elastic: constant, no roots; ratio 1.
    assert_relative_eq!(
        search_plane(&el.stiffness(), &el).det_ratio,
        1.0,
        epsilon = 1e-14
    );
}
