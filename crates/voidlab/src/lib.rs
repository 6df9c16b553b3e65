//! # voidlab
//!
//! Verification of constitutive models of ductile failure: Gurson–Tvergaard–Needleman porous
//! plasticity, loss of material stability through the acoustic tensor, a dissipation-based
//! decohesion law, and a 1D material point method for flyer-plate spall that calls the same
//! verified kernels.
//!
//! Layers (as in MFront/TFEL), each a crate the compiler keeps apart:
//! - `voidlab-kernels`: the material kernels ([`elastic`], [`gtn`], [`decohesion`]) and the
//!   localization analysis ([`bifurcation`]); they know nothing about drivers, files or plots;
//! - `voidlab-sim`: [`driver`] and [`mpm`] integrate them along paths and in space;
//! - this crate: [`case`] reads and validates TOML, [`checks`] and [`formulas`] judge a run,
//!   [`report`] writes CSV, JSON and plots, [`umat`] drives compiled UMATs, [`app`] ties a case to its run and the command line.

pub mod app;
pub mod case;
pub mod checks;
pub mod formulas;
pub mod mpm_output;
pub mod report;
pub mod umat;

// The kernels and the integrators, under one name for users of this crate.
pub use voidlab_kernels::{
    bifurcation, decohesion, elastic, elasticity, elementary, error, gtn, material, solvers, tensor,
};
pub use voidlab_sim::{driver, mpm};
