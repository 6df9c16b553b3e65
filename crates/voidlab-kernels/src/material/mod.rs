//! The behaviour interface shared by every constitutive kernel (MFront's "behaviour" layer).
//!
//! A behaviour is a pure function of (parameters, state, strain increment) that returns the
//! new state (which holds the stress), the tangents the caller asked for and the dissipation
//! increment, or a typed [`MaterialError`]. Drivers (point driver, MPM) are generic over
//! [`Behaviour`], so an effect a case does not ask for is not compiled into its hot loop.

pub mod substep;

use crate::elasticity::IsotropicElasticity;
use crate::error::MaterialError;
use crate::tensor::{Mandel, Mandel4};

/// Which tangents a caller needs (the flags of a [`Tangents`]). Computing none is the cheapest.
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

/// Caller-owned storage for the tangents an update is asked for.
///
/// A caller requests a tangent by lending its storage; the behaviour writes `dσ/dε` there and
/// leaves absent slots alone. MFront's behaviours write the driver's `Dt` the same way. An
/// update asked for no tangent therefore moves no 6×6 matrix: the [`Update`] it returns
/// holds only the state and the dissipation (88 bytes for GTN, against 728 when the update
/// returned two optional tangents by value, which cost a quarter of an elastic GTN update).
///
/// ```text
/// consistent: dσ_{n+1}/dε_{n+1} (theory A.6)     continuum: D_ep at the end of the step (A.7)
/// ```
#[derive(Debug, Default)]
pub struct Tangents<'a> {
    /// Where the consistent (algorithmic) tangent goes, if requested.
    pub consistent: Option<&'a mut Mandel4>,
    /// Where the continuum (rate) tangent goes, if requested.
    pub continuum: Option<&'a mut Mandel4>,
}

impl<'a> Tangents<'a> {
    /// No tangent (explicit dynamics, finite-difference probes).
    pub const NONE: Self = Self {
        consistent: None,
        continuum: None,
    };

    /// The consistent tangent only, into `d` (implicit drivers).
    pub fn consistent(d: &'a mut Mandel4) -> Self {
        Self {
            consistent: Some(d),
            continuum: None,
        }
    }

    /// The continuum tangent only, into `d` (bifurcation checks in explicit dynamics).
    pub fn continuum(d: &'a mut Mandel4) -> Self {
        Self {
            consistent: None,
            continuum: Some(d),
        }
    }

    /// Both tangents.
    pub fn both(consistent: &'a mut Mandel4, continuum: &'a mut Mandel4) -> Self {
        Self {
            consistent: Some(consistent),
            continuum: Some(continuum),
        }
    }

    /// Which slots are present.
    pub fn request(&self) -> TangentRequest {
        TangentRequest {
            consistent: self.consistent.is_some(),
            continuum: self.continuum.is_some(),
        }
    }

    /// A shorter-lived view of the same slots (to pass them on to an inner behaviour).
    pub fn reborrow(&mut self) -> Tangents<'_> {
        Tangents {
            consistent: self.consistent.as_deref_mut(),
            continuum: self.continuum.as_deref_mut(),
        }
    }

    /// Writes `d` into every requested slot: for a step whose two tangents coincide
    /// (elastic, failed, closed crack).
    #[inline]
    pub fn fill(&mut self, d: &Mandel4) {
        if let Some(c) = self.consistent.as_deref_mut() {
            copy_tangent(c, d);
        }
        if let Some(c) = self.continuum.as_deref_mut() {
            copy_tangent(c, d);
        }
    }
}

/// `*dst = *src` in three 96-byte pieces: each is copied inline with vector moves, where one
/// 288-byte assignment becomes a call to `memmove` that cost ~15 ns (a third of an elastic
/// GTN update asked for its tangent, perf on this machine).
#[inline]
fn copy_tangent(dst: &mut Mandel4, src: &Mandel4) {
    let (d, s) = (dst.as_mut_slice(), src.as_slice());
    d[..12].copy_from_slice(&s[..12]);
    d[12..24].copy_from_slice(&s[12..24]);
    d[24..].copy_from_slice(&s[24..]);
}

/// Owned tangents, for callers that keep them past the update (drivers, wrappers whose
/// criteria read the inner behaviour's tangent).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TangentStore {
    /// The consistent tangent, when it was requested.
    pub consistent: Option<Mandel4>,
    /// The continuum tangent, when it was requested.
    pub continuum: Option<Mandel4>,
}

impl TangentStore {
    /// Lends the slots `request` asks for (keeping their storage between calls) and drops
    /// the others, so the store holds exactly what the next update writes.
    pub fn slots(&mut self, request: TangentRequest) -> Tangents<'_> {
        fn slot(s: &mut Option<Mandel4>, wanted: bool) -> Option<&mut Mandel4> {
            if wanted {
                Some(s.get_or_insert_with(Mandel4::zeros))
            } else {
                *s = None;
                None
            }
        }
        Tangents {
            consistent: slot(&mut self.consistent, request.consistent),
            continuum: slot(&mut self.continuum, request.continuum),
        }
    }

    /// Hands `tangents` the tangents it asks for that this store holds.
    pub fn copy_to(&self, tangents: &mut Tangents<'_>) {
        if let (Some(d), Some(c)) = (tangents.consistent.as_deref_mut(), &self.consistent) {
            *d = *c;
        }
        if let (Some(d), Some(c)) = (tangents.continuum.as_deref_mut(), &self.continuum) {
            *d = *c;
        }
    }
}

