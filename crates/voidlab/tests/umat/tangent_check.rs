//! Goal: `[solver] check_tangent = true` catches a wrong tangent: the fixture's deliberately
//! wrong DDSDDE (the elastic one in plastic steps, PROPS(5) = 1) fails a
//! `max_tangent_error` check through the command line (exit 1), and the consistent one
//! passes (exit 0); native models are checked the same way. Reference: central
//! differences of the model itself (`app::tangent_check`).

use crate::common::*;

fn case(extra_props: &str) -> String {
    format!(
        "kind = \"point\"\n{}[path]\ntimes = [0, 1]\nsteps = [20]\ne11 = [0, 4e-3]\n[solver]\ncheck_tangent = true\n[output]\nplots = false\n[[check]]\nname = \"tangent\"\nquantity = \"max_tangent_error\"\nvalue = 0\nrelative = false\ntolerance = 1e-6\n[[check]]\nname = \"tangent at every step\"\nquantity = \"tangent_error\"\nat = \"max\"\nvalue = 0\nrelative = false\ntolerance = 1e-6\n",
        fixture_material(extra_props)
    )
}

#[test]
fn right_tangent_passes_works() {
    let d = scratch("tangent-right");
    let (code, stderr, summary) = run_cli(&d, "right", &case(", 0"));
    assert_eq!(code, 0, "{stderr}");
    let s = summary.unwrap();
    let e = s["scalars"]["max_tangent_error"].as_f64().unwrap();
    assert!(e < 1e-6, "{e}");
    let history = std::fs::read_to_string(d.join("out-right/history.csv")).unwrap();
    assert!(history.lines().next().unwrap().contains("tangent_error"));
}

#[test]
fn wrong_tangent_fails_works() {
    let d = scratch("tangent-wrong");
    let (code, stderr, summary) = run_cli(&d, "wrong", &case(", 1"));
    assert_eq!(code, 1, "a wrong DDSDDE must fail the check: {stderr}");
    let s = summary.unwrap();
    // elastic against consistent tangent in plastic steps: an O(1) error
    let e = s["scalars"]["max_tangent_error"].as_f64().unwrap();
    assert!(e > 0.1, "{e}");
    assert!(s["checks"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["pass"] == false));
}

#[test]
fn native_model_tangent_works() {
    let d = scratch("tangent-native");
    let text = "kind = \"point\"\n[material]\nmodel = \"gtn\"\nyoung = 200e9\npoisson = 0.3\nyield_stress = 250e6\nhardening_modulus = 2e9\nporosity = 1e-3\n[path]\ntimes = [0, 1]\nsteps = [20]\ne11 = [0, 4e-3]\n[solver]\ncheck_tangent = true\n[output]\nplots = false\n";
    let (r, t) = simulate(&d, "native", text);
    let e = r.scalars["max_tangent_error"];
    assert!(e < 1e-6, "GTN consistent tangent error {e}");
    assert_eq!(t.column("tangent_error").unwrap().len(), 21);
}
