//! `kind = "mpm"`: the flyer-plate mesh study on the verified kernels.
//!
//! The behaviour of each level is the case's material (GTN or elastic), wrapped in
//! decohesion when `[decohesion]` is present, with `L_e = h / particles_per_cell` and the
//! bifurcation analysis restricted to the bar normal e1 (a 1-D bar can only open planes normal
//! to its axis; theory D.1, E.4).
//!
//! Checks read per-level fields (`level = i`, negative from the finest; without `level` the
//! worst level is reported) or study scalars:
//! ```text
//! spread_<field>         = (max − min)/|mean| over the levels
//! finest_change_<field>  = |f(finest) − f(second finest)| / |f(finest)|
//! ```

use std::any::Any;
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::Vector3;
use serde::Deserialize;
use serde_json::Value;

use super::build::{self, MaterialSpec};
use super::{summary_head, AppError, CaseOutcome};
use crate::case::check::At;
use crate::case::material::TriggerKind;
use crate::case::{
    self, build_checks, CaseError, Check, CheckConfig, DecohesionConfig, Kind, MaterialConfig,
    OutputConfig, TangentChoice,
};
use crate::checks::{self, CheckOutcome, Row, RunResults};
use crate::error::MaterialError;
use crate::formulas;
use crate::material::{Behaviour, BehaviourVisitor};
use crate::mpm::{self, Scene, StudyResult};
use crate::report::{self, Table};

/// A `kind = "mpm"` case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MpmCase {
    /// Always `"mpm"`.
    pub kind: String,
    /// Free text.
    #[serde(default)]
    pub title: String,
    /// The material (density required).
    pub material: MaterialConfig,
    /// Decohesion (optional effect); `effective_length` is derived from the particle size.
    pub decohesion: Option<DecohesionConfig>,
    /// The scene.
    pub scene: Scene,
    /// Output options.
    #[serde(default)]
    pub output: OutputConfig,
    /// Checks.
    #[serde(default)]
    pub check: Vec<CheckConfig>,
}

/// A validated MPM case.
#[derive(Debug, Clone)]
pub struct PreparedMpm {
    /// The case file.
    pub file: PathBuf,
    /// The parsed tables.
    pub case: MpmCase,
    /// The material (decohesion geometry filled in per level).
    pub spec: MaterialSpec,
    /// ρ.
    pub density: f64,
    /// The checks.
    pub checks: Vec<Check>,
}

/// Parses and validates an MPM case.
pub fn prepare(file: &Path, text: &str) -> Result<PreparedMpm, CaseError> {
    let case: MpmCase = case::parse_toml(file, text)?;
    if let Some(d) = &case.decohesion {
        if d.effective_length.is_some() {
            return Err(CaseError::key(file, "decohesion.effective_length", "is derived by the MPM from the particle size (L_e = h / particles_per_cell); remove it"));
        }
        match (d.trigger, d.normal) {
            (TriggerKind::Bifurcation, Some(_)) => {
                return Err(CaseError::key(
                    file,
                    "decohesion.normal",
                    "is the bar axis e1 for the bifurcation trigger in the 1-D MPM; remove it",
                ));
            }
            (TriggerKind::Prescribed, Some(n)) if n[1] != 0.0 || n[2] != 0.0 || n[0] == 0.0 => {
                return Err(CaseError::key(
                    file,
                    "decohesion.normal",
                    "must be the bar axis [1, 0, 0] in the 1-D MPM",
                ));
            }
            _ => {}
        }
    }
    let spec = build::material_spec(
        file,
        &case.material,
        case.decohesion.as_ref(),
        TangentChoice::Continuum,
        false,
    )?;
    let density = case.material.density(file)?;
    case.scene.validate().map_err(|e| {
        CaseError::key(
            file,
            format!("scene.{}", e.name),
            format!("{} is outside the allowed range {}", e.value, e.allowed),
        )
    })?;
    let checks = build_checks(file, &case.check, &formulas::known)?;
    for (i, c) in checks.iter().enumerate() {
        if c.at != At::End {
            return Err(CaseError::key(
                file,
                format!("check[{i}].at"),
                "MPM checks read level fields or study scalars; leave `at` out",
            ));
        }
        if matches!(c.reference, case::Reference::Table { .. }) {
            return Err(CaseError::key(
                file,
                format!("check[{i}].csv"),
                "MPM checks take a `value` or a `formula`",
            ));
        }
        if let Some(l) = c.level {
            let n = case.scene.cell_sizes.len() * case.scene.velocities().len();
            if l >= n as i64 || l < -(n as i64) {
                return Err(CaseError::key(
                    file,
                    format!("check[{i}].level"),
                    format!(
                        "{l} is outside the allowed range [{}, {}]",
                        -(n as i64),
                        n - 1
                    ),
                ));
            }
        }
    }
    Ok(PreparedMpm {
        file: file.to_path_buf(),
        case,
        spec,
        density,
        checks,
    })
}