/// One step of a path: the strain increment and the time interval it spans.
///
/// Rate-independent kernels read only the strain; rate-dependent ones (and foreign models
/// behind the UMAT interface, which receive `TIME` and `DTIME`) read the times too. A bare
/// strain increment converts into an increment at time 0 with `dt = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Increment {
    /// Strain increment Δε (Mandel).
    pub strain: Mandel,
    /// Time at the start of the step.
    pub time: f64,
    /// Time increment Δt.
    pub dt: f64,
}

impl Increment {
    /// The increment `strain` over `[time, time + dt]`.
    pub fn new(strain: Mandel, time: f64, dt: f64) -> Self {
        Self { strain, time, dt }
    }
}

/// What a behaviour's update accepts as its increment: an [`Increment`], or a bare strain
/// increment (Mandel), which is one at time 0 with `dt = 0`.
pub trait AsIncrement {
    /// The increment.
    fn as_increment(&self) -> Increment;
}

impl AsIncrement for Increment {
    #[inline]
    fn as_increment(&self) -> Increment {
        *self
    }
}

impl AsIncrement for Mandel {
    #[inline]
    fn as_increment(&self) -> Increment {
        Increment::new(*self, 0.0, 0.0)
    }
}

/// A named dissipation channel of a behaviour: each channel is one term of the energy
/// ledger (`d_plastic`, `d_decohesion`, `d_creep` per unit volume).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DissipationChannel {
    /// Plastic work `σ : Δε_p` (GTN, a UMAT's SPD).
    Plastic,
    /// Decohesion work `τ · Δ[u] / L_e`.
    Decohesion,
    /// Creep (viscous) dissipation (a UMAT's SCD).
    Creep,
}

impl DissipationChannel {
    /// The ledger column of the channel.
    pub fn column(&self) -> &'static str {
        match self {
            DissipationChannel::Plastic => "d_plastic",
            DissipationChannel::Decohesion => "d_decohesion",
            DissipationChannel::Creep => "d_creep",
        }
    }
}

/// Result of one constitutive update (the tangents go to the caller's [`Tangents`]).
#[derive(Debug, Clone)]
pub struct Update<S> {
    /// State at the end of the step (holds the stress).
    pub state: S,
    /// Plastic dissipation increment per unit volume, `σ_{n+1} : Δε_p` (J/m³).
    pub plastic_dissipation: f64,
    /// Decohesion dissipation increment per unit volume, `τ · Δ[u] / L_e` (J/m³).
    pub decohesion_dissipation: f64,
    /// Creep dissipation increment per unit volume (J/m³).
    pub creep_dissipation: f64,
}

impl<S> Update<S> {
    /// A step that dissipates nothing.
    pub fn elastic(state: S) -> Self {
        Self::dissipating(state, 0.0, 0.0)
    }

    /// A step with plastic and decohesion dissipation (no creep).
    pub fn dissipating(state: S, plastic: f64, decohesion: f64) -> Self {
        Self {
            state,
            plastic_dissipation: plastic,
            decohesion_dissipation: decohesion,
            creep_dissipation: 0.0,
        }
    }

    /// The dissipation of one channel.
    pub fn dissipation(&self, channel: DissipationChannel) -> f64 {
        match channel {
            DissipationChannel::Plastic => self.plastic_dissipation,
            DissipationChannel::Decohesion => self.decohesion_dissipation,
            DissipationChannel::Creep => self.creep_dissipation,
        }
    }

    /// Adds the dissipation of `other` (a later piece of the same increment).
    pub fn add_dissipation(&mut self, other: &Update<S>) {
        self.plastic_dissipation += other.plastic_dissipation;
        self.decohesion_dissipation += other.decohesion_dissipation;
        self.creep_dissipation += other.creep_dissipation;
    }
}

/// A small-strain constitutive behaviour (MFront's "behaviour" layer): a pure function of
/// (parameters, state, increment) that returns the new state, the tangents asked for and the
/// dissipation, or a typed [`MaterialError`].
///
/// A behaviour names its internal variables ([`Self::variables`]) and its dissipation
/// channels ([`Self::dissipation_channels`]), so drivers and outputs need no model-specific
/// getters: the porosity of GTN, the opening of a crack or the `STATEV` of a foreign model
/// are all variables.
pub trait Behaviour: Send + Sync {
    /// Internal state at a material point, including the stress.
    type State: Clone + std::fmt::Debug + Send + Sync;

