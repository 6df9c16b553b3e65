//! Goal: verify the 1D MPM against the exact solution of a symmetric elastic plate impact
//! (theory E.1, E.3): a flyer of thickness h_f hits a target of thickness h_t at v. The
//! linear wave equation (exact for the engineering-strain increments used, see
//! `crates/voidlab-sim/src/mpm/step.rs`) gives:
//! - particle velocity v/2 and stress −ρ c_L v/2 behind the front in the target;
//! - arrival at the free surface at h_t/c_L, free-surface velocity v (doubling);
//! - a square pulse of duration 2 h_f/c_L, then rest until 3 h_t/c_L;
//! - separation of the flyer, which is left at rest (no tension across the contact).
//!
//! The error must fall under refinement with a measured order. Also: momentum and energy
//! conservation, GIMP vs linear cell-crossing noise, a too-large CFL, a fast flyer.

use voidlab_kernels::elastic::Elastic;
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_sim::mpm::{run_study, LevelResult, MpmError, Scene, ShapeFunction, Simulation};

const RHO: f64 = 7850.0;
const H_F: f64 = 0.005;
const H_T: f64 = 0.01;
const V: f64 = 100.0;

fn steel() -> Elastic {
    Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap())
}

fn wave_speed() -> f64 {
    steel().elasticity.longitudinal_wave_speed(RHO)
}

fn scene(cells: &[f64], v: f64, shape: &str, cfl: f64) -> Scene {
    Scene {
        shape_function: match shape {
            "linear" => ShapeFunction::Linear,
            _ => ShapeFunction::Gimp,
        },
        viscosity_linear: 0.2,
        ..Scene::flyer_plate(H_F, H_T, v, 5e-6, 3, cells.to_vec(), cfl)
    }
}

fn study(cells: &[f64]) -> Vec<LevelResult> {
    run_study(&scene(cells, V, "gimp", 0.5), RHO, |_| Ok(steel()))
        .unwrap()
        .levels
}

/// First time after `after` at which the record crosses `level` upward (`up`) or downward,
/// linearly interpolated.
fn crossing(rec: &[(f64, f64)], level: f64, after: f64, up: bool) -> f64 {
    for w in rec.windows(2) {
        let ((t0, u0), (t1, u1)) = (w[0], w[1]);
        let crossed = if up {
            u0 < level && u1 >= level
        } else {
            u0 > level && u1 <= level
        };
        if t0 >= after && crossed {
            return t0 + (level - u0) / (u1 - u0) * (t1 - t0);
        }
    }
    f64::NAN
}

fn exact_free_surface(t: f64) -> f64 {
    let c = wave_speed();
    if t > H_T / c && t < (H_T + 2.0 * H_F) / c {
        V
    } else {
        0.0
    }
}

fn l1_error(rec: &[(f64, f64)]) -> f64 {
    let mut e = 0.0;
    for w in rec.windows(2) {
        let dt = w[1].0 - w[0].0;
        e += dt * (w[1].1 - exact_free_surface(w[1].0)).abs();
    }
    e / (V * 5e-6)
}

fn order(h: &[f64], e: &[f64]) -> f64 {
    let n = h.len();
    (e[0] / e[n - 1]).ln() / (h[0] / h[n - 1]).ln()
}

#[test]
fn elastic_impact_matches_exact_solution() {
    let cells = [1e-3, 5e-4, 2.5e-4, 1.25e-4];
    let levels = study(&cells);
    let c = wave_speed();
    let (t_arrival, duration) = (H_T / c, 2.0 * H_F / c);
    let mut l1 = Vec::new();
    let mut arrival = Vec::new();
    let mut pulse = Vec::new();
    let mut plateau = Vec::new();
    for l in &levels {
        let rec = &l.free_surface;
        let ta = crossing(rec, 0.5 * V, 0.0, true);
        let te = crossing(rec, 0.5 * V, ta, false);
        let window: Vec<f64> = rec
            .iter()
            .filter(|(t, _)| *t > t_arrival + 0.25 * duration && *t < t_arrival + 0.75 * duration)
            .map(|(_, u)| *u)
            .collect();
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        l1.push(l1_error(rec));
        arrival.push((ta - t_arrival).abs() / t_arrival);
        pulse.push(((te - ta) - duration).abs() / duration);
        plateau.push((mean - V).abs() / V);
        println!(
            "h = {:e}: L1 {:.4e}, arrival {:.4e} (rel err {:.3e}), duration rel err {:.3e}, plateau {:.3} m/s, energy err {:.3e}",
            l.cell_size, l1.last().unwrap(), ta, arrival.last().unwrap(), pulse.last().unwrap(), mean, l.max_energy_error
        );
    }
    let p_l1 = order(&cells, &l1);
    println!("L1 order {p_l1:.3}");
    for k in 1..cells.len() {
        assert!(
            l1[k] < l1[k - 1],
            "L1 error must fall under refinement: {l1:?}"
        );
    }
    assert!(p_l1 > 0.5, "L1 order {p_l1}");
    let fine = cells.len() - 1;
    assert!(arrival[fine] < 0.01, "arrival {arrival:?}");
    assert!(pulse[fine] < 0.02, "pulse duration {pulse:?}");
    assert!(plateau[fine] < 0.02, "plateau {plateau:?}");
}

