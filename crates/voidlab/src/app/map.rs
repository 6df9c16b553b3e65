//! `kind = "map"`: bifurcation-onset maps over triaxiality × Lode parameter.
//!
//! ```text
//! each point: proportional principal stress path, s22 = a s11, s33 = b s11 (case::map::stress_ratios),
//!             e11 driven from 0 to max_strain, shear stresses free, stop at the first onset
//! onset_strain = e11 at the onset,  normal_angle_deg = ∠(n, e1),  opening_fraction = |m·n|
//! ```
//! The points run in parallel (rayon); each one calls the same kernel and driver as a point run.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde_json::{json, Value};

use super::build::{self, MaterialSpec};
use super::point::{self as point_kind, onset_of};
use super::progress::Progress;
use super::{AppError, CaseOutcome, RunOptions, RunStatus, SummaryHead};
use crate::case::check::{validate_checks, At, Quantities, QuantityKind};
use crate::case::map::{stress_ratios, MapCase};
use crate::case::{self, build_checks, CaseError, Check, Kind, TangentChoice};
use crate::checks::{self, CheckOutcome, Row};
use crate::formulas;
use crate::report::plot::{write_heat_map, HeatMap};
use crate::report::{self, Table};
use voidlab_kernels::material::{Behaviour, BehaviourVisitor};
use voidlab_sim::driver::{
    run_path_observed, Control, LoadingPath, LocalizationProbe, LocalizationSample, RunEnd,
    SolverSettings, StepProbe,
};

/// The `map.csv` columns fixed by interface.md.
pub const MAP_COLUMNS: [&str; 6] = [
    "triaxiality",
    "lode",
    "onset_strain",
    "onset_porosity",
    "normal_angle_deg",
    "opening_fraction",
];

/// |det_a_ratio| below which a located onset is a root of det A (continuous onset); above it
/// the ratio jumped below zero at first yield (the onset is the yield point itself).
pub const CONTINUOUS_ONSET: f64 = 1e-6;

/// One map point.
#[derive(Debug, Clone)]
pub struct MapPoint {
    /// Triaxiality T.
    pub triaxiality: f64,
    /// Lode parameter L.
    pub lode: f64,
    /// The onset row (history columns + measures), if the path localized before max_strain.
    pub onset: Option<Row>,
    /// Why the point could not be computed, if it could not.
    pub error: Option<String>,
}

/// A validated map case.
#[derive(Debug, Clone)]
pub struct PreparedMap {
    file: PathBuf,
    case: MapCase,
    spec: MaterialSpec,
    triaxiality: Vec<f64>,
    lode: Vec<f64>,
    settings: SolverSettings,
    checks: Vec<Check>,
}

/// What a map case produces, for its checks: each check reads every point's onset.
pub fn quantities(spec: &MaterialSpec) -> Quantities {
    let mut q = Quantities {
        onset: true,
        time: None,
        allowed_at: Some(&["end", "onset"]),
        ..Default::default()
    };
    q.add(
        QuantityKind::Column,
        &point_kind::history_columns(&point_kind::BIFURCATION_COLUMNS, false, false, &[]),
    );
    q.add(QuantityKind::Column, &point_kind::ONSET_MEASURES);
    q.add(
        QuantityKind::Column,
        &["onset_strain", "onset_porosity", "triaxiality", "lode"],
    );
    if spec.gtn().is_some() {
        q.add(
            QuantityKind::Column,
            &["localization_residual", "continuous_onset_residual"],
        );
    }
    q
}

/// Parses and validates a map case.
pub fn prepare(file: &Path, text: &str) -> Result<PreparedMap, CaseError> {
    prepare_tables(file, text).map_err(|e| e.located(text))
}

fn prepare_tables(file: &Path, text: &str) -> Result<PreparedMap, CaseError> {
    let case: MapCase = case::parse_toml(file, text)?;
    let tangent = case.bifurcation.map(|b| b.tangent).unwrap_or_default();
    let spec = build::material_spec(file, &case.material, None, tangent, true)?;
    if let Some(u) = spec.umat() {
        point_kind::umat_bifurcation(file, tangent, u)?;
    }
    if case.solver.check_tangent.is_some() {
        return Err(CaseError::key(
            file,
            "solver.check_tangent",
            "is for point runs (kind = \"point\"); remove it",
        ));
    }
    let (triaxiality, lode) = case.map.axes(file)?;
    let mut settings = case.solver.settings(file)?;
    let spec = MaterialSpec {
        substepping: case.solver.max_porosity_growth,
        ..spec
    };
    settings.stop_at_onset = true;
    let mut checks = build_checks(file, text, &case.check, &formulas::known)?;
    for (i, (cfg, c)) in case.check.iter().zip(&checks).enumerate() {
        if matches!(c.reference, case::Reference::Table { .. }) {
            return Err(cfg.error(
                file,
                text,
                i,
                "csv",
                "map checks take a `value` or a `formula`",
            ));
        }
    }
    validate_checks(
        file,
        text,
        &case.check,
        &mut checks,
        &quantities(&spec),
        &|f, q| formulas::supports(&spec, f, q),
    )?;
    Ok(PreparedMap {
        file: file.to_path_buf(),
        case,
        spec,
        triaxiality,
        lode,
        settings,
        checks,
    })
}

