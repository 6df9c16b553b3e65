//! `voidlab cost`: work–precision studies across the methods a case kind offers.
//!
//! ```text
//! point runs: steps N_k = round(N/8) · 2^k, k = 0 … 6 per segment (a nested ladder), for
//!             every method:
//!             porosity update exponential | backward Euler, each without and with
//!             substepping (porous GTN; otherwise the case's own method only)
//! reference:  the case's own method at 16 × the finest rung; its own error is estimated by
//!             Richardson, e_ref ≈ |Q_ref − Q_finest| / (16^p − 1), p the method's order
//! error_k  =  max over up to 33 step times t_j of the coarsest rung (which every finer rung
//!             and the reference also reach) and the six stresses of
//!             |σ(t_j; N_k) − σ_ref(t_j)| / max |σ_ref|
//! mpm:        cell sizes h_k (the case's own when it lists ≥ 3, else h·2^−k, k = 0 … 4), for
//!             GIMP and linear shape functions; reference: the finest level of the case's own
//!             shape function, error = mean |Δu_fs| / max |u_fs,ref| of the free-surface record;
//!             its own error estimated by Richardson from its two finest levels
//! order p  =  −slope of the least-squares line through (log N_k, log error_k), over the rungs
//!             whose error is above 10 e_ref (below it the reference's own error dominates)
//! ```
//! Wall time is the median of repeated runs of each rung (at least 3, and at least ~20 ms in
//! total), so short runs are not dominated by timer noise. The consistent and continuum
//! tangents are not separate methods: the point driver's Newton iteration converges to the
//! same path with either (the tangent only changes the iteration count), and the localization
//! analysis reads the tangent without changing the path. The MPM has one update scheme
//! (MUSL), so USL is not offered.

use std::path::Path;
use std::time::Instant;

use serde_json::{json, Value};

use super::mpm;
use super::point::{self, PreparedPoint};
use super::{AppError, RunOptions, RunStatus, EXIT_BAD_INPUT, EXIT_PASS};
use crate::app::build::BulkModel;
use crate::case::CaseError;
use crate::report::plot::{write_line_plot, Dash, LinePlot, Series};
use crate::report::{self, json_number};
use voidlab_kernels::gtn::PorosityUpdate;
use voidlab_sim::mpm::ShapeFunction;

/// One rung of the ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct Rung {
    /// Steps (point) or cell size (mpm).
    pub resolution: f64,
    /// Median wall time of one run (s).
    pub wall_seconds: f64,
    /// Error against the converged reference (NaN for a rung that did not finish).
    pub error: f64,
    /// The case's first check error at this rung (NaN without a check).
    pub check_error: f64,
    /// `None` if the rung finished; else why not (cost.csv `status` shows it).
    pub failure: Option<String>,
}

impl Rung {
    /// The `status` of cost.csv: `ok`, or `incomplete` for a rung that did not finish.
    pub fn status(&self) -> &'static str {
        if self.failure.is_some() {
            "incomplete"
        } else {
            "ok"
        }
    }
}

/// The ladder of one method.
#[derive(Debug, Clone)]
pub struct MethodStudy {
    /// The method's name (cost.csv `method`).
    pub method: String,
    /// Whether it is the case's own method.
    pub own: bool,
    /// The rungs, coarse to fine.
    pub rungs: Vec<Rung>,
    /// Observed convergence order (w.r.t. steps, or 1/cell size).
    pub order: Option<f64>,
}

/// Errors at which cost.json reports each method's cost.
pub const TARGET_ERRORS: [f64; 3] = [1e-2, 1e-4, 1e-6];

