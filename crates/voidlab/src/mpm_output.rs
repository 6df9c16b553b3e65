//! Output files of an MPM study (interface.md "MPM runs"), all written atomically through
//! [`crate::report`]:
//! - `free_surface_velocity.csv`: `cell_size,time,velocity` (SI), all levels stacked; a
//!   velocity sweep adds a fourth column `impact_velocity`;
//! - `free_surface_velocity.png/.svg`: every level overlaid (the seed's Figure 1), t in µs,
//!   each level's pullback minimum (the spall minimum of mpm::signal) marked by a point of
//!   the series "spall minima";
//! - `profiles.csv`: final-state `impact_velocity,cell_size,body,x,stress,porosity,
//!   matrix_plastic_strain,failed,decohesion_dissipation,plastic_dissipation` per particle
//!   (the last two in J/m²: the particle's shares of D_dec and D_pl; D_dec > 0 marks a started
//!   crack);
//! - `porosity_profile.png/.svg` and `stress_profile.png/.svg`: final profiles along x (mm);
//! - `dissipation_per_area.png/.svg`: D_pl, D_band, D_dec and D_pl + D_dec (kJ/m²) against
//!   the cell size (mm, logarithmic), or against the impact velocity in a sweep: how the
//!   dissipation shrinks with h without decohesion, and whether it settles with it.
//!
//! The `levels` array for `summary.json` is returned, not written: the caller adds it to the
//! common summary fields.

use std::path::Path;

use serde_json::Value;

use crate::app::levels::LevelSummary;
use crate::report::plot::{identically_zero, write_line_plot, LinePlot, Series};
use crate::report::{ReportError, Table};
use voidlab_sim::mpm::study::{LevelResult, StudyResult};

fn is_sweep(result: &StudyResult) -> bool {
    result.scene.velocities().len() > 1
}

fn label(result: &StudyResult, level: &LevelResult) -> String {
    let h = format!("h = {} mm", level.cell_size * 1e3);
    if is_sweep(result) {
        format!("v = {} m/s, {h}", level.impact_velocity)
    } else {
        h
    }
}

/// Writes every MPM output into `dir` and returns the `levels` array for `summary.json`.
pub fn write_outputs(
    dir: &Path,
    result: &StudyResult,
    levels: &[LevelSummary],
) -> Result<Value, ReportError> {
    let sweep = is_sweep(result);
    let mut columns = vec!["cell_size", "time", "velocity"];
    if sweep {
        columns.push("impact_velocity");
    }
    let mut fs = Table::new(&columns);
    for l in &result.levels {
        for &(t, u) in &l.free_surface {
            let mut row = vec![l.cell_size, t, u];
            if sweep {
                row.push(l.impact_velocity);
            }
            fs.push(row);
        }
    }
    fs.write_csv(&dir.join("free_surface_velocity.csv"))?;
    write_line_plot(
        &dir.join("free_surface_velocity"),
        &LinePlot {
            title: "Free-surface velocity".into(),
            x_label: "time (µs)".into(),
            y_label: "free-surface velocity (m/s)".into(),
            series: free_surface_series(result),
            ..Default::default()
        },
    )?;
    let mut prof = Table::new(&[
        "impact_velocity",
        "cell_size",
        "body",
        "x",
        "stress",
        "porosity",
        "matrix_plastic_strain",
        "failed",
        "decohesion_dissipation",
        "plastic_dissipation",
    ]);
    for l in &result.levels {
        let p = &l.profile;
        for i in 0..p.position.len() {
            prof.push(vec![
                l.impact_velocity,
                l.cell_size,
                p.body[i] as f64,
                p.position[i],
                p.stress[i],
                p.porosity[i],
                p.matrix_plastic_strain[i],
                if p.failed[i] { 1.0 } else { 0.0 },
                p.decohesion_dissipation[i],
                p.plastic_dissipation[i],
            ]);
        }
    }
    prof.write_csv(&dir.join("profiles.csv"))?;
    let profile_plot =
        |stem: &str, title: &str, y_label: &str, value: &dyn Fn(&LevelResult, usize) -> f64| {
            write_line_plot(
                &dir.join(stem),
                &LinePlot {
                    title: title.into(),
                    x_label: "x (mm)".into(),
                    y_label: y_label.into(),
                    series: result
                        .levels
                        .iter()
                        .map(|l| {
                            Series::line(
                                label(result, l),
                                (0..l.profile.position.len())
                                    .map(|i| (l.profile.position[i] * 1e3, value(l, i)))
                                    .collect(),
                            )
                        })
                        .collect(),
                    ..Default::default()
                },
            )
        };
    // a quantity that is zero everywhere (an elastic target's porosity) gets no plot
    let porous = result
        .levels
        .iter()
        .any(|l| !identically_zero(&l.profile.porosity));
    if porous {
        profile_plot(
            "porosity_profile",
            &format!("Porosity at t = {} µs", result.scene.end_time * 1e6),
            "porosity f",
            &|l, i| l.profile.porosity[i],
        )?;
    }
    profile_plot(
        "stress_profile",
        &format!("Axial stress at t = {} µs", result.scene.end_time * 1e6),
        "σ11 (MPa)",
        &|l, i| l.profile.stress[i] * 1e-6,
    )?;
    let dissipation = dissipation_plot(result);
    if dissipation
        .series
        .iter()
        .any(|s| s.points.iter().any(|p| p.1 != 0.0))
    {
        write_line_plot(&dir.join("dissipation_per_area"), &dissipation)?;
    }
    Ok(Value::Array(
        levels.iter().map(LevelSummary::to_json).collect(),
    ))
}