#[test]
fn momentum_energy_and_contact_work() {
    // Down to 62.5 µm: the flyer's residual momentum converges more slowly since the contact
    // stopped dissipating the impact (docs/notes/mpm.md): 1.6 % of p0 at 125 µm, 0.74 % at
    // 62.5 µm (before: 0.93 % at 125 µm).
    let cells = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5];
    let levels = study(&cells);
    let p0 = RHO * H_F * V;
    let mut energy = Vec::new();
    for l in &levels {
        let total = l.body_momentum[0] + l.body_momentum[1];
        assert!((total - p0).abs() < 1e-10 * p0, "momentum {total} vs {p0}");
        // The contact transmits compression only: the flyer is left (nearly) at rest, the
        // target carries the momentum, and the bodies have separated.
        println!(
            "h = {:e}: flyer momentum {:.4e} of p0, gap {:.3e} m, energy {:.4e}, viscous {:.4e}",
            l.cell_size,
            l.body_momentum[0] / p0,
            l.interface_gap,
            l.max_energy_error,
            l.ledger.viscous / l.ledger.initial_kinetic
        );
        assert!(l.interface_gap > 0.0);
        // The energy balance (theory E.7) closes to 2 % at every level, the coarsest included, at every
        // instant (max over the run) and at the end.
        assert!(l.max_energy_error < 0.02, "{}", l.max_energy_error);
        assert!(l.ledger.error() < 0.02, "{}", l.ledger.error());
        energy.push(l.max_energy_error);
    }
    let fine = &levels[cells.len() - 1];
    assert!(fine.body_momentum[0].abs() < 0.01 * p0);
    let p_e = order(&cells, &energy);
    println!("energy error order {p_e:.3}");
    assert!(p_e > 0.8 && energy[cells.len() - 1] < 0.01, "{energy:?}");
}

fn plateau_roughness(shape: &str, h: f64, v: f64) -> (f64, LevelResult) {
    let l = run_study(&scene(&[h], v, shape, 0.5), RHO, |_| Ok(steel()))
        .unwrap()
        .levels
        .remove(0);
    let c = wave_speed();
    let (t0, t1) = (H_T / c + 0.3e-6, (H_T + 2.0 * H_F) / c - 0.3e-6);
    let w: Vec<f64> = l
        .free_surface
        .iter()
        .filter(|(t, _)| *t > t0 && *t < t1)
        .map(|(_, u)| *u)
        .collect();
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    let rms = (w.iter().map(|u| (u - mean).powi(2)).sum::<f64>() / w.len() as f64).sqrt();
    (rms / v, l)
}

#[test]
fn gimp_suppresses_cell_crossing_noise() {
    // At 1000 m/s the target moves by several cells during the pulse: linear shape
    // functions make noise each time a particle crosses a node, GIMP does not.
    let (gimp, lg) = plateau_roughness("gimp", 2.5e-4, 1000.0);
    let (linear, ll) = plateau_roughness("linear", 2.5e-4, 1000.0);
    println!("plateau rms / v: gimp {gimp:.4e}, linear {linear:.4e}");
    for l in [&lg, &ll] {
        assert!(l.free_surface.iter().all(|(_, u)| u.is_finite()));
        assert!(l.profile.position.iter().all(|x| x.is_finite()));
    }
    assert!(gimp < linear, "gimp {gimp} linear {linear}");
}

#[test]
fn too_large_cfl_is_refused() {
    let e = run_study(&scene(&[5e-4], V, "gimp", 1.5), RHO, |_| Ok(steel())).unwrap_err();
    match &e {
        MpmError::Scene(p) => {
            assert_eq!(p.name, "cfl");
            assert_eq!(p.allowed, "(0, 1]");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("`cfl` = 1.5"), "{e}");
}

#[test]
fn fast_flyer_is_handled() {
    // A flyer at 0.6 c_L: the time step shrinks with |v| (documented in stable_time_step),
    // so no particle moves more than cfl·h per step and the run stays finite.
    let c = wave_speed();
    let s = scene(&[5e-4], 0.6 * c, "gimp", 0.5);
    let l = run_study(&s, RHO, |_| Ok(steel()))
        .unwrap()
        .levels
        .remove(0);
    println!("fast flyer: max cell fraction {:.3}", l.max_cell_fraction);
    assert!(l.max_cell_fraction <= 0.5 + 1e-12);
    assert!(l.free_surface.iter().all(|(_, u)| u.is_finite()));
    // At or beyond c_L the small-strain kernels are meaningless: a clear error.
    let e = Simulation::new(&steel(), RHO, &s, 1.01 * c, 5e-4).unwrap_err();
    assert!(
        matches!(&e, MpmError::Scene(p) if p.name == "impact_velocity"),
        "{e}"
    );
}

#[test]
fn shape_function_key_is_read() {
    assert_eq!(
        scene(&[1e-3], V, "linear", 0.5).shape_function,
        ShapeFunction::Linear
    );
}