impl MethodStudy {
    /// Wall time to reach `target` error: log–log interpolation between the two rungs that
    /// bracket it (None if no finished pair does).
    pub fn cost_at(&self, target: f64) -> Option<f64> {
        let pts: Vec<(f64, f64)> = self
            .rungs
            .iter()
            .filter(|r| r.failure.is_none() && r.error > 0.0 && r.wall_seconds > 0.0)
            .map(|r| (r.wall_seconds.ln(), r.error.ln()))
            .collect();
        let t = target.ln();
        pts.windows(2).find_map(|w| {
            let ((x0, e0), (x1, e1)) = (w[0], w[1]);
            let (lo, hi) = (e0.min(e1), e0.max(e1));
            (t >= lo && t <= hi && e0 != e1).then(|| (x0 + (t - e0) / (e1 - e0) * (x1 - x0)).exp())
        })
    }
}

/// A finished study.
#[derive(Debug, Clone)]
pub struct CostStudy {
    /// `steps` or `cell_size`.
    pub resolution_name: &'static str,
    /// Every method's ladder; the case's own method first.
    pub methods: Vec<MethodStudy>,
    /// What the error is measured against.
    pub reference: String,
    /// The reference's own error, estimated (Richardson).
    pub reference_error: Option<f64>,
    /// Whether the error is relative (a pure number); always true here.
    pub relative: bool,
}

impl CostStudy {
    /// The case's own method.
    pub fn own(&self) -> &MethodStudy {
        self.methods
            .iter()
            .find(|m| m.own)
            .unwrap_or(&self.methods[0])
    }
    /// The rungs of every method.
    pub fn all_rungs(&self) -> impl Iterator<Item = (&MethodStudy, &Rung)> {
        self.methods
            .iter()
            .flat_map(|m| m.rungs.iter().map(move |r| (m, r)))
    }
}

/// Least-squares slope of log(error) against log(resolution), over finite positive errors
/// above `floor`.
pub fn observed_order_above(points: &[(f64, f64)], floor: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(n, e)| *n > 0.0 && e.is_finite() && *e > floor)
        .map(|(n, e)| (n.ln(), e.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let m = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / m, sy / m);
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mx) * (p.1 - my), b + (p.0 - mx) * (p.0 - mx))
    });
    (den > 0.0).then(|| -num / den)
}

/// [`observed_order_above`] with the round-off floor 1e-12.
pub fn observed_order(points: &[(f64, f64)]) -> Option<f64> {
    observed_order_above(points, 1e-12)
}

/// Median wall time of `f`, repeated at least 3 times and for at least ~20 ms.
pub fn time_median<T>(mut f: impl FnMut() -> Result<T, AppError>) -> Result<(f64, T), AppError> {
    let mut times = Vec::new();
    let mut total = 0.0;
    let mut last = None;
    while times.len() < 3 || (total < 0.02 && times.len() < 200) {
        let t0 = Instant::now();
        let v = f()?;
        let dt = t0.elapsed().as_secs_f64();
        total += dt;
        times.push(dt);
        last = Some(v);
    }
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], last.expect("ran at least once")))
}

/// Why a point run did not finish, if it did not.
fn incomplete(pr: &point::PointResults) -> Option<String> {
    match &pr.status {
        RunStatus::Incomplete { reason, .. } => Some(reason.clone()),
        _ => None,
    }
}

/// Times at which the stress path is compared.
pub const SAMPLES: usize = 33;

/// The stresses of a run at fixed times, interpolated between its rows.
struct Sampler {
    times: Vec<f64>,
    next: usize,
    prev: Option<(f64, [f64; 6])>,
    values: Vec<[f64; 6]>,
}

/// Columns of `time` and `s11 … s12` in every history row (interface.md order).
const TIME: usize = 0;
const STRESS: usize = 7;

