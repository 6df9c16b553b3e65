//! The application layer: turns a case file into a run, its outputs and its check results.
//!
//! This is the only layer that knows about files, case keys and the CLI's exit codes.

pub mod build;
pub mod cost;
pub mod map;
pub mod mpm;
pub mod point;
pub mod verify;

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::case::{self, CaseError, Kind};
use crate::checks::CheckOutcome;
use crate::report::ReportError;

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
}

impl CaseOutcome {
    /// True if every check passed.
    pub fn pass(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }

    /// The CLI exit code of this outcome.
    pub fn exit_code(&self) -> i32 {
        if self.pass() {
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

/// The fields every `summary.json` starts with.
pub fn summary_head(
    file: &Path,
    kind: Kind,
    title: &str,
    effects: &[String],
    steps: usize,
    wall_seconds: f64,
    checks: &[CheckOutcome],
) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    m.insert(
        "case".into(),
        json!(file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()),
    );
    m.insert("file".into(), json!(file.display().to_string()));
    m.insert("kind".into(), json!(kind.name()));
    m.insert("title".into(), json!(title));
    m.insert("effects".into(), json!(effects));
    m.insert("steps".into(), json!(steps));
    m.insert("wall_seconds".into(), json!(wall_seconds));
    m.insert("pass".into(), json!(checks.iter().all(|c| c.pass)));
    m.insert(
        "checks".into(),
        Value::Array(checks.iter().map(CheckOutcome::to_json).collect()),
    );
    m
}

/// Runs one case file and writes its results to `out` (default `out/<stem>/`).
pub fn run_case(file: &Path, out: Option<&Path>) -> Result<CaseOutcome, AppError> {
    let text = case::read_text(file)?;
    let kind = case::kind_of(file, &text)?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_out_dir(file));
    match kind {
        Kind::Point => point::run(file, &text, &out),
        Kind::Map => map::run(file, &text, &out),
        Kind::Mpm => mpm::run(file, &text, &out),
    }
}
