//! `kind = "point"`: a material point along a mixed-control path.
//!
//! The run streams: each history row goes, as the driver makes it, to the checks (a
//! [`CheckStream`]), to `history.csv` (a [`CsvStream`], every `history_every`-th row plus the
//! first, the last and every event), to a bounded [`RowDecimator`] for the plots and to the
//! progress bar. Nothing grows with the step count.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{json, Value};

use super::build::{self, MaterialSpec};
use super::progress::Progress;
use super::tangent_check::{initial_tangent_error, Checked, TangentCheck};
use super::{AppError, CaseOutcome, RunOptions, RunStatus, SummaryHead};
use crate::case::check::{validate_checks, Quantities, QuantityKind};
use crate::case::TangentChoice;
use crate::case::{self, build_checks, CaseError, Check, Kind, PointCase};
use crate::checks::{CheckOutcome, CheckStream, Row};
use crate::formulas;
use crate::report::decimate::RowDecimator;
use crate::report::ticks::number;
use crate::report::{self, json_number, CsvStream};
use crate::umat::Umat;
use voidlab_kernels::material::{Behaviour, BehaviourVisitor, DissipationChannel};
use voidlab_kernels::tensor;
use voidlab_sim::driver::{
    run_path_observed, LoadingPath, LocalizationProbe, LocalizationSample, NoProbe, PointRecord,
    PointRun, RunEnd, SolverSettings, StepProbe,
};

/// The history columns fixed by interface.md, in order.
pub const BASE_COLUMNS: [&str; 19] = [
    "time",
    "e11",
    "e22",
    "e33",
    "e23",
    "e13",
    "e12",
    "s11",
    "s22",
    "s33",
    "s23",
    "s13",
    "s12",
    "mean_stress",
    "von_mises",
    "porosity",
    "matrix_plastic_strain",
    "w_ext",
    "w_stored",
];
/// The energy columns that follow.
pub const DISSIPATION_COLUMNS: [&str; 2] = ["d_plastic", "d_decohesion"];
/// Columns added by `[bifurcation]`.
pub const BIFURCATION_COLUMNS: [&str; 7] = ["det_a_ratio", "n1", "n2", "n3", "m1", "m2", "m3"];
/// Columns added by `[decohesion]`.
pub const DECOHESION_COLUMNS: [&str; 3] = ["opening", "sliding", "effective_traction"];
/// Measures of the onset row (summary.json `onset`, checks at `"onset"`).
pub const ONSET_MEASURES: [&str; 2] = ["normal_angle_deg", "opening_fraction"];
/// Onset measures of a GTN point with the continuum tangent: `localization_residual`, the
/// closed-form criterion (H_p − H_crit)/(Q:C:Q) of theory C.2/C.5 at the onset state
/// ([`formulas::gtn_localization_residual`], independent of the kernel's tangent and of the
/// det A search; 0 at a root of det A).
pub const GTN_ONSET_MEASURES: [&str; 1] = ["localization_residual"];

/// Whether the point's onset gets [`GTN_ONSET_MEASURES`]: a GTN bulk analysed with the
/// continuum tangent, the tangent the closed-form criterion describes.
fn closed_form_onset(case: &PointCase) -> bool {
    case.material.model == crate::case::material::ModelKind::Gtn
        && case
            .bifurcation
            .is_some_and(|b| b.tangent == TangentChoice::Continuum)
}
/// Run scalars of every point run.
pub const SCALARS: [&str; 3] = [
    "energy_residual",
    "relative_energy_residual",
    "extra_substeps",
];
/// The history column added by `[solver] check_tangent = true`.
pub const TANGENT_ERROR_COLUMN: &str = "tangent_error";
/// The run scalar added by `[solver] check_tangent = true`: the largest `tangent_error`.
pub const TANGENT_SCALARS: [&str; 1] = ["max_tangent_error"];
/// Run scalars added by `[decohesion]` (per unit area: × L_e).
pub const DECOHESION_SCALARS: [&str; 3] = [
    "decohesion_energy_per_area",
    "plastic_energy_per_area",
    "dissipation_per_area",
];

/// Blocks of the plot decimator, about a plot's pixel width (900): every pixel column keeps
/// its extremes.
const PLOT_BLOCKS: usize = 1024;

/// Records between two looks at the clock (time limit, progress bar).
const CLOCK_EVERY: usize = 512;

