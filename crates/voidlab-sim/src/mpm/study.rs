//! The mesh study: one flyer-plate run per cell size (and per impact velocity of a sweep).
//!
//! The behaviour is built per level by `make_behaviour(h)` because decohesion needs
//! `L_e = h/n_p` (theory D.1); every level is an independent run from the same scene.

use std::ops::ControlFlow;
use std::time::Instant;

use super::body::{FLYER, TARGET};
use super::energy::EnergyLedger;
use super::hugoniot::{self, HugoniotState};
use super::scene::Scene;
use super::signal::{analyse, SpallSignal};
use super::step::Simulation;
use super::MpmError;
use voidlab_kernels::error::MaterialError;
use voidlab_kernels::material::{variable_index, Behaviour};

/// Steps between two evaluations of the energy ledger (its maximum residual over time).
const LEDGER_INTERVAL: usize = 8;

/// Final-state profiles along the bar, one entry per particle (flyer first).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Profile {
    /// Body of the particle (0 flyer, 1 target).
    pub body: Vec<usize>,
    /// Current position (m).
    pub position: Vec<f64>,
    /// Axial stress σ11 (Pa).
    pub stress: Vec<f64>,
    /// Porosity f.
    pub porosity: Vec<f64>,
    /// Matrix equivalent plastic strain ε_M.
    pub matrix_plastic_strain: Vec<f64>,
    /// Whether the particle has failed (carries no stress).
    pub failed: Vec<bool>,
    /// Decohesion dissipation of the particle per unit area (J/m²); > 0 once its crack started.
    pub decohesion_dissipation: Vec<f64>,
    /// Plastic dissipation of the particle per unit area (J/m²).
    pub plastic_dissipation: Vec<f64>,
    /// Whether the particle's crack has started (decohesion past its onset).
    pub crack_started: Vec<bool>,
    /// Whether the particle's crack has separated fully.
    pub crack_separated: Vec<bool>,
}

impl Profile {
    /// Particles whose crack has started.
    pub fn started_cracks(&self) -> usize {
        self.crack_started.iter().filter(|&&c| c).count()
    }

    /// Particles whose crack has separated fully (each has dissipated exactly G_I, theory D.3).
    pub fn separated_cracks(&self) -> usize {
        self.crack_separated.iter().filter(|&&c| c).count()
    }

    /// Separation planes: the places where the bar is cut.
    ///
    /// ```text
    /// planes = maximal runs of adjacent particles of one body whose cracks have separated
    /// ```
    /// Why runs: with GIMP the particles of a cell share its strain, so a plane may open in
    /// two or three neighbouring particles at once; it is still one cut of the bar.
    pub fn separation_planes(&self) -> usize {
        let sep = |i: usize| self.crack_separated.get(i).copied().unwrap_or(false);
        (0..self.crack_separated.len())
            .filter(|&i| sep(i) && (i == 0 || !sep(i - 1) || self.body[i - 1] != self.body[i]))
            .count()
    }
}

/// The result of one level (one cell size, one impact velocity).
#[derive(Debug, Clone, PartialEq)]
pub struct LevelResult {
    /// Impact velocity (m/s).
    pub impact_velocity: f64,
    /// Cell size h (m).
    pub cell_size: f64,
    /// Decohesion element length of the level `h/n_p` (m).
    pub effective_length: f64,
    /// Number of particles.
    pub particles: usize,
    /// Time steps taken.
    pub steps: usize,
    /// Wall time of the run (s).
    pub wall_seconds: f64,
    /// Free-surface velocity record `(t, u_fs)`, from `t = 0`.
    pub free_surface: Vec<(f64, f64)>,
    /// Peak, pullback and spall strength of the record.
    pub signal: SpallSignal,
    /// Energy terms at the end time (J/m²).
    pub ledger: EnergyLedger,
    /// Largest energy residual seen during the run.
    pub max_energy_error: f64,
    /// Largest particle displacement per step over the cell size.
    pub max_cell_fraction: f64,
    /// Constitutive updates that needed substepping.
    pub substepped_updates: usize,
    /// Plastic dissipation per area of the damage band (J/m²): the particles whose final
    /// porosity exceeds twice the initial one (see [`localized_plastic_dissipation`]).
    pub localized_plastic_dissipation: f64,
    /// Final momentum per area of the flyer and the target (kg/(m s)).
    pub body_momentum: [f64; 2],
    /// Final gap between flyer and target (m); positive once they have separated.
    pub interface_gap: f64,
    /// Particles whose crack has started by the end time ([`Profile::started_cracks`]).
    pub started_cracks: usize,
    /// Particles whose crack has separated fully by the end time
    /// ([`Profile::separated_cracks`]); a started crack that has not separated is partial.
    pub separated_cracks: usize,
    /// Separation planes by the end time ([`Profile::separation_planes`]).
    pub separation_planes: usize,
    /// Gauge record `(t, σ11, u)`: the means over the n_p particles of the target's cell at
    /// the depth [`gauge_depth`] (one particle's stress in a uniform state depends on its place
    /// in the cell by up to ~1 %, the cell's mean does not).
    pub gauge: Vec<(f64, f64, f64)>,
    /// Plateau `(σ11, u)` of the gauge behind the plastic wave ([`hugoniot::gauge_plateau`]).
    pub gauge_plateau: Option<(f64, f64)>,
    /// The Rankine–Hugoniot end state of the plastic wave from the point driver's curve (set
    /// by the study, once per impact velocity; None for an elastic impact).
    pub hugoniot: Option<HugoniotState>,
    /// Final-state profiles.
    pub profile: Profile,
}

