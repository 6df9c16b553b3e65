//! Goal: every bundled case under `cases/` runs end to end through the same entry point as
//! `voidlab run` / `voidlab verify`, writes its results, and passes all of its checks; and
//! every bundled check names its reference (`source`), which reference/README.md lists in a
//! table per case.

use std::path::{Path, PathBuf};

use voidlab::app::{self, verify};

#[test]
fn every_bundled_case_passes_its_checks() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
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

/// Goal: the mixed-control predictor is second order (docs/benchmarks.md, "The whole
/// point pipeline"). On the MFront triaxiality-1 path at 10,000 steps, extrapolating the mean
/// rates of the last two steps leaves a first residual of ~2 tolerances, so a quarter of the
/// steps need no Newton correction: 7,376 iterations, against 10,447 with the last rate held.
#[test]
fn quadratic_predictor_saves_newton_iterations() {
    let file = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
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

/// Every `.toml` file under `dir`, sorted.
fn case_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(case_files(&path));
        } else if path.extension().is_some_and(|e| e == "toml") {
            files.push(path);
        }
    }
    files.sort();
    files
}

/// The rows `(check, group)` of each case's table in reference/README.md, by the case's path
/// (a section `` ### `cases/…/x.toml` `` followed by `| check | group | source | measured |`).
fn readme_tables(text: &str) -> std::collections::BTreeMap<String, Vec<(String, String)>> {
    let mut tables = std::collections::BTreeMap::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("### `") {
            current = rest
                .strip_suffix('`')
                .filter(|p| p.starts_with("cases/"))
                .map(str::to_string);
            if let Some(c) = &current {
                tables.insert(c.clone(), Vec::new());
            }
            continue;
        }
        if line.starts_with("## ") {
            current = None;
        }
        let Some(case) = &current else { continue };
        let cells: Vec<&str> = line
            .strip_prefix("| ")
            .map(|l| l.split(" | ").collect())
            .unwrap_or_default();
        if cells.len() >= 3 && cells[0] != "check" && !cells[0].starts_with("---") {
            tables
                .get_mut(case)
                .expect("section")
                .push((cells[0].to_string(), cells[1].to_string()));
        }
    }
    tables
}

/// Goal: every bundled check says what it is compared with. A reference check names its
/// independent reference in `source` (a closed form and its section, a data file, or a
/// self-convergence run); a solver check names the residual it is. reference/README.md has a
/// table per bundled case with exactly its checks and their groups, so a reader finds each
/// check's reference there.
#[test]
fn every_bundled_check_names_its_source() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let readme = std::fs::read_to_string(root.join("reference/README.md")).unwrap();
    let tables = readme_tables(&readme);
    let mut problems = Vec::new();
    let mut checks = 0;
    let files = case_files(&root.join("cases"));
    assert!(files.len() >= 15, "bundled cases missing");
    for file in &files {
        let rel = file
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let case: toml::Table = toml::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        let Some(rows) = tables.get(&rel) else {
            problems.push(format!("{rel}: no table in reference/README.md"));
            continue;
        };
        let list = case
            .get("check")
            .and_then(|c| c.as_array())
            .cloned()
            .unwrap_or_default();
        let mut names = Vec::new();
        for c in &list {
            checks += 1;
            let name = c["name"].as_str().unwrap().to_string();
            let group = c
                .get("group")
                .and_then(|g| g.as_str())
                .unwrap_or("reference");
            let source = c.get("source").and_then(|s| s.as_str()).unwrap_or("");
            if source.trim().is_empty() {
                problems.push(format!("{rel} / {name}: no source ({group} check)"));
            }
            if name.contains('|') {
                problems.push(format!("{rel} / {name}: `|` in a name breaks the table"));
            }
            match rows.iter().find(|(n, _)| *n == name) {
                None => problems.push(format!("{rel} / {name}: not in reference/README.md")),
                Some((_, g)) if g != group => problems.push(format!(
                    "{rel} / {name}: group {group}, reference/README.md says {g}"
                )),
                Some(_) => {}
            }
            names.push(name);
        }
        for (n, _) in rows {
            if !names.contains(n) {
                problems.push(format!(
                    "{rel}: reference/README.md lists \"{n}\", not a check of the case"
                ));
            }
        }
    }
    for case in tables.keys() {
        if !root.join(case).exists() {
            problems.push(format!(
                "reference/README.md has a table for {case}, which does not exist"
            ));
        }
    }
    assert!(checks > 50, "{checks} checks found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn every_bundled_check_names_its_source_handles_errors() {
    // A case section of the README ends at the next section; the header and rule rows are
    // not checks, and a `|` inside a source cell (escaped) stays in that cell.
    let text = "### `cases/a.toml`\n\n| check | group | source | measured |\n|---|---|---|---|\n| x | solver | \\|r\\| | 0 |\n\n## Other\n| y | reference | s | 1 |\n";
    let t = readme_tables(text);
    assert_eq!(t.len(), 1);
    assert_eq!(
        t["cases/a.toml"],
        vec![("x".to_string(), "solver".to_string())]
    );
}
