//! The application layer: turns a case file into a run, its outputs and its check results.
//!
//! This is the only layer that knows about files, case keys and the CLI's exit codes.

pub mod build;
pub mod compare;
pub mod cost;
pub mod html_report;
pub mod levels;
pub mod map;
pub mod mpm;
pub mod point;
pub mod point_plots;
pub mod progress;
pub mod schema;
pub mod tangent_check;
pub mod verify;

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::case::{self, CaseError, Kind};
use crate::checks::CheckOutcome;
use crate::report::{self, ReportError};

/// Exit code: every check passed.
pub const EXIT_PASS: i32 = 0;
/// Exit code: a check failed.
pub const EXIT_CHECK_FAILED: i32 = 1;
/// Exit code: bad input or a run that could not finish.
pub const EXIT_BAD_INPUT: i32 = 2;

/// Why a case could not produce results.
#[derive(Debug)]
pub enum AppError {
    /// The case file is malformed.
    Case(CaseError),
    /// The run could not finish.
    Run {
        /// The case file.
        file: PathBuf,
        /// What happened.
        message: String,
    },
    /// Outputs could not be written.
    Report(ReportError),
}

impl std::fmt::Display for AppError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AppError::Case(e) => write!(f, "{e}"),
            AppError::Run { file, message } => {
                write!(f, "{}: the run could not finish: {message}", file.display())
            }
            AppError::Report(e) => write!(f, "cannot write results: {e}"),
        }
    }
}

impl std::error::Error for AppError {}

impl From<CaseError> for AppError {
    fn from(e: CaseError) -> Self {
        AppError::Case(e)
    }
}

impl From<ReportError> for AppError {
    fn from(e: ReportError) -> Self {
        AppError::Report(e)
    }
}

/// How a run ended (summary.json `status`).
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// The case ran to its end.
    Complete,
    /// A material point failed and the run ended there (point runs; summary.json `failure`).
    MaterialFailure,
    /// The run stopped before its end on a numerical failure or a time limit: what was
    /// computed is kept, no check is evaluated, and the exit code is 2.
    Incomplete {
        /// Why.
        reason: String,
        /// The last converged time (point runs) or the last finished level (MPM), if any.
        last_converged_time: Option<f64>,
    },
}

impl RunStatus {
    /// The `status` string of summary.json.
    pub fn name(&self) -> &'static str {
        match self {
            RunStatus::Complete => "complete",
            RunStatus::MaterialFailure => "material_failure",
            RunStatus::Incomplete { .. } => "incomplete",
        }
    }

    /// The fields this status adds to summary.json: `status`, and for an incomplete run
    /// `reason` and `last_converged_time`.
    pub fn insert_into(&self, summary: &mut serde_json::Map<String, Value>) {
        summary.insert("status".into(), json!(self.name()));
        if let RunStatus::Incomplete {
            reason,
            last_converged_time,
        } = self
        {
            summary.insert("reason".into(), json!(reason));
            summary.insert(
                "last_converged_time".into(),
                last_converged_time.map_or(Value::Null, report::json_number),
            );
        }
    }

    /// Check outcomes as this status allows them: an incomplete run evaluates none (a check
    /// read from a run that did not finish could pass falsely).
    pub fn gate(&self, outcomes: Vec<CheckOutcome>) -> Vec<CheckOutcome> {
        match self {
            RunStatus::Incomplete { reason, .. } => outcomes
                .into_iter()
                .map(|o| CheckOutcome {
                    value: f64::NAN,
                    reference: f64::NAN,
                    error: f64::NAN,
                    pass: false,
                    note: format!("not evaluated: the run is incomplete ({reason})"),
                    ..o
                })
                .collect(),
            _ => outcomes,
        }
    }
}

/// Options of a run that are not part of the case.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunOptions {
    /// Stop the run after this wall time; it is then incomplete (results kept, exit 2).
    pub time_limit: Option<std::time::Duration>,
}

impl RunOptions {
    /// The instant after which the run must stop, measured from `start`.
    pub fn deadline(&self, start: std::time::Instant) -> Option<std::time::Instant> {
        self.time_limit.map(|d| start + d)
    }
}

/// What a finished case reports.
#[derive(Debug, Clone)]
pub struct CaseOutcome {
    /// The case file.
    pub file: PathBuf,
    /// Its kind.
    pub kind: Kind,
    /// The check results.
    pub checks: Vec<CheckOutcome>,
    /// The `summary.json` written.
    pub summary: Value,
    /// How the run ended.
    pub status: RunStatus,
}

