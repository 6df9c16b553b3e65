//! Goal: the GTN kernel with backward-Euler growth and Tvergaard–Needleman coalescence
//! reproduces MFront's published GursonTvergaardNeedleman1982 references (thelfer/tfel,
//! `reference/mfront/gtn1982-test{1,2}.ref`: 500 implicit steps, constant stress ratio
//! s22 = s33 = r s11, q = (2, 1, 4), f_c = 0.01, f_F = 0.10, f0 = 1e-3, E = 200 GPa,
//! ν = 0.3, σ0 = 200 MPa, perfectly plastic). The mixed control (e22 = e33 such that
//! s22 = r s11) is a local Newton with the consistent tangent.
//! Reference: `reference/README.md`; theory A.2–A.5.

use std::path::PathBuf;

use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::*;
use voidlab_kernels::material::{Behaviour, TangentRequest, TangentStore};
use voidlab_kernels::tensor;

/// Rows (exx, s11 [MPa], porosity) of an MFront reference file.
fn load(name: &str) -> Vec<(f64, f64, f64)> {
    let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join("reference")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            (v[1], v[7], v[19])
        })
        .collect()
}

fn mfront_params() -> GtnParameters {
    GtnParameters {
        elasticity: IsotropicElasticity::new(200e9, 0.3).unwrap(),
        yield_stress: 200e6,
        hardening_modulus: 0.0,
        q1: 2.0,
        q2: 1.0,
        q3: 4.0,
        porosity: 1e-3,
        coalescence: Some(Coalescence {
            critical_porosity: 0.01,
            failure_porosity: 0.10,
        }),
        nucleation: None,
        stress_nucleation: None,
        porosity_update: PorosityUpdate::BackwardEuler,
    }
}

/// Runs exx along the reference rows with s22 = s33 = ratio · s11.
fn run(ratio: f64, rows: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    let b = Gtn::<NoHardening, TvergaardNeedleman, NoNucleation>::new(mfront_params()).unwrap();
    let mut s = b.initial_state();
    let mut lateral_total = 0.0;
    let mut out = vec![(0.0, s.porosity)];
    for w in rows.windows(2) {
        let d11 = w[1].0 - w[0].0;
        let mut lat = lateral_total;
        let mut done = false;
        for _ in 0..50 {
            let dl = lat - lateral_total;
            let de = tensor::from_components([d11, dl, dl, 0.0, 0.0, 0.0]);
            let mut t_u = TangentStore::default();
            let u = b
                .update(&s, &de, t_u.slots(TangentRequest::CONSISTENT))
                .unwrap();
            let sig = u.state.stress;
            let r = sig[1] - ratio * sig[0];
            if r.abs() <= 1e-10 * 200e6 {
                s = u.state;
                lateral_total = lat;
                done = true;
                break;
            }
            let d = t_u.consistent.unwrap();
            let slope = (d[(1, 1)] + d[(1, 2)]) - ratio * (d[(0, 1)] + d[(0, 2)]);
            lat -= r / slope;
        }
        assert!(done, "mixed control at exx = {}", w[1].0);
        out.push((s.stress[0] / 1e6, s.porosity));
    }
    out
}

fn compare(file: &str, ratio: f64, stress_tol: f64, porosity_tol: f64) {
    let rows = load(file);
    let ours = run(ratio, &rows);
    let (mut worst_s, mut worst_f) = (0.0_f64, 0.0_f64);
    let mut at = 0.0;
    for (row, (s11, f)) in rows.iter().zip(&ours) {
        let ds = (s11 - row.1).abs() / 200.0;
        let df = (f - row.2).abs() / row.2.max(1e-3);
        if ds > worst_s {
            at = row.0;
        }
        worst_s = worst_s.max(ds);
        worst_f = worst_f.max(df);
    }
    let (last_s, last_f) = ours.last().unwrap();
    eprintln!(
        "{file}: max |Δs11|/σ0 = {worst_s:.3e} (at exx = {at}), max relative Δf = {worst_f:.3e}; \
         final s11 = {last_s:.6} MPa (ref {:.6}), f = {last_f:.8} (ref {:.8})",
        rows.last().unwrap().1,
        rows.last().unwrap().2
    );
    assert!(worst_s <= stress_tol, "{file}: stress {worst_s:e}");
    assert!(worst_f <= porosity_tol, "{file}: porosity {worst_f:e}");
}

#[test]
fn mfront_triaxiality_one_works() {
    // the same backward-Euler scheme on the same 500 steps: measured 2.1e-7 (stress) and
    // 2.6e-7 (porosity); the reference rows themselves satisfy Φ = 0 only to ~1e-4
    compare("gtn1982-test1.ref", 0.4, 1e-6, 1e-6);
}

#[test]
fn mfront_triaxiality_three_works() {
    // measured 4.0e-6 (stress) and 2.3e-6 (porosity), within the ~1e-4 yield consistency of
    // the reference rows (MFront's local tolerance); the ratio is MFront's rounded 0.7273
    compare("gtn1982-test2.ref", 0.7273, 1e-5, 1e-5);
}

#[test]
fn mfront_reference_handles_errors() {
    // a wrong stress ratio must not pass: the comparison is sensitive
    let rows = load("gtn1982-test1.ref");
    let ours = run(0.45, &rows);
    let last = rows.last().unwrap();
    assert!((ours.last().unwrap().0 - last.1).abs() / 200.0 > 1e-3);
}
