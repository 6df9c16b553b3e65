//! Goal: voidlab's verdicts are never wrong and its runs end cleanly, through the CLI.
//!
//! - checks are validated with the case, before anything runs (exit 2, nothing written, the
//!   check named by its name and line);
//! - a check that cannot be evaluated is a FAIL, never a PASS;
//! - a failed material point ends the run and is reported (`failure`); a numerical failure
//!   keeps what was computed (`status = "incomplete"`, exit 2); so does a time limit;
//! - history.csv is streamed (`history_every` keeps the first, last and event rows);
//! - an output folder is replaced as a whole, tested for writing before the run, and left
//!   intact by bad input; SIGINT and SIGTERM leave no temporary file (exit 130, 143);
//! - `verify` names result folders by the case path, exits 2/1/0, and writes `<error>`,
//!   `<failure>` and `time` in its JUnit report;
//! - `cost` keeps the rungs that finished and marks the others.
//!
//! The exit codes and statuses are documented in docs/interface.md.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::voidlab;

fn scratch(name: &str) -> PathBuf {
    crate::common::scratch("verdicts", name)
}

/// Writes `text` as a case in `d` and runs it into `d/out`.
fn run_in(d: &Path, text: &str, extra: &[&str]) -> Output {
    let case = d.join("case.toml");
    std::fs::write(&case, text).unwrap();
    let mut args: Vec<&std::ffi::OsStr> = vec!["run".as_ref(), case.as_os_str(), "--out".as_ref()];
    let out = d.join("out");
    args.push(out.as_os_str());
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    voidlab(&args)
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn summary(d: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap()).unwrap()
}

