//! Goal: verify the MPM with the Gurson kernel (q = 1, 1, 1, f0 = 0.01, σ0 = 207 MPa,
//! non-hardening steel) on a 100 m/s symmetric impact, below the spall regime
//! (theory E.5: at 50–200 m/s the voids compact and nothing spalls). References:
//! - E.2/B.5: the elastic precursor carries the porous first yield in uniaxial strain,
//!   σ_y1 = 3529.5 bar, so the free surface first jumps to 2 σ_y1/(ρ c_L) ≈ 15.1 m/s before
//!   the plastic wave arrives (h_t/c_L = 1.68 µs vs h_t/c_B = 2.13 µs);
//! - E.5: the compressive pulse compacts the voids (f < f0 behind it, never below 0);
//! - without localization the plastic dissipation per area converges under refinement
//!   (successive differences shrink), and the energy balance closes as O(h).
//!
//! Also: no NaN, porosity in [0, 1).

use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::{Gtn, GtnParameters, NoCoalescence, NoHardening, NoNucleation};
use voidlab_sim::mpm::{run_study, Scene};

const RHO: f64 = 7850.0;

fn gurson() -> Gtn<NoHardening, NoCoalescence, NoNucleation> {
    let el = IsotropicElasticity::new(207e9, 0.3).unwrap();
    Gtn::new(GtnParameters::gurson(el, 207e6, 0.01)).unwrap()
}

#[test]
fn gurson_impact_below_spall_works() {
    let s = Scene {
        viscosity_linear: 0.2,
        ..Scene::flyer_plate(
            0.005,
            0.01,
            100.0,
            5e-6,
            3,
            vec![5e-4, 2.5e-4, 1.25e-4],
            0.5,
        )
    };
    let r = run_study(&s, RHO, |_| Ok(gurson())).unwrap();
    let c = r.wave_speed;
    let precursor = 2.0 * 352.95e6 / (RHO * c);
    let mut dissipation = Vec::new();
    for l in &r.levels {
        assert!(l
            .free_surface
            .iter()
            .all(|(t, u)| t.is_finite() && u.is_finite()));
        let f = &l.profile.porosity;
        assert!(
            f.iter().all(|f| (0.0..1.0).contains(f)),
            "porosity out of [0, 1)"
        );
        let f_min = f.iter().cloned().fold(1.0, f64::min);
        assert!(f_min < 0.005, "compaction expected, f_min = {f_min}");
        // The precursor plateau, between the elastic and the plastic arrivals.
        let w: Vec<f64> = l
            .free_surface
            .iter()
            .filter(|(t, _)| *t > 1.74e-6 && *t < 1.86e-6)
            .map(|(_, u)| *u)
            .collect();
        let plateau = w.iter().sum::<f64>() / w.len() as f64;
        println!(
            "h = {:e}: precursor {:.2} m/s (ref {:.2}), D_pl {:.4e} J/m², energy error {:.3e}, f_min {:.2e}, no pullback: {}",
            l.cell_size,
            plateau,
            precursor,
            l.ledger.plastic,
            l.max_energy_error,
            f_min,
            l.signal.pullback_velocity.is_none()
        );
        if l.cell_size <= 2.5e-4 {
            assert!(
                (plateau - precursor).abs() < 0.05 * precursor,
                "{plateau} vs {precursor}"
            );
        }
        assert!(l.ledger.plastic > 0.0);
        assert!(l.signal.pullback_velocity.is_none(), "no spall at 100 m/s");
        dissipation.push(l.ledger.plastic);
    }
    let d1 = (dissipation[1] - dissipation[0]).abs();
    let d2 = (dissipation[2] - dissipation[1]).abs();
    println!(
        "D_pl differences {d1:.3e} {d2:.3e}, observed order {:.2}",
        (d1 / d2).log2()
    );
    assert!(
        d2 < 0.7 * d1,
        "plastic dissipation must converge: {dissipation:?}"
    );
    let errors: Vec<f64> = r.levels.iter().map(|l| l.max_energy_error).collect();
    assert!(errors[2] < errors[0] && errors[2] < 0.01, "{errors:?}");
}

