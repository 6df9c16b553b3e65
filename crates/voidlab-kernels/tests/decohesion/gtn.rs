//! Goal: a GTN point that loses ellipticity switches to "elastic bulk + crack" with no stress
//! jump, and the total dissipation per area converges to G_I plus the plastic part.
//!
//! Uniaxial strain (the flyer-plate state) of the theory steel: E = 207 GPa, ν = 0.3,
//! σ0 = 207 MPa, f0 = 0.01, q = (1.5, 1, 2.25), no hardening. References (theory B.5, C.5):
//! * n = e1 (the 1-D MPM trigger): det A(e1) = 0 exactly at the peak of σ11(e), 5962.8 bar;
//! * full search: onset at e = 0.003624, σ11 = 5945.3 bar, f = 0.010635, normal at 25.5° to e1;
//! * after onset the strengths follow D.4 (the onset traction is on the decohesion surface),
//!   and the crack dissipates G_I per unit area (D.3).

use approx::assert_relative_eq;
use nalgebra::Vector3;
use voidlab_kernels::decohesion::{
    BifurcationOnset, Decohering, DecohesionParameters, JumpDirection,
};
use voidlab_kernels::gtn::{Gtn, NoCoalescence, NoHardening, NoNucleation};
use voidlab_kernels::material::{Behaviour, Tangents};
use voidlab_kernels::tensor::{self, Mandel};

type Bulk = Gtn<NoHardening, NoCoalescence, NoNucleation>;

use crate::common::steel_tvergaard as steel;

const G_I: f64 = 5e3;
const L_E: f64 = 1e-3;

fn point(onset: BifurcationOnset, direction: JumpDirection) -> Decohering<Bulk, BifurcationOnset> {
    Decohering::new(
        Bulk::new(steel()).unwrap(),
        DecohesionParameters {
            normal_strength: 5e8,
            shear_strength: 5e8,
            opening_energy: G_I,
            shear_energy: G_I,
            effective_length: L_E,
            jump_direction: direction,
        },
        onset,
    )
    .unwrap()
}

struct Run {
    plastic: f64,
    decohesion: f64,
    external: f64,
    stored: f64,
    onset_step: Option<usize>,
    max_jump: f64,
    onset_strength: f64,
    onset_porosity: f64,
    onset_normal: Vector3<f64>,
    separated: bool,
}

