//! The per-level results of an MPM study, typed: the `levels` entries of summary.json and
//! the fields checks read.
//!
//! [`LevelField`] names every field once; summary.json, the checks' rows, the study scalars
//! and the validation of a check's quantity all come from it, so they cannot drift apart.
//!
//! ```text
//! dissipated_per_area = D_pl + D_dec
//! dissipated_total_per_area = D_pl + D_dec + D_visc
//! settled_free_surface_velocity = mean u_fs over the last 25 % of the record, if its two
//!                                 halves' means differ by ≤ 5 % (mpm::signal)
//! spall_strength = ½ ρ0 c (u_max − u_min), a pullback only (mpm::signal);  c = spall_wave_speed
//! gauge_stress = median σ11 of the gauge cell (depth min(h_f, h_t)/3) while its velocity is
//!                within 1 % of v/2 (mpm::hugoniot::gauge_plateau)
//! hugoniot_stress = σ_H of the Rankine–Hugoniot state at u = v/2 from the point driver's
//!                   uniaxial-strain curve (mpm::hugoniot::symmetric_impact)
//! hugoniot_error = |gauge_stress − hugoniot_stress| / |hugoniot_stress|
//! plateau_free_surface_velocity = median u_fs over [t_a + τ/4, t_a + 3τ/4],  t_a = h_t/c_L,  τ = 2 h_f/c_L
//! arrival_time = first recorded t with u_fs ≥ plateau/2
//! arrival_time_error = |arrival_time − h_t/c_L| / (h_t/c_L)       (elastic impacts only)
//! ```

use serde_json::{json, Value};

use voidlab_sim::mpm::{LevelResult, StudyResult};

use crate::checks::Row;
use crate::report::json_number;

/// A field of one MPM level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LevelField {
    /// Cell size h (m).
    CellSize,
    /// Number of particles.
    Particles,
    /// Time steps taken.
    Steps,
    /// Wall time of the level (s).
    WallSeconds,
    /// Mean free-surface velocity over the last 5 % of the record (m/s).
    FinalFreeSurfaceVelocity,
    /// Pullback minimum of the free-surface velocity (m/s), if a pullback is detected.
    PullbackVelocity,
    /// Acoustic spall strength ½ ρ0 c Δu (Pa), if a pullback is detected (c: `spall_wave_speed`).
    SpallStrength,
    /// Plastic dissipation per area (J/m²).
    DissipatedPlasticPerArea,
    /// Decohesion dissipation per area (J/m²).
    DissipatedDecohesionPerArea,
    /// Relative energy-balance residual at the end time.
    EnergyError,
    /// Impact velocity (m/s).
    ImpactVelocity,
    /// Decohesion element length h/n_p (m).
    EffectiveLength,
    /// Peak free-surface velocity (m/s).
    MaxFreeSurfaceVelocity,
    /// Artificial-viscosity dissipation per area (J/m²).
    DissipatedViscousPerArea,
    /// Half the last step's internal work (the ledger's time-centring term, J/m²).
    HalfStepWorkPerArea,
    /// Largest energy-balance residual over the run.
    MaxEnergyError,
    /// Final gap between flyer and target (m).
    InterfaceGap,
    /// Particle updates that needed substepping.
    SubsteppedUpdates,
    /// Plastic dissipation per area of the damage band (f > 2 f_0, J/m²).
    DissipatedPlasticLocalizedPerArea,
    /// Particles whose crack started.
    StartedCracks,
    /// Particles whose crack separated fully.
    SeparatedCracks,
    /// D_pl + D_dec (J/m²).
    DissipatedPerArea,
    /// Median free-surface velocity over the middle half of the elastic pulse (m/s).
    PlateauFreeSurfaceVelocity,
    /// First recorded time the free surface reaches half the plateau (s).
    ArrivalTime,
    /// Relative error of the arrival time against h_t/c_L (elastic impacts).
    ArrivalTimeError,
    /// Mean free-surface velocity over the final window, if it has settled (m/s).
    SettledFreeSurfaceVelocity,
    /// Relative drift of the final window's half means (the settling measure).
    FreeSurfaceDrift,
    /// Ringing noise: RMS of u_fs about its mean over the final window (m/s).
    RingingNoise,
    /// Time of the pullback minimum (s), if a pullback is detected.
    PullbackTime,
    /// Wave speed c of the acoustic spall estimate (m/s).
    SpallWaveSpeed,
    /// Separation planes: runs of adjacent separated particles.
    SeparationPlanes,
    /// D_pl + D_dec + D_visc (J/m²).
    DissipatedTotalPerArea,
    /// Plateau σ11 of the gauge behind the plastic wave (Pa).
    GaugeStress,
    /// σ11 of the Rankine–Hugoniot end state of the plastic wave (Pa).
    HugoniotStress,
    /// |gauge_stress − hugoniot_stress| / |hugoniot_stress|.
    HugoniotError,
}

