//! The behaviour interface shared by every constitutive kernel (MFront's "behaviour" layer).
//!
//! A behaviour is a pure function of (parameters, state, strain increment) that returns the
//! new state (which holds the stress), the tangents the caller asked for and the dissipation
//! increment, or a typed [`MaterialError`]. Drivers (point driver, MPM) are generic over
//! [`Behaviour`], so an effect a case does not ask for is not compiled into its hot loop.

use crate::elasticity::IsotropicElasticity;
use crate::error::MaterialError;
use crate::tensor::{Mandel, Mandel4};

/// Which tangents the caller needs from an update. Computing none is the cheapest.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TangentRequest {
    /// The consistent (algorithmic) tangent `dσ_{n+1}/dε_{n+1}` (theory A.6).
    pub consistent: bool,
    /// The continuum (rate) tangent `D_ep` at the end of the step (theory A.7).
    pub continuum: bool,
}

impl TangentRequest {
    /// No tangent (explicit dynamics).
    pub const NONE: Self = Self {
        consistent: false,
        continuum: false,
    };
    /// Consistent tangent only (implicit drivers).
    pub const CONSISTENT: Self = Self {
        consistent: true,
        continuum: false,
    };
    /// Continuum tangent only (bifurcation checks in explicit dynamics).
    pub const CONTINUUM: Self = Self {
        consistent: false,
        continuum: true,
    };
    /// Both tangents.
    pub const BOTH: Self = Self {
        consistent: true,
        continuum: true,
    };
}

/// Result of one constitutive update.
#[derive(Debug, Clone)]
pub struct Update<S> {
    /// State at the end of the step (holds the stress).
    pub state: S,
    /// `dσ_{n+1}/dε_{n+1}`, when requested.
    pub consistent_tangent: Option<Mandel4>,
    /// The rate tangent at the end of the step, when requested.
    pub continuum_tangent: Option<Mandel4>,
    /// Plastic dissipation increment per unit volume, `σ_{n+1} : Δε_p` (J/m³).
    pub plastic_dissipation: f64,
    /// Decohesion dissipation increment per unit volume, `τ · Δ[u] / L_e` (J/m³).
    pub decohesion_dissipation: f64,
}

/// What a decohesion behaviour reports about its crack.
///
/// ```text
/// opening = [u]·n,   sliding = |[u] − ([u]·n) n|,   τ_e = sqrt(<τ_n/τ_n0>² + (τ_t/τ_t0)²)
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CrackObservables {
    /// Normal opening `[u]·n` (m).
    pub opening: f64,
    /// Tangential sliding magnitude (m).
    pub sliding: f64,
    /// Effective traction `τ_e` (dimensionless, 1 on the decohesion surface at onset).
    pub effective_traction: f64,
}

/// A small-strain constitutive behaviour.
pub trait Behaviour: Send + Sync {
    /// Internal state at a material point, including the stress.
    type State: Clone + std::fmt::Debug + Send + Sync;

    /// The elastic constants (used for stored energy, wave speeds and `det A^e`).
    fn elasticity(&self) -> &IsotropicElasticity;

    /// A stress scale for relative tolerances: the yield stress, or a fraction of E if elastic.
    fn stress_scale(&self) -> f64;

    /// The virgin state (zero stress).
    fn initial_state(&self) -> Self::State;

    /// Integrates one strain increment from `state`.
    fn update(
        &self,
        state: &Self::State,
        strain_increment: &Mandel,
        request: TangentRequest,
    ) -> Result<Update<Self::State>, MaterialError>;

    /// Stress held by a state.
    fn stress(&self, state: &Self::State) -> Mandel;

    /// Void volume fraction (0 for dense materials).
    fn porosity(&self, _state: &Self::State) -> f64 {
        0.0
    }

    /// Matrix equivalent plastic strain ε_M (0 for elastic materials).
    fn matrix_plastic_strain(&self, _state: &Self::State) -> f64 {
        0.0
    }

    /// True once the point carries no stress any more (f* ≥ f_u, or full separation).
    fn failed(&self, _state: &Self::State) -> bool {
        false
    }

    /// Stored (recoverable) energy per unit volume, `½ σ : C⁻¹ : σ`.
    fn stored_energy(&self, state: &Self::State) -> f64 {
        self.elasticity().stored_energy(&self.stress(state))
    }

    /// Crack observables (opening, sliding, effective traction) of a decohesion behaviour.
    fn crack_observables(&self, _state: &Self::State) -> Option<CrackObservables> {
        None
    }

    /// Names of the optional effects this behaviour carries (for `summary.json`).
    fn effects(&self) -> Vec<&'static str> {
        Vec::new()
    }
}

/// Visitor that receives a concrete, monomorphised behaviour chosen at run time.
///
/// Case files pick a model and its optional effects at run time; the visitor turns that
/// choice into one concrete type, so the hot loop is compiled for exactly those effects.
pub trait BehaviourVisitor {
    /// What the visit returns.
    type Output;
    /// Called once with the concrete behaviour.
    fn visit<B: Behaviour + Clone + 'static>(self, behaviour: B) -> Self::Output;
}
