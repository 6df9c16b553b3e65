//! `kind = "point"`: a material point along a mixed-control path.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{json, Value};

use super::build::{self, MaterialSpec};
use super::{summary_head, AppError, CaseOutcome};
use crate::case::TangentChoice;
use crate::case::{self, build_checks, CaseError, Check, Kind, PointCase};
use crate::checks::{self, CheckOutcome, Row, RunResults};
use crate::driver::{
    run_path_observed, LoadingPath, LocalizationProbe, LocalizationSample, NoProbe, PointRecord,
    PointRun, SolverSettings, StepProbe,
};
use crate::formulas;
use crate::material::{Behaviour, BehaviourVisitor};
use crate::report::plot::{write_heat_map, write_line_plot, HeatMap, LinePlot, Series};
use crate::report::{self, json_number, Table};
use crate::tensor;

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
/// Columns added by `[decohesion]`.
pub const DECOHESION_COLUMNS: [&str; 3] = ["opening", "sliding", "effective_traction"];

/// A probe sample that contributes history columns.
pub trait SampleColumns {
    /// Column names.
    const NAMES: &'static [&'static str];
    /// Values, in the order of `NAMES`.
    fn values(&self) -> Vec<f64>;
    /// The tangent analysed, for the hemisphere plot (None without a localization probe).
    fn tangent(&self) -> Option<crate::tensor::Mandel4> {
        None
    }
}

impl SampleColumns for () {
    const NAMES: &'static [&'static str] = &[];
    fn values(&self) -> Vec<f64> {
        Vec::new()
    }
}

impl SampleColumns for LocalizationSample {
    const NAMES: &'static [&'static str] = &["det_a_ratio", "n1", "n2", "n3", "m1", "m2", "m3"];
    fn values(&self) -> Vec<f64> {
        let l = &self.localization;
        vec![
            l.det_ratio,
            l.normal.x,
            l.normal.y,
            l.normal.z,
            l.mode.x,
            l.mode.y,
            l.mode.z,
        ]
    }
    fn tangent(&self) -> Option<crate::tensor::Mandel4> {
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
}

/// Parses and validates a point case.
pub fn prepare(file: &Path, text: &str) -> Result<PreparedPoint, CaseError> {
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
    let checks = build_checks(file, &case.check, &formulas::known)?;
    Ok(PreparedPoint {
        file: file.to_path_buf(),
        case,
        spec,
        path,
        settings,
        checks,
    })
}

/// The results of a point run, ready for checks and outputs.
#[derive(Debug)]
pub struct PointResults {
    /// What checks read.
    pub results: RunResults,
    /// Active effects.
    pub effects: Vec<String>,
    /// Steps requested.
    pub steps: usize,
    /// Extra sub-steps from step cuts.
    pub extra_substeps: usize,
    /// Newton iterations.
    pub iterations: usize,
    /// Computation time (s).
    pub compute_seconds: f64,
    /// The onset, as JSON (null if none).
    pub onset_json: Value,
    /// `det A(n)/det A^e` over the hemisphere at the onset (or at the lowest ratio), for a plot:
    /// (label, rows of (polar, azimuth, ratio)).
    pub hemisphere: Option<HemisphereField>,
    /// history.csv, written during the run under a temporary name (`None`: write it from
    /// `results`); [`write_outputs`] renames it into place.
    pub history_file: Option<report::StagedFile>,
}

