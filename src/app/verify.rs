//! `voidlab verify`: runs every bundled case and tabulates its checks.

use std::path::{Path, PathBuf};

use super::{run_case, AppError, CaseOutcome};

/// Every `*.toml` below `dir`, sorted, so the table order is stable.
pub fn find_cases(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d)? {
            let p = entry?.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "toml") {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// One row of the verify table.
#[derive(Debug, Clone)]
pub struct VerifyRow {
    /// Case file stem.
    pub case: String,
    /// Check name (or `run` for a case that could not run).
    pub check: String,
    /// Value.
    pub value: f64,
    /// Reference.
    pub reference: f64,
    /// Error.
    pub error: f64,
    /// Tolerance.
    pub tolerance: f64,
    /// Pass.
    pub pass: bool,
    /// Why a row failed without numbers.
    pub note: String,
}

/// Runs all cases under `dir`, writing each case's results to `out/<stem>/`.
pub fn verify(dir: &Path, out: &Path) -> std::io::Result<Vec<VerifyRow>> {
    let mut rows = Vec::new();
    for file in find_cases(dir)? {
        let stem = file
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let result: Result<CaseOutcome, AppError> = run_case(&file, Some(&out.join(&stem)));
        match result {
            Ok(o) if o.checks.is_empty() => rows.push(VerifyRow {
                case: stem,
                check: "(no checks)".into(),
                value: f64::NAN,
                reference: f64::NAN,
                error: f64::NAN,
                tolerance: f64::NAN,
                pass: false,
                note: "a bundled case must carry checks".into(),
            }),
            Ok(o) => rows.extend(o.checks.into_iter().map(|c| VerifyRow {
                case: stem.clone(),
                check: c.name,
                value: c.value,
                reference: c.reference,
                error: c.error,
                tolerance: c.tolerance,
                pass: c.pass,
                note: c.note,
            })),
            Err(e) => rows.push(VerifyRow {
                case: stem,
                check: "run".into(),
                value: f64::NAN,
                reference: f64::NAN,
                error: f64::NAN,
                tolerance: f64::NAN,
                pass: false,
                note: e.to_string(),
            }),
        }
    }
    Ok(rows)
}

/// The table as text: one row per check, then a totals line.
pub fn format_table(rows: &[VerifyRow]) -> String {
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v:.6e}")
        } else {
            "-".into()
        }
    };
    let header = [
        "case",
        "check",
        "value",
        "reference",
        "error",
        "tolerance",
        "pass",
    ]
    .map(String::from);
    let mut table: Vec<[String; 7]> = vec![header];
    for r in rows {
        table.push([
            r.case.clone(),
            r.check.clone(),
            num(r.value),
            num(r.reference),
            num(r.error),
            num(r.tolerance),
            if r.pass { "PASS".into() } else { "FAIL".into() },
        ]);
    }
    let widths: Vec<usize> = (0..7)
        .map(|c| {
            table
                .iter()
                .map(|r| r[c].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut s = String::new();
    for (i, r) in table.iter().enumerate() {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(v, w)| format!("{v:<w$}"))
            .collect();
        s.push_str(line.join("  ").trim_end());
        s.push('\n');
        if i == 0 {
            s.push_str(
                &widths
                    .iter()
                    .map(|w| "-".repeat(*w))
                    .collect::<Vec<_>>()
                    .join("  "),
            );
            s.push('\n');
        }
    }
    for r in rows.iter().filter(|r| !r.pass && !r.note.is_empty()) {
        s.push_str(&format!("FAIL {} / {}: {}\n", r.case, r.check, r.note));
    }
    let passed = rows.iter().filter(|r| r.pass).count();
    s.push_str(&format!(
        "{} checks: {} passed, {} failed\n",
        rows.len(),
        passed,
        rows.len() - passed
    ));
    s
}
