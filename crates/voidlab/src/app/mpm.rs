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
//! spread_<field>               = (max − min)/|mean| over the levels
//! finest_change_<field>        = |f(finest) − f(second finest)| / |f(finest)|
//! coarsest_over_finest_<field> = f(coarsest) / f(finest)
//! finest3_change_<field>       = max of the finest_change of the finest and second-finest pairs
//! finest3_equal_<field>        = 1 if the finest three levels have the same value, else 0
//! finest4_trend_<field>        = +1 (−1) if f grows (falls) at each refinement among the
//!                                finest four levels, else 0
//! finest4_spread_<field>       = (max − min)/|mean| over the finest four levels
//! ```
//! An error that shrinks under refinement has `coarsest_over_finest_<error> > 1`. The
//! `finest*` scalars need only their finest levels to have the field (a coarse level without
//! a pullback does not remove them); the others need every level.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::Vector3;
use serde::Deserialize;
use serde_json::Value;

use super::build::{self, MaterialSpec};
use super::levels::{study_scalars, LevelField, LevelSummary, Statistic};
use super::progress::Progress;
use super::{AppError, CaseOutcome, RunOptions, RunStatus, SummaryHead};
use crate::case::check::{validate_checks, Quantities, QuantityKind};
use crate::case::material::TriggerKind;
use crate::case::{
    self, build_checks, CaseError, Check, CheckConfig, DecohesionConfig, Kind, MaterialConfig,
    OutputConfig, TangentChoice,
};
use crate::checks::{self, CheckOutcome, Row};
use crate::formulas;
use crate::report;
use voidlab_kernels::error::MaterialError;
use voidlab_kernels::material::{Behaviour, BehaviourVisitor};
use voidlab_sim::mpm::{self, Scene, StudyResult};

/// A `kind = "mpm"` case.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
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
    pub scene: crate::case::scene::SceneConfig,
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
    /// The validated scene.
    pub scene: Scene,
    /// ρ.
    pub density: f64,
    /// The checks.
    pub checks: Vec<Check>,
}

/// Parses and validates an MPM case.
pub fn prepare(file: &Path, text: &str) -> Result<PreparedMpm, CaseError> {
    prepare_tables(file, text).map_err(|e| e.located(text))
}

