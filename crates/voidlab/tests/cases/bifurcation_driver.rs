//! Goal: the localization analysis inside full point-driver runs under mixed control brackets
//! the critical hardening modulus of associated J2 plasticity (GTN with f0 = 0): det_a_ratio
//! stays > 0 just above H_crit and becomes < 0 just below it (Rice 1976; theory C.3). With the
//! case's `hardening_modulus` h = dσ_y/dε_M (uniaxial), C.3's H = (2/3) h, so
//! h_crit = −(3/2) E Ñ2², Ñ2 the intermediate principal value of s/|s|.

use std::path::Path;

use voidlab::app::point;

fn case(h: f64, poisson: f64, path: &str) -> String {
    format!(
        r#"
kind = "point"
[material]
model = "gtn"
young = 200e9
poisson = {poisson}
yield_stress = 200e6
hardening_modulus = {h:e}
porosity = 0
[path]
times = [0, 1]
steps = [200]
{path}
[bifurcation]
[output]
plots = false
"#
    )
}

/// min det_a_ratio over the plastic part of the run (ε_M > 0).
fn min_ratio(text: &str) -> f64 {
    let prep = point::prepare(Path::new("j2.toml"), text).unwrap();
    let (_, history) = point::simulate_collect(&prep, &prep.path).unwrap();
    let g = history.column("det_a_ratio").unwrap();
    let em = history.column("matrix_plastic_strain").unwrap();
    let plastic: Vec<f64> = g
        .iter()
        .zip(&em)
        .filter(|(_, e)| **e > 0.0)
        .map(|(g, _)| *g)
        .collect();
    assert!(
        plastic.len() > 50,
        "the path must be plastic over most steps"
    );
    plastic.into_iter().fold(f64::INFINITY, f64::min)
}

fn bracket(n2_squared: f64, poisson: f64, path: &str) {
    let h_crit = -1.5 * 200e9 * n2_squared;
    // Plane strain / shear has h_crit = 0: bracket it by ±1e-4 E instead of a relative margin.
    let margin = if h_crit == 0.0 {
        2e7
    } else {
        1e-3 * h_crit.abs()
    };
    let above = min_ratio(&case(h_crit + margin, poisson, path));
    let below = min_ratio(&case(h_crit - margin, poisson, path));
    assert!(
        above > 0.0,
        "h = h_crit + margin must not localize: min ratio {above:e} ({path})"
    );
    assert!(
        below < 0.0,
        "h = h_crit − margin must localize: min ratio {below:e} ({path})"
    );
}

#[test]
fn uniaxial_tension_brackets_h_crit() {
    // Ñ2² = 1/6
    for nu in [0.3, 0.45] {
        bracket(1.0 / 6.0, nu, "e11 = [0, 1.6e-3]");
    }
}

#[test]
fn pure_shear_brackets_h_crit_zero() {
    // Ñ2 = 0
    bracket(0.0, 0.3, "e12 = [0, 1.5e-3]");
}

#[test]
fn generic_principal_state_brackets_h_crit() {
    // principal stresses (1, 0.3, −0.2): s = (0.63, −0.07, −0.57)/3·…, Ñ2² = 0.006116 (theory C.3)
    let s = [1.0f64, 0.3, -0.2];
    let m = (s[0] + s[1] + s[2]) / 3.0;
    let d: Vec<f64> = s.iter().map(|x| x - m).collect();
    let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    let n2 = d[1] / norm;
    assert!((n2 * n2 - 0.006116).abs() < 1e-6);
    let path = "e11 = [0, 1.6e-3]\n[[path.ratio]]\ncomponent = \"s22\"\nof = \"s11\"\nfactor = 0.3\n[[path.ratio]]\ncomponent = \"s33\"\nof = \"s11\"\nfactor = -0.2";
    bracket(n2 * n2, 0.3, path);
}

/// Goal: with coarse steps det A crosses zero inside one step; the driver locates the onset
/// inside that step (det_a_ratio ≈ 0 there, theory C.6 step 3) and reports it in summary
/// form, and the effects list names the analysis.
#[test]
fn onset_inside_a_coarse_step_is_located() {
    let text = r#"
kind = "point"
[material]
model = "gtn"
young = 207e9
poisson = 0.3
yield_stress = 207e6
q1 = 1.5
q2 = 1
q3 = 2.25
porosity = 0.01
[path]
times = [0, 1]
steps = [6]
e11 = [0, 0.006]
e22 = [0, 0]
e33 = [0, 0]
[bifurcation]
[output]
plots = false
"#;
    let prep = point::prepare(Path::new("coarse.toml"), text).unwrap();
    let (r, history) = point::simulate_collect(&prep, &prep.path).unwrap();
    assert!(r.effects.iter().any(|e| e == "bifurcation"));
    let onset = r
        .onset
        .clone()
        .expect("det A crosses zero inside one of the 1e-3 steps");
    assert!(
        onset["det_a_ratio"].abs() < 1e-8,
        "{}",
        onset["det_a_ratio"]
    );
    // Inside a step, not at a step end; within the first-order path error of 6 steps of the
    // converged onset e = 0.0036235 (reference/README.md).
    let e = onset["e11"];
    assert!((e / 1e-3 - (e / 1e-3).round()).abs() > 1e-3, "{e}");
    assert!((e - 0.0036235).abs() < 0.15 * 0.0036235, "{e}");
    assert!(
        r.onset_json["time_bracket"].as_f64().unwrap() < 1e-9,
        "{}",
        r.onset_json
    );
    // Mixed mode on the 25.5° cone: |m·n| ≈ 0.63 < 1/√2, classified as shear (theory C.1, C.5).
    assert_eq!(r.onset_json["mode_kind"], "shear");
    assert!(
        (onset["opening_fraction"] - 0.63).abs() < 0.05,
        "{}",
        onset["opening_fraction"]
    );
    for c in ["s11", "porosity", "n1", "m1"] {
        assert!(
            history.column(c).unwrap().iter().all(|v| v.is_finite()),
            "{c}"
        );
    }
}
