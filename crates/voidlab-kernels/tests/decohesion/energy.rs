//! Goal: the decohesion law dissipates the prescribed fracture energies (theory D.3, D.5).
//!
//! A single material point with an elastic bulk and a crack on a prescribed plane
//! (`trigger = "prescribed"`), driven by a tiny strain-controlled loop:
//! * pure opening (uniaxial strain ε11, n = e1): `∫σ:dε · L_e = G_I = τ_n0/(2 S_m)`, the
//!   closed-form σ11(e) of D.5, peak τ_n0, the D.5 reference sums 24.998133 / 24.999862 /
//!   24.999999 bar·cm for 100 / 1000 / 10000 steps, the same G_I for three L_e and the order of
//!   convergence;
//! * pure sliding (simple shear ε12, n = e1): `G_II = τ_t0/(2 b S_m)` for b = 1 and 2;
//! * proportional mixed mode with the associated jump: `G(a) = 1/(2 S_m (cos a/τ_n0 + b sin a/τ_t0))`.
//!
//! References: theory D.3 (energies), D.4 (return map), D.5 (single-point energy check).

use approx::assert_relative_eq;
use nalgebra::Vector3;
use voidlab_kernels::decohesion::{
    Decohering, DecohesionParameters, JumpDirection, PrescribedOnset,
};
use voidlab_kernels::elastic::Elastic;
use voidlab_kernels::material::{Behaviour, Tangents};
use voidlab_kernels::tensor::{self, Mandel};

/// Steel of the theory examples (E = 207 GPa, ν = 0.3).
use crate::common::steel_elasticity as steel;

/// Theory D.5 example in SI: τ_n0 = 5000 bar, G_I = 25 bar·cm (S_m = 100/cm), L_e = 1 cm.
fn parameters(le: f64) -> DecohesionParameters {
    DecohesionParameters {
        normal_strength: 5e8,
        shear_strength: 5e8,
        opening_energy: 2.5e4,
        shear_energy: 2.5e4,
        effective_length: le,
        jump_direction: JumpDirection::FixedMode,
    }
}

fn point(p: DecohesionParameters) -> Decohering<Elastic, PrescribedOnset> {
    Decohering::new(
        Elastic::new(steel()),
        p,
        PrescribedOnset {
            normal: Vector3::x(),
        },
    )
    .unwrap()
}

struct Run {
    /// `∫ σ:dε` by the trapezoid rule (J/m³).
    external_work: f64,
    /// Σ decohesion dissipation increments (J/m³).
    dissipation: f64,
    /// Final stored energy (J/m³).
    stored: f64,
    /// Largest |stress component| seen.
    peak: Mandel,
    /// (strain, stress) after each step.
    history: Vec<(Mandel, Mandel)>,
}

/// Strain-driven loop from zero along `direction` up to `end` in `steps` equal steps.
fn pull<B: Behaviour>(b: &B, direction: &Mandel, end: f64, steps: usize) -> Run {
    let mut state = b.initial_state();
    let de = direction * (end / steps as f64);
    let mut strain = Mandel::zeros();
    let mut run = Run {
        external_work: 0.0,
        dissipation: 0.0,
        stored: 0.0,
        peak: Mandel::zeros(),
        history: Vec::with_capacity(steps),
    };
    for _ in 0..steps {
        let old = b.stress(&state);
        let u = b.update(&state, &de, Tangents::NONE).unwrap();
        state = u.state;
        let new = b.stress(&state);
        strain += de;
        run.external_work += 0.5 * (old + new).dot(&de);
        run.dissipation += u.decohesion_dissipation;
        for k in 0..6 {
            if new[k].abs() > run.peak[k].abs() {
                run.peak[k] = new[k];
            }
        }
        run.history.push((strain, new));
    }
    run.stored = b.stored_energy(&state);
    run
}