impl LevelField {
    /// Every field, in the order of summary.json.
    pub const ALL: [LevelField; 35] = [
        LevelField::CellSize,
        LevelField::Particles,
        LevelField::Steps,
        LevelField::WallSeconds,
        LevelField::FinalFreeSurfaceVelocity,
        LevelField::PullbackVelocity,
        LevelField::SpallStrength,
        LevelField::DissipatedPlasticPerArea,
        LevelField::DissipatedDecohesionPerArea,
        LevelField::EnergyError,
        LevelField::ImpactVelocity,
        LevelField::EffectiveLength,
        LevelField::MaxFreeSurfaceVelocity,
        LevelField::DissipatedViscousPerArea,
        LevelField::HalfStepWorkPerArea,
        LevelField::MaxEnergyError,
        LevelField::InterfaceGap,
        LevelField::SubsteppedUpdates,
        LevelField::DissipatedPlasticLocalizedPerArea,
        LevelField::StartedCracks,
        LevelField::SeparatedCracks,
        LevelField::DissipatedPerArea,
        LevelField::PlateauFreeSurfaceVelocity,
        LevelField::ArrivalTime,
        LevelField::ArrivalTimeError,
        LevelField::SettledFreeSurfaceVelocity,
        LevelField::FreeSurfaceDrift,
        LevelField::RingingNoise,
        LevelField::PullbackTime,
        LevelField::SpallWaveSpeed,
        LevelField::SeparationPlanes,
        LevelField::DissipatedTotalPerArea,
        LevelField::GaugeStress,
        LevelField::HugoniotStress,
        LevelField::HugoniotError,
    ];

    /// The field's name in case files and summary.json.
    pub fn name(self) -> &'static str {
        match self {
            LevelField::CellSize => "cell_size",
            LevelField::Particles => "particles",
            LevelField::Steps => "steps",
            LevelField::WallSeconds => "wall_seconds",
            LevelField::FinalFreeSurfaceVelocity => "final_free_surface_velocity",
            LevelField::PullbackVelocity => "pullback_velocity",
            LevelField::SpallStrength => "spall_strength",
            LevelField::DissipatedPlasticPerArea => "dissipated_plastic_per_area",
            LevelField::DissipatedDecohesionPerArea => "dissipated_decohesion_per_area",
            LevelField::EnergyError => "energy_error",
            LevelField::ImpactVelocity => "impact_velocity",
            LevelField::EffectiveLength => "effective_length",
            LevelField::MaxFreeSurfaceVelocity => "max_free_surface_velocity",
            LevelField::DissipatedViscousPerArea => "dissipated_viscous_per_area",
            LevelField::HalfStepWorkPerArea => "half_step_work_per_area",
            LevelField::MaxEnergyError => "max_energy_error",
            LevelField::InterfaceGap => "interface_gap",
            LevelField::SubsteppedUpdates => "substepped_updates",
            LevelField::DissipatedPlasticLocalizedPerArea => {
                "dissipated_plastic_localized_per_area"
            }
            LevelField::StartedCracks => "started_cracks",
            LevelField::SeparatedCracks => "separated_cracks",
            LevelField::DissipatedPerArea => "dissipated_per_area",
            LevelField::PlateauFreeSurfaceVelocity => "plateau_free_surface_velocity",
            LevelField::ArrivalTime => "arrival_time",
            LevelField::ArrivalTimeError => "arrival_time_error",
            LevelField::SettledFreeSurfaceVelocity => "settled_free_surface_velocity",
            LevelField::FreeSurfaceDrift => "free_surface_drift",
            LevelField::RingingNoise => "ringing_noise",
            LevelField::PullbackTime => "pullback_time",
            LevelField::SpallWaveSpeed => "spall_wave_speed",
            LevelField::SeparationPlanes => "separation_planes",
            LevelField::DissipatedTotalPerArea => "dissipated_total_per_area",
            LevelField::GaugeStress => "gauge_stress",
            LevelField::HugoniotStress => "hugoniot_stress",
            LevelField::HugoniotError => "hugoniot_error",
        }
    }

    /// The field called `name`.
    pub fn named(name: &str) -> Option<LevelField> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Whether summary.json's `levels` entries carry the field (the others are derived
    /// measures that checks read).
    pub fn in_summary(self) -> bool {
        !matches!(
            self,
            LevelField::DissipatedPerArea
                | LevelField::PlateauFreeSurfaceVelocity
                | LevelField::ArrivalTime
                | LevelField::ArrivalTimeError
        )
    }

    /// Whether the field is a count (an integer in summary.json).
    fn is_count(self) -> bool {
        matches!(
            self,
            LevelField::Particles
                | LevelField::Steps
                | LevelField::SubsteppedUpdates
                | LevelField::StartedCracks
                | LevelField::SeparatedCracks
                | LevelField::SeparationPlanes
        )
    }

    /// Whether a study has the field: `arrival_time_error` only for an elastic impact.
    pub fn applies(self, elastic_impact: bool) -> bool {
        self != LevelField::ArrivalTimeError || elastic_impact
    }
}