impl Sampler {
    /// Samples at up to [`SAMPLES`] of the step times of `coarse` (every rung of a nested
    /// ladder has a row there, so no interpolation error enters the comparison).
    fn on(coarse: &voidlab_sim::driver::LoadingPath) -> Self {
        let mut grid = vec![coarse.times[0]];
        for (k, &n) in coarse.steps.iter().enumerate() {
            let (a, b) = (coarse.times[k], coarse.times[k + 1]);
            grid.extend((1..=n).map(|i| a + (b - a) * i as f64 / n as f64));
        }
        let stride = grid.len().div_ceil(SAMPLES - 1).max(1);
        let mut times: Vec<f64> = grid.iter().copied().step_by(stride).collect();
        if times.last() != grid.last() {
            times.extend(grid.last());
        }
        Self::at(times)
    }

    fn at(times: Vec<f64>) -> Self {
        Self {
            times,
            next: 0,
            prev: None,
            values: Vec::new(),
        }
    }
    fn push(&mut self, row: &[f64]) {
        let t = row[TIME];
        let mut s = [0.0; 6];
        s.copy_from_slice(&row[STRESS..STRESS + 6]);
        let span = (self.times[self.times.len() - 1] - self.times[0])
            .abs()
            .max(1e-300);
        while self.next < self.times.len() && self.times[self.next] <= t + 1e-12 * span {
            let ts = self.times[self.next];
            let v = match self.prev {
                Some((tp, sp)) if t > tp => {
                    let u = ((ts - tp) / (t - tp)).clamp(0.0, 1.0);
                    std::array::from_fn(|i| sp[i] + u * (s[i] - sp[i]))
                }
                _ => s,
            };
            self.values.push(v);
            self.next += 1;
        }
        self.prev = Some((t, s));
    }
}

/// Runs `prep` along `path` and samples its stress path.
fn sampled(
    prep: &PreparedPoint,
    path: &voidlab_sim::driver::LoadingPath,
    coarse: &voidlab_sim::driver::LoadingPath,
) -> Result<(point::PointResults, Vec<[f64; 6]>), AppError> {
    let mut sampler = Sampler::on(coarse);
    let mut sink = |r: &[f64]| sampler.push(r);
    let pr = point::simulate_with(
        prep,
        path,
        None,
        false,
        &RunOptions::default(),
        Some(&mut sink),
    )?;
    Ok((pr, sampler.values))
}

/// max over the common samples and components of |a − b| / max |b|.
fn path_error(a: &[[f64; 6]], b: &[[f64; 6]]) -> f64 {
    let scale = b
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (x - y).abs()))
        .fold(0.0f64, f64::max)
        / scale
}

/// The name of a point method.
fn point_method_name(update: PorosityUpdate, substeps: Option<f64>) -> String {
    let u = match update {
        PorosityUpdate::Exponential => "exponential",
        PorosityUpdate::BackwardEuler => "backward Euler",
    };
    match substeps {
        Some(g) => format!("{u}, substepped (f growth ≤ {g})"),
        None => u.to_string(),
    }
}

/// The methods a point case offers: (name, the case prepared with it, is the case's own).
pub fn point_methods(prep: &PreparedPoint) -> Vec<(String, PreparedPoint, bool)> {
    let BulkModel::Gtn(p) = &prep.spec.bulk else {
        return vec![("the case's own".into(), prep.clone(), true)];
    };
    if p.porosity <= 0.0 && p.nucleation.is_none() {
        return vec![("the case's own (no porosity)".into(), prep.clone(), true)];
    }
    let bound = prep.spec.substepping.unwrap_or(1.05);
    let mut out = Vec::new();
    for update in [PorosityUpdate::Exponential, PorosityUpdate::BackwardEuler] {
        for sub in [None, Some(bound)] {
            let mut q = prep.clone();
            if let BulkModel::Gtn(g) = &mut q.spec.bulk {
                g.porosity_update = update;
            }
            q.spec.substepping = sub;
            let own = update == p.porosity_update && sub == prep.spec.substepping;
            out.push((point_method_name(update, sub), q, own));
        }
    }
    // the case's own method first
    out.sort_by_key(|m| !m.2);
    out
}