/// All levels of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyResult {
    /// The scene that was run.
    pub scene: Scene,
    /// Density (kg/m³).
    pub density: f64,
    /// Elastic longitudinal wave speed c_L (m/s).
    pub wave_speed: f64,
    /// Active effects of the behaviour (from the finest level's behaviour).
    pub effects: Vec<&'static str>,
    /// One entry per (velocity, cell size), velocity outer, cell sizes in scene order; only
    /// the levels that finished, if the study is incomplete.
    pub levels: Vec<LevelResult>,
    /// Why the study stopped before its last level, if it did (the levels before are kept).
    pub incomplete: Option<MpmError>,
}

/// Where a study is, for a progress display or a time limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyProgress {
    /// Index of the running level.
    pub level: usize,
    /// Number of levels.
    pub levels: usize,
    /// Fraction of the running level's end time reached.
    pub fraction: f64,
    /// Impact velocity of the running level (m/s).
    pub impact_velocity: f64,
    /// Cell size of the running level (m).
    pub cell_size: f64,
}

/// Plastic dissipation per area of the damage band of a final state.
///
/// ```text
/// D_band = Σ_p D_pl,p  over the particles with f_p > 2 f_0
/// ```
/// Why: D_pl of the whole domain is dominated by the compaction of the target in the
/// compressive pulse, which converges with the mesh. The dissipation the seed's study is about
/// is the spall's, and pure softening localizes it in a band one particle wide, so it shrinks
/// with the cell size. Twice the initial porosity marks the voids that regrew beyond their
/// initial size. A dense material (f_0 = 0) has no band.
pub fn localized_plastic_dissipation(profile: &Profile, initial_porosity: f64) -> f64 {
    if initial_porosity <= 0.0 {
        return 0.0;
    }
    profile
        .porosity
        .iter()
        .zip(&profile.plastic_dissipation)
        .filter(|(f, _)| **f > 2.0 * initial_porosity)
        .map(|(_, d)| d)
        .sum()
}

/// Depth of the gauge in the target (reference coordinates): a third of the thinner plate,
/// where the plastic wave has formed and the flyer's release has not yet arrived.
///
/// ```text
/// X_g = min(h_f, h_t)/3
/// ```
pub fn gauge_depth(scene: &Scene) -> f64 {
    scene.flyer_thickness.min(scene.target_thickness) / 3.0
}