/// A probe sample that contributes history columns.
pub trait SampleColumns {
    /// Column names.
    const NAMES: &'static [&'static str];
    /// Appends the values, in the order of `NAMES`.
    fn push_values(&self, row: &mut Vec<f64>);
    /// The indicator that marks the onset (`det_a_ratio`), if the probe has one.
    fn indicator(&self) -> Option<f64> {
        None
    }
    /// The tangent analysed, for the hemisphere plot (None without a localization probe).
    fn tangent(&self) -> Option<voidlab_kernels::tensor::Mandel4> {
        None
    }
}

impl SampleColumns for () {
    const NAMES: &'static [&'static str] = &[];
    fn push_values(&self, _: &mut Vec<f64>) {}
}

impl SampleColumns for Checked<()> {
    const NAMES: &'static [&'static str] = &[TANGENT_ERROR_COLUMN];
    fn push_values(&self, row: &mut Vec<f64>) {
        row.push(self.tangent_error);
    }
}

impl SampleColumns for LocalizationSample {
    const NAMES: &'static [&'static str] = &BIFURCATION_COLUMNS;
    fn push_values(&self, row: &mut Vec<f64>) {
        let l = &self.localization;
        row.extend([
            l.det_ratio,
            l.normal.x,
            l.normal.y,
            l.normal.z,
            l.mode.x,
            l.mode.y,
            l.mode.z,
        ]);
    }
    fn indicator(&self) -> Option<f64> {
        Some(self.localization.det_ratio)
    }
    fn tangent(&self) -> Option<voidlab_kernels::tensor::Mandel4> {
        Some(self.tangent)
    }
}

/// `det A(n)/det A^e` over the hemisphere for a plot: a label and (polar, azimuth, ratio) rows.
pub type HemisphereField = (String, Vec<(f64, f64, f64)>);

/// A validated point case.
#[derive(Debug, Clone)]
pub struct PreparedPoint {
    /// The case file.
    pub file: PathBuf,
    /// The parsed tables.
    pub case: PointCase,
    /// The material.
    pub spec: MaterialSpec,
    /// The loading path.
    pub path: LoadingPath,
    /// Solver settings.
    pub settings: SolverSettings,
    /// The checks.
    pub checks: Vec<Check>,
    /// Rows between two history.csv rows (1: every step).
    pub history_every: usize,
}

/// The history columns of a point run, in order: the fixed ones, `d_creep` for a behaviour
/// with a creep channel, the probe's columns (`sample`: the localization columns with
/// `[bifurcation]`, then `tangent_error` with `check_tangent`), the crack columns with
/// decohesion, then the behaviour's other variables (a UMAT's `statev1 …`).
pub fn history_columns(
    sample: &[&str],
    decohesion: bool,
    creep: bool,
    extra: &[String],
) -> Vec<String> {
    let mut c: Vec<String> = BASE_COLUMNS.iter().map(|s| s.to_string()).collect();
    c.extend(DISSIPATION_COLUMNS.iter().map(|s| s.to_string()));
    if creep {
        c.push("d_creep".into());
    }
    c.extend(sample.iter().map(|s| s.to_string()));
    if decohesion {
        c.extend(DECOHESION_COLUMNS.iter().map(|s| s.to_string()));
    }
    c.extend(extra.iter().cloned());
    c
}

/// The probe columns of a case: the localization columns with `[bifurcation]`, or
/// `tangent_error` with `check_tangent` (the two are not combined: each probe is one more
/// compiled copy of the point loop per behaviour type).
pub fn sample_columns(bifurcation: bool, check_tangent: bool) -> &'static [&'static str] {
    match (bifurcation, check_tangent) {
        (true, _) => &BIFURCATION_COLUMNS,
        (false, true) => <Checked<()> as SampleColumns>::NAMES,
        (false, false) => &[],
    }
}

/// What a point case produces, for its checks.
pub fn quantities(case: &PointCase, spec: &MaterialSpec, path: &LoadingPath) -> Quantities {
    let bif = case.bifurcation.is_some();
    let check_tangent = case.solver.check_tangent.unwrap_or(false);
    let mut q = Quantities {
        onset: bif,
        time: Some((path.times[0], *path.times.last().expect("validated path"))),
        ..Default::default()
    };
    let (creep, variables) = match spec.umat() {
        Some(u) => (true, u.variables()),
        None => (false, Vec::new()),
    };
    q.add(
        QuantityKind::Column,
        &history_columns(
            sample_columns(bif, check_tangent),
            case.decohesion.is_some(),
            creep,
            &variables,
        ),
    );
    if check_tangent {
        q.add(QuantityKind::Scalar, &TANGENT_SCALARS);
    }
    if bif {
        q.add(QuantityKind::OnsetOnly, &ONSET_MEASURES);
    }
    if closed_form_onset(case) {
        q.add(QuantityKind::OnsetOnly, &GTN_ONSET_MEASURES);
    }
    q.add(QuantityKind::Scalar, &SCALARS);
    if case.decohesion.is_some() {
        q.add(QuantityKind::Scalar, &DECOHESION_SCALARS);
    }
    q
}

