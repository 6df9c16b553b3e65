//! Goal: the global search is cheaper and far more accurate than a 1° latitude–longitude grid,
//! and never misses the global minimum (docs/benchmarks.md).
//!
//! Reference: exact minima of rank-one tangents, `(H − H_crit)/(H + Q:C:P)` with `H_crit` from
//! theory.md C.3 (J2) and C.4 (Rudnicki–Rice), and a 1e6-point brute-force sampling of the
//! hemisphere (equal-area 1000 × 1000 grid in (cos θ, φ)) for tangents without a closed form.
//! Goals: search min ≤ brute-force min (+1e-13), ≤ 3,240 evaluations (10× fewer than the
//! 32,400 of the 1° grid), and ≥ 1e4× smaller error than that grid.

use nalgebra::{Rotation3, Vector3};
use voidlab_kernels::bifurcation::closed_form::{
    j2_critical_hardening, j2_tangent, rudnicki_rice_critical, rudnicki_rice_directions,
    rudnicki_rice_tangent,
};
use voidlab_kernels::bifurcation::{det_ratio, grid_search, search};
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::tensor::{from_components, rotate, Mandel4};

fn brute_force(d: &Mandel4, el: &IsotropicElasticity) -> f64 {
    let (nz, nphi) = (1000, 1000);
    let mut best = f64::INFINITY;
    for i in 0..nz {
        let z = (i as f64 + 0.5) / nz as f64;
        let r = (1.0 - z * z).sqrt();
        for j in 0..nphi {
            let phi = std::f64::consts::TAU * (j as f64 + 0.5) / nphi as f64;
            best = best.min(det_ratio(
                d,
                el,
                &Vector3::new(r * phi.cos(), r * phi.sin(), z),
            ));
        }
    }
    best
}

