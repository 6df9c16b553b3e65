//! # voidlab-sim
//!
//! voidlab's integrators of the kernels: the material-point [`driver`] (piecewise-linear paths
//! with mixed strain, stress and ratio control, step cuts, the energy ledger, onset location)
//! and the 1D flyer-plate material point method [`mpm`] (P2G, grid update, G2P, time step,
//! contact, energy ledger, spall signal). It depends on the kernels and nalgebra only: no
//! file, no plot, no case schema, no progress bar; callers observe a run through callbacks.

pub mod driver;
pub mod mpm;
