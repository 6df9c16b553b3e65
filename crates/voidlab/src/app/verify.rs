//! `voidlab verify`: runs every bundled case and tabulates its checks.
//!
//! Each case's results go to `OUT/<path of the case relative to the cases folder, without
//! .toml>/`, so cases with the same file name in different folders never share one.
//! Exit code: 2 if any case is bad input or its run is incomplete, else 1 if any check
//! fails, else 0.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{
    run_case, AppError, RunOptions, RunStatus, EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_PASS,
};
use crate::case::CheckGroup;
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

/// Why a case gave no verdict of its own checks.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseProblem {
    /// The case file is bad input (or its results could not be written).
    BadInput(String),
    /// The run did not finish; no check was evaluated.
    Incomplete(String),
    /// The case carries no check (a bundled case must).
    NoChecks,
}

/// One case of the verify run.
#[derive(Debug, Clone)]
pub struct VerifyCase {
    /// The case's path relative to the cases folder, without `.toml` (its result folder).
    pub name: String,
    /// The check outcomes (empty for bad input).
    pub checks: Vec<CheckOutcome>,
    /// What kept the case from a verdict, if anything.
    pub problem: Option<CaseProblem>,
    /// Wall time of the case (s).
    pub seconds: f64,
}

impl VerifyCase {
    /// True if the case ran to its end and every check passed.
    pub fn pass(&self) -> bool {
        self.problem.is_none() && self.checks.iter().all(|c| c.pass)
    }
}

/// The case name of `file` below `root`: its relative path without the extension, with `/`.
pub fn case_name(root: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(root).unwrap_or(file).with_extension("");
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// Runs all cases under `dir`, writing each case's results to `out/<case name>/`.
pub fn verify(dir: &Path, out: &Path, options: &RunOptions) -> std::io::Result<Vec<VerifyCase>> {
    let mut cases = Vec::new();
    for file in find_cases(dir)? {
        let name = case_name(dir, &file);
        let start = Instant::now();
        let result: Result<_, AppError> = run_case(&file, Some(&out.join(&name)), options);
        let seconds = start.elapsed().as_secs_f64();
        cases.push(match result {
            Ok(o) => {
                let problem = match &o.status {
                    RunStatus::Incomplete { reason, .. } => {
                        Some(CaseProblem::Incomplete(reason.clone()))
                    }
                    _ if o.checks.is_empty() => Some(CaseProblem::NoChecks),
                    _ => None,
                };
                VerifyCase {
                    name,
                    checks: o.checks,
                    problem,
                    seconds,
                }
            }
            Err(e) => VerifyCase {
                name,
                checks: Vec::new(),
                problem: Some(CaseProblem::BadInput(e.to_string())),
                seconds,
            },
        });
    }
    Ok(cases)
}

/// The exit code of a verify run: 2 if any case is bad input or incomplete, else 1 if any
/// check fails (or a case has none), else 0. An empty run is a failure.
pub fn exit_code(cases: &[VerifyCase]) -> i32 {
    if cases.iter().any(|c| {
        matches!(
            c.problem,
            Some(CaseProblem::BadInput(_) | CaseProblem::Incomplete(_))
        )
    }) {
        EXIT_BAD_INPUT
    } else if cases.is_empty() || cases.iter().any(|c| !c.pass()) {
        EXIT_CHECK_FAILED
    } else {
        EXIT_PASS
    }
}

/// Widths of the table's text columns, chosen so a row fits 120 columns.
const CASE_WIDTH: usize = 26;
const CHECK_WIDTH: usize = 38;

/// `s` cut to `width` characters, with "…" marking the cut.
fn cut(s: &str, width: usize) -> String {
    if s.chars().count() <= width {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(width - 1).collect();
        t.push('…');
        t
    }
}

fn num(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$e}")
    } else {
        "-".into()
    }
}

fn table_rows(cases: &[VerifyCase], group: CheckGroup) -> Vec<[String; 7]> {
    let mut rows = Vec::new();
    for c in cases {
        for o in c.checks.iter().filter(|o| o.group == group) {
            rows.push([
                cut(&c.name, CASE_WIDTH),
                cut(&o.name, CHECK_WIDTH),
                num(o.value, 4),
                num(o.reference, 4),
                num(o.error, 2),
                num(o.tolerance, 0),
                if o.pass { "PASS" } else { "FAIL" }.into(),
            ]);
        }
    }
    rows
}