/// (name, tangent, exact minimum if known).
fn states(
    el: &IsotropicElasticity,
    rotation: &Rotation3<f64>,
) -> Vec<(String, Mandel4, Option<f64>)> {
    let rot = |c: [f64; 6]| rotate(&from_components(c), rotation.matrix());
    let (e, g) = (el.young(), el.shear());
    let mut out = Vec::new();
    for (name, c) in [
        ("J2 uniaxial", [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ("J2 plane strain", [1.0, 0.5, 0.0, 0.0, 0.0, 0.0]),
        ("J2 generic", [1.0, 0.3, -0.2, 0.0, 0.0, 0.0]),
    ] {
        let s = rot(c);
        let hc = j2_critical_hardening(el, &s).unwrap();
        for h in [hc, hc + 0.02 * e] {
            let exact = (h - hc) / (h + 2.0 * g);
            out.push((
                format!("{name} H={:.4}E", h / e),
                j2_tangent(el, &s, h).unwrap(),
                Some(exact),
            ));
        }
    }
    for (c, mu, beta) in [
        ([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.3, 0.3),
        ([1.0, 0.0, -1.0, 0.0, 0.0, 0.0], 0.6, 0.2),
        ([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1.2, 1.2),
        ([1.0, 0.0, -1.0, 0.0, 0.0, 0.0], -0.4, -0.4),
    ] {
        let s = rot(c);
        let hc = rudnicki_rice_critical(el, &s, mu, beta).unwrap().hardening;
        let (p, q) = rudnicki_rice_directions(&s, mu, beta).unwrap();
        let qcp = q.dot(&(el.stiffness() * p));
        for h in [hc, hc + 0.05 * g] {
            let exact = (h - hc) / (h + qcp);
            let d = rudnicki_rice_tangent(el, &s, mu, beta, h).unwrap();
            out.push((
                format!("RR mu={mu} beta={beta} h={:.4}G", h / g),
                d,
                Some(exact),
            ));
        }
    }
    // No closed form: a generic non-symmetric tangent with an elastic part.
    let generic = el.stiffness()
        - Mandel4::from_fn(|i, j| (((i * 7 + j * 5 + 3) % 11) as f64 - 5.0) * 0.04 * e);
    out.push(("generic non-symmetric".into(), generic, None));
    out
}

#[test]
fn search_beats_grid_and_brute_force() {
    println!("| state | evaluations | search error | 1° grid error | grid/search | search − brute(1e6) |");
    println!("|---|---|---|---|---|---|");
    let mut worst_ratio = f64::INFINITY;
    let mut max_evaluations = 0;
    for nu in [0.3, 0.25] {
        let el = IsotropicElasticity::new(2.07e11, nu).unwrap();
        let rotation = Rotation3::from_euler_angles(0.41, -0.27, 0.93);
        for (name, d, exact) in states(&el, &rotation) {
            let loc = search(&d, &el);
            let brute = brute_force(&d, &el);
            assert!(
                loc.det_ratio <= brute + 1e-13,
                "{name}: search {} > brute force {brute}",
                loc.det_ratio
            );
            assert!(
                loc.evaluations <= 3_240,
                "{name}: {} evaluations",
                loc.evaluations
            );
            max_evaluations = max_evaluations.max(loc.evaluations);
            let grid = grid_search(&d, &el, 1.0);
            assert_eq!(grid.evaluations, 32_401);
            let (search_error, grid_error) = match exact {
                Some(x) => ((loc.det_ratio - x).abs(), (grid.det_ratio - x).abs()),
                // No closed form: the search is the reference (it is below the brute force), so
                // only the grid's distance from it is reported.
                None => (f64::NAN, (grid.det_ratio - loc.det_ratio).abs()),
            };
            if exact.is_some() {
                assert!(
                    search_error < 1e-13,
                    "{name}: search error {search_error:e}"
                );
                assert!(
                    grid_error >= 1e4 * search_error,
                    "{name}: grid error {grid_error:e} vs {search_error:e}"
                );
                worst_ratio = worst_ratio.min(grid_error / search_error.max(1e-17));
            }
            println!(
                "| {name} (ν={nu}) | {} | {search_error:.1e} | {grid_error:.1e} | {:.1e} | {:.1e} |",
                loc.evaluations,
                if exact.is_some() { grid_error / search_error.max(1e-17) } else { f64::NAN },
                loc.det_ratio - brute
            );
        }
    }
    println!("max evaluations {max_evaluations}, worst grid/search error ratio {worst_ratio:.2e}");
}

#[test]
fn search_is_deterministic_and_scale_free() {
    let el = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
    let rotation = Rotation3::from_euler_angles(0.1, 0.2, 0.3);
    for (name, d, _) in states(&el, &rotation) {
        let first = search(&d, &el);
        assert_eq!(first, search(&d, &el), "{name}: not deterministic");
        // bar → Pa: D and E both scaled by 1e5 (not a power of two, so round-off differs).
        let el_pa = IsotropicElasticity::new(2.07e11 * 1e5, 0.3).unwrap();
        let scaled = search(&(d * 1e5), &el_pa);
        assert!(
            (scaled.det_ratio - first.det_ratio).abs() < 1e-12,
            "{name}: ratio"
        );
        assert!(
            (scaled.normal - first.normal).norm() < 1e-7,
            "{name}: normal {:?} vs {:?}",
            scaled.normal,
            first.normal
        );
        assert!(
            (scaled.mode - first.mode).norm() < 1e-7,
            "{name}: mode {:?} vs {:?}, n {:?}",
            scaled.mode,
            first.mode,
            first.normal
        );
    }
}

/// Deterministic pseudo-random numbers in [−1, 1) (64-bit LCG, high bits).
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn search_never_misses_on_random_tangents() {
    // Random non-symmetric perturbations of the elastic stiffness, strong enough to put the
    // minimum anywhere (and often below zero): the search must reach the brute-force minimum.
    let el = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
    let mut state = 12345u64;
    let mut worst: f64 = f64::NEG_INFINITY;
    for case in 0..60 {
        let amplitude = [0.1, 0.3, 0.6][case % 3] * el.young();
        let d = el.stiffness() + Mandel4::from_fn(|_, _| amplitude * lcg(&mut state));
        let loc = search(&d, &el);
        let brute = brute_force(&d, &el);
        worst = worst.max(loc.det_ratio - brute);
        assert!(
            loc.det_ratio <= brute + 1e-12,
            "case {case}: search {} > brute force {brute}",
            loc.det_ratio
        );
        assert!(loc.evaluations <= 3_240);
    }
    println!("worst search − brute force over 60 random tangents: {worst:.2e}");
}

#[test]
fn search_handles_degenerate_tangents() {
    // det A ≡ 0 for every n (no shear stiffness): any normal is critical; the result is
    // deterministic and finite.
    let el = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
    let i = voidlab_kernels::tensor::identity();
    let fluid = el.bulk() * voidlab_kernels::tensor::dyad(&i, &i);
    let loc = search(&fluid, &el);
    assert!(loc.det_ratio.abs() < 1e-15);
    assert!(loc
        .normal
        .iter()
        .chain(loc.mode.iter())
        .all(|v| v.is_finite()));
    assert_eq!(loc, search(&fluid, &el));
}