impl CaseOutcome {
    /// True if the run is not incomplete and every check passed.
    pub fn pass(&self) -> bool {
        !matches!(self.status, RunStatus::Incomplete { .. }) && self.checks.iter().all(|c| c.pass)
    }

    /// The CLI exit code of this outcome: 2 for an incomplete run, else 0 if every check
    /// passes and 1 if one fails.
    pub fn exit_code(&self) -> i32 {
        if matches!(self.status, RunStatus::Incomplete { .. }) {
            EXIT_BAD_INPUT
        } else if self.pass() {
            EXIT_PASS
        } else {
            EXIT_CHECK_FAILED
        }
    }
}

/// The default output folder of a case: `out/<file stem>/`.
pub fn default_out_dir(file: &Path) -> PathBuf {
    Path::new("out").join(file.file_stem().unwrap_or_default())
}

/// What every `summary.json` starts with.
#[derive(Debug, Clone, Copy)]
pub struct SummaryHead<'a> {
    /// The case file.
    pub file: &'a Path,
    /// Its kind.
    pub kind: Kind,
    /// Its title.
    pub title: &'a str,
    /// The active effects.
    pub effects: &'a [String],
    /// Steps taken.
    pub steps: usize,
    /// Wall time of the whole case (s).
    pub wall_seconds: f64,
}

impl SummaryHead<'_> {
    /// The common fields of summary.json, with the status and the checks.
    pub fn fields(
        &self,
        checks: &[CheckOutcome],
        status: &RunStatus,
    ) -> serde_json::Map<String, Value> {
        let mut m = serde_json::Map::new();
        m.insert(
            "case".into(),
            json!(self
                .file
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()),
        );
        m.insert("file".into(), json!(self.file.display().to_string()));
        m.insert("kind".into(), json!(self.kind.name()));
        m.insert("title".into(), json!(self.title));
        m.insert("effects".into(), json!(self.effects));
        m.insert("steps".into(), json!(self.steps));
        m.insert("wall_seconds".into(), json!(self.wall_seconds));
        status.insert_into(&mut m);
        m.insert(
            "pass".into(),
            json!(!matches!(status, RunStatus::Incomplete { .. }) && checks.iter().all(|c| c.pass)),
        );
        m.insert(
            "checks".into(),
            Value::Array(checks.iter().map(CheckOutcome::to_json).collect()),
        );
        m
    }
}

/// A validated case of any kind, ready to run.
#[derive(Debug, Clone)]
pub enum Prepared {
    /// `kind = "point"`.
    Point(Box<point::PreparedPoint>),
    /// `kind = "map"`.
    Map(Box<map::PreparedMap>),
    /// `kind = "mpm"`.
    Mpm(Box<mpm::PreparedMpm>),
}

/// Reads and validates a case file: every key, value and check, before anything runs.
pub fn prepare(file: &Path) -> Result<Prepared, CaseError> {
    let text = case::read_text(file)?;
    Ok(match case::kind_of(file, &text)? {
        Kind::Point => Prepared::Point(Box::new(point::prepare(file, &text)?)),
        Kind::Map => Prepared::Map(Box::new(map::prepare(file, &text)?)),
        Kind::Mpm => Prepared::Mpm(Box::new(mpm::prepare(file, &text)?)),
    })
}

/// Runs one case file and writes its results to `out` (default `out/<stem>/`).
///
/// The case is validated first (bad input touches nothing). The results are then written
/// into a staging folder beside `out`, created before the run so that an unwritable `out`
/// is found at once, and swapped in whole at the end: no stale file of an earlier run
/// survives, and a run that fails to produce results leaves the old ones intact.
pub fn run_case(
    file: &Path,
    out: Option<&Path>,
    options: &RunOptions,
) -> Result<CaseOutcome, AppError> {
    let prepared = prepare(file)?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_out_dir(file));
    let staged = report::StagedDir::create(&out)?;
    let outcome = match &prepared {
        Prepared::Point(p) => point::execute(p, staged.path(), options),
        Prepared::Map(m) => map::execute(m, staged.path(), options),
        Prepared::Mpm(m) => mpm::execute(m, staged.path(), options),
    }?;
    staged.commit()?;
    Ok(outcome)
}
