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

use voidlab::elasticity::IsotropicElasticity;
use voidlab::gtn::{Gtn, GtnParameters, NoCoalescence, NoHardening, NoNucleation};
use voidlab::mpm::{run_study, Scene};

const RHO: f64 = 7850.0;

fn gurson() -> Gtn<NoHardening, NoCoalescence, NoNucleation> {
    let el = IsotropicElasticity::new(207e9, 0.3).unwrap();
    Gtn::new(GtnParameters::gurson(el, 207e6, 0.01)).unwrap()
}

#[test]
fn gurson_impact_below_spall_works() {
    let s: Scene = toml::from_str(
        r#"
        flyer_thickness = 0.005
        target_thickness = 0.01
        impact_velocity = 100
        end_time = 5e-6
        particles_per_cell = 3
        cell_sizes = [5e-4, 2.5e-4, 1.25e-4]
        cfl = 0.5
        viscosity_linear = 0.2
        "#,
    )
    .unwrap();
    let r = run_study(&s, RHO, |_| Ok(gurson()), false).unwrap();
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
    // The seed's study (its Figure 1) at v = 500 m/s with a 5 mm flyer (theory E.5): pure
    // GTN softening localizes in a few particles, so the porosity peak, the spall strength
    // and the dissipation keep changing with the cell size.
    let s: Scene = toml::from_str(
        r#"
        flyer_thickness = 0.005
        target_thickness = 0.01
        impact_velocity = 500
        end_time = 5e-6
        particles_per_cell = 3
        cell_sizes = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5]
        cfl = 0.5
        viscosity_linear = 0.2
        "#,
    )
    .unwrap();
    let r = run_study(&s, RHO, |_| Ok(gurson()), false).unwrap();
    let mut f_max = Vec::new();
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
        f_max.push(fm);
        println!(
            "h = {:e}: final u_fs {:.1} m/s, pullback {:?}, spall {:?} MPa, D_pl {:.4e} J/m², D_visc {:.4e}, f_max {:.3}, energy error {:.3e}, wall {:.3} s",
            l.cell_size,
            l.signal.final_velocity,
            l.signal.pullback_velocity,
            l.signal.spall_strength.map(|x| x / 1e6),
            l.ledger.plastic,
            l.ledger.viscous,
            fm,
            l.max_energy_error,
            l.wall_seconds
        );
    }
    let n = r.levels.len();
    let spall: Vec<f64> = r.levels[n - 3..]
        .iter()
        .map(|l| l.signal.spall_strength.expect("the fine levels spall"))
        .collect();
    let d_pl: Vec<f64> = r.levels.iter().map(|l| l.ledger.plastic).collect();
    // Localization: the damage peak sharpens with every refinement of the fine levels.
    assert!(
        f_max[n - 1] > 0.9 && f_max[n - 3] < f_max[n - 1],
        "{f_max:?}"
    );
    // Non-convergence: the apparent spall strength keeps falling with the cell size and the
    // dissipation per area keeps shrinking, by more than 5 % between the two finest levels.
    assert!(spall[0] > spall[1] && spall[1] > spall[2], "{spall:?}");
    assert!(
        d_pl[n - 3] > d_pl[n - 2] && d_pl[n - 2] > d_pl[n - 1],
        "{d_pl:?}"
    );
    assert!((d_pl[n - 2] - d_pl[n - 1]) / d_pl[n - 1] > 0.05, "{d_pl:?}");
    // The fine levels show the flying scab of E.5 (about 450 m/s).
    let scab = r.levels[n - 1].signal.final_velocity;
    assert!((scab - 450.0).abs() < 50.0, "{scab}");
}