/// Every entry of a folder, hidden ones included.
fn entries(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

const ELASTIC: &str = r#"
kind = "point"
title = "elastic uniaxial strain"
[material]
model = "elastic"
young = 200e9
poisson = 0.3
[path]
times = [0, 1]
steps = [10]
e11 = [0, 1e-3]
e22 = [0, 0]
e33 = [0, 0]
[output]
plots = false
"#;

fn elastic_with(check: &str) -> String {
    format!("{ELASTIC}\n[[check]]\n{check}\n")
}

/// A bad check: exit 2, no output folder, the check named with the line of `key`, and
/// `expected`.
fn assert_bad_check(name: &str, check: &str, key: &str, expected: &[&str]) {
    let d = scratch(name);
    let case = elastic_with(check);
    let line = case.lines().position(|l| l.starts_with(key)).unwrap() + 1;
    let o = run_in(&d, &case, &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(!d.join("out").exists(), "nothing is written: {t}");
    assert!(t.contains("check \"c\""), "the check is named: {t}");
    assert!(
        t.contains(&format!("case.toml:{line}:")),
        "line {line} is given: {t}"
    );
    for e in expected {
        assert!(t.contains(e), "`{e}` missing from: {t}");
    }
    assert!(
        !t.contains("PASS") && !t.contains("FAIL"),
        "nothing ran: {t}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn unknown_quantity_is_bad_input_listing_the_valid_names() {
    assert_bad_check(
        "quantity",
        "name = \"c\"\nquantity = \"sigma12\"\nvalue = 1\ntolerance = 1",
        "quantity",
        &["\"sigma12\" is not a quantity", "s12", "energy_residual"],
    );
}

#[test]
fn quantity_of_another_kind_is_bad_input() {
    // triaxiality is a map quantity, not a point one
    assert_bad_check(
        "triaxiality",
        "name = \"c\"\nquantity = \"triaxiality\"\nvalue = 1\ntolerance = 1",
        "quantity",
        &["\"triaxiality\" is not a quantity"],
    );
}

#[test]
fn time_past_the_end_is_bad_input() {
    assert_bad_check(
        "at",
        "name = \"c\"\nquantity = \"s11\"\nat = 5.0\nvalue = 1\ntolerance = 1",
        "at",
        &["outside the path", "[0, 1]"],
    );
}

#[test]
fn onset_without_bifurcation_is_bad_input() {
    assert_bad_check(
        "onset",
        "name = \"c\"\nquantity = \"s11\"\nat = \"onset\"\nvalue = 1\ntolerance = 1",
        "at",
        &["needs a located onset"],
    );
}

#[test]
fn relative_check_against_zero_is_refused() {
    assert_bad_check(
        "zero",
        "name = \"c\"\nquantity = \"s12\"\nvalue = 0\ntolerance = 1",
        "value",
        &["relative = false"],
    );
}

#[test]
fn formula_that_cannot_give_the_quantity_is_bad_input() {
    assert_bad_check(
        "formula",
        "name = \"c\"\nquantity = \"s11\"\nformula = \"gtn_pure_shear_plateau\"\ntolerance = 1",
        "formula",
        &["gives no value for quantity \"s11\""],
    );
}

#[test]
fn check_that_cannot_be_evaluated_fails() {
    // s12 of uniaxial strain is 0, so a relative error against the closed form is undefined:
    // a FAIL that says why, with a null error in summary.json, never a PASS.
    let d = scratch("undefined");
    let o = run_in(
        &d,
        &elastic_with(
            "name = \"c\"\nquantity = \"s12\"\nformula = \"elastic_stress\"\ntolerance = 1",
        ),
        &[],
    );
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("FAIL") && t.contains("zero reference"), "{t}");
    let s = summary(&d);
    assert_eq!(s["pass"], false);
    assert_eq!(s["checks"][0]["pass"], false);
    assert!(s["checks"][0]["error"].is_null());
    let _ = std::fs::remove_dir_all(&d);
}

const COALESCENCE: &str = r#"
kind = "point"
title = "uniaxial stress through coalescence to failure"
[material]
model = "gtn"
young = 207e9
poisson = 0.3
yield_stress = 207e6
q1 = 1.5
q3 = 2.25
porosity = 0.01
[material.coalescence]
critical_porosity = 0.015
failure_porosity = 0.04
[path]
times = [0, 1]
steps = [1200]
e11 = [0, 0.6]
[output]
plots = false
[[check]]
name = "no stress at the end"
quantity = "s11"
value = 0
relative = false
tolerance = 1e-6
"#;

#[test]
fn failed_material_point_ends_the_run_and_is_reported() {
    let d = scratch("failure");
    let o = run_in(&d, COALESCENCE, &[]);
    let t = text(&o);
    // the exit code follows the checks
    assert_eq!(o.status.code(), Some(0), "{t}");
    let s = summary(&d);
    assert_eq!(s["status"], "material_failure", "{s}");
    let f = &s["failure"];
    let e11 = f["e11"].as_f64().unwrap();
    assert!(e11 > 0.45 && e11 < 0.55, "{f}");
    assert!(f["reason"].as_str().unwrap().contains("failed"));
    // history.csv ends at the failure, without NaN rows
    let h = std::fs::read_to_string(d.join("out/history.csv")).unwrap();
    let rows: Vec<&str> = h.lines().skip(1).collect();
    assert_eq!(rows.len() as u64, f["step"].as_u64().unwrap() + 1);
    assert!(!h.contains("NaN") && !h.contains("inf"));
    let last: Vec<f64> = rows
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(last[1], e11);
    assert_eq!(last[7], 0.0, "the failed point carries no stress");
    // a point that never fails reports null
    let d2 = scratch("no-failure");
    run_in(
        &d2,
        &elastic_with(
            "name = \"c\"\nquantity = \"s11\"\nformula = \"elastic_stress\"\ntolerance = 1e-9",
        ),
        &[],
    );
    let s = summary(&d2);
    assert_eq!(s["status"], "complete");
    assert!(s["failure"].is_null());
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&d2);
}

const BEYOND_LIMIT: &str = r#"
kind = "point"
title = "stress beyond the porous limit load"
[material]
model = "gtn"
young = 200e9
poisson = 0.3
yield_stress = 200e6
porosity = 0.01
[path]
times = [0, 1]
steps = [20]
s11 = [0, 4e8]
[output]
plots = false
[[check]]
name = "unreachable"
quantity = "s11"
value = 4e8
tolerance = 1e-9
"#;

#[test]
fn numerical_failure_keeps_what_was_computed() {
    let d = scratch("incomplete");
    let o = run_in(&d, BEYOND_LIMIT, &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("incomplete"), "{t}");
    let s = summary(&d);
    assert_eq!(s["status"], "incomplete");
    assert!(s["reason"].as_str().unwrap().contains("step"), "{s}");
    let t_last = s["last_converged_time"].as_f64().unwrap();
    assert!(t_last > 0.3 && t_last < 1.0, "{s}");
    // the history up to there, and no check is evaluated
    let h = std::fs::read_to_string(d.join("out/history.csv")).unwrap();
    let last: f64 = h
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last, t_last);
    assert_eq!(s["pass"], false);
    assert!(s["checks"][0]["note"]
        .as_str()
        .unwrap()
        .contains("not evaluated"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn time_limit_ends_the_run_as_incomplete() {
    let d = scratch("time-limit");
    let long = ELASTIC.replace("steps = [10]", "steps = [50000000]")
        + "[[check]]\nname = \"c\"\nquantity = \"s11\"\nformula = \"elastic_stress\"\ntolerance = 1e-6\n";
    let long = long.replace("plots = false", "plots = false\nhistory_every = 1000000");
    let o = run_in(&d, &long, &["--time-limit", "0.2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let s = summary(&d);
    assert_eq!(s["status"], "incomplete");
    assert!(s["reason"].as_str().unwrap().contains("time limit"), "{s}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn history_every_keeps_first_last_and_events() {
    // GTN uniaxial strain with the onset analysis: yield and onset rows are kept.
    let case = r#"
kind = "point"
[material]
model = "gtn"
young = 207e9
poisson = 0.3
yield_stress = 207e6
porosity = 0.01
[path]
times = [0, 1]
steps = [1003]
e11 = [0, 0.02]
e22 = [0, 0]
e33 = [0, 0]
[bifurcation]
[output]
plots = false
history_every = 100
[[check]]
name = "c"
quantity = "s11"
at = "max"
value = 1e9
compare = "at_most"
tolerance = 0
"#;
    let d = scratch("every");
    let o = run_in(&d, case, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let s = summary(&d);
    let h = std::fs::read_to_string(d.join("out/history.csv")).unwrap();
    let times: Vec<f64> = h
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    let step = |t: f64| (t * 1003.0).round() as u64;
    let steps: Vec<u64> = times.iter().map(|&t| step(t)).collect();
    assert_eq!(steps[0], 0);
    assert_eq!(*steps.last().unwrap(), 1003);
    for k in (0..1003).step_by(100) {
        assert!(steps.contains(&k), "step {k} missing: {steps:?}");
    }
    // first yield: e11 = σ_y-ish / M ≈ 7e-4 of 0.02 → step ≈ 37; the onset step
    let onset_step = s["onset"]["step"].as_u64().unwrap();
    assert!(
        steps.contains(&onset_step),
        "onset step {onset_step}: {steps:?}"
    );
    let extra: Vec<&u64> = steps
        .iter()
        .filter(|k| *k % 100 != 0 && **k != 1003)
        .collect();
    assert!(!extra.is_empty() && extra.len() <= 2, "{extra:?}");
    assert_eq!(s["history"]["rows"].as_u64().unwrap() as usize, steps.len());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn reused_out_is_replaced_as_a_whole() {
    let d = scratch("reuse");
    let with_bif = ELASTIC.replace("[output]\nplots = false", "[bifurcation]")
        + "[[check]]\nname = \"c\"\nquantity = \"s11\"\nformula = \"elastic_stress\"\ntolerance = 1e-9\n";
    let o = run_in(&d, &with_bif, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(d.join("out/det_a_ratio.png").exists());
    let o = run_in(
        &d,
        &elastic_with(
            "name = \"c\"\nquantity = \"s11\"\nformula = \"elastic_stress\"\ntolerance = 1e-9",
        ),
        &[],
    );
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(entries(&d.join("out")), vec!["history.csv", "summary.json"]);
    // bad input leaves the previous results intact, and nothing else
    let o = run_in(&d, "kind = \"point\"\n[material]\nmodel = \"nope\"\n", &[]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(entries(&d.join("out")), vec!["history.csv", "summary.json"]);
    assert_eq!(entries(&d), vec!["case.toml", "out"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn unwritable_out_is_found_before_the_run() {
    let d = scratch("unwritable");
    std::fs::write(d.join("blocker"), b"a file").unwrap();
    let case = d.join("case.toml");
    std::fs::write(&case, BEYOND_LIMIT).unwrap();
    let out = d.join("blocker").join("out");
    let o = voidlab(&[
        "run".as_ref(),
        case.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("blocker"), "{t}");
    assert!(
        !t.contains("incomplete") && !t.contains("PASS"),
        "the run did not start: {t}"
    );
    // a folder that does not hold voidlab results is never replaced
    let foreign = d.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), b"mine").unwrap();
    let o = voidlab(&[
        "run".as_ref(),
        case.as_os_str(),
        "--out".as_ref(),
        foreign.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("refusing to replace"), "{}", text(&o));
    assert_eq!(entries(&foreign), vec!["notes.txt"]);
    let _ = std::fs::remove_dir_all(&d);
}

fn interrupted(signal: &str, expected: i32) {
    let d = scratch(&format!("signal-{signal}"));
    // a previous good result, which the interrupted run must not touch
    let o = run_in(
        &d,
        &elastic_with(
            "name = \"c\"\nquantity = \"s11\"\nformula = \"elastic_stress\"\ntolerance = 1e-9",
        ),
        &[],
    );
    assert_eq!(o.status.code(), Some(0));
    let before = std::fs::read(d.join("out/summary.json")).unwrap();
    let long = ELASTIC.replace("steps = [10]", "steps = [50000000]")
        + "[[check]]\nname = \"c\"\nquantity = \"s11\"\nformula = \"elastic_stress\"\ntolerance = 1e-6\n";
    let case = d.join("long.toml");
    std::fs::write(&case, long).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(d.join("out"))
        .spawn()
        .unwrap();
    // wait until the run is under way: its staging folder holds a growing history.csv
    let staging = d.join(format!(".out.staging-{}", child.id()));
    for _ in 0..200 {
        if std::fs::metadata(staging.join("history.csv")).is_ok_and(|m| m.len() > 100_000) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(25));
    }
    assert!(staging.exists(), "the run writes into its staging folder");
    Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(expected));
    assert_eq!(
        entries(&d),
        vec!["case.toml", "long.toml", "out"],
        "no temporary file"
    );
    assert_eq!(std::fs::read(d.join("out/summary.json")).unwrap(), before);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sigint_removes_temporary_files_and_exits_130() {
    interrupted("INT", 130);
}

#[test]
fn sigterm_removes_temporary_files_and_exits_143() {
    interrupted("TERM", 143);
}

#[test]
fn verify_names_folders_by_path_and_reports_errors() {
    let d = scratch("verify");
    let good = elastic_with(
        "name = \"c\"\nquantity = \"s11\"\nformula = \"elastic_stress\"\ntolerance = 1e-9",
    );
    for sub in ["a", "b"] {
        std::fs::create_dir_all(d.join("cases").join(sub)).unwrap();
        std::fs::write(d.join("cases").join(sub).join("same.toml"), &good).unwrap();
    }
    let cases = d.join("cases");
    let out = d.join("out");
    let junit = d.join("junit.xml");
    let run = || {
        voidlab(&[
            "verify".as_ref(),
            cases.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--junit".as_ref(),
            junit.as_os_str(),
        ])
    };
    let o = run();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(out.join("a/same/summary.json").exists() && out.join("b/same/summary.json").exists());
    for line in String::from_utf8_lossy(&o.stdout).lines() {
        assert!(line.chars().count() <= 120, "{line}");
    }
    // a failing check: exit 1 and a <failure>
    std::fs::write(
        cases.join("b/fails.toml"),
        elastic_with("name = \"c\"\nquantity = \"s11\"\nvalue = 1\ntolerance = 1e-9"),
    )
    .unwrap();
    let o = run();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(x.contains("<failure") && !x.contains("<error"), "{x}");
    // a bad case: exit 2 and an <error>, with time on every testcase
    std::fs::write(cases.join("a/bad.toml"), "kind = \"point\"\n[material]\n").unwrap();
    let o = run();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(x.contains("<error message=\"bad input\""), "{x}");
    assert!(x.contains("<failure"), "{x}");
    let testcases = x.matches("<testcase ").count();
    assert_eq!(testcases, 4, "{x}");
    assert_eq!(
        x.lines()
            .filter(|l| l.contains("<testcase ") && l.contains(" time=\""))
            .count(),
        testcases
    );
    assert!(!out.join("a/bad").exists(), "bad input leaves nothing");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn cost_keeps_the_rungs_that_finish() {
    // Without step cuts and with 3 Newton iterations, the coarse rungs of uniaxial stress
    // into the softening range do not converge; the fine ones do.
    let case = BEYOND_LIMIT
        .replace("steps = [20]", "steps = [40]")
        .replace("s11 = [0, 4e8]", "e11 = [0, 0.2]")
        .replace(
            "[output]",
            "[solver]\nmax_cuts = 0\nmax_iterations = 3\n[output]",
        )
        .replace(
            "name = \"unreachable\"\nquantity = \"s11\"\nvalue = 4e8\ntolerance = 1e-9",
            "name = \"s11 at the end\"\nquantity = \"s11\"\nvalue = 1.9e8\ntolerance = 1",
        );
    let d = scratch("cost");
    let file = d.join("case.toml");
    std::fs::write(&file, &case).unwrap();
    let out = d.join("cost");
    let o = voidlab(&[
        "cost".as_ref(),
        file.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let t = text(&o);
    let csv = std::fs::read_to_string(out.join("cost.csv")).unwrap_or_default();
    assert!(
        csv.starts_with("steps,wall_seconds,error,status,method,check_error\n"),
        "{t}\n{csv}"
    );
    // the case's own method (exponential, no substepping) comes first, one row per rung
    let statuses: Vec<&str> = csv
        .lines()
        .skip(1)
        .filter(|l| l.contains(",exponential,"))
        .map(|l| l.split(',').nth(3).unwrap())
        .collect();
    assert_eq!(statuses.len(), 7, "{csv}");
    assert!(
        statuses.contains(&"ok") && statuses.contains(&"incomplete"),
        "{csv}"
    );
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(out.join("cost.png").exists());
    let _ = std::fs::remove_dir_all(&d);
}
