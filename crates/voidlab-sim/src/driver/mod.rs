//! Single-point driver: piecewise-linear paths, mixed strain/stress control, energy ledger
//! (MTest's job, plus energy bookkeeping and onset location).

pub mod ledger;
pub mod mixed;
pub mod path;
pub mod probe;
pub mod run;

pub use ledger::EnergyLedger;
pub use mixed::{solve_step, SolverSettings, StepFailure, StepStart};
pub use path::{Control, LoadingPath, Target};
pub use probe::{LocalizationProbe, LocalizationSample, NoProbe, ProbeStep, StepProbe};
pub use run::{
    run_path, run_path_observed, FailureEvent, Onset, PointRecord, PointRun, RunEnd, RunError,
    ONSET_TIME_TOLERANCE,
};