/// Parses and validates a point case.
pub fn prepare(file: &Path, text: &str) -> Result<PreparedPoint, CaseError> {
    prepare_tables(file, text).map_err(|e| e.located(text))
}

fn prepare_tables(file: &Path, text: &str) -> Result<PreparedPoint, CaseError> {
    let case: PointCase = case::parse_toml(file, text)?;
    let tangent = case.bifurcation.map(|b| b.tangent).unwrap_or_default();
    let spec = build::material_spec(
        file,
        &case.material,
        case.decohesion.as_ref(),
        tangent,
        true,
    )?;
    let path = case.path.build(file)?;
    let settings = case.solver.settings(file)?;
    if case.solver.check_tangent == Some(true) && case.bifurcation.is_some() {
        return Err(CaseError::key(
            file,
            "solver.check_tangent",
            "cannot be combined with [bifurcation]; check the tangent in a case of its own",
        ));
    }
    if let Some(u) = spec.umat() {
        check_umat_case(file, &case, u)?;
    }
    let spec = MaterialSpec {
        substepping: case.solver.max_porosity_growth,
        ..spec
    };
    let history_every = match case.output.history_every {
        None => 1,
        Some(n) if (1..=1_000_000_000).contains(&n) => n,
        Some(n) => {
            return Err(CaseError::key(
                file,
                "output.history_every",
                format!("{n} is outside the allowed range [1, 1e9]"),
            ))
        }
    };
    let mut checks = build_checks(file, text, &case.check, &formulas::known)?;
    validate_checks(
        file,
        text,
        &case.check,
        &mut checks,
        &quantities(&case, &spec, &path),
        &|f, q| formulas::supports(&spec, f, q),
    )?;
    Ok(PreparedPoint {
        file: file.to_path_buf(),
        case,
        spec,
        path,
        settings,
        checks,
        history_every,
    })
}

/// What a UMAT point case must satisfy beyond the keys: `[bifurcation]` analyses DDSDDE
/// (`tangent = "consistent"`) against an isotropic elastic reference, and with `NTENS = 4`
/// the path leaves ε13 and ε23 at zero.
fn check_umat_case(file: &Path, case: &PointCase, u: &Umat) -> Result<(), CaseError> {
    if let Some(b) = case.bifurcation {
        umat_bifurcation(file, b.tangent, u)?;
    }
    if u.ntens() == 4 {
        let p = &case.path;
        for (k, v) in [
            ("e13", &p.e13),
            ("e23", &p.e23),
            ("s13", &p.s13),
            ("s23", &p.s23),
        ] {
            if v.as_ref().is_some_and(|v| v.iter().any(|x| *x != 0.0)) {
                return Err(CaseError::key(file, format!("path.{k}"), "must be zero at every knot (or absent) with material.ntens = 4: a plane-strain UMAT (NSHR = 1) has no 13 and 23 components"));
            }
        }
        if let Some(r) = p.ratio.iter().find(|r| {
            ["s13", "s23"].contains(&r.component.as_str())
                || ["s13", "s23"].contains(&r.of.as_str())
        }) {
            return Err(CaseError::key(file, "path.ratio", format!("{} = {} {} drives a 13 or 23 component, which a plane-strain UMAT (material.ntens = 4) does not have", r.component, r.factor, r.of)));
        }
    }
    Ok(())
}

/// A UMAT's `[bifurcation]`: its one tangent is DDSDDE (consistent), and det A^e needs its
/// elastic reference to be isotropic.
pub fn umat_bifurcation(file: &Path, tangent: TangentChoice, u: &Umat) -> Result<(), CaseError> {
    if tangent != TangentChoice::Consistent {
        return Err(CaseError::key(file, "bifurcation.tangent", "model = \"umat\" gives one tangent, DDSDDE (the consistent tangent); set tangent = \"consistent\""));
    }
    let dev = u.isotropy_deviation();
    if dev > crate::umat::behaviour::ISOTROPY_TOLERANCE {
        return Err(CaseError::key(file, "material.library", format!("DDSDDE at the initial state deviates from isotropic elasticity by {dev:.3e} (relative, max norm; allowed {:e}); det A^e of [bifurcation] needs an isotropic elastic reference", crate::umat::behaviour::ISOTROPY_TOLERANCE)));
    }
    Ok(())
}