/// The fields of one level.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelSummary {
    values: Vec<Option<f64>>,
}

impl LevelSummary {
    /// The summary of `level` of `study`; `exact_arrival` is h_t/c_L for an elastic impact.
    pub fn of(study: &StudyResult, level: &LevelResult, exact_arrival: Option<f64>) -> Self {
        let (plateau, arrival) = elastic_pulse(study, level);
        let count = |n: usize| Some(n as f64);
        let l = level;
        let values = LevelField::ALL
            .iter()
            .map(|f| match f {
                LevelField::CellSize => Some(l.cell_size),
                LevelField::Particles => count(l.particles),
                LevelField::Steps => count(l.steps),
                LevelField::WallSeconds => Some(l.wall_seconds),
                LevelField::FinalFreeSurfaceVelocity => Some(l.signal.final_velocity),
                LevelField::PullbackVelocity => l.signal.pullback_velocity,
                LevelField::SpallStrength => l.signal.spall_strength,
                LevelField::DissipatedPlasticPerArea => Some(l.ledger.plastic),
                LevelField::DissipatedDecohesionPerArea => Some(l.ledger.decohesion),
                LevelField::EnergyError => Some(l.ledger.error()),
                LevelField::ImpactVelocity => Some(l.impact_velocity),
                LevelField::EffectiveLength => Some(l.effective_length),
                LevelField::MaxFreeSurfaceVelocity => Some(l.signal.max_velocity),
                LevelField::DissipatedViscousPerArea => Some(l.ledger.viscous),
                LevelField::HalfStepWorkPerArea => Some(l.ledger.half_step_work),
                LevelField::MaxEnergyError => Some(l.max_energy_error),
                LevelField::InterfaceGap => Some(l.interface_gap),
                LevelField::SubsteppedUpdates => count(l.substepped_updates),
                LevelField::DissipatedPlasticLocalizedPerArea => {
                    Some(l.localized_plastic_dissipation)
                }
                LevelField::StartedCracks => count(l.started_cracks),
                LevelField::SeparatedCracks => count(l.separated_cracks),
                LevelField::DissipatedPerArea => Some(l.ledger.plastic + l.ledger.decohesion),
                LevelField::PlateauFreeSurfaceVelocity => plateau,
                LevelField::ArrivalTime => arrival,
                LevelField::ArrivalTimeError => match (arrival, exact_arrival) {
                    (Some(t), Some(exact)) => Some((t - exact).abs() / exact),
                    _ => None,
                },
                LevelField::SettledFreeSurfaceVelocity => l.signal.settled_velocity,
                LevelField::FreeSurfaceDrift => Some(l.signal.drift),
                LevelField::RingingNoise => Some(l.signal.noise),
                LevelField::PullbackTime => l.signal.time_of_pullback,
                LevelField::SpallWaveSpeed => Some(l.signal.wave_speed),
                LevelField::SeparationPlanes => count(l.separation_planes),
                LevelField::DissipatedTotalPerArea => {
                    Some(l.ledger.plastic + l.ledger.decohesion + l.ledger.viscous)
                }
                LevelField::GaugeStress => l.gauge_plateau.map(|g| g.0),
                LevelField::HugoniotStress => l.hugoniot.map(|h| h.stress),
                LevelField::HugoniotError => match (l.gauge_plateau, l.hugoniot) {
                    (Some(g), Some(h)) => Some((g.0 - h.stress).abs() / h.stress.abs()),
                    _ => None,
                },
            })
            .collect();
        Self { values }
    }

