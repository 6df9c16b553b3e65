//! Goal: the global det A search reproduces the Rudnicki–Rice critical hardening, band angle
//! and vertex regime of a pressure-sensitive, non-associated (non-symmetric) tangent.
//!
//! Reference: Rudnicki & Rice (1975), theory.md C.4 (four checks at ν = 0.25: μ=β=0.3,
//! N=−0.577: h/G = −0.08900, θ = 31.46°; μ=0.6, β=0.2, N=0: −0.01481, 35.26°; μ=β=1.2,
//! N=−0.577: vertex, −0.08262, n = e1; μ=β=−0.4, N=0: −0.04444, 54.74°), and the exact
//! minimum `(h − h_crit)/(h + Q:C:P)` of the rank-one tangent (C.2).

use approx::assert_relative_eq;
use nalgebra::{Rotation3, Vector3};
use voidlab_kernels::bifurcation::closed_form::{
    rank_one_critical_modulus, rudnicki_rice_critical, rudnicki_rice_directions,
    rudnicki_rice_tangent,
};
use voidlab_kernels::bifurcation::search;
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::tensor::{from_components, rotate, rotation4, traction, Mandel};

struct Case {
    stress: Mandel,
    friction: f64,
    dilatancy: f64,
    h_over_g: f64,
    theta_deg: Option<f64>,
}

fn cases() -> Vec<Case> {
    // N = s_II/τ̄ = −1/√3 for uniaxial tension, 0 for (1, 0, −1).
    let uniaxial = from_components([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let shear = from_components([1.0, 0.0, -1.0, 0.0, 0.0, 0.0]);
    vec![
        Case {
            stress: uniaxial,
            friction: 0.3,
            dilatancy: 0.3,
            h_over_g: -0.08900,
            theta_deg: Some(31.46),
        },
        Case {
            stress: shear,
            friction: 0.6,
            dilatancy: 0.2,
            h_over_g: -0.01481,
            theta_deg: Some(35.26),
        },
        Case {
            stress: uniaxial,
            friction: 1.2,
            dilatancy: 1.2,
            h_over_g: -0.08262,
            theta_deg: None,
        },
        Case {
            stress: shear,
            friction: -0.4,
            dilatancy: -0.4,
            h_over_g: -0.04444,
            theta_deg: Some(54.74),
        },
    ]
}

#[test]
fn rudnicki_rice_cases_match_closed_form() {
    let el = IsotropicElasticity::new(1.0, 0.25).unwrap();
    let g = el.shear();
    let r = Rotation3::from_euler_angles(0.61, 0.23, -1.17);
    let q = rotation4(r.matrix());
    for case in cases() {
        let rr = rudnicki_rice_critical(&el, &case.stress, case.friction, case.dilatancy).unwrap();
        // The closed form reproduces the published digits.
        assert!(
            (rr.hardening / g - case.h_over_g).abs() < 5e-6,
            "h/G {}",
            rr.hardening / g
        );
        let (p, qn) =
            rudnicki_rice_directions(&case.stress, case.friction, case.dilatancy).unwrap();
        let qcp = qn.dot(&(el.stiffness() * p));
        for (frame, rot) in [("principal", None), ("rotated", Some(r))] {
            let stress = rot.map_or(case.stress, |r| rotate(&case.stress, r.matrix()));
            let axis = rot.map_or(Vector3::x(), |r| r * Vector3::x());
            let tangent = |h: f64| {
                rudnicki_rice_tangent(&el, &stress, case.friction, case.dilatancy, h).unwrap()
            };
            if rot.is_some() {
                let principal =
                    rudnicki_rice_tangent(&el, &case.stress, case.friction, case.dilatancy, 0.1)
                        .unwrap();
                assert_relative_eq!(tangent(0.1), q * principal * q.transpose(), epsilon = 1e-12);
            }
            // At h_crit the minimum is 0; the non-symmetric tangent is handled.
            let at = search(&tangent(rr.hardening), &el);
            assert!(
                at.det_ratio.abs() < 1e-12,
                "{frame}: ratio at h_crit {}",
                at.det_ratio
            );
            let theta = at.normal_angle_deg(&axis);
            match case.theta_deg {
                Some(t) => {
                    let exact = rr.angle.unwrap().to_degrees();
                    assert!(
                        (theta - exact).abs() < 0.01,
                        "{frame}: θ {theta} vs {exact}"
                    );
                    assert!((exact - t).abs() < 0.005);
                }
                None => {
                    // Vertex regime |α| > 1: the normal is the most tensile axis, pure opening.
                    assert!(rr.alpha > 1.0);
                    assert!(theta < 0.01, "{frame}: vertex θ {theta}");
                    assert!(at.opening_fraction() > 1.0 - 1e-9);
                }
            }
            // The mode is the C.2 jump direction a − (a·n) n/(2(1−ν)) at the search's normal.
            let p_frame = rot.map_or(p, |r| rotate(&p, r.matrix()));
            let a = traction(&(el.stiffness() * p_frame), &at.normal);
            let m = (a - a.dot(&at.normal) * at.normal / (2.0 * (1.0 - el.poisson()))).normalize();
            assert!(
                m.dot(&at.mode).abs() > 1.0 - 1e-9,
                "{frame}: mode {:?} vs {:?}",
                at.mode,
                m
            );
            // Either side of h_crit: the exact minimum and its sign.
            for dh in [1e-3 * g, -1e-3 * g, 0.2 * g] {
                let h = rr.hardening + dh;
                let ratio = search(&tangent(h), &el).det_ratio;
                assert_relative_eq!(ratio, (h - rr.hardening) / (h + qcp), max_relative = 1e-9);
                assert_eq!(ratio > 0.0, dh > 0.0);
            }
        }
        // The simplex enumeration of C.2 agrees.
        let crit = rank_one_critical_modulus(&el, &p, &qn).unwrap();
        assert_relative_eq!(crit.modulus, rr.hardening, epsilon = 1e-13);
    }
}