/// The nested ladder: the case's steps / 8 (rounded per segment), times 2^k, k = 0 … 6; and
/// its reference, 16 × the finest rung.
fn ladder(
    path: &voidlab_sim::driver::LoadingPath,
) -> (
    Vec<voidlab_sim::driver::LoadingPath>,
    voidlab_sim::driver::LoadingPath,
) {
    let coarse = path.scaled_steps(0.125);
    let times = |k: u32| {
        let mut p = coarse.clone();
        for s in &mut p.steps {
            *s <<= k;
        }
        p
    };
    ((0..=6).map(times).collect(), times(10))
}

/// The point study: every method on the step ladder, against the converged reference.
pub fn point_study(prep: &PreparedPoint) -> Result<CostStudy, AppError> {
    let methods = point_methods(prep);
    let (paths, ref_path) = ladder(&prep.path);
    let coarse = &paths[0];
    let own = &methods[0].1;
    let (ref_run, reference) = sampled(own, &ref_path, coarse)?;
    if let Some(why) = incomplete(&ref_run) {
        return Err(AppError::Case(CaseError::file(
            &prep.file,
            format!("the reference run (16 × the finest rung) did not finish: {why}"),
        )));
    }
    let options = RunOptions::default();
    let mut studies = Vec::new();
    for (name, m, is_own) in &methods {
        let mut rungs = Vec::new();
        for path in &paths {
            let (wall, pr) = time_median(|| point::simulate(m, path, &options))?;
            let failure = incomplete(&pr);
            let error = if failure.is_some() {
                f64::NAN
            } else {
                let (_, s) = sampled(m, path, coarse)?;
                path_error(&s, &reference)
            };
            rungs.push(Rung {
                resolution: path.total_steps() as f64,
                wall_seconds: wall,
                error,
                check_error: pr.outcomes.first().map_or(f64::NAN, |o| o.error),
                failure,
            });
        }
        studies.push(MethodStudy {
            method: name.clone(),
            own: *is_own,
            rungs,
            order: None,
        });
    }
    // the reference's own error (Richardson with the own method's order, fitted first
    // above round-off)
    let own_pts: Vec<(f64, f64)> = studies[0]
        .rungs
        .iter()
        .filter(|r| r.failure.is_none())
        .map(|r| (r.resolution, r.error))
        .collect();
    let p = observed_order(&own_pts).filter(|p| *p > 0.2);
    let reference_error = match (p, studies[0].rungs.last()) {
        (Some(p), Some(r)) if r.failure.is_none() => Some(r.error / (16f64.powf(p) - 1.0)),
        _ => None,
    };
    let floor = reference_error.map_or(1e-12, |e| (10.0 * e).max(1e-12));
    for s in &mut studies {
        let pts: Vec<(f64, f64)> = s
            .rungs
            .iter()
            .filter(|r| r.failure.is_none())
            .map(|r| (r.resolution, r.error))
            .collect();
        s.order = observed_order_above(&pts, floor);
    }
    Ok(CostStudy {
        resolution_name: "steps",
        methods: studies,
        reference: format!(
            "the stress path of {} at {} steps",
            methods[0].0,
            ref_path.total_steps()
        ),
        reference_error,
        relative: true,
    })
}

/// The value at time `t` of a free-surface record (the first sample at or after `t`).
fn record_at(rec: &[(f64, f64)], t: f64) -> f64 {
    let i = rec
        .partition_point(|p| p.0 < t)
        .min(rec.len().saturating_sub(1));
    rec.get(i).map_or(f64::NAN, |p| p.1)
}

/// Mean |u − u_ref| over the reference record, over max |u_ref|.
fn record_error(rec: &[(f64, f64)], reference: &[(f64, f64)]) -> f64 {
    let peak = reference
        .iter()
        .fold(0.0f64, |a, p| a.max(p.1.abs()))
        .max(f64::MIN_POSITIVE);
    reference
        .iter()
        .map(|&(t, u)| (record_at(rec, t) - u).abs())
        .sum::<f64>()
        / (reference.len().max(1) as f64 * peak)
}