/// The results of a point run, ready for outputs.
#[derive(Debug)]
pub struct PointResults {
    /// The check outcomes (all failing, with the reason, if the run is incomplete).
    pub outcomes: Vec<CheckOutcome>,
    /// The last history row, by column name.
    pub last: Row,
    /// The run scalars.
    pub scalars: Row,
    /// The history columns.
    pub columns: Vec<String>,
    /// How the run ended.
    pub status: RunStatus,
    /// The failure event as JSON (null if none).
    pub failure_json: Value,
    /// Active effects.
    pub effects: Vec<String>,
    /// Steps requested.
    pub steps: usize,
    /// History rows produced (steps taken + 1).
    pub records: usize,
    /// Rows written to history.csv (0 when it was not written).
    pub rows_written: usize,
    /// Extra sub-steps from step cuts.
    pub extra_substeps: usize,
    /// Newton iterations.
    pub iterations: usize,
    /// Computation time (s).
    pub compute_seconds: f64,
    /// The onset, as JSON (null if none).
    pub onset_json: Value,
    /// The onset as a row (history columns and mode measures), if any.
    pub onset: Option<Row>,
    /// What the plots are drawn from (when plots are on).
    pub plot: Option<PlotData>,
}

/// The bounded data the plots of a point run are drawn from.
#[derive(Debug)]
pub struct PlotData {
    /// The history columns.
    pub columns: Vec<String>,
    /// The decimated rows.
    pub rows: RowDecimator,
    /// `det A(n)/det A^e` over the hemisphere at the onset (or at the lowest ratio).
    pub hemisphere: Option<HemisphereField>,
}

/// Variables of a behaviour that are not history columns: the crack's flags (visible through
/// `opening` and summary.json).
pub const UNLISTED_VARIABLES: [&str; 2] = ["crack_started", "crack_separated"];

/// How a point run's history rows are formed from the records of one behaviour: which of its
/// variables fill the fixed columns `porosity`, `matrix_plastic_strain` and the crack
/// columns, and which follow as columns of their own (a foreign model's `statev1 …`).
#[derive(Debug, Clone)]
pub struct HistoryLayout {
    /// The columns, in order.
    pub columns: Vec<String>,
    porosity: Option<usize>,
    matrix_plastic_strain: Option<usize>,
    crack: Option<[usize; 3]>,
    creep: bool,
    extra: Vec<usize>,
}

impl HistoryLayout {
    /// The layout of `behaviour`'s records, with the probe's columns `sample`.
    pub fn new<B: Behaviour>(behaviour: &B, sample: &[&str]) -> Self {
        let names = behaviour.variables();
        let find = |n: &str| names.iter().position(|v| v == n);
        let crack = match (find("opening"), find("sliding"), find("effective_traction")) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            _ => None,
        };
        let fixed: Vec<&str> = ["porosity", "matrix_plastic_strain"]
            .into_iter()
            .chain(DECOHESION_COLUMNS)
            .chain(UNLISTED_VARIABLES)
            .collect();
        let extra: Vec<usize> = (0..names.len())
            .filter(|&i| !fixed.contains(&names[i].as_str()))
            .collect();
        let creep = behaviour
            .dissipation_channels()
            .contains(&DissipationChannel::Creep);
        let extra_names: Vec<String> = extra.iter().map(|&i| names[i].clone()).collect();
        Self {
            columns: history_columns(sample, crack.is_some(), creep, &extra_names),
            porosity: find("porosity"),
            matrix_plastic_strain: find("matrix_plastic_strain"),
            crack,
            creep,
            extra,
        }
    }

    /// The history row of a record.
    pub fn row<B: Behaviour, P: SampleColumns>(
        &self,
        behaviour: &B,
        r: &PointRecord<B::State, P>,
    ) -> Vec<f64> {
        let e = tensor::to_components(&r.strain);
        let s = tensor::to_components(&r.stress);
        let l = &r.ledger;
        let var = |i: Option<usize>| i.map_or(0.0, |i| behaviour.variable(&r.state, i));
        let mut row: Vec<f64> = Vec::with_capacity(self.columns.len());
        row.push(r.time);
        row.extend(e.iter().chain(s.iter()));
        row.extend([
            tensor::mean(&r.stress),
            tensor::von_mises(&r.stress),
            var(self.porosity),
            var(self.matrix_plastic_strain),
            l.external_work,
            l.stored,
            l.plastic_dissipation,
            l.decohesion_dissipation,
        ]);
        if self.creep {
            row.push(l.creep_dissipation);
        }
        r.sample.push_values(&mut row);
        if let Some(c) = self.crack {
            row.extend(c.map(|i| behaviour.variable(&r.state, i)));
        }
        row.extend(self.extra.iter().map(|&i| behaviour.variable(&r.state, i)));
        debug_assert_eq!(row.len(), self.columns.len());
        row
    }
}