/// Hands the concrete behaviour back as `Any`, so that the behaviour of each level (same type,
/// other L_e) can be rebuilt through the same dispatch.
struct ToAny;

impl BehaviourVisitor for ToAny {
    type Output = Box<dyn Any>;
    fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Box<dyn Any> {
        Box::new(b)
    }
}

struct RunStudy<'a> {
    m: &'a PreparedMpm,
    scene: &'a Scene,
}

impl BehaviourVisitor for RunStudy<'_> {
    type Output = Result<StudyResult, AppError>;
    fn visit<B: Behaviour + Clone + 'static>(self, _first: B) -> Self::Output {
        let (m, scene) = (self.m, self.scene);
        let make = |h: f64| -> Result<B, MaterialError> {
            let spec = level_spec(m, scene, h);
            let any = build::dispatch(&spec, ToAny)?;
            any.downcast::<B>()
                .map(|b| *b)
                .map_err(|_| MaterialError::NonFinite("behaviour type of an MPM level"))
        };
        mpm::run_study(scene, m.density, make, true).map_err(|e| AppError::Run {
            file: m.file.clone(),
            message: e.to_string(),
        })
    }
}

fn level_spec(m: &PreparedMpm, scene: &Scene, h: f64) -> MaterialSpec {
    m.spec
        .with_decohesion_geometry(scene.effective_length(h), Some(Vector3::x()))
}

/// Runs the study for `scene` (the case's own, or a refined one for `voidlab cost`).
pub fn simulate(m: &PreparedMpm, scene: &Scene) -> Result<StudyResult, AppError> {
    let h0 = scene.cell_sizes.first().copied().unwrap_or(1e-3);
    build::dispatch(&level_spec(m, scene, h0), RunStudy { m, scene })
        .map_err(|e| AppError::Case(build::parameter_error(&m.file, &e)))?
}

/// One row of numbers per level: the `levels` entries of summary.json, `dissipated_per_area`
/// (plastic + decohesion) and the elastic-pulse measures `plateau_free_surface_velocity` and
/// `arrival_time`.
pub fn level_rows(result: &StudyResult) -> Vec<Row> {
    let Value::Array(levels) = mpm::output::levels_json(result) else {
        return Vec::new();
    };
    levels
        .iter()
        .zip(&result.levels)
        .map(|(v, l)| {
            let mut row: Row = v
                .as_object()
                .map(|o| {
                    o.iter()
                        .filter_map(|(k, x)| x.as_f64().map(|x| (k.clone(), x)))
                        .collect()
                })
                .unwrap_or_default();
            if let (Some(p), Some(d)) = (
                row.get("dissipated_plastic_per_area"),
                row.get("dissipated_decohesion_per_area"),
            ) {
                row.insert("dissipated_per_area".into(), p + d);
            }
            // The elastic pulse: plateau = median u_fs over the middle half of the pulse
            // duration 2 h_f/c_L after the arrival; arrival = first crossing of half the plateau.
            let tau = 2.0 * result.scene.flyer_thickness / result.wave_speed;
            let t_wave = result.scene.target_thickness / result.wave_speed;
            let mut mid: Vec<f64> = l
                .free_surface
                .iter()
                .filter(|p| p.0 >= t_wave + 0.25 * tau && p.0 <= t_wave + 0.75 * tau)
                .map(|p| p.1)
                .collect();
            if !mid.is_empty() {
                mid.sort_by(f64::total_cmp);
                let plateau = mid[mid.len() / 2];
                row.insert("plateau_free_surface_velocity".into(), plateau);
                if let Some(&(t, _)) = l
                    .free_surface
                    .iter()
                    .find(|p| p.1 >= 0.5 * plateau && plateau > 0.0)
                {
                    row.insert("arrival_time".into(), t);
                }
            }
            row
        })
        .collect()
}

