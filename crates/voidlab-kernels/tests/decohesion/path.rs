//! Goal: the crack's behaviour after onset along non-monotone paths (theory D.4 and the
//! "Decisions": jump frozen on unloading, contact without interpenetration, zero traction after
//! full separation in tension and shear, compression transmitted once closed, snap-back refused).
//!
//! Independent references: the elastic closed forms σ11 = M (e − [u]_n/L_e) with the jump
//! frozen, the D.5 softening line, the D.3 energy G_I, the D.4 snap-back limits
//! L_e < 2 M G_I/τ_n0² and L_e < 2 G G_II/τ_t0², central finite differences of the tangent,
//! and frame invariance (rotating the plane and the path rotates the stress).

use approx::assert_relative_eq;
use nalgebra::{Rotation3, Vector3};
use voidlab_kernels::decohesion::{
    Decohering, DecoheringState, DecohesionParameters, JumpDirection, PrescribedOnset,
};
use voidlab_kernels::elastic::Elastic;
use voidlab_kernels::error::MaterialError;
use voidlab_kernels::material::{Behaviour, TangentRequest, TangentStore, Tangents};
use voidlab_kernels::tensor::{self, Mandel, Mandel4};

type Point = Decohering<Elastic, PrescribedOnset>;

use crate::common::steel_elasticity as steel;

/// Theory D.5 example (τ_n0 = 5000 bar, S_m = 100/cm, G_I = 25 bar·cm) on the plane `normal`.
fn point(le: f64, direction: JumpDirection, normal: Vector3<f64>) -> Point {
    Decohering::new(
        Elastic::new(steel()),
        DecohesionParameters {
            normal_strength: 5e8,
            shear_strength: 5e8,
            opening_energy: 2.5e4,
            shear_energy: 2.5e4,
            effective_length: le,
            jump_direction: direction,
        },
        PrescribedOnset { normal },
    )
    .unwrap()
}

struct Step {
    strain: Mandel,
    stress: Mandel,
    dissipation: f64,
    opening: f64,
    sliding: f64,
}

/// Strain-driven loop through piecewise-linear knots, `steps` per segment.
fn follow(
    b: &Point,
    state: &mut DecoheringState<Mandel>,
    strain: &mut Mandel,
    knots: &[Mandel],
    steps: usize,
) -> Vec<Step> {
    let mut out = Vec::new();
    for knot in knots {
        let de = (knot - *strain) / steps as f64;
        for _ in 0..steps {
            let u = b.update(state, &de, Tangents::NONE).unwrap();
            *state = u.state;
            *strain += de;
            assert!(state.stress.iter().all(|v| v.is_finite()));
            assert!(
                state.opening() >= 0.0,
                "negative opening {}",
                state.opening()
            );
            out.push(Step {
                strain: *strain,
                stress: state.stress,
                dissipation: u.decohesion_dissipation,
                opening: state.opening(),
                sliding: state.sliding(),
            });
        }
        *strain = *knot;
    }
    out
}

fn e(c: [f64; 6]) -> Mandel {
    tensor::from_components(c)
}

