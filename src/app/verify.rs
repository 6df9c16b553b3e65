//! `voidlab verify`: runs every bundled case and tabulates its checks.

use std::path::{Path, PathBuf};

use super::{run_case, AppError, CaseOutcome};
use crate::checks::CheckOutcome;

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

/// One row of the verify table: a case and one of its check outcomes (a case that could not
/// run, or carries no check, gives one failing row that says why).
#[derive(Debug, Clone)]
pub struct VerifyRow {
    /// Case file stem.
    pub case: String,
    /// The check (name, value, reference, error, tolerance, pass, note).
    pub outcome: CheckOutcome,
}

fn failing_row(case: &str, check: &str, note: String) -> VerifyRow {
    VerifyRow {
        case: case.to_string(),
        outcome: CheckOutcome {
            name: check.into(),
            quantity: String::new(),
            value: f64::NAN,
            reference: f64::NAN,
            error: f64::NAN,
            tolerance: f64::NAN,
            pass: false,
            note,
        },
    }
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
            Ok(o) if o.checks.is_empty() => rows.push(failing_row(
                &stem,
                "(no checks)",
                "a bundled case must carry checks".into(),
            )),
            Ok(o) => rows.extend(o.checks.into_iter().map(|c| VerifyRow {
                case: stem.clone(),
                outcome: c,
            })),
            Err(e) => rows.push(failing_row(&stem, "run", e.to_string())),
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
            r.outcome.name.clone(),
            num(r.outcome.value),
            num(r.outcome.reference),
            num(r.outcome.error),
            num(r.outcome.tolerance),
            if r.outcome.pass {
                "PASS".into()
            } else {
                "FAIL".into()
            },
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
    for r in rows
        .iter()
        .filter(|r| !r.outcome.pass && !r.outcome.note.is_empty())
    {
        s.push_str(&format!(
            "FAIL {} / {}: {}\n",
            r.case, r.outcome.name, r.outcome.note
        ));
    }
    let passed = rows.iter().filter(|r| r.outcome.pass).count();
    s.push_str(&format!(
        "{} checks: {} passed, {} failed\n",
        rows.len(),
        passed,
        rows.len() - passed
    ));
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The rows as a JUnit XML report (one test suite per case, one test case per check), the
/// format CI systems read (MTest writes the same).
pub fn junit_xml(rows: &[VerifyRow]) -> String {
    let mut cases: Vec<&str> = rows.iter().map(|r| r.case.as_str()).collect();
    cases.dedup();
    let failures = rows.iter().filter(|r| !r.outcome.pass).count();
    let mut x = format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"voidlab verify\" tests=\"{}\" failures=\"{failures}\">\n", rows.len());
    for case in cases {
        let mine: Vec<&VerifyRow> = rows.iter().filter(|r| r.case == case).collect();
        let f = mine.iter().filter(|r| !r.outcome.pass).count();
        x.push_str(&format!(
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{f}\">\n",
            xml_escape(case),
            mine.len()
        ));
        for r in mine {
            let o = &r.outcome;
            x.push_str(&format!(
                "    <testcase classname=\"{}\" name=\"{}\">",
                xml_escape(case),
                xml_escape(&o.name)
            ));
            if !o.pass {
                x.push_str(&format!(
                    "<failure message=\"error {:e} &gt; tolerance {:e}\">value {:e}, reference {:e}. {}</failure>",
                    o.error,
                    o.tolerance,
                    o.value,
                    o.reference,
                    xml_escape(&o.note)
                ));
            }
            x.push_str("</testcase>\n");
        }
        x.push_str("  </testsuite>\n");
    }
    x.push_str("</testsuites>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn junit_xml_works() {
        let rows = vec![failing_row("a<b", "run", "bad \"input\"".into())];
        let x = junit_xml(&rows);
        assert!(x.contains("<testsuite name=\"a&lt;b\" tests=\"1\" failures=\"1\">"));
        assert!(x.contains("bad &quot;input&quot;"));
        assert!(x.contains("failures=\"1\""));
    }
}