fn history_row<S, P: SampleColumns>(r: &PointRecord<S, P>, with_crack: bool) -> Vec<Option<f64>> {
    let e = tensor::to_components(&r.strain);
    let s = tensor::to_components(&r.stress);
    let l = &r.ledger;
    let mut row: Vec<Option<f64>> = Vec::with_capacity(BASE_COLUMNS.len() + 2 + P::NAMES.len() + 3);
    row.push(Some(r.time));
    row.extend(e.iter().chain(s.iter()).map(|v| Some(*v)));
    row.extend(
        [
            tensor::mean(&r.stress),
            tensor::von_mises(&r.stress),
            r.porosity,
            r.matrix_plastic_strain,
            l.external_work,
            l.stored,
            l.plastic_dissipation,
            l.decohesion_dissipation,
        ]
        .map(Some),
    );
    row.extend(r.sample.values().into_iter().map(Some));
    if with_crack {
        let c = r.crack.unwrap_or_default();
        row.extend([c.opening, c.sliding, c.effective_traction].map(Some));
    }
    row
}

fn columns<P: SampleColumns>(with_crack: bool) -> Vec<&'static str> {
    let mut c: Vec<&str> = BASE_COLUMNS.to_vec();
    c.extend(DISSIPATION_COLUMNS);
    c.extend(P::NAMES);
    if with_crack {
        c.extend(DECOHESION_COLUMNS);
    }
    c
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

/// Converts a finished run into tables and scalars.
pub fn collect<S, P: SampleColumns>(
    run: &PointRun<S, P>,
    effective_length: Option<f64>,
    with_crack: bool,
) -> (RunResults, Value) {
    let rows = run
        .records
        .iter()
        .map(|r| history_row(r, with_crack))
        .collect();
    collect_rows(run, rows, effective_length, with_crack)
}

