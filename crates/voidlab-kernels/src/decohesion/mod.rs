//! Dissipation-based decohesion (a strong discontinuity inside a material point, theory D).
//!
//! ```text
//! ε = ε_e + ε_dc,   ε_dc = sym([u] ⊗ n) / L_e,          L_e = V_m / A_dc          (D.1)
//! τ = σ·n,  τ_e = sqrt((<τ_n>/τ_n0)² + (τ_t/τ_t0)²),  g(ū) = max(0, 1 − S_m ū)   (D.2)
//! S_m = τ_n0 / (2 G_I),   b = (τ_t0/τ_n0)(G_I/G_II)                              (D.3)
//! ```
//!
//! One concept per file: [`parameters`] (strengths, energies, snap-back limits), [`traction`]
//! (τ_n, τ_t, τ_e), [`softening`] (g(ū)), [`return_map`] (the local jump solve, fixed mode F and
//! associated A), [`crack`] (crack state, unloading, contact, full separation) and
//! [`behaviour`] (the composite "bulk until onset, then elastic + crack" behaviour).

pub mod behaviour;
pub mod crack;
pub mod parameters;
pub mod return_map;
pub mod softening;
pub mod traction;

pub use behaviour::{
    BifurcationOnset, Decohering, DecoheringState, OnsetCheck, OnsetCriterion, PrescribedOnset,
    WithDecohesion,
};
pub use crack::{crack_update, Crack, CrackRegime, CrackUpdate};
pub use parameters::{
    snap_back_check, snap_back_check_associated, DecohesionParameters, JumpDirection,
};
pub use return_map::{associated_return, fixed_mode_return, CohesiveLaw, JumpSolution};
pub use softening::LinearSoftening;
pub use traction::{decompose, effective_traction, effective_traction_gradient, Traction};