    /// The elastic constants (used for stored energy, wave speeds and `det A^e`).
    fn elasticity(&self) -> &IsotropicElasticity;

    /// A stress scale for relative tolerances: the yield stress, or a fraction of E if elastic.
    fn stress_scale(&self) -> f64;

    /// The virgin state (zero stress).
    fn initial_state(&self) -> Self::State;

    /// Integrates one increment (a strain increment, or an [`Increment`] with its times) from
    /// `state`, writing the tangents `tangents` asks for.
    fn update(
        &self,
        state: &Self::State,
        increment: &impl AsIncrement,
        tangents: Tangents<'_>,
    ) -> Result<Update<Self::State>, MaterialError>;

    /// Stress held by a state.
    fn stress(&self, state: &Self::State) -> Mandel;

    /// The names of the internal variables, in a fixed order (`porosity`,
    /// `matrix_plastic_strain`, `opening`, …, or `statev1 …` of a foreign model).
    fn variables(&self) -> Vec<String> {
        Vec::new()
    }

    /// The number of internal variables (`variables().len()`, without forming the names).
    fn variable_count(&self) -> usize {
        self.variables().len()
    }

    /// The value of variable `index` (in the order of [`Self::variables`]) in `state`.
    fn variable(&self, _state: &Self::State, _index: usize) -> f64 {
        f64::NAN
    }

    /// The dissipation channels this behaviour books.
    fn dissipation_channels(&self) -> &'static [DissipationChannel] {
        &[]
    }

    /// True once the point carries no stress any more (f* ≥ f_u, or full separation).
    fn failed(&self, _state: &Self::State) -> bool {
        false
    }

    /// Why the point has failed as a material, if it has: it carries no stress any more, so
    /// nothing a driver computes after it is physics, and a point run ends there. A fully
    /// separated crack is not such a failure (it still carries contact in compression).
    fn failure(&self, _state: &Self::State) -> Option<&'static str> {
        None
    }

    /// Stored (recoverable) energy per unit volume, `½ σ : C⁻¹ : σ`.
    fn stored_energy(&self, state: &Self::State) -> f64 {
        self.elasticity().stored_energy(&self.stress(state))
    }

    /// Wave speed c of the acoustic spall estimate σ = ½ ρ0 c Δu_fs (theory E.4): the speed
    /// at which the release from the peak and the tension up to the spall strength travel in
    /// uniaxial strain.
    ///
    /// ```text
    /// c = c_L = sqrt(M/ρ0)   (an elastic bulk, the default)
    /// ```
    fn spall_wave_speed(&self, density: f64) -> f64 {
        self.elasticity().longitudinal_wave_speed(density)
    }

    /// Sets the element length `L_e = V/A` of a behaviour that depends on it (decohesion,
    /// theory D.1); others ignore it. The MPM sets it per level from the particle size.
    fn set_effective_length(&mut self, _length: f64) {}

    /// Names of the optional effects this behaviour carries (for `summary.json`).
    fn effects(&self) -> Vec<&'static str> {
        Vec::new()
    }
}

/// The index of the variable called `name`, if the behaviour has one.
pub fn variable_index<B: Behaviour>(behaviour: &B, name: &str) -> Option<usize> {
    behaviour.variables().iter().position(|v| v == name)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangents_works() {
        let (mut a, mut b) = (Mandel4::zeros(), Mandel4::zeros());
        let mut t = Tangents::both(&mut a, &mut b);
        assert_eq!(t.request(), TangentRequest::BOTH);
        assert_eq!(t.reborrow().request(), TangentRequest::BOTH);
        t.fill(&Mandel4::identity());
        assert_eq!((a, b), (Mandel4::identity(), Mandel4::identity()));
        assert_eq!(Tangents::NONE.request(), TangentRequest::NONE);
        assert_eq!(
            Tangents::continuum(&mut a).request(),
            TangentRequest::CONTINUUM
        );
        // a store lends exactly the requested slots, keeps their storage, drops the rest
        let mut store = TangentStore::default();
        store.slots(TangentRequest::BOTH).fill(&Mandel4::identity());
        assert_eq!(store.consistent, Some(Mandel4::identity()));
        assert_eq!(
            store.slots(TangentRequest::CONSISTENT).request(),
            TangentRequest::CONSISTENT
        );
        assert_eq!(store.consistent, Some(Mandel4::identity()));
        assert!(store.continuum.is_none());
        // and copies only what the receiver asks for
        let mut c = Mandel4::zeros();
        store.copy_to(&mut Tangents::consistent(&mut c));
        assert_eq!(c, Mandel4::identity());
        let mut d = Mandel4::zeros();
        store.copy_to(&mut Tangents::continuum(&mut d));
        assert_eq!(d, Mandel4::zeros());
        // the update carries no tangent: the state and one number per dissipation channel
        assert_eq!(
            std::mem::size_of::<Update<[f64; 14]>>(),
            (14 + 3) * std::mem::size_of::<f64>()
        );
    }
}