/// [`collect`] with the history rows already formed (one per record, in order).
fn collect_rows<S, P: SampleColumns>(
    run: &PointRun<S, P>,
    rows: Vec<Vec<Option<f64>>>,
    effective_length: Option<f64>,
    with_crack: bool,
) -> (RunResults, Value) {
    debug_assert_eq!(rows.len(), run.records.len());
    let cols = columns::<P>(with_crack);
    let mut history = Table::new(&cols);
    history.rows = rows;
    let last = run.records.last().expect("a run has its initial record");
    let l = &last.ledger;
    let mut scalars = Row::new();
    scalars.insert("energy_residual".into(), l.residual());
    scalars.insert("relative_energy_residual".into(), l.relative_residual());
    scalars.insert("extra_substeps".into(), run.extra_substeps as f64);
    if let Some(le) = effective_length {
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
    let (onset, onset_json) = match &run.onset {
        None => (None, Value::Null),
        Some(o) => {
            let vals = history_row(&o.record, with_crack);
            let mut row: Row = cols
                .iter()
                .map(|c| c.to_string())
                .zip(vals.iter().map(|v| v.unwrap_or(f64::NAN)))
                .collect();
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
    };
    (
        RunResults {
            history,
            onset,
            scalars,
        },
        onset_json,
    )
}

struct Simulate<'a> {
    prep: &'a PreparedPoint,
    path: &'a LoadingPath,
    /// Where to stream history.csv while the run goes on (`voidlab run` only).
    history_to: Option<&'a Path>,
}

/// Rows per block sent to the formatting thread: small, so that little is left to format
/// once the run ends.
const STREAM_BLOCK_ROWS: usize = 256;

/// Hands blocks of history rows to a formatting thread as the run produces them.
struct RowStream {
    block: Vec<Vec<Option<f64>>>,
    to_formatter: std::sync::mpsc::Sender<Vec<Vec<Option<f64>>>>,
}

impl RowStream {
    fn push(&mut self, row: Vec<Option<f64>>) {
        self.block.push(row);
        if self.block.len() == STREAM_BLOCK_ROWS {
            self.flush();
        }
    }

    fn flush(&mut self) {
        let block = std::mem::take(&mut self.block);
        // the receiver lives until the run ends; a send can only fail if it panicked
        let _ = self.to_formatter.send(block);
    }
}

impl Simulate<'_> {
    fn go<B: Behaviour, P: StepProbe<B>>(
        &self,
        b: &B,
        probe: &P,
        initial: P::Sample,
        extra_effects: &[&str],
    ) -> Result<PointResults, AppError>
    where
        P::Sample: SampleColumns,
    {
        let start = Instant::now();
        let with_crack = self.prep.case.decohesion.is_some();
        let settings = &self.prep.settings;
        // The run is serial; its CSV is formatted on the other core meanwhile (it was a
        // quarter of a 10,000-step run when formatted afterwards).
        let le = self
            .prep
            .case
            .decohesion
            .as_ref()
            .and_then(|d| d.effective_length);
        let (run, collected, history_file) = std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::channel::<Vec<Vec<Option<f64>>>>();
            // history.csv is written block by block on the other core; each block comes back
            // to become the history table's rows
            let writer = self.history_to.map(|dest| {
                let header = report::csv_header(&columns::<P::Sample>(with_crack));
                scope.spawn(move || {
                    let header = header.map_err(|e| report::ReportError::at(dest, e))?;
                    let mut file = report::StagedFile::create(dest)?;
                    file.write(&header)?;
                    let mut blocks = Vec::new();
                    for rows in rx.iter() {
                        file.write(&report::csv_rows(&rows))?;
                        blocks.push(rows);
                    }
                    Ok::<_, report::ReportError>((file, blocks))
                })
            });
            let mut stream = writer.is_some().then(|| RowStream {
                block: Vec::new(),
                to_formatter: tx,
            });
            let run = run_path_observed(b, self.path, settings, probe, initial, &mut |r| {
                if let Some(s) = stream.as_mut() {
                    s.push(history_row(r, with_crack));
                }
            });
            // the last block; dropping the sender then ends the writer's loop
            if let Some(mut s) = stream.take() {
                s.flush();
            }
            let written = writer.map(|w| w.join().expect("history writer"));
            let (file, rows) = match written {
                Some(Ok((file, blocks))) => (Some(Ok(file)), Some(blocks)),
                Some(Err(e)) => (Some(Err(e)), None),
                None => (None, None),
            };
            let collected = run.as_ref().ok().map(|r| match rows {
                Some(blocks) => {
                    collect_rows(r, blocks.into_iter().flatten().collect(), le, with_crack)
                }
                None => collect(r, le, with_crack),
            });
            (run, collected, file)
        });
        let run = run.map_err(|e| AppError::Run {
            file: self.prep.file.clone(),
            message: e.to_string(),
        })?;
        let history_file = history_file.transpose().map_err(AppError::from)?;
        let (results, onset_json) = collected.expect("collected for a finished run");
        let mut effects: Vec<String> = b.effects().iter().map(|s| s.to_string()).collect();
        effects.extend(extra_effects.iter().map(|s| s.to_string()));
        let mut hemisphere = None;
        if self.prep.case.output.plots {
            effects.push("plots".into());
            let chosen = match &run.onset {
                Some(o) => Some((
                    format!("onset, t = {:.6e}", o.record.time),
                    &o.record.sample,
                )),
                None => run
                    .records
                    .iter()
                    .filter_map(|r| r.sample.values().first().copied().map(|g| (g, r)))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, r)| (format!("lowest det ratio, t = {:.6e}", r.time), &r.sample)),
            };
            if let Some((label, sample)) = chosen {
                if let Some(t) = sample.tangent() {
                    hemisphere = Some((
                        label,
                        crate::bifurcation::hemisphere_field(&t, b.elasticity(), 46, 90),
                    ));
                }
            }
        }
        Ok(PointResults {
            results,
            effects,
            steps: self.path.total_steps(),
            extra_substeps: run.extra_substeps,
            iterations: run.iterations,
            compute_seconds: start.elapsed().as_secs_f64(),
            onset_json,
            hemisphere,
            history_file,
        })
    }
}