fn shape_name(s: ShapeFunction) -> &'static str {
    match s {
        ShapeFunction::Gimp => "GIMP",
        ShapeFunction::Linear => "linear shape functions",
    }
}

/// The MPM study: GIMP and linear shape functions on the cell-size ladder.
pub fn mpm_study(m: &mpm::PreparedMpm) -> Result<CostStudy, AppError> {
    let mut scene = m.scene.clone();
    if scene.cell_sizes.len() < 3 {
        let h = scene.cell_sizes[0];
        scene.cell_sizes = (0..5).map(|k| h / 2f64.powi(k)).collect();
    }
    let own_shape = scene.shape_function;
    let shapes = [
        own_shape,
        if own_shape == ShapeFunction::Gimp {
            ShapeFunction::Linear
        } else {
            ShapeFunction::Gimp
        },
    ];
    let mut results = Vec::new();
    for shape in shapes {
        let s = voidlab_sim::mpm::Scene {
            shape_function: shape,
            ..scene.clone()
        };
        results.push((shape, mpm::simulate(m, &s, None)?));
    }
    let own = &results[0].1;
    let Some(reference) = own.levels.last().map(|l| l.free_surface.clone()) else {
        return Err(AppError::Case(CaseError::file(
            &m.file,
            "no level of the cost study finished",
        )));
    };
    let mut studies = Vec::new();
    for (shape, result) in &results {
        let mut rungs: Vec<Rung> = result
            .levels
            .iter()
            .map(|l| Rung {
                resolution: l.cell_size,
                wall_seconds: l.wall_seconds,
                error: record_error(&l.free_surface, &reference),
                check_error: f64::NAN,
                failure: None,
            })
            .collect();
        if let Some(e) = &result.incomplete {
            for (k, &h) in scene.cell_sizes.iter().enumerate().skip(rungs.len()) {
                rungs.push(Rung {
                    resolution: h,
                    wall_seconds: f64::NAN,
                    error: f64::NAN,
                    check_error: f64::NAN,
                    failure: Some(if k == result.levels.len() {
                        e.to_string()
                    } else {
                        "not run: a coarser level failed".into()
                    }),
                });
            }
        }
        studies.push(MethodStudy {
            method: shape_name(*shape).to_string(),
            own: *shape == own_shape,
            rungs,
            order: None,
        });
    }
    // the reference's own error: Richardson from the own method's two finest levels
    let lv = &own.levels;
    let reference_error = if lv.len() >= 3 {
        let n = lv.len();
        let d1 = record_error(&lv[n - 2].free_surface, &lv[n - 1].free_surface);
        let d0 = record_error(&lv[n - 3].free_surface, &lv[n - 1].free_surface);
        let r = lv[n - 2].cell_size / lv[n - 1].cell_size;
        let p = if d1 > 0.0 && d0 > d1 {
            ((d0 / d1).ln() / r.ln()).max(0.5)
        } else {
            1.0
        };
        Some(d1 / (r.powf(p) - 1.0))
    } else {
        None
    };
    let floor = reference_error.map_or(1e-12, |e| (10.0 * e).max(1e-12));
    for s in &mut studies {
        let pts: Vec<(f64, f64)> = s
            .rungs
            .iter()
            .filter(|r| r.failure.is_none())
            .map(|r| (1.0 / r.resolution, r.error))
            .collect();
        s.order = observed_order_above(&pts, floor);
    }
    Ok(CostStudy {
        resolution_name: "cell_size",
        methods: studies,
        reference: format!(
            "the free-surface velocity of {} at h = {} m",
            shape_name(own_shape),
            own.levels.last().map_or(f64::NAN, |l| l.cell_size)
        ),
        reference_error,
        relative: true,
    })
}

/// Errors below this are drawn at it on the log axis (0 has no logarithm).
pub const ERROR_FLOOR: f64 = 1e-16;

