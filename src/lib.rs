//! # voidlab
//!
//! Verification of constitutive models of ductile failure: Gurson–Tvergaard–Needleman porous
//! plasticity, loss of material stability through the acoustic tensor, a dissipation-based
//! decohesion law, and a 1D material point method for flyer-plate spall that calls the same
//! verified kernels.
//!
//! Layers (as in MFront/TFEL): material kernels ([`elastic`], [`gtn`], [`decohesion`]) and
//! the localization analysis ([`bifurcation`]) know nothing about drivers, files or plots;
//! [`driver`] and [`mpm`] integrate them along paths and in space; [`case`] reads and
//! validates TOML; [`report`] writes CSV, JSON and plots.

pub mod app;
pub mod bifurcation;
pub mod case;
pub mod checks;
pub mod decohesion;
pub mod driver;
pub mod elastic;
pub mod elasticity;
pub mod elementary;
pub mod error;
pub mod formulas;
pub mod gtn;
pub mod material;
pub mod mpm;
pub mod report;
pub mod roots;
pub mod tensor;