impl BehaviourVisitor for Simulate<'_> {
    type Output = Result<PointResults, AppError>;
    fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Self::Output {
        let virgin = || LocalizationSample::of(b.elasticity().stiffness(), b.elasticity());
        match self.prep.case.bifurcation.map(|c| c.tangent) {
            None => self.go(&b, &NoProbe, (), &[]),
            Some(TangentChoice::Continuum) => {
                self.go(&b, &LocalizationProbe::<false>, virgin(), &["bifurcation"])
            }
            Some(TangentChoice::Consistent) => {
                self.go(&b, &LocalizationProbe::<true>, virgin(), &["bifurcation"])
            }
        }
    }
}

/// Runs the prepared case along `path` (the case's own path, or a refined one).
pub fn simulate(prep: &PreparedPoint, path: &LoadingPath) -> Result<PointResults, AppError> {
    simulate_with(prep, path, None)
}

fn simulate_with(
    prep: &PreparedPoint,
    path: &LoadingPath,
    history_to: Option<&Path>,
) -> Result<PointResults, AppError> {
    let sim = Simulate {
        prep,
        path,
        history_to,
    };
    build::dispatch(&prep.spec, sim)
        .map_err(|e| AppError::Case(build::parameter_error(&prep.file, &e)))?
}

/// Evaluates the case's checks on results.
pub fn evaluate_checks(prep: &PreparedPoint, results: &RunResults) -> Vec<CheckOutcome> {
    let f =
        |name: &str, quantity: &str, row: &Row| formulas::evaluate(&prep.spec, name, quantity, row);
    prep.checks
        .iter()
        .map(|c| checks::evaluate(c, results, &f))
        .collect()
}

fn plots(prep: &PreparedPoint, r: &RunResults, out: &Path) -> Result<(), AppError> {
    let h = &r.history;
    let col = |n: &str| h.column(n).unwrap_or_default();
    let pairs = |x: &[f64], y: &[f64]| x.iter().copied().zip(y.iter().copied()).collect::<Vec<_>>();
    let title = if prep.case.title.is_empty() {
        prep.file.display().to_string()
    } else {
        prep.case.title.clone()
    };
    // Stress against the largest strain component, so any path gives a readable curve.
    let strain_cols = ["e11", "e22", "e33", "e23", "e13", "e12"];
    let main = strain_cols
        .iter()
        .max_by(|a, b| {
            col(a)
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
                .total_cmp(&col(b).iter().fold(0.0f64, |m, v| m.max(v.abs())))
        })
        .copied()
        .unwrap_or("e11");
    let x = col(main);
    let series = ["s11", "s22", "s33", "s12", "mean_stress", "von_mises"]
        .iter()
        .filter(|c| col(c).iter().any(|v| v.abs() > 0.0))
        .map(|c| Series::line(format!("{c} (Pa)"), pairs(&x, &col(c))))
        .collect();
    write_line_plot(
        &out.join("stress_strain"),
        &LinePlot {
            title: title.clone(),
            x_label: main.into(),
            y_label: "stress (Pa)".into(),
            series,
            ..Default::default()
        },
    )?;
    write_line_plot(
        &out.join("porosity"),
        &LinePlot {
            title: title.clone(),
            x_label: main.into(),
            y_label: "porosity f".into(),
            series: vec![Series::line("porosity", pairs(&x, &col("porosity")))],
            ..Default::default()
        },
    )?;
    let t = col("time");
    let mut series: Vec<Series> = ["w_ext", "w_stored", "d_plastic", "d_decohesion"]
        .iter()
        .map(|c| Series::line(format!("{c} (J/m³)"), pairs(&t, &col(c))))
        .collect();
    let residual: Vec<f64> = (0..t.len())
        .map(|i| {
            col("w_ext")[i] - col("w_stored")[i] - col("d_plastic")[i] - col("d_decohesion")[i]
        })
        .collect();
    series.push(Series::line("residual", pairs(&t, &residual)));
    write_line_plot(
        &out.join("energy"),
        &LinePlot {
            title,
            x_label: "time".into(),
            y_label: "energy per unit volume (J/m³)".into(),
            series,
            ..Default::default()
        },
    )?;
    Ok(())
}