/// Runs one level to `end_time`; `progress(t/t_end)` is called now and then, and a `Break`
/// stops the level ([`MpmError::Stopped`]).
pub fn run_level<B: Behaviour>(
    scene: &Scene,
    density: f64,
    behaviour: &B,
    impact_velocity: f64,
    cell_size: f64,
    progress: &mut dyn FnMut(f64) -> ControlFlow<()>,
) -> Result<LevelResult, MpmError> {
    let start = Instant::now();
    let mut sim = Simulation::new(behaviour, density, scene, impact_velocity, cell_size)?;
    let end = scene.end_time;
    let mut record = vec![(0.0, sim.free_surface_velocity())];
    // the gauge: the n_p particles of the target's cell at the gauge depth
    let target = sim.bodies[TARGET].clone();
    let ppc = scene.particles_per_cell;
    let cell = ((gauge_depth(scene) / cell_size).floor() as usize).min(target.count / ppc - 1);
    let gauge_cell = target.first + cell * ppc..target.first + (cell + 1) * ppc;
    let mut gauge = vec![(0.0, 0.0, 0.0)];
    let mut max_error: f64 = 0.0;
    while sim.time < end * (1.0 - 1e-12) {
        let dt = sim.stable_time_step().min(end - sim.time);
        sim.step(dt)?;
        record.push((sim.time, sim.free_surface_velocity()));
        let (stress, velocity) = gauge_cell.clone().fold((0.0, 0.0), |(s, u), i| {
            (s + sim.stress(i), u + sim.particles.velocity[i])
        });
        gauge.push((sim.time, stress / ppc as f64, velocity / ppc as f64));
        if sim.steps % LEDGER_INTERVAL == 0 {
            max_error = max_error.max(sim.ledger().error());
            if progress(sim.time / end).is_break() {
                return Err(MpmError::Stopped {
                    cell_size,
                    time: sim.time,
                });
            }
        }
    }
    let ledger = sim.ledger();
    max_error = max_error.max(ledger.error());
    // the earliest return of a wave reflected at the target's impact face (signal.rs)
    let echo_time = 3.0 * scene.target_thickness / sim.wave_speed();
    let spall_wave_speed = behaviour.spall_wave_speed(density);
    let signal =
        analyse(&record, density, spall_wave_speed, echo_time).ok_or(MpmError::NonFinite {
            cell_size,
            time: sim.time,
            what: "free-surface record",
        })?;
    let p = &sim.particles;
    let b = sim.behaviour();
    // the variables the profiles show, by name (absent ones are 0)
    let column = |name: &str| -> Vec<f64> {
        let index = variable_index(b, name);
        p.state
            .iter()
            .map(|s| index.map_or(0.0, |i| b.variable(s, i)))
            .collect()
    };
    let flags = |name: &str| column(name).into_iter().map(|v| v > 0.5).collect();
    let profile = Profile {
        body: p.body.clone(),
        position: p.position.clone(),
        stress: (0..p.len()).map(|i| sim.stress(i)).collect(),
        porosity: column("porosity"),
        matrix_plastic_strain: column("matrix_plastic_strain"),
        failed: p.state.iter().map(|s| b.failed(s)).collect(),
        decohesion_dissipation: p.decohesion_dissipation.clone(),
        plastic_dissipation: p.plastic_dissipation.clone(),
        crack_started: flags("crack_started"),
        crack_separated: flags("crack_separated"),
    };
    let initial_porosity =
        variable_index(b, "porosity").map_or(0.0, |i| b.variable(&b.initial_state(), i));
    let localized = localized_plastic_dissipation(&profile, initial_porosity);
    Ok(LevelResult {
        impact_velocity,
        cell_size,
        effective_length: scene.effective_length(cell_size),
        particles: p.len(),
        steps: sim.steps,
        wall_seconds: 0.0,
        free_surface: record,
        signal,
        ledger,
        max_energy_error: max_error,
        max_cell_fraction: sim.max_cell_fraction,
        substepped_updates: sim.substepped_updates,
        localized_plastic_dissipation: localized,
        body_momentum: [sim.body_momentum(FLYER), sim.body_momentum(TARGET)],
        interface_gap: sim.interface_gap(),
        started_cracks: profile.started_cracks(),
        separated_cracks: profile.separated_cracks(),
        separation_planes: profile.separation_planes(),
        gauge_plateau: hugoniot::gauge_plateau(&gauge, 0.5 * impact_velocity),
        gauge,
        hugoniot: None,
        profile,
    })
    .map(|mut r| {
        r.wall_seconds = start.elapsed().as_secs_f64();
        r
    })
}

/// Runs every level of `scene`, building the behaviour of each from its cell size; a level
/// that fails is an error.
///
/// ```text
/// for v in velocities, for h in cell_sizes:  B = make_behaviour(h)  (L_e = h/n_p),  run_level
/// ```
pub fn run_study<B, F>(
    scene: &Scene,
    density: f64,
    make_behaviour: F,
) -> Result<StudyResult, MpmError>
where
    B: Behaviour,
    F: Fn(f64) -> Result<B, MaterialError>,
{
    let r = run_study_observed(scene, density, make_behaviour, &mut |_| {
        ControlFlow::Continue(())
    })?;
    match r.incomplete {
        Some(e) => Err(e),
        None => Ok(r),
    }
}