fn point_path(m: &PreparedMap, t: f64, l: f64) -> LoadingPath {
    let (a, b) = stress_ratios(t, l);
    let free = || Control::Stress(vec![0.0, 0.0]);
    LoadingPath {
        times: vec![0.0, 1.0],
        steps: vec![m.case.map.steps],
        controls: [
            Control::Strain(vec![0.0, m.case.map.max_strain]),
            Control::Ratio { of: 0, factor: a },
            Control::Ratio { of: 0, factor: b },
            free(),
            free(),
            free(),
        ],
    }
}

struct RunMap<'a> {
    m: &'a PreparedMap,
    progress: &'a Progress,
    deadline: Option<Instant>,
}

impl RunMap<'_> {
    fn go<B: Behaviour, P: StepProbe<B, Sample = LocalizationSample>>(
        &self,
        b: &B,
        probe: &P,
    ) -> Vec<MapPoint> {
        let m = self.m;
        let grid: Vec<(f64, f64)> = m
            .lode
            .iter()
            .flat_map(|&l| m.triaxiality.iter().map(move |&t| (t, l)))
            .collect();
        let virgin = LocalizationSample::of(b.elasticity().stiffness(), b.elasticity());
        let layout = point_kind::HistoryLayout::new(b, &point_kind::BIFURCATION_COLUMNS);
        grid.par_iter()
            .map(|&(t, l)| {
                if self.deadline.is_some_and(|d| Instant::now() >= d) {
                    self.progress.inc(1);
                    return MapPoint {
                        triaxiality: t,
                        lode: l,
                        onset: None,
                        error: Some("not run: the time limit was reached".into()),
                    };
                }
                let path = point_path(m, t, l);
                let mut seen = 0usize;
                let run = run_path_observed(b, &path, &m.settings, probe, virgin, &mut |_| {
                    seen += 1;
                    if seen.is_multiple_of(256)
                        && self.deadline.is_some_and(|d| Instant::now() >= d)
                    {
                        ControlFlow::Break(())
                    } else {
                        ControlFlow::Continue(())
                    }
                });
                self.progress.inc(1);
                let error = match &run.end {
                    RunEnd::Incomplete(e) => Some(e.to_string()),
                    RunEnd::Stopped => Some("the time limit was reached".to_string()),
                    RunEnd::Completed | RunEnd::MaterialFailure(_) => None,
                };
                let onset = if error.is_some() {
                    None
                } else {
                    onset_of(b, &layout, &run).0
                };
                let onset = onset.map(|mut row| {
                    row.insert("onset_strain".into(), row["e11"]);
                    row.insert("onset_porosity".into(), row["porosity"]);
                    row.insert("triaxiality".into(), t);
                    row.insert("lode".into(), l);
                    if let Some(p) = m.spec.gtn() {
                        if let Some(r) = formulas::localization_residual_of_row(p, &row) {
                            row.insert("localization_residual".into(), r);
                            // A root of det A inside the plastic range (not a jump at first yield).
                            if row["det_a_ratio"].abs() < CONTINUOUS_ONSET {
                                row.insert("continuous_onset_residual".into(), r);
                            }
                        }
                    }
                    row
                });
                MapPoint {
                    triaxiality: t,
                    lode: l,
                    onset,
                    error,
                }
            })
            .collect()
    }
}

impl BehaviourVisitor for RunMap<'_> {
    type Output = Vec<MapPoint>;
    fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Vec<MapPoint> {
        match self
            .m
            .case
            .bifurcation
            .map(|c| c.tangent)
            .unwrap_or_default()
        {
            TangentChoice::Continuum => self.go(&b, &LocalizationProbe::<false>),
            TangentChoice::Consistent => self.go(&b, &LocalizationProbe::<true>),
        }
    }
}

/// Runs every map point (stopping each at the deadline, if any).
pub fn simulate(m: &PreparedMap, deadline: Option<Instant>) -> Result<Vec<MapPoint>, AppError> {
    let progress = Progress::new((m.triaxiality.len() * m.lode.len()) as u64, "map points");
    let points = build::dispatch(
        &m.spec,
        RunMap {
            m,
            progress: &progress,
            deadline,
        },
    )
    .map_err(|e| AppError::Case(build::parameter_error(&m.file, &e)))?;
    progress.finish();
    Ok(points)
}