/// The free-surface velocity of every level (t in µs), and the levels' pullback minima as
/// one point series, `spall minima`, when any level has one.
pub fn free_surface_series(result: &StudyResult) -> Vec<Series> {
    let mut series: Vec<Series> = result
        .levels
        .iter()
        .map(|l| {
            Series::line(
                label(result, l),
                l.free_surface.iter().map(|&(t, u)| (t * 1e6, u)).collect(),
            )
        })
        .collect();
    let minima: Vec<(f64, f64)> = result
        .levels
        .iter()
        .filter_map(|l| {
            let s = &l.signal;
            s.time_of_pullback.zip(s.pullback_velocity)
        })
        .map(|(t, u)| (t * 1e6, u))
        .collect();
    if !minima.is_empty() {
        series.push(Series::points("spall minima", minima));
    }
    series
}

/// Legend names of the dissipation terms: D_pl + D_dec, D_pl, D_band (particles with
/// f > 2 f_0) and D_dec.
const TOTAL: &str = "plastic + decohesion";
const PLASTIC: &str = "plastic";
const BAND: &str = "plastic, in the band (f > 2 f₀)";

/// A scalar of a level, such as one term of its energy ledger.
type LevelMeasure = fn(&LevelResult) -> f64;

/// The dissipation per area of every level, in kJ/m²: against the cell size in mm
/// (logarithmic) for a mesh study, against the impact velocity for a sweep (one set of
/// series per cell size).
///
/// ```text
/// D_pl, D_band (particles with f > 2 f_0), D_dec (if any level decoheres), D_pl + D_dec
/// ```
pub fn dissipation_plot(result: &StudyResult) -> LinePlot {
    let sweep = is_sweep(result);
    let terms: [(&str, LevelMeasure); 4] = [
        (TOTAL, |l| l.ledger.plastic + l.ledger.decohesion),
        (PLASTIC, |l| l.ledger.plastic),
        (BAND, |l| l.localized_plastic_dissipation),
        ("decohesion", |l| l.ledger.decohesion),
    ];
    let decoheres = result.levels.iter().any(|l| l.ledger.decohesion > 0.0);
    // A mesh study is one group; a sweep has one group (series set) per cell size.
    let mut groups: Vec<Vec<&LevelResult>> = Vec::new();
    for l in &result.levels {
        match groups
            .iter_mut()
            .find(|g| !sweep || g[0].cell_size == l.cell_size)
        {
            Some(g) => g.push(l),
            None => groups.push(vec![l]),
        }
    }
    let mut series = Vec::new();
    for members in &groups {
        for (name, value) in terms {
            if !decoheres && name != PLASTIC && name != BAND {
                continue;
            }
            let label = if sweep {
                format!("{name}, h = {} mm", members[0].cell_size * 1e3)
            } else {
                name.to_string()
            };
            let points = members
                .iter()
                .map(|l| {
                    let x = if sweep {
                        l.impact_velocity
                    } else {
                        l.cell_size * 1e3
                    };
                    (x, value(l) * 1e-3)
                })
                .collect();
            series.push(Series::line_points(label, points));
        }
    }
    LinePlot {
        title: "Dissipated energy per area".into(),
        x_label: if sweep {
            "impact velocity (m/s)".into()
        } else {
            "cell size h (mm)".into()
        },
        y_label: "dissipated energy per area (kJ/m²)".into(),
        series,
        log_x: !sweep,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use voidlab_kernels::elastic::Elastic;
    use voidlab_kernels::elasticity::IsotropicElasticity;
    use voidlab_sim::mpm::{run_study, Scene};

    fn study() -> StudyResult {
        let s = Scene::flyer_plate(0.002, 0.004, 100.0, 1e-6, 2, vec![1e-3, 5e-4], 0.5);
        run_study(&s, 7850.0, |_| {
            Ok(Elastic::new(IsotropicElasticity::new(207e9, 0.3)?))
        })
        .unwrap()
    }

    fn summaries(r: &StudyResult) -> Vec<LevelSummary> {
        r.levels
            .iter()
            .map(|l| LevelSummary::of(r, l, None))
            .collect()
    }

    #[test]
    fn write_outputs_works() {
        let r = study();
        let dir = std::env::temp_dir().join(format!("voidlab-mpm-out-{}", std::process::id()));
        let levels = write_outputs(&dir, &r, &summaries(&r)).unwrap();
        for f in [
            "free_surface_velocity.csv",
            "free_surface_velocity.png",
            "free_surface_velocity.svg",
            "profiles.csv",
            "stress_profile.svg",
        ] {
            assert!(dir.join(f).exists(), "{f}");
        }
        // an elastic study has no porosity and dissipates nothing: those plots are not drawn
        for f in ["porosity_profile.png", "dissipation_per_area.png"] {
            assert!(!dir.join(f).exists(), "{f}");
        }
        let text = std::fs::read_to_string(dir.join("free_surface_velocity.csv")).unwrap();
        assert_eq!(text.lines().next(), Some("cell_size,time,velocity"));
        let rows = r.levels.iter().map(|l| l.free_surface.len()).sum::<usize>();
        assert_eq!(text.lines().count(), rows + 1);
        let arr = levels.as_array().unwrap();
        assert_eq!(arr.len(), 2);
        for key in [
            "cell_size",
            "particles",
            "steps",
            "wall_seconds",
            "final_free_surface_velocity",
            "pullback_velocity",
            "spall_strength",
            "dissipated_plastic_per_area",
            "dissipated_decohesion_per_area",
            "energy_error",
        ] {
            assert!(arr[0].get(key).is_some(), "{key}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn free_surface_series_works() {
        // An elastic study has no pullback: one line per level and no minima.
        let mut r = study();
        let s = free_surface_series(&r);
        assert_eq!(s.len(), 2);
        assert!(s.iter().all(|s| s.label != "spall minima"));
        // A level with a pullback is marked at its minimum, in µs.
        r.levels[1].signal.time_of_pullback = Some(2e-6);
        r.levels[1].signal.pullback_velocity = Some(40.0);
        let s = free_surface_series(&r);
        assert_eq!(s.len(), 3);
        assert_eq!(s[2].label, "spall minima");
        assert_eq!(s[2].points, vec![(2.0, 40.0)]);
    }

    #[test]
    fn dissipation_plot_works() {
        let mut r = study();
        // Elastic levels: no decohesion, so only D_pl and D_band, against h in mm.
        let p = dissipation_plot(&r);
        assert!(p.log_x);
        let names: Vec<&str> = p.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(names, [PLASTIC, BAND]);
        assert_eq!(p.series[0].points.len(), 2);
        assert_relative_eq!(p.series[0].points[1].0, 0.5);
        // With decohesion the total comes first, in kJ/m².
        r.levels[0].ledger.plastic = 3e3;
        r.levels[0].ledger.decohesion = 2e3;
        let p = dissipation_plot(&r);
        assert_eq!(p.series.len(), 4);
        assert_eq!(p.series[0].label, TOTAL);
        assert_relative_eq!(p.series[0].points[0].1, 5.0);
        assert_relative_eq!(p.series[3].points[0].1, 2.0);
        // A sweep: x is the impact velocity, one set of series per cell size.
        r.scene.impact_velocity = None;
        r.scene.impact_velocities = Some(vec![100.0, 200.0]);
        r.levels[1].cell_size = r.levels[0].cell_size;
        r.levels[1].impact_velocity = 200.0;
        let p = dissipation_plot(&r);
        assert!(!p.log_x);
        assert_eq!(p.series.len(), 4);
        assert_eq!(p.series[0].label, format!("{TOTAL}, h = 1 mm"));
        assert_relative_eq!(p.series[0].points[1].0, 200.0);
    }

    #[test]
    fn dissipation_plot_handles_errors() {
        // No levels: no series, and writing the empty plot still succeeds.
        let mut r = study();
        r.levels.clear();
        let p = dissipation_plot(&r);
        assert!(p.series.is_empty());
        let dir = std::env::temp_dir().join(format!("voidlab-mpm-dis-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        write_line_plot(&dir.join("d"), &p).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn write_outputs_handles_errors() {
        // A file where the directory should be: a ReportError naming the path, no panic.
        let r = study();
        let file = std::env::temp_dir().join(format!("voidlab-mpm-blocker-{}", std::process::id()));
        std::fs::write(&file, b"x").unwrap();
        let e = write_outputs(&file.join("sub"), &r, &summaries(&r)).unwrap_err();
        assert!(e.to_string().contains("voidlab-mpm-blocker"), "{e}");
        let _ = std::fs::remove_file(&file);
    }
}