/// Adds `normal_angle_deg` (angle between n and e1) and `opening_fraction` (|m·n|) to a row
/// that carries a localization result.
pub fn add_mode_measures(row: &mut Row) {
    let v = |k: &str| row.get(k).copied();
    if let (Some(n1), Some(n2), Some(n3), Some(m1), Some(m2), Some(m3)) =
        (v("n1"), v("n2"), v("n3"), v("m1"), v("m2"), v("m3"))
    {
        let (n, m) = (
            nalgebra::Vector3::new(n1, n2, n3),
            nalgebra::Vector3::new(m1, m2, m3),
        );
        row.insert(
            "normal_angle_deg".into(),
            (n.x.abs() / n.norm()).min(1.0).acos().to_degrees(),
        );
        row.insert(
            "opening_fraction".into(),
            (n.dot(&m) / (n.norm() * m.norm())).abs(),
        );
    }
}

fn named(columns: &[String], values: &[f64]) -> Row {
    columns
        .iter()
        .map(|c| c.to_string())
        .zip(values.iter().copied())
        .collect()
}

/// The onset of a run as a row (history columns and mode measures) and as summary.json's
/// `onset` object (null if none).
pub fn onset_of<B: Behaviour, P: SampleColumns>(
    behaviour: &B,
    layout: &HistoryLayout,
    run: &PointRun<B::State, P>,
) -> (Option<Row>, Value) {
    let Some(o) = &run.onset else {
        return (None, Value::Null);
    };
    let mut row = named(&layout.columns, &layout.row(behaviour, &o.record));
    add_mode_measures(&mut row);
    let mut j = serde_json::Map::new();
    j.insert("step".into(), json!(o.step));
    j.insert("time_bracket".into(), json_number(o.time_bracket));
    if let Some(f) = row.get("opening_fraction") {
        // theory C.1: m·n ≈ 1 opening (spall), m·n ≈ 0 shear band; split at 45°.
        let kind = if *f >= std::f64::consts::FRAC_1_SQRT_2 {
            "opening"
        } else {
            "shear"
        };
        j.insert("mode_kind".into(), json!(kind));
    }
    for (k, v) in &row {
        j.insert(k.clone(), json_number(*v));
    }
    (Some(row), Value::Object(j))
}

/// Picks the history rows written with `history_every = n`: every n-th, the first, the last
/// and every event (first yield, the step of the onset, failure).
struct HistorySelector {
    every: usize,
    index: usize,
    yielded: bool,
    /// The latest row not written yet (written at the end if it is the last).
    pending: Option<Vec<f64>>,
}

impl HistorySelector {
    fn offer(&mut self, row: Vec<f64>, event: bool, csv: &mut CsvStream) {
        let take = self.index.is_multiple_of(self.every) || event;
        self.index += 1;
        if take {
            self.pending = None;
            csv.push(row);
        } else {
            self.pending = Some(row);
        }
    }

    fn finish(&mut self, csv: &mut CsvStream) {
        if let Some(row) = self.pending.take() {
            csv.push(row);
        }
    }
}

struct Simulate<'a> {
    prep: &'a PreparedPoint,
    path: &'a LoadingPath,
    /// Where to stream history.csv (`voidlab run`; `None` for cost studies).
    history_to: Option<&'a Path>,
    /// Draw plots from this run.
    plots: bool,
    options: &'a RunOptions,
    /// Also hands every history row to this sink (to collect a whole history).
    sink: RowSink<'a>,
}

