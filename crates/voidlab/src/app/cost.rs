//! `voidlab cost`: work–precision studies.
//!
//! ```text
//! point runs: steps N_k = N · r^k on a geometric ladder (every segment scaled alike)
//! error_k  = the case's check error (its closed form or reference CSV), or, without checks,
//!            max_i |s_i(N_k) − s_i(N_finest)| / max_i |s_i(N_finest)| on the final stress
//! order p  = −slope of the least-squares line through (log N_k, log error_k)
//! ```
//! Wall time is the median of repeated runs of each rung (at least 3, and at least ~20 ms in
//! total), so short runs are not dominated by timer noise.

use std::path::Path;
use std::time::Instant;

use serde_json::json;

use super::mpm;
use super::point::{self, PreparedPoint};
use super::{AppError, RunOptions, RunStatus, EXIT_BAD_INPUT, EXIT_PASS};
use crate::case::CaseError;
use crate::case::Check;
use crate::checks::Row;
use crate::report::plot::{write_line_plot, LinePlot, Series};
use crate::report::{self, json_number};

/// One rung of the ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct Rung {
    /// Steps (point) or cell size (mpm).
    pub resolution: f64,
    /// Median wall time of one run (s).
    pub wall_seconds: f64,
    /// Error against the reference (NaN for a rung that did not finish).
    pub error: f64,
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

/// A finished study.
#[derive(Debug, Clone)]
pub struct CostStudy {
    /// `steps` or `cell_size`.
    pub resolution_name: &'static str,
    /// The rungs, coarse to fine.
    pub rungs: Vec<Rung>,
    /// Observed convergence order (w.r.t. steps, or 1/cell size).
    pub order: Option<f64>,
    /// What the error is measured against.
    pub reference: String,
}

/// Least-squares slope of log(error) against log(resolution), over finite positive errors
/// above the round-off floor (1e-12; the errors are relative or in SI units).
pub fn observed_order(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(n, e)| *n > 0.0 && e.is_finite() && *e > 1e-12)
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

fn final_stress(pr: &point::PointResults) -> Vec<f64> {
    ["s11", "s22", "s33", "s23", "s13", "s12"]
        .iter()
        .map(|c| pr.last.get(*c).copied().unwrap_or(f64::NAN))
        .collect()
}

/// Why a point run did not finish, if it did not.
fn incomplete(pr: &point::PointResults) -> Option<String> {
    match &pr.status {
        RunStatus::Incomplete { reason, .. } => Some(reason.clone()),
        _ => None,
    }
}

/// The step ladder of a point case: factors 2^k, k = −3 … 3 of the case's own steps.
/// A rung that does not finish is kept as `incomplete`; the others are still measured.
pub fn point_study(prep: &PreparedPoint) -> Result<CostStudy, AppError> {
    let factors: Vec<f64> = (-3..=3).map(|k| 2f64.powi(k)).collect();
    let options = RunOptions::default();
    let mut runs = Vec::new();
    for f in &factors {
        let path = prep.path.scaled_steps(*f);
        let (wall, pr) = time_median(|| point::simulate(prep, &path, &options))?;
        runs.push((path.total_steps() as f64, wall, pr));
    }
    let rung = |n: f64, w: f64, pr: &point::PointResults, error: f64| Rung {
        resolution: n,
        wall_seconds: w,
        error: if incomplete(pr).is_some() {
            f64::NAN
        } else {
            error
        },
        failure: incomplete(pr),
    };
    let (rungs, reference) = if let Some(check) = prep.checks.first() {
        let rungs = runs
            .iter()
            .map(|(n, w, pr)| rung(*n, *w, pr, pr.outcomes[0].error))
            .collect();
        (rungs, format!("check \"{}\"", check.name))
    } else {
        // against the finest rung that finished
        let Some(finest) = runs.iter().rev().find(|r| incomplete(&r.2).is_none()) else {
            let rungs = runs
                .iter()
                .map(|(n, w, pr)| rung(*n, *w, pr, f64::NAN))
                .collect();
            return Ok(CostStudy {
                resolution_name: "steps",
                rungs,
                order: None,
                reference: "no rung finished".into(),
            });
        };
        let finest = final_stress(&finest.2);
        let scale = finest
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        let rungs = runs
            .iter()
            .map(|(n, w, pr)| {
                let e = final_stress(pr)
                    .iter()
                    .zip(&finest)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                    / scale;
                rung(*n, *w, pr, e)
            })
            .collect();
        (rungs, "the finest finished run (final stress)".to_string())
    };
    let mut study = CostStudy {
        resolution_name: "steps",
        rungs,
        order: None,
        reference,
    };
    // Against the finest run the last rung has zero error by construction; exclude it.
    let usable: Vec<(f64, f64)> = study
        .rungs
        .iter()
        .filter(|r| r.failure.is_none() && r.error > 0.0)
        .map(|r| (r.resolution, r.error))
        .collect();
    study.order = observed_order(&usable);
    Ok(study)
}

