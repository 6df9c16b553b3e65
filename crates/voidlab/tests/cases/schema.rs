//! Goal: `voidlab schema` describes every case file voidlab accepts: each bundled case
//! (TOML read as JSON) is valid against it, and case files the parser rejects for an unknown
//! key, a wrong kind or a value outside a documented range are invalid against it too. The
//! validator is the `jsonschema` crate (JSON Schema draft 2020-12).

use std::path::{Path, PathBuf};

fn schema() -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .arg("schema")
        .output()
        .unwrap();
    assert!(out.status.success());
    serde_json::from_slice(&out.stdout).unwrap()
}

fn cases(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            cases(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

fn as_json(text: &str) -> serde_json::Value {
    let v: toml::Value = toml::from_str(text).unwrap();
    serde_json::to_value(v).unwrap()
}

#[test]
fn every_bundled_case_is_valid_against_the_schema() {
    let s = schema();
    let validator = jsonschema::validator_for(&s).unwrap();
    let mut files = Vec::new();
    cases(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases"),
        &mut files,
    );
    assert!(files.len() >= 15, "{files:?}");
    for f in &files {
        let case = as_json(&std::fs::read_to_string(f).unwrap());
        let errors: Vec<String> = validator
            .iter_errors(&case)
            .map(|e| format!("{} at {}", e, e.instance_path()))
            .collect();
        assert!(errors.is_empty(), "{}: {errors:?}", f.display());
    }
}

#[test]
fn the_schema_rejects_what_the_parser_rejects() {
    let s = schema();
    let validator = jsonschema::validator_for(&s).unwrap();
    let good = r#"
        kind = "point"
        [material]
        model = "elastic"
        young = 200e9
        poisson = 0.3
        [path]
        times = [0, 1]
        steps = [10]
        e11 = [0, 1e-3]
    "#;
    assert!(validator.is_valid(&as_json(good)));
    for (bad, what) in [
        (
            good.replace("poisson = 0.3", "poisson = 0.3\nmodulus = 1"),
            "an unknown key",
        ),
        (
            good.replace("kind = \"point\"", "kind = \"pointy\""),
            "an unknown kind",
        ),
        (
            good.replace("young = 200e9", "young = -1"),
            "a negative Young's modulus",
        ),
        (good.replace("poisson = 0.3", "poisson = 0.5"), "ν = 0.5"),
        (
            good.replace("model = \"elastic\"", "model = \"gurson\""),
            "an unknown model",
        ),
        (
            good.replace("steps = [10]", "steps = [-10]"),
            "negative steps",
        ),
    ] {
        assert!(
            !validator.is_valid(&as_json(&bad)),
            "{what} passes the schema"
        );
    }
}

#[test]
fn the_schema_carries_units_ranges_and_defaults() {
    let s = schema();
    let m = &s["$defs"]["MaterialConfig"]["properties"];
    assert_eq!(m["young"]["x-unit"], "Pa");
    assert_eq!(m["q1"]["default"], 1.0);
    assert!(m["porosity_update"]["description"].as_str().unwrap().len() > 10);
    let scene = &s["$defs"]["SceneConfig"]["properties"];
    assert_eq!(scene["impact_velocity"]["x-unit"], "m/s");
    let keys = std::process::Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .arg("keys")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&keys.stdout);
    for k in [
        "material.young",
        "scene.cell_sizes",
        "check.tolerance",
        "path.ratio.factor",
    ] {
        assert!(text.contains(k), "{k} missing from `voidlab keys`");
    }
}