#[test]
fn unloading_is_elastic_and_decohesion_resumes_where_it_stopped() {
    let le = 0.01;
    let b = point(le, JumpDirection::FixedMode, Vector3::x());
    let m = steel().p_wave();
    let (e0, ef) = (5e8 / m, 0.01);
    let e_mid = 0.5 * (e0 + ef);
    let mut state = b.initial_state();
    let mut strain = Mandel::zeros();
    let load = follow(
        &b,
        &mut state,
        &mut strain,
        &[e([e_mid, 0., 0., 0., 0., 0.])],
        1000,
    );
    let d_load: f64 = load.iter().map(|s| s.dissipation).sum();
    let stop_stress = state.stress[0];
    let w = state.opening();
    assert!(w > 0.0 && stop_stress > 0.0 && stop_stress < 5e8);
    // Unload through zero into compression, then reload to the stopping point.
    let e_c = -0.5 * e0;
    let cycle = follow(
        &b,
        &mut state,
        &mut strain,
        &[e([e_c, 0., 0., 0., 0., 0.]), e([e_mid, 0., 0., 0., 0., 0.])],
        1000,
    );
    for s in &cycle {
        let x = s.strain[0];
        // Jump frozen above w/L_e (slope M), faces closing at zero traction in between,
        // full stiffness in compression once closed (no interpenetration).
        let expected = if x >= w / le {
            m * (x - w / le)
        } else if x >= 0.0 {
            0.0
        } else {
            m * x
        };
        assert!(
            (s.stress[0] - expected).abs() <= 1e-6 * 5e8,
            "{x}: {} vs {expected}",
            s.stress[0]
        );
        assert_eq!(s.dissipation, 0.0);
        assert_eq!(s.sliding, 0.0);
        if x <= 0.0 {
            assert!(s.opening.abs() <= 1e-18);
        }
    }
    let min = cycle
        .iter()
        .map(|s| s.stress[0])
        .fold(f64::INFINITY, f64::min);
    assert_relative_eq!(min, m * e_c, max_relative = 1e-9);
    // Back at the stopping strain: same stress, same opening.
    assert_relative_eq!(state.stress[0], stop_stress, max_relative = 1e-9);
    assert_relative_eq!(state.opening(), w, max_relative = 1e-9);
    // Decohesion resumes on the D.5 line, and the total is still G_I.
    let rest = follow(
        &b,
        &mut state,
        &mut strain,
        &[e([2.0 * ef, 0., 0., 0., 0., 0.])],
        1000,
    );
    let tn0 = 5e8;
    let c = 1e4 * le;
    for s in &rest {
        let x = s.strain[0];
        let expected = if x <= ef {
            tn0 * (1.0 - c * x) / (1.0 - c * tn0 / m)
        } else {
            0.0
        };
        assert!((s.stress[0] - expected).abs() <= 1e-6 * tn0);
    }
    let d_rest: f64 = rest.iter().map(|s| s.dissipation).sum();
    assert!(d_rest > 0.0);
    assert_relative_eq!((d_load + d_rest) * le, 2.5e4, max_relative = 1e-6);
}

#[test]
fn full_separation_in_tension_shear_and_compression() {
    let le = 0.01;
    let b = point(le, JumpDirection::FixedMode, Vector3::x());
    let m = steel().p_wave();
    let mut state = b.initial_state();
    let mut strain = Mandel::zeros();
    follow(
        &b,
        &mut state,
        &mut strain,
        &[e([0.012, 0., 0., 0., 0., 0.])],
        600,
    );
    assert!(b.failed(&state));
    let u_open = state.opening();
    // Tension then shear on the separated point: no traction on the crack plane.
    let steps = follow(
        &b,
        &mut state,
        &mut strain,
        &[
            e([0.02, 0., 0., 0., 0., 0.]),
            e([0.02, 0., 0., 0., 0., 0.01]),
        ],
        200,
    );
    for s in &steps {
        let t = tensor::traction(&s.stress, &Vector3::x());
        assert!(t.norm() <= 1e-6, "traction {t:?}");
        assert_eq!(s.dissipation, 0.0);
    }
    assert!(
        state.sliding() > 0.0 && state.opening() > u_open,
        "{} {} {}",
        state.sliding(),
        state.opening(),
        u_open
    );
    // Compression closes the crack: σ11 = M e11 transmitted, shear still free (frictionless).
    let steps = follow(
        &b,
        &mut state,
        &mut strain,
        &[e([-1e-3, 0., 0., 0., 0., 0.01])],
        400,
    );
    let last = steps.last().unwrap();
    assert_relative_eq!(last.stress[0], m * -1e-3, max_relative = 1e-9);
    assert!(last.stress[5].abs() <= 1e-6);
    assert!(last.opening.abs() <= 1e-18);
    for s in &steps {
        assert!(s.stress[0] <= 1e-6);
    }
}

#[test]
fn snap_back_is_refused_with_the_limit() {
    let el = steel();
    // Mode I: L_e above 2 M G_I/τ_n0² (5.57 cm here).
    let limit_i = 2.0 * el.p_wave() * 2.5e4 / 25e16;
    let b = point(0.06, JumpDirection::FixedMode, Vector3::x());
    let de = e([4e-3, 0., 0., 0., 0., 0.]);
    match b.update(&b.initial_state(), &de, Tangents::NONE) {
        Err(MaterialError::SnapBack {
            limit,
            limit_value,
            value,
        }) => {
            assert_eq!(limit, "mode I");
            assert_relative_eq!(limit_value, limit_i, max_relative = 1e-12);
            assert_eq!(value, 0.06);
        }
        other => panic!("expected a snap-back error, got {other:?}"),
    }
    // Below the limit the same step integrates.
    assert!(point(0.05, JumpDirection::FixedMode, Vector3::x())
        .update(&b.initial_state(), &de, Tangents::NONE)
        .is_ok());
    // Mode II (simple shear): L_e above 2 G G_II/τ_t0² (1.59 cm here).
    let limit_ii = 2.0 * el.shear() * 2.5e4 / 25e16;
    let b = point(0.02, JumpDirection::FixedMode, Vector3::x());
    let de = e([0., 0., 0., 0., 0., 4e-3]);
    match b.update(&b.initial_state(), &de, Tangents::NONE) {
        Err(MaterialError::SnapBack {
            limit, limit_value, ..
        }) => {
            assert_eq!(limit, "mode II");
            assert_relative_eq!(limit_value, limit_ii, max_relative = 1e-12);
        }
        other => panic!("expected a snap-back error, got {other:?}"),
    }
    // The error message names the limit and the value.
    let text = MaterialError::SnapBack {
        limit: "mode I",
        limit_value: limit_i,
        value: 0.06,
    }
    .to_string();
    assert!(text.contains("mode I") && text.contains("6.000000e-2"));
}