    /// The value of a field (None where it does not exist, e.g. no pullback).
    pub fn get(&self, field: LevelField) -> Option<f64> {
        let i = LevelField::ALL
            .iter()
            .position(|f| *f == field)
            .expect("every field is in ALL");
        self.values[i]
    }

    /// The fields that exist, by name, for checks and formulas.
    pub fn row(&self) -> Row {
        LevelField::ALL
            .iter()
            .zip(&self.values)
            .filter_map(|(f, v)| v.map(|v| (f.name().to_string(), v)))
            .collect()
    }

    /// The `levels` entry of summary.json (absent values are `null`, counts integers).
    pub fn to_json(&self) -> Value {
        let mut m = serde_json::Map::new();
        for (f, v) in LevelField::ALL.iter().zip(&self.values) {
            if !f.in_summary() {
                continue;
            }
            let value = match v {
                Some(x) if f.is_count() => json!(*x as u64),
                Some(x) => json_number(*x),
                None => Value::Null,
            };
            m.insert(f.name().to_string(), value);
        }
        Value::Object(m)
    }
}

/// The plateau and arrival of the elastic pulse on the free surface (module documentation).
fn elastic_pulse(study: &StudyResult, level: &LevelResult) -> (Option<f64>, Option<f64>) {
    let tau = 2.0 * study.scene.flyer_thickness / study.wave_speed;
    let t_wave = study.scene.target_thickness / study.wave_speed;
    let mut mid: Vec<f64> = level
        .free_surface
        .iter()
        .filter(|p| p.0 >= t_wave + 0.25 * tau && p.0 <= t_wave + 0.75 * tau)
        .map(|p| p.1)
        .collect();
    if mid.is_empty() {
        return (None, None);
    }
    mid.sort_by(f64::total_cmp);
    let plateau = mid[mid.len() / 2];
    let arrival = level
        .free_surface
        .iter()
        .find(|p| p.1 >= 0.5 * plateau && plateau > 0.0)
        .map(|p| p.0);
    (Some(plateau), arrival)
}

/// The statistics of a level field across the levels of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// `spread_<field>` = (max − min)/|mean| over the levels.
    Spread,
    /// `finest_change_<field>` = |f(finest) − f(second finest)| / |f(finest)|.
    FinestChange,
    /// `coarsest_over_finest_<field>` = f(coarsest)/f(finest).
    CoarsestOverFinest,
    /// `finest3_change_<field>` = the larger finest-pair change of the finest three levels,
    /// max(|f_n − f_{n−1}|/|f_n|, |f_{n−1} − f_{n−2}|/|f_{n−1}|).
    Finest3Change,
    /// `finest3_equal_<field>` = 1 if the finest three levels have the same value, else 0.
    Finest3Equal,
    /// `finest4_trend_<field>` = +1 if f grows at each of the three refinements among the
    /// finest four levels, −1 if it falls at each, else 0.
    Finest4Trend,
    /// `finest4_spread_<field>` = (max − min)/|mean| over the finest four levels.
    Finest4Spread,
}

impl Statistic {
    /// Every statistic.
    pub const ALL: [Statistic; 7] = [
        Statistic::Spread,
        Statistic::FinestChange,
        Statistic::CoarsestOverFinest,
        Statistic::Finest3Change,
        Statistic::Finest3Equal,
        Statistic::Finest4Trend,
        Statistic::Finest4Spread,
    ];

    /// The finest levels the statistic needs (None: every level).
    pub fn finest(self) -> Option<usize> {
        match self {
            Statistic::Spread | Statistic::CoarsestOverFinest => None,
            Statistic::FinestChange => Some(2),
            Statistic::Finest3Change | Statistic::Finest3Equal => Some(3),
            Statistic::Finest4Trend | Statistic::Finest4Spread => Some(4),
        }
    }