/// Study scalars across levels: `spread_<field>` and `finest_change_<field>`.
pub fn study_scalars(rows: &[Row]) -> Row {
    let mut s = Row::new();
    let Some(first) = rows.first() else { return s };
    for k in first.keys() {
        let v: Vec<f64> = rows.iter().filter_map(|r| r.get(k).copied()).collect();
        if v.len() != rows.len() || v.is_empty() {
            continue;
        }
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            });
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        s.insert(format!("spread_{k}"), (hi - lo) / mean.abs());
        if v.len() >= 2 {
            let (f, g) = (v[v.len() - 1], v[v.len() - 2]);
            s.insert(format!("finest_change_{k}"), (f - g).abs() / f.abs());
        }
    }
    s
}

/// Evaluates the checks: per level (`level`), worst level (level field without `level`), or scalar.
pub fn evaluate_checks(m: &PreparedMpm, rows: &[Row], scalars: &Row) -> Vec<CheckOutcome> {
    let f =
        |name: &str, quantity: &str, row: &Row| formulas::evaluate(&m.spec, name, quantity, row);
    let one = |c: &Check, row: &Row| {
        let mut history = Table::new(&row.keys().collect::<Vec<_>>());
        history.push(row.values().copied().collect());
        checks::evaluate(
            c,
            &RunResults {
                history,
                onset: None,
                scalars: Row::new(),
            },
            &f,
        )
    };
    m.checks
        .iter()
        .map(|c| {
            if let Some(l) = c.level {
                let i = if l < 0 {
                    (rows.len() as i64 + l) as usize
                } else {
                    l as usize
                };
                let mut o = one(c, &rows[i]);
                o.note = format!(
                    "level {i} (cell size {:e} m)",
                    rows[i].get("cell_size").copied().unwrap_or(f64::NAN)
                );
                return o;
            }
            if rows.first().is_some_and(|r| r.contains_key(&c.quantity)) {
                let mut worst: Option<(usize, CheckOutcome)> = None;
                for (i, r) in rows.iter().enumerate() {
                    let o = one(c, r);
                    let worse = worst.as_ref().is_none_or(|(_, w)| {
                        (!o.pass && w.pass)
                            || (o.pass == w.pass && (o.error > w.error || o.error.is_nan()))
                    });
                    if worse {
                        worst = Some((i, o));
                    }
                }
                let (i, mut o) = worst.expect("at least one level");
                o.note = format!("worst of {} levels: level {i}", rows.len());
                return o;
            }
            one(c, scalars)
        })
        .collect()
}

/// Runs an MPM case end to end.
pub fn run(file: &Path, text: &str, out: &Path) -> Result<CaseOutcome, AppError> {
    let start = Instant::now();
    let m = prepare(file, text)?;
    let result = simulate(&m, &m.case.scene)?;
    let levels = mpm::output::write_outputs(out, &result)?;
    let rows = level_rows(&result);
    let scalars = study_scalars(&rows);
    let outcomes = evaluate_checks(&m, &rows, &scalars);
    let mut effects: Vec<String> = result.effects.iter().map(|s| s.to_string()).collect();
    effects.push("plots".into());
    let steps: usize = result.levels.iter().map(|l| l.steps).sum();
    let mut summary = summary_head(
        &m.file,
        Kind::Mpm,
        &m.case.title,
        &effects,
        steps,
        start.elapsed().as_secs_f64(),
        &outcomes,
    );
    summary.insert("levels".into(), levels);
    summary.insert(
        "study".into(),
        Value::Object(
            scalars
                .iter()
                .map(|(k, v)| (k.clone(), report::json_number(*v)))
                .collect(),
        ),
    );
    let value = Value::Object(summary);
    report::write_json(&out.join("summary.json"), &value)?;
    Ok(CaseOutcome {
        file: file.to_path_buf(),
        kind: Kind::Mpm,
        checks: outcomes,
        summary: value,
    })
}