fn pull(b: &Decohering<Bulk, BifurcationOnset>, end: f64, steps: usize) -> Run {
    let de = tensor::from_components([end / steps as f64, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut state = b.initial_state();
    let mut run = Run {
        plastic: 0.0,
        decohesion: 0.0,
        external: 0.0,
        stored: 0.0,
        onset_step: None,
        max_jump: 0.0,
        onset_strength: 0.0,
        onset_porosity: 0.0,
        onset_normal: Vector3::zeros(),
        separated: false,
    };
    for k in 0..steps {
        let old: Mandel = state.stress;
        let u = b.update(&state, &de, Tangents::NONE).unwrap();
        let had_crack = state.crack.is_some();
        state = u.state;
        let new = state.stress;
        run.plastic += u.plastic_dissipation;
        run.decohesion += u.decohesion_dissipation;
        run.external += 0.5 * (old + new).dot(&de);
        run.max_jump = run.max_jump.max((new[0] - old[0]).abs());
        if !had_crack {
            if let Some(c) = &state.crack {
                run.onset_step = Some(k);
                run.onset_strength = c.law.normal_strength;
                run.onset_porosity = state.bulk.porosity;
                run.onset_normal = c.normal;
            }
        }
    }
    run.stored = b.stored_energy(&state);
    run.separated = b.failed(&state);
    run
}

#[test]
fn gtn_onset_on_e1_switches_without_jump_and_dissipates_g_i() {
    let b = point(
        BifurcationOnset {
            use_consistent_tangent: false,
            fixed_normal: Some(Vector3::x()),
        },
        JumpDirection::FixedMode,
    );
    let m = steel().elasticity.p_wave();
    let end = 0.03;
    let mut plastic = Vec::new();
    let mut strengths = Vec::new();
    let mut decohesion = Vec::new();
    for steps in [375, 750, 1500, 3000, 6000] {
        let r = pull(&b, end, steps);
        assert!(r.onset_step.is_some() && r.separated);
        // Onset at the peak of σ11 (det A(e1) = 0 there, B.5): 5962.8 bar; the strengths are
        // the onset traction (D.4), so there is no stress jump: no step changes σ11 by more
        // than an elastic step would.
        strengths.push(r.onset_strength);
        assert!(r.max_jump <= m * end / steps as f64 * (1.0 + 1e-9));
        // The crack dissipates G_I per area; energy ledger closes as the steps increase.
        decohesion.push((
            (end / steps as f64).ln(),
            ((r.decohesion * L_E - G_I).abs() / G_I).ln(),
        ));
        assert!((r.decohesion * L_E - G_I).abs() < 1e-4 * G_I);
        let ledger = (r.external - r.stored - r.plastic - r.decohesion).abs() / r.external;
        assert!(ledger < 20.0 / steps as f64, "{steps}: ledger {ledger:e}");
        eprintln!(
            "steps {steps}: onset at step {:?}, tau_n0 = {:.6e}, plastic*L_e = {:.9e}, total*L_e = {:.9e}, ledger {ledger:.2e}",
            r.onset_step,
            r.onset_strength,
            r.plastic * L_E,
            (r.plastic + r.decohesion) * L_E
        );
        plastic.push(r.plastic);
    }
    // The decohesion energy converges to G_I at second order.
    let n = decohesion.len() as f64;
    let (sx, sy) = decohesion
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (sxx, sxy) = decohesion
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 * p.0, a.1 + p.0 * p.1));
    let order = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    eprintln!(
        "decohesion energy: order {order:.3}, errors {:?}",
        decohesion.iter().map(|p| p.1.exp()).collect::<Vec<_>>()
    );
    assert!(order > 1.5, "order {order}");
    // The onset strength converges at first order to the B.5 peak (Richardson extrapolation).
    let sd: Vec<f64> = strengths.windows(2).map(|w| w[1] - w[0]).collect();
    for w in sd.windows(2) {
        assert!((w[0] / w[1] - 2.0).abs() < 0.2, "{sd:?}");
    }
    let extrapolated = 2.0 * strengths[4] - strengths[3];
    eprintln!("onset strength extrapolated: {extrapolated:.6e} Pa");
    assert_relative_eq!(extrapolated, 5962.8e5, max_relative = 1e-4);
    // The plastic part converges (successive differences shrink, first order or better).
    let diffs: Vec<f64> = plastic.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    for w in diffs.windows(2) {
        assert!(w[1] <= 0.75 * w[0] + 1e-12 * plastic[0], "{diffs:?}");
    }
    let order = (diffs[diffs.len() - 2] / diffs[diffs.len() - 1]).log2();
    eprintln!("plastic dissipation: differences {diffs:?}, observed order {order:.2}");
}

#[test]
fn gtn_onset_from_the_search_matches_b5() {
    for direction in [JumpDirection::FixedMode, JumpDirection::Associated] {
        let b = point(
            BifurcationOnset {
                use_consistent_tangent: false,
                fixed_normal: None,
            },
            direction,
        );
        let r = pull(&b, 0.004, 4000);
        assert!(r.onset_step.is_some());
        let angle = r.onset_normal.x.abs().acos().to_degrees();
        eprintln!(
            "{direction:?}: onset step {:?}, f = {:.6}, angle = {angle:.2}",
            r.onset_step, r.onset_porosity
        );
        assert_relative_eq!(r.onset_porosity, 0.010635, max_relative = 2e-4);
        assert!((angle - 25.5).abs() < 0.1, "angle {angle}");
        // Continue to full separation on the inclined plane. With τ_t0 = τ_n0 and b = 1 the
        // associated jump is parallel to τ, so D = τ_n0 g dū/(cos a + sin a) with a the
        // traction angle: the crack dissipates between G_I/√2 and G_I per area (D.3). The
        // fixed mode (m frozen from the analysis) cannot follow the traction that rotates
        // under uniaxial strain and separates early (a forced separation), dissipating less.
        let r = pull(&b, 0.03, 30000);
        eprintln!(
            "{direction:?}: separated {}, decohesion*L_e = {:.6e}, plastic*L_e = {:.6e}",
            r.separated,
            r.decohesion * L_E,
            r.plastic * L_E
        );
        assert!(r.separated);
        assert!(r.decohesion * L_E <= G_I * (1.0 + 1e-3));
        if direction == JumpDirection::Associated {
            assert!(r.decohesion * L_E >= G_I / 2f64.sqrt() * (1.0 - 1e-3));
        }
    }
}