/// [`run_study`] that reports its progress to `observe` (a `Break` stops it) and keeps the
/// finished levels when a level fails or is stopped ([`StudyResult::incomplete`]). Errors
/// that come before any level runs (the scene, the behaviour) are still errors.
pub fn run_study_observed<B, F>(
    scene: &Scene,
    density: f64,
    make_behaviour: F,
    observe: &mut dyn FnMut(&StudyProgress) -> ControlFlow<()>,
) -> Result<StudyResult, MpmError>
where
    B: Behaviour,
    F: Fn(f64) -> Result<B, MaterialError>,
{
    scene.validate()?;
    let velocities = scene.velocities();
    let total = velocities.len() * scene.cell_sizes.len();
    let mut levels = Vec::with_capacity(total);
    let mut effects = Vec::new();
    let mut wave_speed = f64::NAN;
    let mut incomplete = None;
    'study: for &v in &velocities {
        let mut hugoniot_state = None;
        for (k, &h) in scene.cell_sizes.iter().enumerate() {
            let behaviour = make_behaviour(h).map_err(|error| MpmError::Material {
                cell_size: h,
                time: 0.0,
                particle: 0,
                error,
            })?;
            effects = behaviour.effects();
            wave_speed = behaviour.elasticity().longitudinal_wave_speed(density);
            let level = levels.len();
            let mut tick = |fraction: f64| {
                observe(&StudyProgress {
                    level,
                    levels: total,
                    fraction,
                    impact_velocity: v,
                    cell_size: h,
                })
            };
            if k == 0 {
                hugoniot_state = hugoniot::symmetric_impact(&behaviour, density, v);
            }
            match run_level(scene, density, &behaviour, v, h, &mut tick) {
                Ok(l) => levels.push(LevelResult {
                    hugoniot: hugoniot_state,
                    ..l
                }),
                Err(e) => {
                    incomplete = Some(e);
                    break 'study;
                }
            }
        }
    }
    Ok(StudyResult {
        scene: scene.clone(),
        density,
        wave_speed,
        effects,
        levels,
        incomplete,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use voidlab_kernels::elastic::Elastic;
    use voidlab_kernels::elasticity::IsotropicElasticity;

    /// A two-velocity sweep on two cell sizes.
    fn sweep() -> Scene {
        Scene {
            impact_velocity: None,
            impact_velocities: Some(vec![50.0, 100.0]),
            ..Scene::flyer_plate(0.002, 0.004, 50.0, 1e-6, 2, vec![1e-3, 5e-4], 0.5)
        }
    }

    #[test]
    fn localized_plastic_dissipation_works() {
        let profile = Profile {
            body: vec![1; 4],
            position: vec![0.0, 1.0, 2.0, 3.0],
            stress: vec![0.0; 4],
            porosity: vec![0.005, 0.019, 0.021, 0.3],
            matrix_plastic_strain: vec![0.0; 4],
            failed: vec![false; 4],
            decohesion_dissipation: vec![0.0; 4],
            plastic_dissipation: vec![1.0, 2.0, 4.0, 8.0],
            crack_started: vec![false, true, true, true],
            crack_separated: vec![false, false, true, false],
        };
        assert_eq!(
            (profile.started_cracks(), profile.separated_cracks()),
            (3, 1)
        );
        assert_eq!(profile.separation_planes(), 1);
        // two runs of separated particles, one split by the body boundary: three planes
        let planes = Profile {
            body: vec![0, 0, 1, 1, 1, 1],
            crack_separated: vec![false, true, true, false, true, true],
            ..Profile::default()
        };
        assert_eq!(
            (planes.separated_cracks(), planes.separation_planes()),
            (4, 3)
        );
        // the band is f > 2 f_0 = 0.02: the last two particles
        assert_eq!(localized_plastic_dissipation(&profile, 0.01), 12.0);
        // a dense material has no band
        assert_eq!(localized_plastic_dissipation(&profile, 0.0), 0.0);
    }

    #[test]
    fn run_study_works() {
        let s = sweep();
        let r = run_study(&s, 7850.0, |_| {
            Ok(Elastic::new(IsotropicElasticity::new(207e9, 0.3)?))
        })
        .unwrap();
        assert_eq!(r.levels.len(), 4);
        assert_eq!(r.levels[3].impact_velocity, 100.0);
        assert_eq!(r.levels[1].particles, 2 * 6 * 2);
        for l in &r.levels {
            assert!(l
                .free_surface
                .iter()
                .all(|(t, u)| t.is_finite() && u.is_finite()));
            let (t_end, _) = *l.free_surface.last().unwrap();
            assert!((t_end - 1e-6).abs() < 1e-15);
        }
    }

    #[test]
    fn run_study_handles_errors() {
        let s = Scene {
            cfl: 2.0,
            ..sweep()
        };
        let e = run_study(&s, 7850.0, |_| {
            Ok(Elastic::new(IsotropicElasticity::new(207e9, 0.3)?))
        })
        .unwrap_err();
        assert!(e.to_string().contains("cfl"), "{e}");
        let s = sweep();
        let e = run_study(&s, 7850.0, |_| {
            Ok(Elastic::new(IsotropicElasticity::new(-1.0, 0.3)?))
        })
        .unwrap_err();
        assert!(e.to_string().contains("young"), "{e}");
    }
}