/// The work–precision diagram: every method's error against its wall time, both
/// logarithmic, in the style of DifferentialEquations.jl's work–precision diagrams. A rung
/// whose error is zero (exact to round-off) is drawn at [`ERROR_FLOOR`] with its own legend
/// entry, not dropped; the reference's estimated own error is a dashed line.
pub fn cost_plot(study: &CostStudy, title: &str) -> LinePlot {
    let mut series = Vec::new();
    let mut zero = Vec::new();
    for m in &study.methods {
        let finished = || m.rungs.iter().filter(|r| r.failure.is_none());
        let pts: Vec<(f64, f64)> = finished()
            .filter(|r| r.error > 0.0)
            .map(|r| (r.wall_seconds, r.error))
            .collect();
        zero.extend(
            finished()
                .filter(|r| r.error == 0.0)
                .map(|r| (r.wall_seconds, ERROR_FLOOR)),
        );
        let order = m
            .order
            .map(|p| format!(", order {p:.2}"))
            .unwrap_or_default();
        series.push(Series::line_points(format!("{}{order}", m.method), pts));
    }
    if !zero.is_empty() {
        series.push(Series::points(
            "error 0 (exact to round-off), drawn at 10⁻¹⁶",
            zero,
        ));
    }
    if let Some(e) = study.reference_error.filter(|e| *e > 0.0) {
        let (lo, hi) = study
            .all_rungs()
            .filter(|(_, r)| r.wall_seconds > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(a, b), (_, r)| {
                (a.min(r.wall_seconds), b.max(r.wall_seconds))
            });
        if lo < hi {
            series.push(
                Series::line(
                    "reference's own error (Richardson estimate)",
                    vec![(lo, e), (hi, e)],
                )
                .reference()
                .with_dash(Dash::Dotted),
            );
        }
    }
    LinePlot {
        title: format!("{title}: work–precision"),
        x_label: "wall time per run (s)".into(),
        y_label: "relative error of the path".into(),
        series,
        log_x: true,
        log_y: true,
        note: Some(format!("error vs {}", study.reference)),
        ..Default::default()
    }
}

/// Writes `cost.csv`, `cost.json`, `cost.png` and `cost.svg`.
pub fn write_study(study: &CostStudy, title: &str, out: &Path) -> Result<(), AppError> {
    let mut csv = format!(
        "{},wall_seconds,error,status,method,check_error\n",
        study.resolution_name
    );
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v:e}")
        } else {
            String::new()
        }
    };
    for (m, r) in study.all_rungs() {
        let name = if m.method.contains(',') {
            format!("\"{}\"", m.method)
        } else {
            m.method.clone()
        };
        csv.push_str(&format!(
            "{},{},{},{},{},{}\n",
            num(r.resolution),
            num(r.wall_seconds),
            num(r.error),
            r.status(),
            name,
            num(r.check_error)
        ));
    }
    report::atomic_write(&out.join("cost.csv"), csv.as_bytes())?;
    write_line_plot(&out.join("cost"), &cost_plot(study, title))?;
    let rung_json = |r: &Rung| {
        json!({
            study.resolution_name: r.resolution,
            "wall_seconds": json_number(r.wall_seconds),
            "error": json_number(r.error),
            "check_error": json_number(r.check_error),
            "status": r.status(),
            "reason": r.failure,
        })
    };
    let own = study.own();
    let methods: Vec<Value> = study
        .methods
        .iter()
        .map(|m| {
            json!({
                "method": m.method,
                "own": m.own,
                "order": m.order.map(json_number),
                "cost_at_error": TARGET_ERRORS.iter().map(|e| json!({
                    "error": e,
                    "wall_seconds": m.cost_at(*e).map(json_number),
                })).collect::<Vec<_>>(),
                "rungs": m.rungs.iter().map(rung_json).collect::<Vec<_>>(),
            })
        })
        .collect();
    report::write_json(
        &out.join("cost.json"),
        &json!({
            "resolution": study.resolution_name,
            "reference": study.reference,
            "reference_error": study.reference_error.map(json_number),
            "order": own.order.map(json_number),
            "rungs": own.rungs.iter().map(rung_json).collect::<Vec<_>>(),
            "methods": methods,
        }),
    )?;
    Ok(())
}

