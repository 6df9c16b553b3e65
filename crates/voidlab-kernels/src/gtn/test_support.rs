//! Shared fixtures of the GTN unit tests.

use super::GtnParameters;
use crate::elasticity::IsotropicElasticity;

/// The seed's steel (E = 207 GPa, ν = 0.3, σ_0 = 207 MPa, f_0 = 0.01) with Tvergaard's
/// q1 = 1.5, q3 = q1² = 2.25.
pub(crate) fn seed_steel() -> GtnParameters {
    GtnParameters::tvergaard(
        IsotropicElasticity::new(2.07e11, 0.3).unwrap(),
        2.07e8,
        0.01,
    )
}

/// A reproducible stream of uniform numbers in [0, 1) (xorshift64, 53-bit mantissa).
pub(crate) fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}