    /// The name prefix of its study scalars.
    pub fn prefix(self) -> &'static str {
        match self {
            Statistic::Spread => "spread_",
            Statistic::FinestChange => "finest_change_",
            Statistic::CoarsestOverFinest => "coarsest_over_finest_",
            Statistic::Finest3Change => "finest3_change_",
            Statistic::Finest3Equal => "finest3_equal_",
            Statistic::Finest4Trend => "finest4_trend_",
            Statistic::Finest4Spread => "finest4_spread_",
        }
    }

    /// The statistic of `values` (one per level, coarse to fine), if defined.
    pub fn of(self, values: &[f64]) -> Option<f64> {
        let n = values.len();
        let spread = |v: &[f64]| {
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(*x), b.max(*x))
                });
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            (hi - lo) / mean.abs()
        };
        let change = |i: usize| (values[i] - values[i - 1]).abs() / values[i].abs();
        match self {
            Statistic::Spread if n >= 1 => Some(spread(values)),
            Statistic::FinestChange if n >= 2 => Some(change(n - 1)),
            Statistic::CoarsestOverFinest if n >= 2 => Some(values[0] / values[n - 1]),
            Statistic::Finest3Change if n >= 3 => Some(change(n - 1).max(change(n - 2))),
            Statistic::Finest3Equal if n >= 3 => {
                let v = &values[n - 3..];
                Some(f64::from(u8::from(v[0] == v[1] && v[1] == v[2])))
            }
            Statistic::Finest4Trend if n >= 4 => {
                let v = &values[n - 4..];
                Some(if v.windows(2).all(|w| w[1] > w[0]) {
                    1.0
                } else if v.windows(2).all(|w| w[1] < w[0]) {
                    -1.0
                } else {
                    0.0
                })
            }
            Statistic::Finest4Spread if n >= 4 => Some(spread(&values[n - 4..])),
            _ => None,
        }
    }
}

/// The study scalars by name: a statistic over every level of a field that every level has,
/// and a statistic of the finest k levels ([`Statistic::finest`]) of a field those k levels
/// have (a level without the value, such as one without a pullback, leaves the scalar out, so
/// a check on it fails as not evaluated).
pub fn study_scalars(levels: &[LevelSummary]) -> Row {
    let mut s = Row::new();
    for f in LevelField::ALL {
        let v: Vec<Option<f64>> = levels.iter().map(|l| l.get(f)).collect();
        for stat in Statistic::ALL {
            let k = stat.finest().unwrap_or(v.len());
            if k == 0 || v.len() < k {
                continue;
            }
            let Some(values) = v[v.len() - k..]
                .iter()
                .copied()
                .collect::<Option<Vec<f64>>>()
            else {
                continue;
            };
            if let Some(x) = stat.of(&values) {
                s.insert(format!("{}{}", stat.prefix(), f.name()), x);
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_field_works() {
        for f in LevelField::ALL {
            assert_eq!(LevelField::named(f.name()), Some(f));
        }
        assert_eq!(LevelField::named("nope"), None);
        assert!(!LevelField::ArrivalTimeError.applies(false));
        assert_eq!(Statistic::FinestChange.of(&[1.0, 2.0, 4.0]), Some(0.5));
        assert_eq!(Statistic::CoarsestOverFinest.of(&[1.0, 4.0]), Some(0.25));
        assert!((Statistic::Spread.of(&[1.0, 3.0]).unwrap() - 1.0).abs() < 1e-15);
        assert_eq!(Statistic::FinestChange.of(&[1.0]), None);
        // the finest-level statistics look at the finest levels only
        let v = [9.0, 1.0, 2.0, 4.0, 8.0];
        assert_eq!(Statistic::Finest4Trend.of(&v), Some(1.0));
        assert_eq!(
            Statistic::Finest4Trend.of(&[8.0, 4.0, 2.0, 1.0]),
            Some(-1.0)
        );
        assert_eq!(Statistic::Finest4Trend.of(&[1.0, 4.0, 2.0, 8.0]), Some(0.0));
        assert_eq!(Statistic::Finest4Trend.of(&[1.0, 2.0, 4.0]), None);
        assert_eq!(Statistic::Finest3Change.of(&v), Some(0.5));
        assert_eq!(
            Statistic::Finest3Change.of(&[1.0, 1.0, 1.1]),
            Some((1.1f64 - 1.0) / 1.1)
        );
        assert_eq!(Statistic::Finest3Equal.of(&[5.0, 1.0, 1.0, 1.0]), Some(1.0));
        assert_eq!(Statistic::Finest3Equal.of(&[1.0, 1.0, 2.0]), Some(0.0));
        assert!((Statistic::Finest4Spread.of(&v).unwrap() - 7.0 / 3.75).abs() < 1e-15);
    }
}
