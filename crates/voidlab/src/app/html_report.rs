//! `--html FILE` of `voidlab verify` and `voidlab run`: the results as one self-contained
//! page ([`crate::report::html`]), written atomically.

use std::path::Path;

use super::verify::{CaseProblem, VerifyCase};
use super::{CaseOutcome, RunStatus};
use crate::report::html::{page, provenance_href, Provenance, ReportCase};
use crate::report::{self, ReportError};

/// The title of the case whose results are in `dir` (summary.json `title`), or "".
fn title_in(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("title").and_then(|t| t.as_str()).map(str::to_string))
        .unwrap_or_default()
}

/// The report cases of a verify run whose results went to `out/<case name>/`.
pub fn from_verify(cases: &[VerifyCase], out: &Path) -> Vec<ReportCase> {
    cases
        .iter()
        .map(|c| {
            let dir = out.join(&c.name);
            let wrote = dir.join("summary.json").exists();
            ReportCase {
                name: c.name.clone(),
                title: if wrote { title_in(&dir) } else { String::new() },
                checks: c.checks.clone(),
                problem: c.problem.as_ref().map(|p| match p {
                    CaseProblem::BadInput(m) => format!("bad input: {m}"),
                    CaseProblem::Incomplete(m) => format!("the run is incomplete: {m}"),
                    CaseProblem::NoChecks => "the case has no check".to_string(),
                }),
                seconds: c.seconds,
                out: wrote.then_some(dir),
            }
        })
        .collect()
}

/// The report case of one `voidlab run` whose results are in `out`.
pub fn from_run(o: &CaseOutcome, out: &Path) -> ReportCase {
    let field = |k: &str| o.summary.get(k);
    ReportCase {
        name: o.file.display().to_string(),
        title: field("title")
            .and_then(|t| t.as_str())
            .unwrap_or_default()
            .to_string(),
        checks: o.checks.clone(),
        problem: match &o.status {
            RunStatus::Incomplete { reason, .. } => {
                Some(format!("the run is incomplete: {reason}"))
            }
            _ if o.checks.is_empty() => Some("the case has no check".to_string()),
            _ => None,
        },
        seconds: field("wall_seconds")
            .and_then(|t| t.as_f64())
            .unwrap_or(f64::NAN),
        out: Some(out.to_path_buf()),
    }
}

/// Writes the page of `cases` to `file`.
pub fn write(file: &Path, title: &str, cases: &[ReportCase]) -> Result<(), ReportError> {
    let html = page(title, cases, &Provenance::here(), &provenance_href(file));
    report::atomic_write(file, html.as_bytes())
}
