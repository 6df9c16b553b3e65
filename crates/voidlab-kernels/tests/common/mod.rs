//! Materials shared by the kernel test binaries: the seed's steel (E = 207 GPa, ν = 0.3,
//! σ_0 = 207 MPa, f_0 = 0.01, non-hardening), as Gurson, Tvergaard or with given q.
//!
//! Each binary includes this module with `mod common;` next to its `main.rs`, so a helper a
//! binary does not use is not dead code of the others.
#![allow(dead_code)]

use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::GtnParameters;

/// Young's modulus of the steel (Pa).
pub const YOUNG: f64 = 207e9;
/// Poisson's ratio of the steel.
pub const POISSON: f64 = 0.3;
/// Initial matrix yield stress σ_0 (Pa).
pub const YIELD_STRESS: f64 = 207e6;
/// Initial porosity f_0.
pub const POROSITY: f64 = 0.01;

/// The steel's isotropic elasticity.
pub fn steel_elasticity() -> IsotropicElasticity {
    IsotropicElasticity::new(YOUNG, POISSON).unwrap()
}

/// The steel as a GTN material with the given (q1, q2, q3), no hardening.
pub fn steel_gtn(q: [f64; 3]) -> GtnParameters {
    GtnParameters {
        q1: q[0],
        q2: q[1],
        q3: q[2],
        ..GtnParameters::gurson(steel_elasticity(), YIELD_STRESS, POROSITY)
    }
}

/// The steel with Tvergaard's q = (1.5, 1, 2.25).
pub fn steel_tvergaard() -> GtnParameters {
    GtnParameters::tvergaard(steel_elasticity(), YIELD_STRESS, POROSITY)
}
