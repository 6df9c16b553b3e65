//! Goal: the optional Needleman cubic cohesive law reproduces MFront's cohesive reference
//! `reference/tvergaard.ref` (opening-controlled with unloading, compression and
//! reloading; k_n = 2e16 Pa/m, σ_max = 200 MPa, δ = 3e-6 m; law in `reference/README.md`,
//! from thelfer/tfel `mfront/tests/behaviours/Tvergaard.mfront`).

use voidlab_kernels::decohesion::NeedlemanCubic;

fn reference() -> String {
    let local = concat!(env!("CARGO_MANIFEST_DIR"), "/../../reference/tvergaard.ref");
    std::fs::read_to_string(local).expect("reference/tvergaard.ref is part of the repository")
}

#[test]
fn needleman_cubic_reproduces_mfront_tvergaard_ref() {
    let law = NeedlemanCubic {
        normal_stiffness: 2e16,
        max_traction: 2e8,
        critical_opening: 3e-6,
    };
    let mut damage = 0.0;
    let mut rows = 0;
    for line in reference().lines() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let c: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let (opening, traction, d_ref) = (c[1], c[4], c[7]);
        let r = law.normal_response(damage, opening);
        damage = r.damage;
        // The file keeps 6 significant digits.
        assert!(
            (r.traction - traction).abs() <= 1e-5 * traction.abs().max(1e3),
            "t = {}: {} vs {traction}",
            c[0],
            r.traction
        );
        assert!(
            (damage - d_ref).abs() <= 1e-6,
            "t = {}: d {damage} vs {d_ref}",
            c[0]
        );
        rows += 1;
    }
    assert_eq!(rows, 38);
}
