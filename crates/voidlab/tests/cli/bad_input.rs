//! Goal: every malformed case exits with code 2, never panics, never leaves a `summary.json`,
//! and names the file, the key and the problem (docs/interface.md, exit codes).

use std::path::PathBuf;
use std::process::Command;

const GOOD: &str = r#"
kind = "point"
title = "bad-input template"
[material]
model = "elastic"
young = 200e9
poisson = 0.3
[path]
times = [0, 1]
steps = [10]
e11 = [0, 1e-3]
[[check]]
name = "hooke"
quantity = "s11"
value = 2e8
tolerance = 1e-9
"#;

fn scratch(name: &str) -> PathBuf {
    crate::common::scratch("bad", name)
}

/// Runs `voidlab run` on `text`; returns (exit code, stderr, whether summary.json exists).
fn run(name: &str, text: &str) -> (i32, String, bool) {
    let (code, stderr, left) = run_listing(name, text);
    let summary = left.iter().any(|f| f == "summary.json");
    (code, stderr, summary)
}

/// Runs `voidlab run` on `text`; returns (exit code, stderr, the files left in the output
/// folder).
fn run_listing(name: &str, text: &str) -> (i32, String, Vec<String>) {
    let d = scratch(name);
    let case = d.join(format!("{name}.toml"));
    std::fs::write(&case, text).unwrap();
    let out = d.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let left = std::fs::read_dir(&out)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    let _ = std::fs::remove_dir_all(&d);
    (o.status.code().unwrap_or(-1), stderr, left)
}

fn assert_bad(name: &str, text: &str, expected: &[&str]) {
    let (code, stderr, summary) = run(name, text);
    assert_eq!(code, 2, "{name}: exit code {code}, stderr: {stderr}");
    assert!(!summary, "{name}: a summary.json was left behind");
    assert!(!stderr.contains("panicked"), "{name}: panic: {stderr}");
    assert!(
        stderr.contains(&format!("{name}.toml")),
        "{name}: the file is not named: {stderr}"
    );
    for e in expected {
        assert!(stderr.contains(e), "{name}: `{e}` missing from: {stderr}");
    }
}

#[test]
fn good_case_passes() {
    let (code, stderr, summary) = run("good", GOOD);
    assert_eq!(code, 0, "{stderr}");
    assert!(summary);
}

#[test]
fn failing_check_exits_1() {
    let (code, _, summary) = run("failing", &GOOD.replace("value = 2e8", "value = 3e8"));
    assert_eq!(code, 1);
    assert!(summary, "a run whose check fails still writes its results");
}

#[test]
fn toml_syntax_error_names_the_line() {
    assert_bad(
        "syntax",
        &GOOD.replace("steps = [10]", "steps = [10"),
        &["line 11"],
    );
}

#[test]
fn unknown_key_is_named() {
    assert_bad(
        "unknown",
        &GOOD.replace("poisson = 0.3", "poisson = 0.3\nyoungs = 1"),
        &["youngs", "line 8"],
    );
}

#[test]
fn wrong_type_is_reported() {
    assert_bad(
        "wrongtype",
        &GOOD.replace("young = 200e9", "young = \"steel\""),
        &["young", "line 6"],
    );
}

#[test]
fn out_of_range_value_names_key_and_range() {
    assert_bad(
        "range",
        &GOOD.replace("poisson = 0.3", "poisson = 0.6"),
        &["material.poisson", "(-1, 0.5)"],
    );
}

#[test]
fn steps_length_must_match_times() {
    assert_bad(
        "steps",
        &GOOD.replace("steps = [10]", "steps = [10, 5]"),
        &["path.steps"],
    );
}

#[test]
fn value_list_length_must_match_times() {
    assert_bad(
        "values",
        &GOOD.replace("e11 = [0, 1e-3]", "e11 = [0, 1e-3, 2e-3]"),
        &["path.e11", "one value per knot"],
    );
}

#[test]
fn component_controlled_twice() {
    assert_bad(
        "twice",
        &GOOD.replace("e11 = [0, 1e-3]", "e11 = [0, 1e-3]\ns11 = [0, 1e6]"),
        &["path.s11", "controlled twice"],
    );
}

#[test]
fn times_must_increase() {
    assert_bad(
        "times",
        &GOOD.replace("times = [0, 1]", "times = [1, 1]"),
        &["path.times", "strictly increasing"],
    );
}

#[test]
fn ratio_names_unknown_component() {
    let text = format!("{GOOD}\n[[path.ratio]]\ncomponent = \"s22\"\nof = \"s99\"\nfactor = 0.5\n");
    assert_bad("ratio", &text, &["path.ratio[0].of", "s99"]);
}

#[test]
fn missing_reference_file() {
    let text = format!("{GOOD}\n[[check]]\nname = \"mfront\"\nquantity = \"s11\"\ncsv = \"reference/does-not-exist.ref\"\ny_column = 8\ntolerance = 1e-3\n");
    assert_bad(
        "missingref",
        &text,
        &["check.csv", "does-not-exist.ref", "not found"],
    );
}

#[test]
fn missing_case_file() {
    let o = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .args(["run", "no/such/case.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/case.toml"));
}

#[test]
fn unknown_kind() {
    assert_bad(
        "kind",
        &GOOD.replace("kind = \"point\"", "kind = \"points\""),
        &["kind", "\"points\""],
    );
}

#[test]
fn help_is_available_for_each_command() {
    for cmd in ["run", "verify", "cost"] {
        let o = Command::new(env!("CARGO_BIN_EXE_voidlab"))
            .args([cmd, "--help"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{cmd} --help");
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("Usage"),
            "{cmd} --help"
        );
    }
}

#[test]
fn snap_back_is_refused_naming_the_limit() {
    // theory D.4: mode-I limit 2 M G_I / τ_n0² = 5.57 cm for this steel; L_e = 10 cm exceeds it.
    let text = r#"
kind = "point"
[material]
model = "elastic"
young = 207e9
poisson = 0.3
[decohesion]
normal_strength = 500e6
shear_strength = 500e6
opening_energy = 25e3
shear_energy = 25e3
effective_length = 0.1
trigger = "prescribed"
normal = [1, 0, 0]
[path]
times = [0, 1]
steps = [100]
e11 = [0, 0.02]
e22 = [0, 0]
e33 = [0, 0]
[[check]]
name = "G_I"
quantity = "decohesion_energy_per_area"
formula = "decohesion_opening_energy"
tolerance = 1e-3
"#;
    let (code, stderr, summary) = run("snapback", text);
    assert_eq!(code, 2, "{stderr}");
    assert!(!summary);
    assert!(
        stderr.contains("snap-back") && stderr.contains("mode I"),
        "{stderr}"
    );
    assert!(
        stderr.contains("1.000000e-1"),
        "the given L_e is named: {stderr}"
    );
}
