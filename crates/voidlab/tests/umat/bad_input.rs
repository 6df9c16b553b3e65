//! Goal: a UMAT case that cannot run is bad input: exit 2, no summary.json, and the message
//! names the key and its line (interface.md, exit codes).

use crate::common::*;

fn good() -> String {
    format!(
        "kind = \"point\"\n{}[path]\ntimes = [0, 1]\nsteps = [4]\ne11 = [0, 1e-3]\n[[check]]\nname = \"s\"\nquantity = \"s11\"\nvalue = 2e8\ntolerance = 1e-6\n",
        fixture_material("")
    )
}

fn assert_bad(name: &str, text: &str, expected: &[&str]) {
    let d = scratch(&format!("bad-{name}"));
    let (code, stderr, summary) = run_cli(&d, name, text);
    assert_eq!(code, 2, "{name}: {stderr}");
    assert!(summary.is_none(), "{name}: summary.json written");
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{name}: `{e}` not in: {stderr}");
    }
}

#[test]
fn umat_bad_input_handles_errors() {
    let g = good();
    assert_bad(
        "missing_library",
        &g.replace("\"@j2_fixture\"", "\"no/such/libumat.so\""),
        &["material.library", "no/such/libumat.so", ":4:"],
    );
    assert_bad(
        "unknown_bundled",
        &g.replace("\"@j2_fixture\"", "\"@nope\""),
        &["material.library", "@j2_fixture"],
    );
    assert_bad(
        "missing_symbol",
        &g.replace(
            "library = \"@j2_fixture\"",
            "library = \"@j2_fixture\"\nsymbol = \"umat_missing_\"",
        ),
        &["material.symbol", "umat_missing_", ":5:"],
    );
    assert_bad(
        "state_length",
        &g.replace("state = [0, 0, 0, 0, 0, 0, 0]", "state = [0, 0, 0]"),
        &["material.state", "NSTATV = 7"],
    );
    assert_bad(
        "young_with_umat",
        &g.replace("model = \"umat\"", "model = \"umat\"\nyoung = 1e9"),
        &["material.young"],
    );
    assert_bad(
        "umat_key_on_gtn",
        "kind = \"point\"\n[material]\nmodel = \"elastic\"\nyoung = 1e9\npoisson = 0.3\nlibrary = \"x.so\"\n[path]\ntimes = [0, 1]\nsteps = [4]\ne11 = [0, 1e-3]\n",
        &["material.library", "UMAT key"],
    );
    assert_bad(
        "ntens",
        &g.replace("model = \"umat\"", "model = \"umat\"\nntens = 3"),
        &["material.ntens"],
    );
    assert_bad(
        "plane_strain_shear",
        &g.replace(
            "state = [0, 0, 0, 0, 0, 0, 0]",
            "state = [0, 0, 0, 0, 0]\nntens = 4",
        )
        .replace("e11 = [0, 1e-3]", "e11 = [0, 1e-3]\ne13 = [0, 1e-4]"),
        &["path.e13", "ntens = 4"],
    );
    assert_bad(
        "continuum_bifurcation",
        &format!("{g}[bifurcation]\n"),
        &["bifurcation.tangent", "consistent"],
    );
    assert_bad(
        "tangent_check_with_bifurcation",
        &format!("{g}[solver]\ncheck_tangent = true\n[bifurcation]\ntangent = \"consistent\"\n"),
        &["solver.check_tangent", "[bifurcation]"],
    );
    assert_bad(
        "tangent_error_without_check",
        &g.replace("quantity = \"s11\"", "quantity = \"max_tangent_error\""),
        &["max_tangent_error"],
    );
}
