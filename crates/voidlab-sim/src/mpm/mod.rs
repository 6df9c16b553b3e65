//! 1D material point method for flyer-plate impact and spall (theory E).
//!
//! A flyer of thickness h_f hits a target of thickness h_t at `impact_velocity` at t = 0
//! (same material, symmetric impact, theory E.3); the free-surface velocity of the target's
//! rear face is recorded and analysed for the spall pullback (E.4). The bar is in uniaxial
//! strain with a unit cross-section, so every extensive quantity is per unit area.
//!
//! Design:
//! - generic over [`voidlab_kernels::material::Behaviour`]: every particle carries the full 3D state
//!   and receives `Δε = (ΔF11, 0, 0, 0, 0, 0)`; there is no 1D constitutive code;
//! - explicit MUSL with FLIP velocities ([`step`]), lumped mass, GIMP (default) or linear
//!   shape functions ([`shape`]), time step from a Courant number on `c_L = sqrt(M/ρ)`;
//! - flyer and target are separate bodies with separate grid fields and frictionless
//!   multi-velocity-field contact ([`contact`]): they share a velocity while they approach
//!   and separate freely, so the interface never carries tension;
//! - an energy ledger ([`energy`]), free-surface analysis ([`signal`]), the Rankine–Hugoniot
//!   cross-check of the plastic wave against the point driver ([`hugoniot`]) and the mesh
//!   study ([`study`]); the outputs are written by the application crate.
//!
//! The free-surface velocity is the velocity of the target's last (rear) particle.

pub mod body;
pub mod contact;
pub mod energy;
pub mod grid;
pub mod hugoniot;
pub mod particles;
pub mod scene;
pub mod shape;
pub mod signal;
pub mod step;
pub mod study;

pub use scene::Scene;
pub use shape::ShapeFunction;
pub use step::Simulation;
pub use study::{
    run_level, run_study, run_study_observed, LevelResult, StudyProgress, StudyResult,
};

use std::fmt;

use voidlab_kernels::error::{MaterialError, ParameterError};

/// Why an MPM run could not be set up or finished.
#[derive(Debug, Clone, PartialEq)]
pub enum MpmError {
    /// A `[scene]` (or material) value is out of range; names the key and the allowed range.
    Scene(ParameterError),
    /// A constitutive update failed.
    Material {
        /// Cell size of the level (m).
        cell_size: f64,
        /// Time of the failing step (s).
        time: f64,
        /// Particle index.
        particle: usize,
        /// The kernel's error.
        error: MaterialError,
    },
    /// A particle's support left the grid.
    LeftGrid {
        /// Cell size of the level (m).
        cell_size: f64,
        /// Time (s).
        time: f64,
        /// Particle index.
        particle: usize,
        /// Its position (m).
        position: f64,
    },
    /// A particle would move more than one cell in one step.
    TooFast {
        /// Cell size of the level (m).
        cell_size: f64,
        /// Time (s).
        time: f64,
        /// Particle index.
        particle: usize,
        /// Displacement in the step (m).
        displacement: f64,
    },
    /// A particle's stretch F11 became non-positive (inverted) or non-finite.
    Inverted {
        /// Cell size of the level (m).
        cell_size: f64,
        /// Time (s).
        time: f64,
        /// Particle index.
        particle: usize,
        /// The stretch F11.
        stretch: f64,
    },
    /// The run was stopped from outside (a time limit).
    Stopped {
        /// Cell size of the level (m).
        cell_size: f64,
        /// Time reached (s).
        time: f64,
    },
    /// A NaN or infinity appeared.
    NonFinite {
        /// Cell size of the level (m).
        cell_size: f64,
        /// Time (s).
        time: f64,
        /// Where.
        what: &'static str,
    },
}

impl fmt::Display for MpmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MpmError::Scene(e) => write!(f, "[scene]: {e}"),
            MpmError::Material { cell_size, time, particle, error } => write!(
                f,
                "cell size {cell_size:e} m, t = {time:e} s, particle {particle}: {error}"
            ),
            MpmError::LeftGrid { cell_size, time, particle, position } => write!(
                f,
                "cell size {cell_size:e} m, t = {time:e} s: particle {particle} at x = {position:e} m left the grid"
            ),
            MpmError::TooFast { cell_size, time, particle, displacement } => write!(
                f,
                "cell size {cell_size:e} m, t = {time:e} s: particle {particle} moved {displacement:e} m, more than one cell, in one step; lower `cfl` (allowed (0, 1])"
            ),
            MpmError::Inverted { cell_size, time, particle, stretch } => write!(
                f,
                "cell size {cell_size:e} m, t = {time:e} s: particle {particle} has stretch F11 = {stretch:e} (inverted); the impact is too strong for a small-strain kernel or `cfl` too large"
            ),
            MpmError::Stopped { cell_size, time } => {
                write!(f, "cell size {cell_size:e} m: stopped at t = {time:e} s")
            }
            MpmError::NonFinite { cell_size, time, what } => {
                write!(f, "cell size {cell_size:e} m, t = {time:e} s: non-finite {what}")
            }
        }
    }
}

impl std::error::Error for MpmError {}

impl From<ParameterError> for MpmError {
    fn from(e: ParameterError) -> Self {
        MpmError::Scene(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_display_works() {
        let e = MpmError::from(ParameterError::new("cfl", 2.0, "(0, 1]"));
        assert_eq!(
            e.to_string(),
            "[scene]: `cfl` = 2 is outside the allowed range (0, 1]"
        );
    }

    #[test]
    fn error_display_handles_errors() {
        let e = MpmError::NonFinite {
            cell_size: 1e-3,
            time: 0.0,
            what: "stress",
        };
        assert!(e.to_string().contains("non-finite stress"));
    }
}