/// Evaluates each check on every point with an onset; the worst point is reported.
pub fn evaluate_checks(m: &PreparedMap, points: &[MapPoint]) -> Vec<CheckOutcome> {
    let f =
        |name: &str, quantity: &str, row: &Row| formulas::evaluate(&m.spec, name, quantity, row);
    m.checks
        .iter()
        .map(|c| {
            let mut worst: Option<CheckOutcome> = None;
            let mut count = 0;
            for p in points {
                let Some(row) = &p.onset else { continue };
                if !row.contains_key(&c.quantity) {
                    continue;
                }
                let c_end = Check {
                    at: At::End,
                    ..c.clone()
                };
                let o = checks::evaluate_row(&c_end, row, &f);
                count += 1;
                let worse = match &worst {
                    None => true,
                    Some(w) => {
                        !o.pass && w.pass
                            || (o.pass == w.pass && (o.error > w.error || o.error.is_nan()))
                    }
                };
                if worse {
                    worst = Some(CheckOutcome {
                        note: format!(
                            "worst of the map points, at T = {:.4}, L = {:.4}",
                            p.triaxiality, p.lode
                        ),
                        ..o
                    });
                }
            }
            let mut o =
                worst.unwrap_or_else(|| CheckOutcome::failed(c, "no map point reached an onset"));
            o.note = format!("{} ({count} points)", o.note);
            o
        })
        .collect()
}

fn heat_maps(m: &PreparedMap, points: &[MapPoint], out: &Path) -> Result<(), AppError> {
    let (nt, nl) = (m.triaxiality.len(), m.lode.len());
    for (col, label) in [
        ("onset_strain", "strain ε11 at the onset"),
        ("onset_porosity", "porosity f at the onset"),
        ("normal_angle_deg", "angle between n and e1 (°)"),
        ("opening_fraction", "opening fraction |m·n|"),
    ] {
        let failed = points.iter().any(|p| p.error.is_some());
        let z = (0..nl)
            .map(|il| {
                (0..nt)
                    .map(|it| {
                        points[il * nt + it]
                            .onset
                            .as_ref()
                            .and_then(|r| r.get(col).copied())
                    })
                    .collect()
            })
            .collect();
        write_heat_map(
            &out.join(format!("map_{col}")),
            &HeatMap {
                title: format!(
                    "{}: {label}",
                    if m.case.title.is_empty() {
                        "onset map"
                    } else {
                        &m.case.title
                    }
                ),
                x_label: "triaxiality T".into(),
                y_label: "Lode parameter L".into(),
                z_label: label.into(),
                x: m.triaxiality.clone(),
                y: m.lode.clone(),
                z,
                missing: Some(format!(
                    "no onset before ε11 = {}{}",
                    m.case.map.max_strain,
                    if failed {
                        " (or the point did not finish)"
                    } else {
                        ""
                    }
                )),
                marks: Vec::new(),
            },
        )?;
    }
    Ok(())
}

/// Runs a validated map case, writing its results into `out`.
///
/// A point that does not converge (or is stopped by the time limit) leaves its cells empty,
/// is listed in summary.json `failed_points`, and makes the run incomplete (exit 2).
pub fn execute(m: &PreparedMap, out: &Path, options: &RunOptions) -> Result<CaseOutcome, AppError> {
    let start = Instant::now();
    let points = simulate(m, options.deadline(start))?;
    let failed: Vec<&MapPoint> = points.iter().filter(|p| p.error.is_some()).collect();
    let status = match failed.first() {
        None => RunStatus::Complete,
        Some(p) => RunStatus::Incomplete {
            reason: format!(
                "{} of {} map points did not finish; the first, T = {}, L = {}: {}",
                failed.len(),
                points.len(),
                p.triaxiality,
                p.lode,
                p.error.as_deref().unwrap_or_default()
            ),
            last_converged_time: None,
        },
    };
    let mut table = Table::new(&MAP_COLUMNS);
    for p in &points {
        let v = |c: &str| p.onset.as_ref().and_then(|r| r.get(c).copied());
        table.push_optional(vec![
            Some(p.triaxiality),
            Some(p.lode),
            v("onset_strain"),
            v("onset_porosity"),
            v("normal_angle_deg"),
            v("opening_fraction"),
        ]);
    }
    table.write_csv(&out.join("map.csv"))?;
    let mut effects: Vec<String> = vec!["bifurcation".into()];
    if m.case.output.plots {
        heat_maps(m, &points, out)?;
        effects.push("plots".into());
    }
    let outcomes = status.gate(evaluate_checks(m, &points));
    let onsets = points.iter().filter(|p| p.onset.is_some()).count();
    let mut summary = SummaryHead {
        file: &m.file,
        kind: Kind::Map,
        title: &m.case.title,
        effects: &effects,
        steps: m.case.map.steps,
        wall_seconds: start.elapsed().as_secs_f64(),
    }
    .fields(&outcomes, &status);
    summary.insert("points".into(), json!(points.len()));
    summary.insert("onsets".into(), json!(onsets));
    summary.insert("steps_per_point".into(), json!(m.case.map.steps));
    summary.insert(
        "failed_points".into(),
        Value::Array(
            failed
                .iter()
                .map(|p| json!({"triaxiality": p.triaxiality, "lode": p.lode, "reason": p.error}))
                .collect(),
        ),
    );
    let value = Value::Object(summary);
    report::write_json(&out.join("summary.json"), &value)?;
    Ok(CaseOutcome {
        file: m.file.clone(),
        kind: Kind::Map,
        checks: outcomes,
        summary: value,
        status,
    })
}