#[test]
fn gurson_mesh_study_does_not_converge() {
    // The seed's study (its Figure 1) at v = 500 m/s with a 5 mm flyer, Gurson without
    // nucleation. The compressive pulse compacts the voids: under plastic straining at
    // σ_m ≈ −5 GPa the exact Gurson rate d ln f/dε_q = (3/2) cosh(3σ_m/2σ_y)/(q/σ_y) ~ 1e16
    // closes them completely (f = 0, von Mises, theory A.4, E.5 caveat), and closed voids
    // never regrow (f = 0 is the growth law's invariant set). So the fine levels do not spall (final u_fs ≈ 25 m/s, no pullback),
    // while the coarse levels, whose few large steps leave some particles with f > 0, show a
    // spurious scab: the final free-surface velocity does not converge over the five levels.
    let s = Scene {
        viscosity_linear: 0.2,
        ..Scene::flyer_plate(
            0.005,
            0.01,
            500.0,
            5e-6,
            3,
            vec![1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5],
            0.5,
        )
    };
    let r = run_study(&s, RHO, |_| Ok(gurson())).unwrap();
    let mut closed = Vec::new();
    for l in &r.levels {
        assert!(l
            .free_surface
            .iter()
            .all(|(t, u)| t.is_finite() && u.is_finite()));
        let f = &l.profile.porosity;
        assert!(
            f.iter().all(|f| (0.0..1.0).contains(f)),
            "porosity out of [0, 1)"
        );
        let fm = f.iter().cloned().fold(0.0, f64::max);
        let fraction = f.iter().filter(|f| **f == 0.0).count() as f64 / f.len() as f64;
        closed.push(fraction);
        println!(
            "h = {:e}: final u_fs {:.1} m/s, pullback {:?}, D_pl {:.4e} J/m², D_visc {:.4e}, f_max {:.3}, closed {:.3}, energy error {:.3e}, wall {:.3} s",
            l.cell_size,
            l.signal.final_velocity,
            l.signal.pullback_velocity,
            l.ledger.plastic,
            l.ledger.viscous,
            fm,
            fraction,
            l.max_energy_error,
            l.wall_seconds
        );
    }
    let n = r.levels.len();
    let u: Vec<f64> = r.levels.iter().map(|l| l.signal.final_velocity).collect();
    // Compaction to f = 0 in nearly every particle on the two finest levels, and more with
    // every refinement (measured 0.89, 0.93, 0.97, 0.98, 0.99; 0.62 … 0.98 before version
    // 0.1.0's kernel, whose nearly closed voids could not regrow and so did not need to
    // close).
    assert!(closed[n - 2..].iter().all(|c| *c > 0.95), "{closed:?}");
    assert!(closed.windows(2).all(|w| w[1] > w[0]), "{closed:?}");
    // No spall on the two finest levels: the free surface nearly comes to rest (< 10 % of v).
    assert!(u[n - 2..].iter().all(|u| *u < 50.0), "{u:?}");
    // A spurious scab on the coarsest level: the result depends on the mesh.
    assert!(u[0] > 4.0 * u[n - 1], "{u:?}");
}

#[test]
fn gurson_spall_window_localizes() {
    // The seed's study in the spall window of the compacting Gurson material, v = 150 m/s
    // (cases/mpm/flyer_plate_gurson.toml): the pulse compacts the voids to f ~ 2e-4 without
    // closing them (uniaxial strain to 1.6 %, converged in the step size), and the tension
    // regrows them. Pure GTN softening then localizes in fewer and fewer particles: the
    // porosity peak sharpens with every refinement (E.4), and the spall signal differs from
    // level to level (the seed's finding).
    let s = Scene {
        viscosity_linear: 0.2,
        ..Scene::flyer_plate(
            0.005,
            0.01,
            150.0,
            5e-6,
            3,
            vec![1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5],
            0.5,
        )
    };
    let r = run_study(&s, RHO, |_| Ok(gurson())).unwrap();
    let mut f_max = Vec::new();
    for l in &r.levels {
        let fm = l.profile.porosity.iter().cloned().fold(0.0, f64::max);
        f_max.push(fm);
        println!(
            "h = {:e}: final u_fs {:.1} m/s, pullback {:?}, spall {:?} MPa, D_pl {:.4e} J/m², f_max {:.3}, energy error {:.3e}",
            l.cell_size,
            l.signal.final_velocity,
            l.signal.pullback_velocity,
            l.signal.spall_strength.map(|x| x / 1e6),
            l.ledger.plastic,
            fm,
            l.max_energy_error
        );
        // The energy balance (theory E.7) closes to 2 % at every level, the coarsest included
        // (max over the run and at the end).
        assert!(l.max_energy_error < 0.02, "{}", l.max_energy_error);
        assert!(l.ledger.error() < 0.02, "{}", l.ledger.error());
    }
    let n = r.levels.len();
    assert!(f_max.windows(2).all(|w| w[1] > w[0]), "{f_max:?}");
    // The peak porosity grows more than tenfold from the coarsest to the finest level (0.026 →
    // 0.65; 0.011 → 0.49 before version 0.1.0's tiny-porosity fix, docs/notes/gtn.md).
    assert!(
        f_max[n - 1] > 0.4 && f_max[n - 1] > 10.0 * f_max[0] && f_max[0] < 0.05,
        "{f_max:?}"
    );
    // No pullback is asserted: the 5 µs record ends before the scab's velocity settles, so
    // the spall detector (mpm::signal) need not find one; the spall pair cases
    // (cases/mpm/spall_gurson*.toml, 16 µs) check the spall strength.
    // The dissipation of the damage band (particles with f > 2 f_0) shrinks with the cell
    // size once the band has formed: 22.0, 15.3, 12.9 kJ/m² on the finest three levels
    // (19.3 and 22.1 on the coarser two), while D_pl of the whole target, dominated by the
    // compaction, converges (186.7, 186.8, 186.5 kJ/m²).
    let band: Vec<f64> = r
        .levels
        .iter()
        .map(|l| l.localized_plastic_dissipation)
        .collect();
    assert!(band[n - 3..].windows(2).all(|w| w[1] < w[0]), "{band:?}");
    let band_max = band.iter().cloned().fold(0.0, f64::max);
    assert!(band[n - 1] < 0.7 * band_max, "{band:?}");
    let d_pl: Vec<f64> = r.levels.iter().map(|l| l.ledger.plastic).collect();
    assert!(
        (d_pl[n - 1] / d_pl[n - 3] - 1.0).abs() < 0.01,
        "whole-target D_pl of the finest three: {d_pl:?}"
    );
    // Not converged: the final free-surface velocity differs by > 5 % between levels.
    let u: Vec<f64> = r.levels.iter().map(|l| l.signal.final_velocity).collect();
    let spread =
        u.iter().cloned().fold(f64::MIN, f64::max) - u.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 0.05 * u[n - 1], "{u:?}");
}