/// Where every history row also goes, if anywhere (to collect a whole history).
pub type RowSink<'a> = Option<&'a mut (dyn FnMut(&[f64]) + 'a)>;

impl Simulate<'_> {
    fn go<B: Behaviour, P: StepProbe<B>>(
        &mut self,
        b: &B,
        probe: &P,
        initial: P::Sample,
        extra_effects: &[&str],
    ) -> Result<PointResults, AppError>
    where
        P::Sample: SampleColumns,
    {
        let start = Instant::now();
        let prep = self.prep;
        let layout = HistoryLayout::new(b, P::Sample::NAMES);
        let cols = &layout.columns;
        let tangent_column = cols.iter().position(|c| c == TANGENT_ERROR_COLUMN);
        // the largest tangent error (NaN once any is NaN, so that a check on it fails)
        let mut max_tangent_error = 0.0f64;
        let (t0, t1) = (
            self.path.times[0],
            *self.path.times.last().expect("validated path"),
        );
        let mut checks = CheckStream::new(&prep.checks, cols, t1 - t0);
        let mut csv = match self.history_to {
            Some(p) => Some(CsvStream::create(p, cols)?),
            None => None,
        };
        let mut selector = HistorySelector {
            every: prep.history_every,
            index: 0,
            yielded: false,
            pending: None,
        };
        let mut decimated = self
            .plots
            .then(|| RowDecimator::new(cols.len(), PLOT_BLOCKS));
        // the lowest det ratio seen, with its tangent, for the hemisphere when no onset occurs
        let mut lowest: Option<(f64, f64, voidlab_kernels::tensor::Mandel4)> = None;
        let total = self.path.total_steps() as u64;
        let progress = Progress::new(total + 1, "steps");
        let deadline = self.options.deadline(start);
        let mut stopped_by_clock = false;
        let mut seen = 0usize;
        let mut sink = self.sink.take();
        let run = run_path_observed(b, self.path, &prep.settings, probe, initial, &mut |r| {
            let row = layout.row(b, r);
            if let Some(i) = tangent_column {
                let e = row[i];
                max_tangent_error = if e.is_nan() || max_tangent_error.is_nan() {
                    f64::NAN
                } else {
                    max_tangent_error.max(e)
                };
            }
            checks.observe(&row);
            if let Some(s) = sink.as_mut() {
                s(&row);
            }
            if let Some(d) = decimated.as_mut() {
                d.push(&row);
                if let (Some(g), Some(t)) = (r.sample.indicator(), r.sample.tangent()) {
                    if lowest.as_ref().is_none_or(|l| g < l.0) {
                        lowest = Some((g, r.time, t));
                    }
                }
            }
            if let Some(csv) = csv.as_mut() {
                // first yield: the first record that has dissipated plastically
                let first_yield = !selector.yielded && r.ledger.plastic_dissipation > 0.0;
                selector.yielded |= first_yield;
                let event = first_yield || r.onset_in_step || r.failure.is_some();
                selector.offer(row, event, csv);
            }
            seen += 1;
            if seen.is_multiple_of(CLOCK_EVERY) {
                progress.set(seen as u64);
                if deadline.is_some_and(|d| Instant::now() >= d) {
                    stopped_by_clock = true;
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        });
        progress.finish();
        if let RunEnd::Incomplete(e) = &run.end {
            if let Some(bad) = build::input_error_of(&prep.file, &e.failure) {
                return Err(AppError::Case(bad));
            }
        }
        let rows_written = match csv {
            Some(mut c) => {
                selector.finish(&mut c);
                c.finish()?
            }
            None => 0,
        };
        let (mut onset_row, mut onset_json) = onset_of(b, &layout, &run);
        if let (Some(row), Some(p), true) = (
            onset_row.as_mut(),
            prep.spec.gtn(),
            closed_form_onset(&prep.case),
        ) {
            if let Some(r) = formulas::localization_residual_of_row(p, row) {
                row.insert("localization_residual".into(), r);
                if let Some(o) = onset_json.as_object_mut() {
                    o.insert("localization_residual".into(), json_number(r));
                }
            }
        }
        let l = &run.last.ledger;
        let mut scalars = Row::new();
        scalars.insert("energy_residual".into(), l.residual());
        scalars.insert("relative_energy_residual".into(), l.relative_residual());
        scalars.insert("extra_substeps".into(), run.extra_substeps as f64);
        if tangent_column.is_some() {
            scalars.insert(TANGENT_SCALARS[0].into(), max_tangent_error);
        }
        if let Some(le) = prep
            .case
            .decohesion
            .as_ref()
            .and_then(|d| d.effective_length)
        {
            scalars.insert(
                "decohesion_energy_per_area".into(),
                l.decohesion_dissipation * le,
            );
            scalars.insert("plastic_energy_per_area".into(), l.plastic_dissipation * le);
            scalars.insert(
                "dissipation_per_area".into(),
                (l.plastic_dissipation + l.decohesion_dissipation) * le,
            );
        }
        let last = named(cols, &layout.row(b, &run.last));
        let (status, failure_json) = match &run.end {
            RunEnd::Completed => (RunStatus::Complete, Value::Null),
            RunEnd::MaterialFailure(f) => {
                let mut j = serde_json::Map::new();
                j.insert("time".into(), json_number(f.time));
                j.insert("step".into(), json!(f.step));
                let e = tensor::to_components(&f.strain);
                for (name, v) in tensor::COMPONENT_NAMES.iter().zip(e) {
                    j.insert(format!("e{name}"), json_number(v));
                }
                j.insert("reason".into(), json!(f.reason));
                (RunStatus::MaterialFailure, Value::Object(j))
            }
            RunEnd::Stopped => (
                RunStatus::Incomplete {
                    reason: if stopped_by_clock {
                        format!(
                            "the time limit of {} s was reached",
                            self.options.time_limit.map_or(0.0, |d| d.as_secs_f64())
                        )
                    } else {
                        "stopped".into()
                    },
                    last_converged_time: Some(run.last.time),
                },
                Value::Null,
            ),
            RunEnd::Incomplete(e) => (
                RunStatus::Incomplete {
                    reason: e.to_string(),
                    last_converged_time: Some(e.last_converged_time),
                },
                Value::Null,
            ),
        };
        let formula = |name: &str, quantity: &str, row: &Row| {
            formulas::evaluate(&prep.spec, name, quantity, row)
        };
        let outcomes = status.gate(checks.finish(onset_row.as_ref(), &scalars, &formula));
        let mut effects: Vec<String> = b.effects().iter().map(|s| s.to_string()).collect();
        effects.extend(extra_effects.iter().map(|s| s.to_string()));
        let plot = decimated.map(|rows| {
            effects.push("plots".into());
            let chosen = match &run.onset {
                Some(o) => o
                    .record
                    .sample
                    .tangent()
                    .map(|t| (format!("onset, t = {}", number(o.record.time)), t)),
                None => lowest
                    .map(|(_, time, t)| (format!("lowest det ratio, t = {}", number(time)), t)),
            };
            PlotData {
                columns: cols.clone(),
                rows,
                hemisphere: chosen.map(|(label, t)| {
                    (
                        label,
                        voidlab_kernels::bifurcation::hemisphere_field(&t, b.elasticity(), 46, 90),
                    )
                }),
            }
        });
        Ok(PointResults {
            outcomes,
            last,
            scalars,
            columns: cols.clone(),
            status,
            failure_json,
            effects,
            steps: self.path.total_steps(),
            records: run.records,
            rows_written,
            extra_substeps: run.extra_substeps,
            iterations: run.iterations,
            compute_seconds: start.elapsed().as_secs_f64(),
            onset_json,
            onset: onset_row,
            plot,
        })
    }
}

impl BehaviourVisitor for Simulate<'_> {
    type Output = Result<PointResults, AppError>;
    fn visit<B: Behaviour + Clone + 'static>(mut self, b: B) -> Self::Output {
        let virgin = || LocalizationSample::of(b.elasticity().stiffness(), b.elasticity());
        if !self.prep.case.solver.check_tangent.unwrap_or(false) {
            return match self.prep.case.bifurcation.map(|c| c.tangent) {
                None => self.go(&b, &NoProbe, (), &[]),
                Some(TangentChoice::Continuum) => {
                    self.go(&b, &LocalizationProbe::<false>, virgin(), &["bifurcation"])
                }
                Some(TangentChoice::Consistent) => {
                    self.go(&b, &LocalizationProbe::<true>, virgin(), &["bifurcation"])
                }
            };
        }
        // validated: check_tangent runs without [bifurcation]
        let start = Checked {
            inner: (),
            tangent_error: initial_tangent_error(&b, self.path.times[0]),
        };
        self.go(&b, &TangentCheck(NoProbe), start, &["tangent_check"])
    }
}