fn fd_tangent(b: &Point, state: &DecoheringState<Mandel>, de: &Mandel) -> Mandel4 {
    tensor::central_differences(
        |e| b.update(state, e, Tangents::NONE).map(|u| u.state.stress),
        de,
        1e-9,
    )
    .unwrap()
}

#[test]
fn consistent_tangent_matches_finite_differences() {
    // Mixed loading on an inclined plane, both jump options, while decohering, while unloading
    // elastically and after separation.
    let n = Vector3::new(1.0, 0.4, -0.2).normalize();
    for direction in [JumpDirection::FixedMode, JumpDirection::Associated] {
        let b = point(0.004, direction, n);
        let mut state = b.initial_state();
        let mut strain = Mandel::zeros();
        let dir = e([1.0, 0.2, -0.1, 0.05, 0.1, 0.3]);
        follow(&b, &mut state, &mut strain, &[2.5e-3 * dir], 50);
        assert!(state.crack.is_some() && !b.failed(&state));
        for (label, de) in [("decohering", 1e-5 * dir), ("unloading", -1e-5 * dir)] {
            let mut t_u = TangentStore::default();
            b.update(&state, &de, t_u.slots(TangentRequest::CONSISTENT))
                .unwrap();
            let d = t_u.consistent.unwrap();
            let fd = fd_tangent(&b, &state, &de);
            assert!(
                (d - fd).norm() <= 1e-5 * steel().young(),
                "{direction:?} {label}: {}",
                (d - fd).norm()
            );
        }
        // Mixed path to full separation. For option F the traction rotates away from what
        // the frozen m can relax, and the crack separates when the surface shrinks past it.
        follow(&b, &mut state, &mut strain, &[0.05 * dir], 100);
        assert!(b.failed(&state));
        let de = 1e-5 * dir;
        let mut d = Mandel4::zeros();
        b.update(&state, &de, Tangents::consistent(&mut d)).unwrap();
        let fd = fd_tangent(&b, &state, &de);
        assert!(
            (d - fd).norm() <= 1e-5 * steel().young(),
            "{direction:?} separated"
        );
    }
}

#[test]
fn rotating_the_plane_and_the_path_rotates_the_response() {
    let r = Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
    let q = tensor::rotation4(&r);
    // Pure opening for the fixed mode; mixed opening and sliding for the associated jump.
    for (direction, path) in [
        (
            JumpDirection::FixedMode,
            [
                e([3e-3, 0., 0., 0., 0., 0.]),
                e([1.2e-2, 0., 0., 0., 0., 0.]),
            ],
        ),
        (
            JumpDirection::Associated,
            [
                e([3e-3, 0., 0., 0., 0., 1e-3]),
                e([1.2e-2, 0., 0., 0., 0., 4e-3]),
            ],
        ),
    ] {
        let rotated: Vec<Mandel> = path.iter().map(|p| q * p).collect();
        let a = point(0.004, direction, Vector3::x());
        let b = point(0.004, direction, r * Vector3::x());
        let (mut sa, mut sb) = (a.initial_state(), b.initial_state());
        let (mut ea, mut eb) = (Mandel::zeros(), Mandel::zeros());
        let ha = follow(&a, &mut sa, &mut ea, &path, 300);
        let hb = follow(&b, &mut sb, &mut eb, &rotated, 300);
        for (x, y) in ha.iter().zip(&hb) {
            assert!(
                (q * x.stress - y.stress).norm() <= 1e-6 * 5e8,
                "{direction:?} {:?} {:?} {} {}",
                q * x.stress,
                y.stress,
                x.opening,
                y.opening
            );
            assert_relative_eq!(
                x.dissipation,
                y.dissipation,
                epsilon = 1e-6,
                max_relative = 1e-8
            );
            assert_relative_eq!(x.opening, y.opening, epsilon = 1e-15, max_relative = 1e-8);
        }
    }
}