/// `det_a_ratio` against time and the hemisphere heat map of `det A(n)/det A^e`.
fn bifurcation_plots(prep: &PreparedPoint, pr: &PointResults, out: &Path) -> Result<(), AppError> {
    let h = &pr.results.history;
    let (Some(t), Some(g)) = (h.column("time"), h.column("det_a_ratio")) else {
        return Ok(());
    };
    write_line_plot(
        &out.join("det_a_ratio"),
        &LinePlot {
            title: format!("{}: min over n of det A(n) / det A^e", prep.case.title),
            x_label: "time".into(),
            y_label: "det_a_ratio".into(),
            series: vec![Series::line("det_a_ratio", t.into_iter().zip(g).collect())],
            ..Default::default()
        },
    )?;
    if let Some((label, field)) = &pr.hemisphere {
        let mut polar: Vec<f64> = field.iter().map(|p| p.0.to_degrees()).collect();
        polar.dedup();
        let n_az = field.len() / polar.len().max(1);
        let azimuth: Vec<f64> = field[..n_az].iter().map(|p| p.1.to_degrees()).collect();
        let z = polar
            .iter()
            .enumerate()
            .map(|(i, _)| (0..n_az).map(|j| Some(field[i * n_az + j].2)).collect())
            .collect();
        write_heat_map(
            &out.join("det_a_hemisphere"),
            &HeatMap {
                title: format!("det A(n)/det A^e over the hemisphere ({label})"),
                x_label: "azimuth φ from e1 towards e2 (deg)".into(),
                y_label: "polar angle θ from e3 (deg)".into(),
                z_label: "det A / det A^e".into(),
                x: azimuth,
                y: polar,
                z,
            },
        )?;
    }
    Ok(())
}

/// Writes `history.csv`, the plots and, last, `summary.json`.
pub fn write_outputs(
    prep: &PreparedPoint,
    pr: &mut PointResults,
    outcomes: &[CheckOutcome],
    out: &Path,
    start: Instant,
) -> Result<Value, AppError> {
    let history = &pr.results.history;
    let history_path = out.join("history.csv");
    match pr.history_file.take() {
        Some(file) => file.commit()?,
        None => history.write_csv(&history_path)?,
    }
    if prep.case.output.plots {
        plots(prep, &pr.results, out)?;
        bifurcation_plots(prep, pr, out)?;
    }
    let mut summary = summary_head(
        &prep.file,
        Kind::Point,
        &prep.case.title,
        &pr.effects,
        pr.steps,
        start.elapsed().as_secs_f64(),
        outcomes,
    );
    let s = &pr.results.scalars;
    let last = pr.results.history.rows.len() - 1;
    let at = |c: &str| {
        pr.results
            .history
            .column_index(c)
            .and_then(|i| pr.results.history.rows[last][i])
            .unwrap_or(f64::NAN)
    };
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
    summary.insert("onset".into(), pr.onset_json.clone());
    summary.insert("compute_seconds".into(), json!(pr.compute_seconds));
    summary.insert(
        "solver".into(),
        json!({"iterations": pr.iterations, "extra_substeps": pr.extra_substeps}),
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

/// Runs a point case end to end.
pub fn run(file: &Path, text: &str, out: &Path) -> Result<CaseOutcome, AppError> {
    let start = Instant::now();
    let prep = prepare(file, text)?;
    let mut pr = simulate_with(&prep, &prep.path, Some(&out.join("history.csv")))?;
    let outcomes = evaluate_checks(&prep, &pr.results);
    let summary = write_outputs(&prep, &mut pr, &outcomes, out, start)?;
    Ok(CaseOutcome {
        file: file.to_path_buf(),
        kind: Kind::Point,
        checks: outcomes,
        summary,
    })
}
