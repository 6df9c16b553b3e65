//! Goal: the global det A search finds the critical hardening and band angle of associated
//! J2 plasticity exactly.
//!
//! Reference: Rice (1976), Rudnicki & Rice (1975); theory.md C.3: with the plastic modulus H
//! of `|s| = R(λ)` (so that Q:C:P = 2G), localization first occurs at
//! `H_crit = −E N̂2²` on normals in the plane of the major and minor principal axes with
//! `tan²θ = (N̂1 + (1−ν)N̂2)/(−N̂3 − (1−ν)N̂2)`. The rank-one structure (C.2) also gives the
//! exact minimum `min_n det A/det A^e = (H − H_crit)/(H + 2G)` at any H.

use approx::assert_relative_eq;
use nalgebra::{Rotation3, Vector3};
use voidlab_kernels::bifurcation::closed_form::{
    j2_critical_angle, j2_critical_hardening, j2_tangent,
};
use voidlab_kernels::bifurcation::search;
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::tensor::{from_components, rotate, rotation4, Mandel};

/// The three states of C.3 (principal stresses along e1, e2, e3, major first).
fn states() -> Vec<(&'static str, Mandel)> {
    vec![
        (
            "uniaxial tension",
            from_components([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ),
        (
            "plane strain",
            from_components([1.0, 0.5, 0.0, 0.0, 0.0, 0.0]),
        ),
        (
            "generic (1, 0.3, -0.2)",
            from_components([1.0, 0.3, -0.2, 0.0, 0.0, 0.0]),
        ),
    ]
}

/// Min det ratio of the J2 tangent at hardening `h`, in the frame rotated by `r`.
fn ratio(
    el: &IsotropicElasticity,
    stress: &Mandel,
    h: f64,
    r: &Rotation3<f64>,
) -> (f64, Vector3<f64>) {
    let q = rotation4(r.matrix());
    let d = j2_tangent(el, &rotate(stress, r.matrix()), h).unwrap();
    // Build in the principal frame and rotate, so that the two paths agree.
    let d_rotated = q * j2_tangent(el, stress, h).unwrap() * q.transpose();
    assert_relative_eq!(d, d_rotated, epsilon = 1e-9 * el.young());
    let loc = search(&d, el);
    (loc.det_ratio, loc.normal)
}

/// Root of `H ↦ min det ratio` by the secant method (the search is the only model of H_crit).
fn numerical_critical_hardening(
    el: &IsotropicElasticity,
    stress: &Mandel,
    r: &Rotation3<f64>,
) -> (f64, Vector3<f64>) {
    let e = el.young();
    let (mut h0, mut h1) = (0.05 * e, -0.05 * e);
    let (mut g0, mut g1) = (ratio(el, stress, h0, r).0, ratio(el, stress, h1, r).0);
    for _ in 0..60 {
        if g1 == 0.0 || (h1 - h0).abs() < 1e-15 * e {
            break;
        }
        let h2 = h1 - g1 * (h1 - h0) / (g1 - g0);
        (h0, g0) = (h1, g1);
        h1 = h2;
        g1 = ratio(el, stress, h1, r).0;
    }
    (h1, ratio(el, stress, h1, r).1)
}

#[test]
fn j2_critical_hardening_matches_rice() {
    for nu in [0.3, 0.45] {
        let el = IsotropicElasticity::new(2.07e11, nu).unwrap();
        let e = el.young();
        for r in [
            Rotation3::identity(),
            Rotation3::from_euler_angles(0.37, -0.81, 1.93),
        ] {
            for (name, stress) in states() {
                let exact = j2_critical_hardening(&el, &stress).unwrap();
                let (numerical, normal) = numerical_critical_hardening(&el, &stress, &r);
                let error = (numerical - exact).abs();
                // Relative 1e-6 (absolute 1e-6 E where H_crit = 0, plane strain).
                let tolerance = if exact == 0.0 {
                    1e-6 * e
                } else {
                    1e-6 * exact.abs()
                };
                assert!(
                    error <= tolerance,
                    "{name} ν={nu}: H_crit {numerical} vs {exact}"
                );
                // In fact the search is exact to round-off.
                assert!(
                    error <= 1e-11 * e,
                    "{name} ν={nu}: H_crit {numerical} vs {exact}"
                );
                // Angle to the major principal axis; plane of major and minor axes.
                let axis = r * Vector3::x();
                let minor = r * Vector3::z();
                let theta = normal.dot(&axis).abs().min(1.0).acos().to_degrees();
                let theta_exact = j2_critical_angle(nu, &stress).unwrap().to_degrees();
                assert!(
                    (theta - theta_exact).abs() < 0.01,
                    "{name} ν={nu}: θ {theta} vs {theta_exact}"
                );
                if !name.starts_with("uniaxial") {
                    // Non-axisymmetric: n lies in the (major, minor) plane.
                    let middle = r * Vector3::y();
                    assert!(
                        normal.dot(&middle).abs() < 1e-7,
                        "{name}: n·e2 = {}",
                        normal.dot(&middle)
                    );
                    assert_relative_eq!(
                        normal.dot(&axis).powi(2) + normal.dot(&minor).powi(2),
                        1.0,
                        epsilon = 1e-12
                    );
                }
            }
        }
    }
}

#[test]
fn j2_ratio_changes_sign_at_critical_hardening() {
    let r = Rotation3::from_euler_angles(-0.2, 0.5, 0.1);
    for nu in [0.3, 0.45] {
        let el = IsotropicElasticity::new(2.07e11, nu).unwrap();
        let (e, g2) = (el.young(), 2.0 * el.shear());
        for (name, stress) in states() {
            let hc = j2_critical_hardening(&el, &stress).unwrap();
            let (at, _) = ratio(&el, &stress, hc, &r);
            assert!(at.abs() < 1e-12, "{name}: ratio at H_crit = {at}");
            for dh in [1e-6 * e, -1e-6 * e] {
                let h = hc + dh;
                let (g, _) = ratio(&el, &stress, h, &r);
                assert_eq!(g > 0.0, dh > 0.0, "{name}: sign at H_crit {dh:+e}");
                // Exact minimum of the rank-one tangent (C.2).
                assert_relative_eq!(g, (h - hc) / (h + g2), max_relative = 1e-6);
            }
        }
    }
}

#[test]
fn j2_uniaxial_cone_is_stable_and_scale_free() {
    // Axisymmetric state: a cone of critical normals; the member returned must be
    // deterministic and independent of the stress units.
    let el = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
    let stress = from_components([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let hc = j2_critical_hardening(&el, &stress).unwrap();
    let d = j2_tangent(&el, &stress, hc * 0.9).unwrap();
    let first = search(&d, &el);
    assert_eq!(first, search(&d, &el));
    assert!(first.det_ratio.is_finite() && first.normal.iter().all(|v| v.is_finite()));
    for scale in [1e-5, 3.7, 1e3] {
        let el_s = IsotropicElasticity::new(2.07e11 * scale, 0.3).unwrap();
        let other = search(&(d * scale), &el_s);
        assert_relative_eq!(other.det_ratio, first.det_ratio, epsilon = 1e-12);
        assert_relative_eq!(other.normal, first.normal, epsilon = 1e-7);
        assert_relative_eq!(other.mode, first.mode, epsilon = 1e-7);
        // Scaling D alone scales det A by scale³ and leaves n, m unchanged.
        let alone = search(&(d * scale), &el);
        assert_relative_eq!(
            alone.det_ratio,
            first.det_ratio * scale.powi(3),
            max_relative = 1e-9
        );
        assert_relative_eq!(alone.normal, first.normal, epsilon = 1e-7);
    }
}