/// Runs the prepared case along `path` (the case's own path, or a refined one), without
/// writing history.csv or drawing plots (cost studies).
pub fn simulate(
    prep: &PreparedPoint,
    path: &LoadingPath,
    options: &RunOptions,
) -> Result<PointResults, AppError> {
    simulate_with(prep, path, None, false, options, None)
}

/// [`simulate`] that also returns the whole history as a table (its memory grows with the
/// steps: for tests and short runs).
pub fn simulate_collect(
    prep: &PreparedPoint,
    path: &LoadingPath,
) -> Result<(PointResults, report::Table), AppError> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut sink = |r: &[f64]| rows.push(r.to_vec());
    let pr = simulate_with(
        prep,
        path,
        None,
        false,
        &RunOptions::default(),
        Some(&mut sink),
    )?;
    let mut table = report::Table::new(&pr.columns);
    for r in rows {
        table.push(r);
    }
    Ok((pr, table))
}

/// Runs the prepared case along `path`: history.csv to `history_to` if given, plots if
/// `plots`, and every history row to `sink` if given.
pub fn simulate_with<'a>(
    prep: &'a PreparedPoint,
    path: &'a LoadingPath,
    history_to: Option<&'a Path>,
    plots: bool,
    options: &'a RunOptions,
    sink: RowSink<'a>,
) -> Result<PointResults, AppError> {
    let sim = Simulate {
        prep,
        path,
        history_to,
        plots,
        options,
        sink,
    };
    build::dispatch(&prep.spec, sim)
        .map_err(|e| AppError::Case(build::parameter_error(&prep.file, &e)))?
}