/// The MPM ladder: the case's own cell sizes when it lists at least three, else h·2^−k,
/// k = 0 … 4. Error: the case's first two-sided check on a level field (its error per level), or else
/// the L1 distance of the free-surface record from the finest level's, relative to its peak.
pub fn mpm_study(m: &mpm::PreparedMpm) -> Result<CostStudy, AppError> {
    let mut scene = m.scene.clone();
    if scene.cell_sizes.len() < 3 {
        let h = scene.cell_sizes[0];
        scene.cell_sizes = (0..5).map(|k| h / 2f64.powi(k)).collect();
    }
    let result = mpm::simulate(m, &scene, None)?;
    let levels = mpm::level_summaries(m, &result);
    // Only a two-sided check against a true reference measures an error; bounds do not.
    let level_check = m.checks.iter().find(|c| {
        c.compare == crate::case::Compare::Equal && c.kind == crate::case::QuantityKind::LevelField
    });
    let (errors, reference): (Vec<f64>, String) = match level_check {
        Some(c) => {
            let one = Check {
                level: None,
                ..c.clone()
            };
            let pm = mpm::PreparedMpm {
                checks: vec![one],
                ..m.clone()
            };
            let errs = levels
                .iter()
                .map(|l| mpm::evaluate_checks(&pm, std::slice::from_ref(l), &Row::new())[0].error)
                .collect();
            (errs, format!("check \"{}\"", c.name))
        }
        None if result.levels.is_empty() => (Vec::new(), "no level finished".into()),
        None => {
            let finest = &result.levels.last().expect("levels").free_surface;
            let peak = finest
                .iter()
                .fold(0.0f64, |a, p| a.max(p.1.abs()))
                .max(f64::MIN_POSITIVE);
            let at = |rec: &[(f64, f64)], t: f64| {
                let i = rec.partition_point(|p| p.0 < t).min(rec.len() - 1);
                rec[i].1
            };
            let errs = result
                .levels
                .iter()
                .map(|l| {
                    finest
                        .iter()
                        .map(|&(t, u)| (at(&l.free_surface, t) - u).abs())
                        .sum::<f64>()
                        / (finest.len() as f64 * peak)
                })
                .collect();
            (
                errs,
                "the finest level (free-surface velocity, mean |Δu|/u_max)".to_string(),
            )
        }
    };
    let mut rungs: Vec<Rung> = result
        .levels
        .iter()
        .zip(errors)
        .map(|(l, e)| Rung {
            resolution: l.cell_size,
            wall_seconds: l.wall_seconds,
            error: e,
            failure: None,
        })
        .collect();
    // The level that failed, and the finer ones that were not run, are kept as incomplete.
    if let Some(e) = &result.incomplete {
        for (k, &h) in scene.cell_sizes.iter().enumerate().skip(rungs.len()) {
            rungs.push(Rung {
                resolution: h,
                wall_seconds: f64::NAN,
                error: f64::NAN,
                failure: Some(if k == result.levels.len() {
                    e.to_string()
                } else {
                    "not run: a coarser level failed".into()
                }),
            });
        }
    }
    // Order in 1/h: error ∝ h^p.
    let usable: Vec<(f64, f64)> = rungs
        .iter()
        .filter(|r| r.failure.is_none() && r.error > 0.0)
        .map(|r| (1.0 / r.resolution, r.error))
        .collect();
    Ok(CostStudy {
        resolution_name: "cell_size",
        order: observed_order(&usable),
        rungs,
        reference,
    })
}

/// Writes `cost.csv`, `cost.json`, `cost.png` and `cost.svg`.
pub fn write_study(study: &CostStudy, title: &str, out: &Path) -> Result<(), AppError> {
    let mut csv = format!("{},wall_seconds,error,status\n", study.resolution_name);
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v:e}")
        } else {
            String::new()
        }
    };
    for r in &study.rungs {
        csv.push_str(&format!(
            "{},{},{},{}\n",
            num(r.resolution),
            num(r.wall_seconds),
            num(r.error),
            r.status()
        ));
    }
    report::atomic_write(&out.join("cost.csv"), csv.as_bytes())?;
    let pts: Vec<(f64, f64)> = study
        .rungs
        .iter()
        .filter(|r| r.failure.is_none())
        .map(|r| (r.wall_seconds, r.error))
        .collect();
    let order = study
        .order
        .map(|p| format!(", observed order {p:.2}"))
        .unwrap_or_default();
    write_line_plot(
        &out.join("cost"),
        &LinePlot {
            title: format!("{title}: work–precision{order}"),
            x_label: "wall time per run (s)".into(),
            y_label: format!("error vs {}", study.reference),
            series: vec![Series::line_points(study.resolution_name, pts)],
            log_x: true,
            log_y: true,
        },
    )?;
    report::write_json(
        &out.join("cost.json"),
        &json!({
            "resolution": study.resolution_name,
            "reference": study.reference,
            "order": study.order.map(json_number),
            "rungs": study.rungs.iter().map(|r| json!({
                study.resolution_name: r.resolution,
                "wall_seconds": json_number(r.wall_seconds),
                "error": json_number(r.error),
                "status": r.status(),
                "reason": r.failure,
            })).collect::<Vec<_>>(),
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
    let code = if study.rungs.iter().any(|r| r.failure.is_some()) {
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
    }

    #[test]
    fn observed_order_handles_errors() {
        assert!(observed_order(&[(10.0, 1e-3)]).is_none());
        assert!(observed_order(&[(10.0, 0.0), (20.0, 0.0)]).is_none());
    }
}