fn render(rows: &[[String; 7]], out: &mut String) {
    let header = [
        "case",
        "check",
        "value",
        "reference",
        "error",
        "tol",
        "pass",
    ]
    .map(String::from);
    let all: Vec<&[String; 7]> = std::iter::once(&header).chain(rows).collect();
    let widths: Vec<usize> = (0..7)
        .map(|c| all.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    for (i, r) in all.iter().enumerate() {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(v, w)| format!("{v:<w$}"))
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
        if i == 0 {
            let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
            out.push_str(&rule.join("  "));
            out.push('\n');
        }
    }
}

/// The table as text: the reference checks, then the solver checks (residuals of voidlab's
/// own numerics), then what failed and why, then the totals. Rows fit 120 columns; long
/// names are cut with "…" (the JUnit report has them in full).
pub fn format_table(cases: &[VerifyCase]) -> String {
    let mut s = String::new();
    let reference = table_rows(cases, CheckGroup::Reference);
    render(&reference, &mut s);
    let solver = table_rows(cases, CheckGroup::Solver);
    if !solver.is_empty() {
        s.push_str("\nsolver checks (residuals of voidlab's own numerics, not references):\n");
        render(&solver, &mut s);
    }
    let mut notes = String::new();
    for c in cases {
        match &c.problem {
            Some(CaseProblem::BadInput(e)) => notes.push_str(&format!("ERROR {}: {e}\n", c.name)),
            Some(CaseProblem::Incomplete(e)) => {
                notes.push_str(&format!("ERROR {}: the run is incomplete: {e}\n", c.name))
            }
            Some(CaseProblem::NoChecks) => notes.push_str(&format!(
                "FAIL {}: a bundled case must carry checks\n",
                c.name
            )),
            None => {}
        }
        if matches!(c.problem, Some(CaseProblem::Incomplete(_))) {
            continue;
        }
        for o in c.checks.iter().filter(|o| !o.pass) {
            notes.push_str(&format!("FAIL {} / {}: {}\n", c.name, o.name, o.note));
        }
    }
    if !notes.is_empty() {
        s.push('\n');
        s.push_str(&notes);
    }
    let checks: Vec<&CheckOutcome> = cases.iter().flat_map(|c| &c.checks).collect();
    let passed = checks.iter().filter(|o| o.pass).count();
    let errors = cases
        .iter()
        .filter(|c| {
            matches!(
                c.problem,
                Some(CaseProblem::BadInput(_) | CaseProblem::Incomplete(_))
            )
        })
        .count();
    s.push_str(&format!(
        "{} cases, {} checks: {} passed, {} failed; {} cases in error\n",
        cases.len(),
        checks.len(),
        passed,
        checks.len() - passed,
        errors
    ));
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The cases as a JUnit XML report: one test suite per case, one test case per check, the
/// format CI systems read (MTest writes the same). A failed check is a `<failure>`; bad
/// input or an incomplete run is an `<error>`. Every element carries a `time` (a case's
/// wall time, shared evenly by its checks).
pub fn junit_xml(cases: &[VerifyCase]) -> String {
    let is_error = |c: &VerifyCase| {
        matches!(
            c.problem,
            Some(CaseProblem::BadInput(_) | CaseProblem::Incomplete(_))
        )
    };
    let tests: usize = cases.iter().map(|c| c.checks.len().max(1)).sum();
    let errors: usize = cases
        .iter()
        .filter(|c| is_error(c))
        .map(|c| c.checks.len().max(1))
        .sum();
    let failures: usize = cases
        .iter()
        .filter(|c| !is_error(c))
        .map(|c| {
            if c.problem == Some(CaseProblem::NoChecks) {
                1
            } else {
                c.checks.iter().filter(|o| !o.pass).count()
            }
        })
        .sum();
    let total_time: f64 = cases.iter().map(|c| c.seconds).sum();
    let mut x = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"voidlab verify\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{total_time:.6}\">\n"
    );
    for c in cases {
        let n = c.checks.len().max(1);
        let (f, e) = if is_error(c) {
            (0, n)
        } else if c.problem == Some(CaseProblem::NoChecks) {
            (1, 0)
        } else {
            (c.checks.iter().filter(|o| !o.pass).count(), 0)
        };
        let name = xml_escape(&c.name);
        x.push_str(&format!(
            "  <testsuite name=\"{name}\" tests=\"{n}\" failures=\"{f}\" errors=\"{e}\" time=\"{:.6}\">\n",
            c.seconds
        ));
        let share = c.seconds / n as f64;
        let case_error = match &c.problem {
            Some(CaseProblem::BadInput(m)) => Some(("bad input", m.as_str())),
            Some(CaseProblem::Incomplete(m)) => Some(("incomplete run", m.as_str())),
            _ => None,
        };
        if c.checks.is_empty() {
            x.push_str(&format!(
                "    <testcase classname=\"{name}\" name=\"(case)\" time=\"{share:.6}\">"
            ));
            match &c.problem {
                Some(CaseProblem::NoChecks) => x.push_str(
                    "<failure message=\"no checks\">a bundled case must carry checks</failure>",
                ),
                _ => {
                    if let Some((kind, m)) = case_error {
                        x.push_str(&format!(
                            "<error message=\"{kind}\">{}</error>",
                            xml_escape(m)
                        ));
                    }
                }
            }
            x.push_str("</testcase>\n");
        }
        for o in &c.checks {
            x.push_str(&format!(
                "    <testcase classname=\"{name}\" name=\"{}\" time=\"{share:.6}\">",
                xml_escape(&o.name)
            ));
            if let Some((kind, m)) = case_error {
                x.push_str(&format!(
                    "<error message=\"{kind}\">{}</error>",
                    xml_escape(m)
                ));
            } else if !o.pass {
                x.push_str(&format!(
                    "<failure message=\"error {} &gt; tolerance {:e}\">value {}, reference {}. {}</failure>",
                    num(o.error, 3),
                    o.tolerance,
                    num(o.value, 6),
                    num(o.reference, 6),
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

    fn outcome(name: &str, pass: bool) -> CheckOutcome {
        CheckOutcome {
            name: name.into(),
            quantity: "s11".into(),
            value: 1.0,
            reference: 1.0,
            error: if pass { 0.0 } else { 1.0 },
            tolerance: 1e-6,
            pass,
            note: String::new(),
            group: CheckGroup::Reference,
            source: String::new(),
        }
    }

    #[test]
    fn junit_xml_works() {
        let cases = vec![
            VerifyCase {
                name: "a<b".into(),
                checks: vec![],
                problem: Some(CaseProblem::BadInput("bad \"input\"".into())),
                seconds: 0.5,
            },
            VerifyCase {
                name: "point/c".into(),
                checks: vec![outcome("ok", true), outcome("no", false)],
                problem: None,
                seconds: 1.0,
            },
        ];
        let x = junit_xml(&cases);
        assert!(x.contains("<testsuite name=\"a&lt;b\" tests=\"1\" failures=\"0\" errors=\"1\""));
        assert!(x.contains("<error message=\"bad input\">bad &quot;input&quot;</error>"));
        assert!(x.contains("failures=\"1\" errors=\"1\""), "{x}");
        assert!(x.contains("name=\"no\" time=\"0.500000\"><failure"));
        assert_eq!(
            x.matches("<testcase").count(),
            x.matches("time=\"").count() - 3
        );
        assert_eq!(exit_code(&cases), EXIT_BAD_INPUT);
        assert_eq!(exit_code(&cases[1..]), EXIT_CHECK_FAILED);
    }

    #[test]
    fn format_table_fits_120_columns() {
        let cases = vec![VerifyCase {
            name: "mpm/a_very_long_case_name_that_goes_on_and_on".into(),
            checks: vec![outcome(
                "a check with a name much longer than any column should hold, really",
                false,
            )],
            problem: None,
            seconds: 1.0,
        }];
        let t = format_table(&cases);
        for line in t.lines().take(3) {
            assert!(line.chars().count() <= 120, "{line}");
        }
        assert!(t.contains('…'));
        assert_eq!(
            case_name(Path::new("cases"), Path::new("cases/point/x.toml")),
            "point/x"
        );
    }
}