/// The default output folder of a cost study: `out/<file stem>-cost/` (beside, not inside,
/// the folder `voidlab run` replaces).
pub fn default_out_dir(file: &Path) -> std::path::PathBuf {
    Path::new("out").join(format!(
        "{}-cost",
        file.file_stem().unwrap_or_default().to_string_lossy()
    ))
}

/// Runs `voidlab cost` on one case, writing into a staging folder swapped in for `out`.
/// Exit code 0 if every rung finished, 2 if one did not (the others are kept and plotted).
pub fn run(file: &Path, out: &Path) -> Result<(CostStudy, i32), AppError> {
    let prepared = super::prepare(file)?;
    let staged = report::StagedDir::create(out)?;
    let (study, title) = match &prepared {
        super::Prepared::Point(prep) => (point_study(prep)?, prep.case.title.clone()),
        super::Prepared::Mpm(m) => (mpm_study(m)?, m.case.title.clone()),
        super::Prepared::Map(_) => {
            return Err(AppError::Case(CaseError::key(
                file,
                "kind",
                "`voidlab cost` supports kind = \"point\" and \"mpm\"; this case is \"map\"",
            )))
        }
    };
    write_study(&study, &title, staged.path())?;
    staged.commit()?;
    let code = if study.all_rungs().any(|(_, r)| r.failure.is_some()) {
        EXIT_BAD_INPUT
    } else {
        EXIT_PASS
    };
    Ok((study, code))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observed_order_works() {
        let pts: Vec<(f64, f64)> = [10.0, 20.0, 40.0, 80.0]
            .iter()
            .map(|n: &f64| (*n, 3.0 / (n * n)))
            .collect();
        assert!((observed_order(&pts).unwrap() - 2.0).abs() < 1e-12);
        // rungs at the reference's own error are left out of the fit
        let mut pts = pts;
        pts.push((160.0, 1e-9));
        assert!((observed_order_above(&pts, 1e-8).unwrap() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn observed_order_handles_errors() {
        assert!(observed_order(&[(10.0, 1e-3)]).is_none());
        assert!(observed_order(&[(10.0, 0.0), (20.0, 0.0)]).is_none());
    }

    #[test]
    fn cost_at_interpolates() {
        let rung = |w: f64, e: f64| Rung {
            resolution: 1.0,
            wall_seconds: w,
            error: e,
            check_error: f64::NAN,
            failure: None,
        };
        let m = MethodStudy {
            method: "m".into(),
            own: true,
            rungs: vec![rung(1e-3, 1e-2), rung(1e-2, 1e-4)],
            order: Some(2.0),
        };
        let w = m.cost_at(1e-3).unwrap();
        assert!((w - 10f64.powf(-2.5)).abs() < 1e-12, "{w}");
        assert!(m.cost_at(1e-6).is_none());
    }

    #[test]
    fn sampler_interpolates_in_time() {
        let mut s = Sampler::at(
            (0..SAMPLES)
                .map(|j| j as f64 / (SAMPLES - 1) as f64)
                .collect(),
        );
        let row = |t: f64| {
            let mut r = vec![0.0; 13];
            r[0] = t;
            r[7] = 2.0 * t;
            r
        };
        for k in 0..=7 {
            s.push(&row(k as f64 / 7.0));
        }
        assert_eq!(s.values.len(), SAMPLES);
        for (j, v) in s.values.iter().enumerate() {
            let t = j as f64 / (SAMPLES - 1) as f64;
            assert!((v[0] - 2.0 * t).abs() < 1e-12);
        }
    }
}
