//! Goal: every bundled case under `cases/` runs end to end through the same entry point as
//! `voidlab run` / `voidlab verify`, writes its results, and passes all of its checks. The references behind the checks are listed
//! in reference/README.md.

use std::path::Path;

use voidlab::app::{self, verify};

#[test]
fn every_bundled_case_passes_its_checks() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("voidlab-bundled-{}", std::process::id()));
    let cases = verify::verify(&root.join("cases"), &out, &Default::default()).unwrap();
    assert!(cases.len() >= 15, "bundled cases missing");
    let mut failures = Vec::new();
    for c in &cases {
        assert!(!c.checks.is_empty(), "{} has no checks", c.name);
        if c.problem.is_none() {
            assert!(
                out.join(&c.name).join("summary.json").exists(),
                "{}: no summary.json",
                c.name
            );
        }
        if let Some(p) = &c.problem {
            failures.push(format!("{}: {p:?}", c.name));
        }
        for o in c.checks.iter().filter(|o| !o.pass) {
            failures.push(format!(
                "{} / {}: value {:e}, reference {:e}, error {:e} > {:e} {}",
                c.name, o.name, o.value, o.reference, o.error, o.tolerance, o.note
            ));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        failures.is_empty(),
        "failing checks:\n{}",
        failures.join("\n")
    );
    assert_eq!(verify::exit_code(&cases), app::EXIT_PASS);
}

#[test]
fn verify_table_lists_every_check() {
    let cases = vec![verify::VerifyCase {
        name: "c".into(),
        checks: vec![voidlab::checks::CheckOutcome {
            name: "k".into(),
            quantity: "s11".into(),
            value: 1.0,
            reference: 1.0,
            error: 0.0,
            tolerance: 1e-9,
            pass: true,
            note: String::new(),
            group: voidlab::case::CheckGroup::Reference,
            source: String::new(),
        }],
        problem: None,
        seconds: 0.1,
    }];
    let t = verify::format_table(&cases);
    assert!(t.lines().next().unwrap().starts_with("case  check"));
    assert!(t.contains("PASS") && t.contains("1 cases, 1 checks: 1 passed, 0 failed"));
}

/// Goal: the mixed-control predictor is second order (docs/benchmarks.md, "Fourth session,
/// point pipeline"). On the MFront triaxiality-1 path at 10,000 steps, extrapolating the mean
/// rates of the last two steps leaves a first residual of ~2 tolerances, so a quarter of the
/// steps need no Newton correction: 7,376 iterations, against 10,447 with the last rate held.
#[test]
fn quadratic_predictor_saves_newton_iterations() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases/point/mfront_gtn_triaxiality1.toml");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("steps = [500]", "steps = [10000]");
    let prep = voidlab::app::point::prepare(&file, &text).unwrap();
    let pr = voidlab::app::point::simulate(&prep, &prep.path, &Default::default()).unwrap();
    assert_eq!(pr.steps, 10_000);
    assert_eq!(pr.extra_substeps, 0);
    assert!(
        pr.iterations < 8_000,
        "{} Newton iterations for 10,000 steps",
        pr.iterations
    );
}