fn e11() -> Mandel {
    tensor::from_components([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
}

/// Piecewise-linear strain path through `knots` (from zero), `steps` per segment.
fn follow<B: Behaviour>(b: &B, knots: &[Mandel], steps: usize) -> Run {
    let mut state = b.initial_state();
    let mut strain = Mandel::zeros();
    let mut run = Run {
        external_work: 0.0,
        dissipation: 0.0,
        stored: 0.0,
        peak: Mandel::zeros(),
        history: Vec::new(),
    };
    for knot in knots {
        let de = (knot - strain) / steps as f64;
        for _ in 0..steps {
            let old = b.stress(&state);
            let u = b.update(&state, &de, Tangents::NONE).unwrap();
            state = u.state;
            let new = b.stress(&state);
            strain += de;
            run.external_work += 0.5 * (old + new).dot(&de);
            run.dissipation += u.decohesion_dissipation;
            assert!(new.iter().all(|v| v.is_finite()));
            run.history.push((strain, new));
        }
        strain = *knot;
    }
    run.stored = b.stored_energy(&state);
    run
}

/// σ11(e) of theory D.5 (uniaxial strain, elastic bulk, crack at τ_n0 on n = e1).
fn d5_stress(e: f64, m: f64, tn0: f64, sm: f64, le: f64) -> f64 {
    let e0 = tn0 / m;
    let ef = 1.0 / (sm * le);
    if e <= e0 {
        m * e
    } else if e <= ef {
        tn0 * (1.0 - sm * le * e) / (1.0 - sm * le * tn0 / m)
    } else {
        0.0
    }
}

#[test]
fn opening_reproduces_theory_d5_sums() {
    // The D.5 reference sums were produced by pulling to 2 e_f = 0.02 (checked: the closed-form
    // σ11(e) summed by the trapezoid over [0, 2 e_f] gives exactly these digits).
    let le = 0.01;
    let b = point(parameters(le));
    for (steps, reference) in [(100, 24.998133), (1000, 24.999862), (10000, 24.999999)] {
        let r = pull(&b, &e11(), 0.02, steps);
        let w_bar_cm = r.external_work * le / 1e3;
        assert!(
            (w_bar_cm - reference).abs() < 1e-6,
            "{steps}: {w_bar_cm} vs {reference}"
        );
    }
}

#[test]
fn opening_follows_closed_form_and_dissipates_g_i() {
    let el = steel();
    let m = el.p_wave();
    let lam = el.lame();
    for le in [0.002, 0.01, 0.03] {
        let p = parameters(le);
        let b = point(p);
        let ef = 1.0 / (p.softening_slope() * le);
        let r = pull(&b, &e11(), 2.0 * ef, 4000);
        // Closed form of D.5 at every step, lateral stresses λ/M σ11.
        for (strain, stress) in &r.history {
            let expected = d5_stress(strain[0], m, 5e8, 1e4, le);
            assert!(
                (stress[0] - expected).abs() <= 1e-9 * 5e8,
                "{} {}",
                stress[0],
                expected
            );
            assert!((stress[1] - lam / m * stress[0]).abs() <= 1e-9 * 5e8);
            assert!((stress[2] - lam / m * stress[0]).abs() <= 1e-9 * 5e8);
        }
        // Peak traction τ_n0 (the onset is located inside the step).
        assert_relative_eq!(r.peak[0], 5e8, max_relative = 2e-3);
        let g_i = 2.5e4;
        // Dissipation per area = G_I, for every L_e; zero stress left after separation.
        assert_relative_eq!(r.dissipation * le, g_i, max_relative = 1e-3);
        assert!(r.stored.abs() <= 1e-12 * g_i / le);
        assert_relative_eq!(r.external_work * le, g_i, max_relative = 1e-3);
    }
}

/// Least-squares slope of log(error) against log(step size).
fn observed_order(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (sxx, sxy) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 * p.0, a.1 + p.0 * p.1));
    (n * sxy - sx * sy) / (n * sxx - sx * sx)
}

#[test]
fn opening_energy_converges_with_steps() {
    // Dissipation: pull to 1.5 e_f with step counts never divisible by 3, so that both kinks
    // (onset and separation) fall inside a step. Both the dissipation and the external work
    // (trapezoid) converge at second order (theory D.5: "O(Δε²) from the two kinks only").
    let le = 0.01;
    let b = point(parameters(le));
    let g_i = 2.5e4;
    let (mut dissipation, mut work) = (Vec::new(), Vec::new());
    for steps in [125, 250, 500, 1000, 2000, 4000, 8000] {
        let r = pull(&b, &e11(), 0.015, steps);
        let h = (0.015 / steps as f64).ln();
        dissipation.push((h, ((r.dissipation * le - g_i).abs() / g_i).ln()));
        // The external work on the D.5 procedure (pull to 2 e_f; the two kink errors of the
        // trapezoid partly cancel on [0, 1.5 e_f], which blurs its order).
        let r2 = pull(&b, &e11(), 0.02, steps);
        work.push((h, ((r2.external_work * le - g_i).abs() / g_i).ln()));
        if steps == 4000 {
            assert!((r.dissipation * le - g_i).abs() < 1e-3 * g_i);
        }
    }
    let (od, ow) = (observed_order(&dissipation), observed_order(&work));
    eprintln!("order of convergence: dissipation {od:.3}, external work {ow:.3}");
    eprintln!(
        "dissipation errors: {:?}",
        dissipation.iter().map(|p| p.1.exp()).collect::<Vec<_>>()
    );
    assert!((od - 2.0).abs() < 0.35, "dissipation order {od}");
    assert!((ow - 2.0).abs() < 0.35, "work order {ow}");
}

