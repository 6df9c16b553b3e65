//! Goal: every bundled case under `cases/` runs end to end through the same entry point as
//! `voidlab run` / `voidlab verify`, writes its results, and passes all of its checks (issue 3
//! "Integration tests run every bundled case"). The references behind the checks are listed
//! in reference/README.md.

use std::path::Path;

use voidlab::app::{self, verify};

#[test]
fn every_bundled_case_passes_its_checks() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cases = verify::find_cases(&root.join("cases")).unwrap();
    assert!(cases.len() >= 15, "bundled cases missing: {cases:?}");
    let out = std::env::temp_dir().join(format!("voidlab-bundled-{}", std::process::id()));
    let mut failures = Vec::new();
    for file in &cases {
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        match app::run_case(file, Some(&out.join(&stem))) {
            Ok(o) => {
                assert!(!o.checks.is_empty(), "{stem} has no checks");
                assert!(
                    out.join(&stem).join("summary.json").exists(),
                    "{stem}: no summary.json"
                );
                for c in o.checks.iter().filter(|c| !c.pass) {
                    failures.push(format!(
                        "{stem} / {}: value {:e}, reference {:e}, error {:e} > {:e} {}",
                        c.name, c.value, c.reference, c.error, c.tolerance, c.note
                    ));
                }
            }
            Err(e) => failures.push(format!("{stem}: {e}")),
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        failures.is_empty(),
        "failing checks:\n{}",
        failures.join("\n")
    );
}

#[test]
fn verify_table_lists_every_check() {
    let rows = vec![verify::VerifyRow {
        case: "c".into(),
        outcome: voidlab::checks::CheckOutcome {
            name: "k".into(),
            quantity: "s11".into(),
            value: 1.0,
            reference: 1.0,
            error: 0.0,
            tolerance: 1e-9,
            pass: true,
            note: String::new(),
        },
    }];
    let t = verify::format_table(&rows);
    assert!(t.lines().next().unwrap().starts_with("case  check"));
    assert!(t.contains("PASS") && t.contains("1 checks: 1 passed, 0 failed"));
}

/// Goal: `voidlab run` writes the history.csv that its own results hold. The file is formatted
/// on a second thread while the run goes on (docs/benchmarks.md); it must equal, byte for
/// byte, the table the checks read, formatted afterwards.
#[test]
fn streamed_history_matches_the_results() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases/point/mfront_gtn_triaxiality1.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let out = std::env::temp_dir().join(format!("voidlab-stream-{}", std::process::id()));
    voidlab::app::point::run(&file, &text, &out).unwrap();
    let written = std::fs::read(out.join("history.csv")).unwrap();
    let prep = voidlab::app::point::prepare(&file, &text).unwrap();
    let pr = voidlab::app::point::simulate(&prep, &prep.path).unwrap();
    assert!(pr.history_file.is_none(), "simulate alone writes nothing");
    assert_eq!(written, pr.results.history.to_csv().unwrap());
    assert_eq!(
        written.iter().filter(|&&c| c == b'\n').count(),
        pr.results.history.rows.len() + 1
    );
    let _ = std::fs::remove_dir_all(&out);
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
    let pr = voidlab::app::point::simulate(&prep, &prep.path).unwrap();
    assert_eq!(pr.steps, 10_000);
    assert_eq!(pr.extra_substeps, 0);
    assert!(
        pr.iterations < 8_000,
        "{} Newton iterations for 10,000 steps",
        pr.iterations
    );
}