fn prepare_tables(file: &Path, text: &str) -> Result<PreparedMpm, CaseError> {
    let case: MpmCase = case::parse_toml(file, text)?;
    if case.material.model == crate::case::material::ModelKind::Umat {
        return Err(CaseError::key(
            file,
            "material.model",
            "\"umat\" is for point and map cases; the MPM runs \"gtn\" or \"elastic\"",
        ));
    }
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
    let scene = case.scene.scene();
    scene.validate().map_err(|e| {
        CaseError::key(
            file,
            format!("scene.{}", e.name),
            format!(
                "{} is outside the allowed range {}",
                voidlab_kernels::error::show(e.value),
                e.allowed
            ),
        )
    })?;
    let mut checks = build_checks(file, text, &case.check, &formulas::known)?;
    let n = scene.cell_sizes.len() * scene.velocities().len();
    for (i, (cfg, c)) in case.check.iter().zip(&checks).enumerate() {
        if matches!(c.reference, case::Reference::Table { .. }) {
            return Err(cfg.error(
                file,
                text,
                i,
                "csv",
                "MPM checks take a `value` or a `formula`",
            ));
        }
        if let Some(l) = c.level {
            if l >= n as i64 || l < -(n as i64) {
                return Err(cfg.error(
                    file,
                    text,
                    i,
                    "level",
                    format!(
                        "{l} is outside the allowed range [{}, {}]",
                        -(n as i64),
                        n - 1
                    ),
                ));
            }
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
    Ok(PreparedMpm {
        file: file.to_path_buf(),
        case,
        spec,
        scene,
        density,
        checks,
    })
}

/// Whether the material is an elastic impact, whose exact solution is known (theory E.1,
/// E.3): such a study has `arrival_time_error`.
fn elastic_impact(spec: &MaterialSpec) -> bool {
    spec.gtn().is_none() && spec.decohesion.is_none()
}

/// What an MPM case produces, for its checks: level fields and the study scalars across
/// levels (`spread_<field>`, `finest_change_<field>`, `coarsest_over_finest_<field>`). No
/// `at`: a level's fields are its end state.
pub fn quantities(spec: &MaterialSpec) -> Quantities {
    let mut q = Quantities {
        allowed_at: Some(&["end"]),
        ..Default::default()
    };
    let fields: Vec<&str> = LevelField::ALL
        .into_iter()
        .filter(|f| f.applies(elastic_impact(spec)))
        .map(LevelField::name)
        .collect();
    q.add(QuantityKind::LevelField, &fields);
    let study: Vec<String> = fields
        .iter()
        .flat_map(|f| {
            Statistic::ALL
                .iter()
                .map(move |s| format!("{}{f}", s.prefix()))
        })
        .collect();
    q.add(QuantityKind::StudyScalar, &study);
    q
}

struct RunStudy<'a> {
    m: &'a PreparedMpm,
    scene: &'a Scene,
    deadline: Option<Instant>,
}

impl BehaviourVisitor for RunStudy<'_> {
    type Output = Result<StudyResult, AppError>;
    fn visit<B: Behaviour + Clone + 'static>(self, first: B) -> Self::Output {
        let (m, scene) = (self.m, self.scene);
        // the levels differ only in the decohesion length L_e = h/n_p, a value on the behaviour
        let make = |h: f64| -> Result<B, MaterialError> {
            let mut b = first.clone();
            b.set_effective_length(scene.effective_length(h));
            Ok(b)
        };
        let levels = scene.cell_sizes.len() * scene.velocities().len();
        let progress = Progress::new(1000 * levels as u64, "MPM levels");
        let deadline = self.deadline;
        let result = mpm::run_study_observed(scene, m.density, make, &mut |p| {
            progress.set_message(&format!(
                "level {}/{}: v = {} m/s, h = {:e} m",
                p.level + 1,
                p.levels,
                p.impact_velocity,
                p.cell_size
            ));
            progress.set(1000 * p.level as u64 + (1000.0 * p.fraction) as u64);
            if deadline.is_some_and(|d| Instant::now() >= d) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        progress.finish();
        result.map_err(|e| AppError::Run {
            file: m.file.clone(),
            message: e.to_string(),
        })
    }
}

fn level_spec(m: &PreparedMpm, scene: &Scene, h: f64) -> MaterialSpec {
    m.spec
        .with_decohesion_geometry(scene.effective_length(h), Some(Vector3::x()))
}

/// Runs the study for `scene` (the case's own, or a refined one for `voidlab cost`); the
/// levels stop at `deadline`, if any. A level that fails ends the study, and the result
/// keeps the levels before it ([`StudyResult::incomplete`]).
pub fn simulate(
    m: &PreparedMpm,
    scene: &Scene,
    deadline: Option<Instant>,
) -> Result<StudyResult, AppError> {
    let h0 = scene.cell_sizes.first().copied().unwrap_or(1e-3);
    build::dispatch(&level_spec(m, scene, h0), RunStudy { m, scene, deadline })
        .map_err(|e| AppError::Case(build::parameter_error(&m.file, &e)))?
}

/// The row a formula reads on an MPM level: the level's fields plus the scene
/// (`target_thickness`, `flyer_thickness`, `end_time`) and the `density`.
pub fn formula_row(scene: &Scene, density: f64, row: &Row) -> Row {
    let mut r = row.clone();
    r.insert("target_thickness".into(), scene.target_thickness);
    r.insert("flyer_thickness".into(), scene.flyer_thickness);
    r.insert("end_time".into(), scene.end_time);
    r.insert("density".into(), density);
    r
}

/// The typed summary of every level that ran.
pub fn level_summaries(m: &PreparedMpm, result: &StudyResult) -> Vec<LevelSummary> {
    let exact_arrival = elastic_impact(&m.spec)
        .then(|| {
            formulas::evaluate(
                &m.spec,
                "elastic_arrival_time",
                "arrival_time",
                &formula_row(&result.scene, result.density, &Row::new()),
            )
            .ok()
        })
        .flatten();
    result
        .levels
        .iter()
        .map(|l| LevelSummary::of(result, l, exact_arrival))
        .collect()
}

/// Evaluates the checks: per level (`level`), worst level (level field without `level`), or scalar.
pub fn evaluate_checks(
    m: &PreparedMpm,
    levels: &[LevelSummary],
    scalars: &Row,
) -> Vec<CheckOutcome> {
    let rows: Vec<Row> = levels.iter().map(LevelSummary::row).collect();
    let f = |name: &str, quantity: &str, row: &Row| {
        let row = formula_row(&m.scene, m.density, row);
        formulas::evaluate(&m.spec, name, quantity, &row)
    };
    let one = |c: &Check, row: &Row| checks::evaluate_row(c, row, &f);
    m.checks
        .iter()
        .map(|c| {
            if let Some(l) = c.level {
                let i = if l < 0 { rows.len() as i64 + l } else { l };
                let Some(row) = usize::try_from(i).ok().and_then(|i| rows.get(i)) else {
                    return CheckOutcome::failed(
                        c,
                        format!("level {l} was not run ({} levels finished)", rows.len()),
                    );
                };
                let i = i as usize;
                let mut o = one(c, row);
                o.note = format!(
                    "level {i} (cell size {:e} m)",
                    rows[i].get("cell_size").copied().unwrap_or(f64::NAN)
                );
                return o;
            }
            if c.kind == QuantityKind::LevelField {
                if rows.is_empty() {
                    return CheckOutcome::failed(c, "no level finished");
                }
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

/// Runs a validated MPM case, writing its results into `out`. A level that fails ends the
/// study: the levels before it are written, and the run is incomplete (exit 2).
pub fn execute(m: &PreparedMpm, out: &Path, options: &RunOptions) -> Result<CaseOutcome, AppError> {
    let start = Instant::now();
    let result = simulate(m, &m.scene, options.deadline(start))?;
    if let Some(mpm::MpmError::Material { error, .. }) = &result.incomplete {
        if let Some(bad) = build::material_input_error(&m.file, error) {
            return Err(AppError::Case(bad));
        }
    }
    let status = match &result.incomplete {
        None => RunStatus::Complete,
        Some(e) => RunStatus::Incomplete {
            reason: format!(
                "level {} of {}: {e}",
                result.levels.len() + 1,
                m.scene.cell_sizes.len() * m.scene.velocities().len()
            ),
            last_converged_time: None,
        },
    };
    let summaries = level_summaries(m, &result);
    let levels = crate::mpm_output::write_outputs(out, &result, &summaries)?;
    let scalars = study_scalars(&summaries);
    let outcomes = status.gate(evaluate_checks(m, &summaries, &scalars));
    let mut effects: Vec<String> = result.effects.iter().map(|s| s.to_string()).collect();
    effects.push("plots".into());
    let steps: usize = result.levels.iter().map(|l| l.steps).sum();
    let mut summary = SummaryHead {
        file: &m.file,
        kind: Kind::Mpm,
        title: &m.case.title,
        effects: &effects,
        steps,
        wall_seconds: start.elapsed().as_secs_f64(),
    }
    .fields(&outcomes, &status);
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
        file: m.file.clone(),
        kind: Kind::Mpm,
        checks: outcomes,
        summary: value,
        status,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const CASE: &str = r#"
        kind = "mpm"
        [material]
        model = "elastic"
        young = 207e9
        poisson = 0.3
        density = 7850
        [scene]
        flyer_thickness = 0.002
        target_thickness = 0.004
        impact_velocity = 100
        end_time = 1.6e-6
        particles_per_cell = 2
        cell_sizes = [1e-3, 5e-4]
        cfl = 0.5
        [[check]]
        name = "arrival"
        quantity = "arrival_time"
        level = -1
        formula = "elastic_arrival_time"
        tolerance = 0.5
        [[check]]
        name = "gap"
        quantity = "interface_gap"
        formula = "elastic_interface_gap"
        relative = false
        tolerance = 1
    "#;

    fn study() -> (PreparedMpm, StudyResult) {
        let m = prepare(Path::new("c.toml"), CASE).unwrap();
        let r = simulate(&m, &m.scene, None).unwrap();
        (m, r)
    }

    #[test]
    fn level_fields_work() {
        // Every numeric key of summary.json's levels is a level field a check may read, and
        // every key of the rows and study scalars is a quantity of the case.
        let (m, r) = study();
        let summaries = level_summaries(&m, &r);
        for level in summaries.iter().map(LevelSummary::to_json) {
            for (k, v) in level.as_object().unwrap() {
                assert!(LevelField::named(k).is_some(), "{k} is not a level field");
                assert!(v.is_number() || v.is_null(), "{k}");
            }
        }
        let q = quantities(&m.spec);
        for s in &summaries {
            let row = s.row();
            for k in row.keys() {
                assert_eq!(q.kind_of(k), Some(QuantityKind::LevelField), "{k}");
            }
            assert!(row.contains_key("arrival_time_error"));
            assert_eq!(row["started_cracks"], 0.0);
            assert_eq!(row["separated_cracks"], 0.0);
        }
        let scalars = study_scalars(&summaries);
        for k in scalars.keys() {
            assert_eq!(q.kind_of(k), Some(QuantityKind::StudyScalar), "{k}");
        }
        let ratio = scalars["coarsest_over_finest_cell_size"];
        assert!((ratio - 2.0).abs() < 1e-12, "{ratio}");
        // The formulas read the scene: arrival h_t/c_L, gap v (t_end − 2 h_t/c_L).
        let outcomes = evaluate_checks(&m, &summaries, &scalars);
        let c = (207e9 * 0.7 / (1.3 * 0.4) / 7850.0_f64).sqrt();
        assert!(
            (outcomes[0].reference - 0.004 / c).abs() < 1e-18,
            "{outcomes:?}"
        );
        let gap = 100.0 * (1.6e-6 - 0.008 / c);
        assert!((outcomes[1].reference - gap).abs() < 1e-15, "{outcomes:?}");
        assert!(outcomes.iter().all(|o| o.pass), "{outcomes:?}");
    }

    #[test]
    fn stress_nucleation_keys_handle_errors() {
        // exactly one of mean_strain (strain control) and mean_stress (stress control)
        let gtn = |nucleation: &str| {
            CASE.replace(
                "model = \"elastic\"",
                "model = \"gtn\"\nyield_stress = 207e6\nporosity = 0.01",
            )
            .replace(
                "density = 7850",
                &format!(
                    "density = 7850\n[material.nucleation]\nvolume_fraction = 0.04\ndeviation = 0.15e9\n{nucleation}"
                ),
            )
            .replace("formula = \"elastic_arrival_time\"", "value = 1")
            .replace("formula = \"elastic_interface_gap\"", "value = 1")
        };
        let key = |text: &str| prepare(Path::new("c.toml"), text).unwrap_err().key;
        assert_eq!(
            key(&gtn("mean_strain = 0.3\nmean_stress = 1.5e9")).as_deref(),
            Some("material.nucleation.mean_stress")
        );
        assert_eq!(
            key(&gtn("")).as_deref(),
            Some("material.nucleation.mean_strain")
        );
        assert_eq!(
            key(&gtn("mean_stress = nan")).as_deref(),
            Some("material.nucleation.mean_stress")
        );
    }

    #[test]
    fn level_fields_handle_errors() {
        // arrival_time_error exists only for an elastic impact; a GTN case asking for it is
        // bad input, and so are the elastic formulas.
        let gtn = CASE.replace(
            "model = \"elastic\"",
            "model = \"gtn\"\nyield_stress = 207e6\nporosity = 0.01",
        );
        let asks = |q: &str| {
            gtn.replace(
                "quantity = \"arrival_time\"",
                &format!("quantity = \"{q}\""),
            )
            .replace("formula = \"elastic_arrival_time\"", "value = 1")
        };
        let e = prepare(Path::new("c.toml"), &asks("arrival_time_error")).unwrap_err();
        assert!(e.to_string().contains("not a quantity"), "{e}");
        let e = prepare(Path::new("c.toml"), &gtn).unwrap_err();
        assert!(e.to_string().contains("needs model = \"elastic\""), "{e}");
    }
}