#[test]
fn sliding_dissipates_g_ii() {
    // Simple shear ε12 on n = e1: mode II, G_II = τ_t0/(2 b S_m), for b = 1 and b = 2.
    let el = steel();
    let le = 0.005;
    for (shear_energy, b_expected) in [(2.5e4, 1.0), (1.25e4, 2.0)] {
        let p = DecohesionParameters {
            shear_energy,
            effective_length: le,
            ..parameters(le)
        };
        assert_relative_eq!(p.mixity(), b_expected, max_relative = 1e-15);
        let b = point(p);
        let gamma_f = 5e8 / el.shear() + 1.0 / (b_expected * 1e4 * le);
        let e12 = tensor::from_components([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        let r = pull(&b, &e12, 1.5 * gamma_f, 4000);
        assert_relative_eq!(
            r.peak[5] / std::f64::consts::SQRT_2,
            5e8,
            max_relative = 2e-3
        );
        assert_relative_eq!(r.dissipation * le, shear_energy, max_relative = 1e-6);
        assert_relative_eq!(r.external_work * le, shear_energy, max_relative = 1e-3);
        // Closed form: σ12 = τ_t0 (1 − b S_m L_e γ)/(1 − b S_m L_e τ_t0/G) on the softening branch.
        let c = b_expected * 1e4 * le;
        for (strain, stress) in &r.history {
            let gamma = 2.0 * strain[5] / std::f64::consts::SQRT_2;
            let s12 = stress[5] / std::f64::consts::SQRT_2;
            let expected = if gamma <= 5e8 / el.shear() {
                el.shear() * gamma
            } else if gamma <= 1.0 / c {
                5e8 * (1.0 - c * gamma) / (1.0 - c * 5e8 / el.shear())
            } else {
                0.0
            };
            assert!((s12 - expected).abs() <= 1e-9 * 5e8, "{s12} vs {expected}");
            assert!(stress[0].abs() <= 1e-6 && stress[1].abs() <= 1e-6);
        }
    }
}

#[test]
fn proportional_mixed_mode_matches_g_of_a() {
    // Associated jump, traction kept on the ray τ = τ_e (τ_n0 cos a, τ_t0 sin a): the strain
    // path that keeps it there is piecewise linear (onset knot, separation knot). D.3:
    // G(a) = 1/(2 S_m (cos a/τ_n0 + b sin a/τ_t0)).
    let el = steel();
    let (tn0, tt0, gi, gii, le) = (5e8, 4e8, 2.5e4, 3e4, 0.004);
    let p = DecohesionParameters {
        normal_strength: tn0,
        shear_strength: tt0,
        opening_energy: gi,
        shear_energy: gii,
        effective_length: le,
        jump_direction: JumpDirection::Associated,
    };
    let (sm, b) = (p.softening_slope(), p.mixity());
    let point = point(p);
    for a_deg in [0.0f64, 30.0, 60.0, 90.0] {
        let a = a_deg.to_radians();
        let (ca, sa) = (a.cos(), a.sin());
        let k = 1.0 / (ca / tn0 + b * sa / tt0);
        let (un, ut) = (k * ca / tn0 / sm, k * sa / tt0 / sm);
        let onset = tensor::from_components([
            tn0 * ca / el.p_wave(),
            0.0,
            0.0,
            0.0,
            0.0,
            tt0 * sa / (2.0 * el.shear()),
        ]);
        let separation = tensor::from_components([un / le, 0.0, 0.0, 0.0, 0.0, ut / (2.0 * le)]);
        let beyond = 1.5 * separation;
        let r = follow(&point, &[onset, separation, beyond], 2000);
        let g_a = 1.0 / (2.0 * sm * (ca / tn0 + b * sa / tt0));
        assert_relative_eq!(r.dissipation * le, g_a, max_relative = 1e-8);
        assert_relative_eq!(r.external_work * le, g_a, max_relative = 1e-3);
        // The traction stays on the ray until separation, then vanishes.
        for (_, stress) in &r.history {
            let (s11, s12) = (stress[0], stress[5] / std::f64::consts::SQRT_2);
            assert!((s11 * tt0 * sa - s12 * tn0 * ca).abs() <= 1e-6 * tn0 * tt0);
        }
        let last = r.history.last().unwrap().1;
        assert!(last[0].abs() <= 1e-6 && last[5].abs() <= 1e-6);
    }
}
