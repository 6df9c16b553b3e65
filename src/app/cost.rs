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
use super::{AppError, EXIT_PASS};
use crate::case::Check;
use crate::case::{self, CaseError, Kind};
use crate::checks::Row;
use crate::report::plot::{write_line_plot, LinePlot, Series};
use crate::report::{self, json_number, Table};

/// One rung of the ladder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rung {
    /// Steps (point) or cell size (mpm).
    pub resolution: f64,
    /// Median wall time of one run (s).
    pub wall_seconds: f64,
    /// Error against the reference.
    pub error: f64,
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
    let h = &pr.results.history;
    ["s11", "s22", "s33", "s23", "s13", "s12"]
        .iter()
        .map(|c| {
            h.column(c)
                .and_then(|v| v.last().copied())
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// The step ladder of a point case: factors 2^k, k = −3 … 3 of the case's own steps.
pub fn point_study(prep: &PreparedPoint) -> Result<CostStudy, AppError> {
    let factors: Vec<f64> = (-3..=3).map(|k| 2f64.powi(k)).collect();
    let mut runs = Vec::new();
    for f in &factors {
        let path = prep.path.scaled_steps(*f);
        let (wall, pr) = time_median(|| point::simulate(prep, &path))?;
        runs.push((path.total_steps() as f64, wall, pr));
    }
    let (rungs, reference) = if let Some(check) = prep.checks.first() {
        let rungs = runs
            .iter()
            .map(|(n, w, pr)| {
                let o = point::evaluate_checks(prep, &pr.results);
                Rung {
                    resolution: *n,
                    wall_seconds: *w,
                    error: o[0].error,
                }
            })
            .collect();
        (rungs, format!("check \"{}\"", check.name))
    } else {
        let finest = final_stress(&runs.last().expect("ladder").2);
        let scale = finest
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        let rungs = runs
            .iter()
            .map(|(n, w, pr)| {
                let s = final_stress(pr);
                let e = s
                    .iter()
                    .zip(&finest)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                    / scale;
                Rung {
                    resolution: *n,
                    wall_seconds: *w,
                    error: e,
                }
            })
            .collect();
        (rungs, "the finest run (final stress)".to_string())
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
        .filter(|r| r.error > 0.0)
        .map(|r| (r.resolution, r.error))
        .collect();
    study.order = observed_order(&usable);
    Ok(study)
}

/// The MPM ladder: the case's own cell sizes when it lists at least three, else h·2^−k,
/// k = 0 … 4. Error: the case's first two-sided check on a level field (its error per level), or else
/// the L1 distance of the free-surface record from the finest level's, relative to its peak.
pub fn mpm_study(m: &mpm::PreparedMpm) -> Result<CostStudy, AppError> {
    let mut scene = m.case.scene.clone();
    if scene.cell_sizes.len() < 3 {
        let h = scene.cell_sizes[0];
        scene.cell_sizes = (0..5).map(|k| h / 2f64.powi(k)).collect();
    }
    let result = mpm::simulate(m, &scene)?;
    let rows = mpm::level_rows(&result);
    // Only a two-sided check against a true reference measures an error; bounds do not.
    let level_check = m.checks.iter().find(|c| {
        c.compare == crate::case::Compare::Equal
            && rows.first().is_some_and(|r| r.contains_key(&c.quantity))
    });
    let (errors, reference): (Vec<f64>, String) = match level_check {
        Some(c) => {
            let one = Check {
                level: None,
                ..c.clone()
            };
            let errs = rows
                .iter()
                .map(|r| {
                    let pm = mpm::PreparedMpm {
                        checks: vec![one.clone()],
                        ..m.clone()
                    };
                    mpm::evaluate_checks(&pm, std::slice::from_ref(r), &Row::new())[0].error
                })
                .collect();
            (errs, format!("check \"{}\"", c.name))
        }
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
    let rungs: Vec<Rung> = result
        .levels
        .iter()
        .zip(errors)
        .map(|(l, e)| Rung {
            resolution: l.cell_size,
            wall_seconds: l.wall_seconds,
            error: e,
        })
        .collect();
    // Order in 1/h: error ∝ h^p.
    let usable: Vec<(f64, f64)> = rungs
        .iter()
        .filter(|r| r.error > 0.0)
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
    let mut t = Table::new(&[study.resolution_name, "wall_seconds", "error"]);
    for r in &study.rungs {
        t.push(vec![r.resolution, r.wall_seconds, r.error]);
    }
    t.write_csv(&out.join("cost.csv"))?;
    let pts: Vec<(f64, f64)> = study
        .rungs
        .iter()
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
            "rungs": study.rungs.iter().map(|r| json!({study.resolution_name: r.resolution, "wall_seconds": r.wall_seconds, "error": json_number(r.error)})).collect::<Vec<_>>(),
        }),
    )?;
    Ok(())
}

/// Runs `voidlab cost` on one case.
pub fn run(file: &Path, out: &Path) -> Result<(CostStudy, i32), AppError> {
    let text = case::read_text(file)?;
    let (study, title) = match case::kind_of(file, &text)? {
        Kind::Point => {
            let prep = point::prepare(file, &text)?;
            (point_study(&prep)?, prep.case.title.clone())
        }
        Kind::Mpm => {
            let m = mpm::prepare(file, &text)?;
            (mpm_study(&m)?, m.case.title.clone())
        }
        k => {
            return Err(AppError::Case(CaseError::key(
                file,
                "kind",
                format!(
                    "`voidlab cost` supports kind = \"point\" and \"mpm\"; this case is \"{}\"",
                    k.name()
                ),
            )))
        }
    };
    write_study(&study, &title, out)?;
    Ok((study, EXIT_PASS))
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