/// Writes the plots and, last, `summary.json` (history.csv was streamed during the run).
pub fn write_outputs(
    prep: &PreparedPoint,
    pr: &PointResults,
    out: &Path,
    start: Instant,
) -> Result<Value, AppError> {
    if let Some(data) = &pr.plot {
        super::point_plots::write(prep, data, pr.onset.as_ref(), out)?;
    }
    let mut summary = SummaryHead {
        file: &prep.file,
        kind: Kind::Point,
        title: &prep.case.title,
        effects: &pr.effects,
        steps: pr.steps,
        wall_seconds: start.elapsed().as_secs_f64(),
    }
    .fields(&pr.outcomes, &pr.status);
    let s = &pr.scalars;
    let at = |c: &str| pr.last.get(c).copied().unwrap_or(f64::NAN);
    summary.insert(
        "energy".into(),
        json!({
            "w_ext": json_number(at("w_ext")),
            "w_stored": json_number(at("w_stored")),
            "d_plastic": json_number(at("d_plastic")),
            "d_decohesion": json_number(at("d_decohesion")),
            "residual": json_number(s["energy_residual"]),
            "relative_residual": json_number(s["relative_energy_residual"]),
        }),
    );
    if let (Some(c), Some(energy)) = (
        pr.last.get("d_creep"),
        summary.get_mut("energy").and_then(Value::as_object_mut),
    ) {
        energy.insert("d_creep".into(), json_number(*c));
    }
    summary.insert("onset".into(), pr.onset_json.clone());
    summary.insert("failure".into(), pr.failure_json.clone());
    summary.insert("compute_seconds".into(), json!(pr.compute_seconds));
    summary.insert(
        "solver".into(),
        json!({"iterations": pr.iterations, "extra_substeps": pr.extra_substeps}),
    );
    summary.insert(
        "history".into(),
        json!({"rows": pr.rows_written, "steps_taken": pr.records.saturating_sub(1), "every": prep.history_every}),
    );
    let scalars: serde_json::Map<String, Value> = s
        .iter()
        .map(|(k, v)| (k.clone(), json_number(*v)))
        .collect();
    summary.insert("scalars".into(), Value::Object(scalars));
    let value = Value::Object(summary);
    report::write_json(&out.join("summary.json"), &value)?;
    Ok(value)
}

/// Runs a validated point case, writing its results into `out`.
pub fn execute(
    prep: &PreparedPoint,
    out: &Path,
    options: &RunOptions,
) -> Result<CaseOutcome, AppError> {
    let start = Instant::now();
    let pr = simulate_with(
        prep,
        &prep.path,
        Some(&out.join("history.csv")),
        prep.case.output.plots,
        options,
        None,
    )?;
    let summary = write_outputs(prep, &pr, out, start)?;
    Ok(CaseOutcome {
        file: prep.file.clone(),
        kind: Kind::Point,
        checks: pr.outcomes,
        summary,
        status: pr.status,
    })
}
