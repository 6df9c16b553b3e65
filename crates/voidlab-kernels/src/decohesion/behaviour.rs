//! The composite behaviour: the bulk model until onset, then an elastic bulk carrying a crack
//! (theory D.1, D.4 and the "Decisions").
//!
//! ```text
//! before onset:  σ from the bulk behaviour B (e.g. GTN);  onset criterion checked at the end of each step
//! at onset:      the step is split at the onset fraction α (margin(α) = 0), the crack gets n, m and
//!                strengths, the snap-back limit is checked, and (1 − α)Δε goes to the crack
//! after onset:   bulk elastic (frozen internal variables) + crack_update
//! ```

use super::crack::{crack_update, Crack, CrackUpdate};
use super::parameters::{
    snap_back_check, snap_back_check_associated, DecohesionParameters, JumpDirection,
};
use super::return_map::CohesiveLaw;
use super::traction::{decompose, effective_traction, effective_traction_gradient};
use crate::elasticity::IsotropicElasticity;
use crate::error::{MaterialError, ParameterError};
use crate::material::{
    AsIncrement, Behaviour, BehaviourVisitor, DissipationChannel, Increment, TangentRequest,
    TangentStore, Tangents, Update,
};
use crate::solvers::{illinois_keeping, Bracket};
use crate::tensor::{self, Mandel, Mandel4};
use nalgebra::Vector3;
use std::ops::ControlFlow;

/// Outcome of an onset check at the end of a bulk step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnsetCheck {
    /// Onset margin: positive before onset, `≤ 0` once the crack must start.
    pub margin: f64,
    /// The reported indicator (τ_e on the prescribed normal, or `det_a_ratio`).
    pub indicator: f64,
    /// Effective traction to report before onset (0 when the criterion has none).
    pub effective_traction: f64,
    /// Crack normal n if the crack starts now.
    pub normal: Vector3<f64>,
    /// Jump direction m if the crack starts now.
    pub mode: Vector3<f64>,
}

/// The scalar part of an [`OnsetCheck`]: what every bulk step needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnsetScreen {
    /// Onset margin: positive before onset, `≤ 0` once the crack must start.
    pub margin: f64,
    /// The reported indicator (τ_e on the prescribed normal, or `det_a_ratio`).
    pub indicator: f64,
    /// Effective traction to report before onset (0 when the criterion has none).
    pub effective_traction: f64,
}

/// Decides at the end of a bulk step whether (and with which n, m and strengths) a crack starts.
///
/// Implementations are small value types, so `Decohering<B, O>` is monomorphised per criterion.
pub trait OnsetCriterion: Clone + Send + Sync + std::fmt::Debug {
    /// Name as written in case files (`trigger = "..."`).
    fn name(&self) -> &'static str;

    /// Bulk tangents the check needs.
    fn tangent_request(&self) -> TangentRequest;

    /// Evaluates the criterion for the end-of-step stress and bulk tangents.
    fn check(
        &self,
        elasticity: &IsotropicElasticity,
        parameters: &DecohesionParameters,
        stress: &Mandel,
        consistent_tangent: Option<&Mandel4>,
        continuum_tangent: Option<&Mandel4>,
    ) -> Result<OnsetCheck, MaterialError>;

    /// The onset margin, indicator and effective traction alone, without the crack's n and m.
    ///
    /// ```text
    /// screen(σ, D) = (margin, indicator, τ_e)  of  check(σ, D)
    /// ```
    /// Called on every bulk step, so criteria whose n, m are costly (a null vector, a
    /// hemisphere search) override it; `check` then runs only once, at onset.
    /// Default: [`OnsetCriterion::check`].
    fn screen(
        &self,
        elasticity: &IsotropicElasticity,
        parameters: &DecohesionParameters,
        stress: &Mandel,
        consistent_tangent: Option<&Mandel4>,
        continuum_tangent: Option<&Mandel4>,
    ) -> Result<OnsetScreen, MaterialError> {
        let c = self.check(
            elasticity,
            parameters,
            stress,
            consistent_tangent,
            continuum_tangent,
        )?;
        Ok(OnsetScreen {
            margin: c.margin,
            indicator: c.indicator,
            effective_traction: c.effective_traction,
        })
    }

    /// Strengths `(τ_n0, τ_t0)` of the crack that starts at `stress` on `normal`.
    /// Default: the input strengths.
    fn strengths(
        &self,
        parameters: &DecohesionParameters,
        _stress: &Mandel,
        _normal: &Vector3<f64>,
    ) -> (f64, f64) {
        (parameters.normal_strength, parameters.shear_strength)
    }
}

/// Onset on a given plane when the effective traction with the input strengths reaches 1
/// (`trigger = "prescribed"`, used with `model = "elastic"`).
///
/// ```text
/// margin = 1 − τ_e(σ·n; τ_n0, τ_t0),   m = ∂τ_e/∂τ / |∂τ_e/∂τ|  at onset (frozen for option F)
/// ```
/// Source: theory D.2, D.5 (decohesion starting at τ_n0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrescribedOnset {
    /// Crack normal (normalised when used).
    pub normal: Vector3<f64>,
}

impl OnsetCriterion for PrescribedOnset {
    fn name(&self) -> &'static str {
        "prescribed"
    }

    fn tangent_request(&self) -> TangentRequest {
        TangentRequest::NONE
    }

    fn check(
        &self,
        _elasticity: &IsotropicElasticity,
        parameters: &DecohesionParameters,
        stress: &Mandel,
        _consistent: Option<&Mandel4>,
        _continuum: Option<&Mandel4>,
    ) -> Result<OnsetCheck, MaterialError> {
        let norm = self.normal.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(MaterialError::NonFinite("prescribed crack normal"));
        }
        let n = self.normal / norm;
        let t = decompose(stress, &n);
        let (tn0, tt0) = (parameters.normal_strength, parameters.shear_strength);
        let te = effective_traction(&t, tn0, tt0);
        let v = effective_traction_gradient(&t, &n, tn0, tt0);
        let mode = if v.norm() > 0.0 { v.normalize() } else { n };
        Ok(OnsetCheck {
            margin: 1.0 - te,
            indicator: te,
            effective_traction: te,
            normal: n,
            mode,
        })
    }
}

/// Onset at loss of ellipticity of the bulk tangent (`trigger = "bifurcation"`), with n and m
/// from the localization analysis and strengths set so that the onset traction lies on the
/// decohesion surface.
///
/// ```text
/// margin = det_a_ratio = min_n det A(n) / det A^e          (theory C.6; onset when ≤ 0)
/// r = τ_t0/τ_n0 (input),  τ_n0 = sqrt(<τ_n>² + τ_t²/r²),  τ_t0 = r τ_n0   (theory D.4, recommendation)
/// ```
/// With `fixed_normal = Some(n)` only that normal is analysed (the 1-D MPM uses `n = e1`).
/// The continuum tangent (A.7) is used by default, the consistent one (A.6) on request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BifurcationOnset {
    /// Analyse the consistent tangent instead of the continuum tangent.
    pub use_consistent_tangent: bool,
    /// Analyse only this normal instead of searching the hemisphere.
    pub fixed_normal: Option<Vector3<f64>>,
}

impl BifurcationOnset {
    /// The tangent the analysis runs on: continuum (default) or consistent.
    fn analysed_tangent<'a>(
        &self,
        consistent: Option<&'a Mandel4>,
        continuum: Option<&'a Mandel4>,
    ) -> Result<&'a Mandel4, MaterialError> {
        if self.use_consistent_tangent {
            consistent
        } else {
            continuum
        }
        .ok_or(MaterialError::NonFinite(
            "bulk tangent for the bifurcation check",
        ))
    }
}

impl OnsetCriterion for BifurcationOnset {
    fn name(&self) -> &'static str {
        "bifurcation"
    }

    fn tangent_request(&self) -> TangentRequest {
        if self.use_consistent_tangent {
            TangentRequest::CONSISTENT
        } else {
            TangentRequest::CONTINUUM
        }
    }

    fn check(
        &self,
        elasticity: &IsotropicElasticity,
        _parameters: &DecohesionParameters,
        _stress: &Mandel,
        consistent: Option<&Mandel4>,
        continuum: Option<&Mandel4>,
    ) -> Result<OnsetCheck, MaterialError> {
        let tangent = self.analysed_tangent(consistent, continuum)?;
        let loc = match &self.fixed_normal {
            Some(n) => crate::bifurcation::evaluate_normal(tangent, elasticity, n),
            None => crate::bifurcation::search(tangent, elasticity),
        };
        if !loc.det_ratio.is_finite() {
            return Err(MaterialError::NonFinite("det A ratio"));
        }
        Ok(OnsetCheck {
            margin: loc.det_ratio,
            indicator: loc.det_ratio,
            effective_traction: 0.0,
            normal: loc.normal,
            mode: loc.mode,
        })
    }

    /// With a fixed normal only `det A(n)/det A^e` is needed before onset: one 3×3
    /// determinant of the acoustic tensor (theory C.1, C.6); the null vector m (an SVD) is
    /// left to [`OnsetCriterion::check`] at onset.
    ///
    /// ```text
    /// margin = det A(n̂) / (G² (λ + 2G)),   A_ik = n_j D_ijkl n_l
    /// ```
    fn screen(
        &self,
        elasticity: &IsotropicElasticity,
        parameters: &DecohesionParameters,
        stress: &Mandel,
        consistent: Option<&Mandel4>,
        continuum: Option<&Mandel4>,
    ) -> Result<OnsetScreen, MaterialError> {
        let Some(n) = &self.fixed_normal else {
            let c = self.check(elasticity, parameters, stress, consistent, continuum)?;
            return Ok(OnsetScreen {
                margin: c.margin,
                indicator: c.indicator,
                effective_traction: c.effective_traction,
            });
        };
        let tangent = self.analysed_tangent(consistent, continuum)?;
        let ratio = crate::bifurcation::det_ratio(tangent, elasticity, n);
        if !ratio.is_finite() {
            return Err(MaterialError::NonFinite("det A ratio"));
        }
        Ok(OnsetScreen {
            margin: ratio,
            indicator: ratio,
            effective_traction: 0.0,
        })
    }

    fn strengths(
        &self,
        parameters: &DecohesionParameters,
        stress: &Mandel,
        normal: &Vector3<f64>,
    ) -> (f64, f64) {
        let r = parameters.strength_ratio();
        let t = decompose(stress, normal);
        let tn0 = t.normal.max(0.0).hypot(t.shear.norm() / r);
        (tn0, r * tn0)
    }
}

/// The bulk behaviour until onset, then an elastic bulk with a crack (theory D).
///
/// Tangents: before onset, the bulk's; after onset, the crack's consistent tangent is returned
/// for both `consistent` and `continuum` requests (for option F it equals the rate form at the
/// end state; for option A it tends to it as the step goes to zero).
/// `plastic_dissipation` is the bulk's (0 after onset); `decohesion_dissipation` is the crack's.
///
/// # Examples
/// Mode I on an elastic bulk with a crack prescribed normal to e1, pulled in uniaxial strain
/// until the faces separate: the stress never exceeds τ_n0, ends at zero, and the dissipation
/// per unit volume is G_I / L_e (the whole fracture energy of the crack, theory D.3).
/// ```
/// use nalgebra::Vector3;
/// use voidlab_kernels::decohesion::{
///     Decohering, DecohesionParameters, JumpDirection, PrescribedOnset,
/// };
/// use voidlab_kernels::elastic::Elastic;
/// use voidlab_kernels::elasticity::IsotropicElasticity;
/// use voidlab_kernels::material::{Behaviour, Tangents};
/// use voidlab_kernels::tensor::from_components;
///
/// let bulk = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
/// let law = DecohesionParameters {
///     normal_strength: 500e6,
///     shear_strength: 500e6,
///     opening_energy: 1e3,
///     shear_energy: 1e3,
///     effective_length: 1e-3,
///     jump_direction: JumpDirection::FixedMode,
/// };
/// let onset = PrescribedOnset { normal: Vector3::x() };
/// let point = Decohering::new(bulk, law, onset).unwrap();
/// let (mut state, mut dissipated, mut peak) = (point.initial_state(), 0.0, 0.0_f64);
/// let step = from_components([2e-6, 0.0, 0.0, 0.0, 0.0, 0.0]);
/// for _ in 0..3000 {
///     let up = point.update(&state, &step, Tangents::NONE).unwrap();
///     dissipated += up.decohesion_dissipation;
///     state = up.state;
///     peak = peak.max(point.stress(&state)[0]);
/// }
/// assert!(peak <= 500e6 * (1.0 + 1e-12));
/// assert_eq!(point.stress(&state)[0], 0.0);
/// assert!((dissipated - 1e3 / 1e-3).abs() < 1e-9 * 1e6);
/// ```
#[derive(Debug, Clone)]
pub struct Decohering<B: Behaviour, O: OnsetCriterion> {
    /// The bulk behaviour before onset.
    pub bulk: B,
    /// Decohesion input.
    pub parameters: DecohesionParameters,
    /// Onset criterion.
    pub onset: O,
}

/// State of a [`Decohering`] point.
#[derive(Debug, Clone, PartialEq)]
pub struct DecoheringState<S> {
    /// Bulk state (frozen after onset: porosity and matrix plastic strain keep their onset values).
    pub bulk: S,
    /// The crack, once started.
    pub crack: Option<Crack>,
    /// Current stress.
    pub stress: Mandel,
    /// Onset margin at the end of the last bulk step (positive before onset).
    pub onset_margin: f64,
    /// Onset indicator at the end of the last bulk step (τ_e on the prescribed normal, or det ratio).
    pub onset_indicator: f64,
    /// Effective traction τ_e at the end of the last step (crack strengths after onset).
    pub effective_traction: f64,
}

impl<S> DecoheringState<S> {
    /// Opening `[u]·n` (m), 0 before onset.
    pub fn opening(&self) -> f64 {
        self.crack.as_ref().map_or(0.0, Crack::opening)
    }

    /// Sliding `|[u] − ([u]·n) n|` (m), 0 before onset.
    pub fn sliding(&self) -> f64 {
        self.crack.as_ref().map_or(0.0, Crack::sliding)
    }

    /// Effective traction `τ_e` (theory D.2): with the crack's strengths after onset; before
    /// onset the prescribed trigger's value on its normal, 0 for other triggers.
    pub fn effective_traction(&self) -> f64 {
        self.effective_traction
    }
}

impl<B: Behaviour, O: OnsetCriterion> Decohering<B, O> {
    /// Builds the behaviour after validating the decohesion parameters.
    pub fn new(
        bulk: B,
        parameters: DecohesionParameters,
        onset: O,
    ) -> Result<Self, ParameterError> {
        parameters.validate()?;
        Ok(Self {
            bulk,
            parameters,
            onset,
        })
    }

    fn bulk_request(&self, request: TangentRequest) -> TangentRequest {
        let o = self.onset.tangent_request();
        TangentRequest {
            consistent: request.consistent || o.consistent,
            continuum: request.continuum || o.continuum,
        }
    }

    /// The bulk's update over `fraction` of the increment, and the onset screen at its end.
    fn bulk_piece(
        &self,
        state: &DecoheringState<B::State>,
        increment: &Increment,
        fraction: f64,
        request: TangentRequest,
        store: &mut TangentStore,
    ) -> Result<(Update<B::State>, OnsetScreen), MaterialError> {
        let u = self.bulk.update(
            &state.bulk,
            &Increment::new(
                fraction * increment.strain,
                increment.time,
                fraction * increment.dt,
            ),
            store.slots(request),
        )?;
        let stress = self.bulk.stress(&u.state);
        let check = self.onset.screen(
            self.bulk.elasticity(),
            &self.parameters,
            &stress,
            store.consistent.as_ref(),
            store.continuum.as_ref(),
        )?;
        Ok((u, check))
    }

    /// Locates an onset inside the step: margin(α) = 0 by Illinois regula falsi on [0, 1], so
    /// that the crack starts on the onset surface (no stress jump, theory D.4). Returns the
    /// bulk update to the end of the bracket past the onset (margin ≤ 0), where the crack
    /// starts, its tangents and that fraction α.
    fn onset_in_step(
        &self,
        state: &DecoheringState<B::State>,
        increment: &Increment,
        request: TangentRequest,
        full: (Update<B::State>, OnsetScreen, TangentStore),
    ) -> Result<(Update<B::State>, TangentStore, f64), MaterialError> {
        let end_margin = full.1.margin;
        let mut best = full;
        let search = illinois_keeping(
            |fraction| {
                let mut store = TangentStore::default();
                let (u, c) = self.bulk_piece(state, increment, fraction, request, &mut store)?;
                Ok::<_, MaterialError>(Some((c.margin, (u, c, store))))
            },
            Bracket {
                a: 0.0,
                ga: state.onset_margin.max(f64::MIN_POSITIVE),
                b: 1.0,
                gb: end_margin,
            },
            |r| r.gb.abs() <= 1e-13 || r.b - r.a <= 1e-13,
            ONSET_ITERATIONS,
            |sample, _| {
                if sample.g <= 0.0 {
                    best = sample.state;
                }
                ControlFlow::Continue(())
            },
        )?;
        let (onset_update, _, tangents) = best;
        Ok((onset_update, tangents, search.bracket.b))
    }

    /// The cohesive law of a crack starting at `stress` on `normal` (theory D.3, D.4).
    ///
    /// ```text
    /// (τ_n0, τ_t0) from the onset criterion,   S_m = τ_n0/(2 G_I),   b = (τ_t0/τ_n0)(G_I/G_II)
    /// ```
    pub fn cohesive_law(&self, stress: &Mandel, normal: &Vector3<f64>) -> CohesiveLaw {
        let (tn0, tt0) = self.onset.strengths(&self.parameters, stress, normal);
        let p = &self.parameters;
        CohesiveLaw {
            normal_strength: tn0,
            shear_strength: tt0,
            softening_slope: tn0 / (2.0 * p.opening_energy),
            mixity: (tt0 / tn0) * (p.opening_energy / p.shear_energy),
        }
    }

    /// Starts the crack at `stress` (snap-back checked first, theory D.4).
    pub fn start_crack(&self, stress: &Mandel, check: &OnsetCheck) -> Result<Crack, MaterialError> {
        let law = self.cohesive_law(stress, &check.normal);
        if !(law.normal_strength.is_finite()
            && law.normal_strength > 0.0
            && law.shear_strength.is_finite()
            && law.shear_strength > 0.0)
        {
            return Err(MaterialError::NonFinite("crack strengths at onset"));
        }
        let crack = Crack::new(
            &check.normal,
            &check.mode,
            self.parameters.jump_direction,
            law,
        )?;
        let elasticity = self.bulk.elasticity();
        match self.parameters.jump_direction {
            JumpDirection::FixedMode => snap_back_check(
                elasticity,
                law.normal_strength,
                law.shear_strength,
                law.softening_slope,
                law.mixity,
                self.parameters.effective_length,
                &crack.mode,
                &crack.normal,
            )?,
            JumpDirection::Associated => snap_back_check_associated(
                elasticity,
                law.normal_strength,
                law.shear_strength,
                law.softening_slope,
                law.mixity,
                self.parameters.effective_length,
            )?,
        }
        Ok(crack)
    }
}

/// A [`BehaviourVisitor`] adapter that wraps the visited bulk behaviour in [`Decohering`] and
/// forwards the composite to `inner`, so a run-time choice of bulk model (e.g.
/// `gtn::dispatch`) plus decohesion still yields one monomorphised type.
///
/// ```text
/// visit(B)  →  inner.visit(Decohering<B, O> { bulk: B, parameters, onset })
/// ```
#[derive(Debug, Clone)]
pub struct WithDecohesion<O, V> {
    /// Decohesion input.
    pub parameters: DecohesionParameters,
    /// Onset criterion.
    pub onset: O,
    /// The visitor that receives the composite behaviour.
    pub inner: V,
}

impl<O: OnsetCriterion + 'static, V: BehaviourVisitor> BehaviourVisitor for WithDecohesion<O, V> {
    type Output = Result<V::Output, ParameterError>;

    fn visit<B: Behaviour + Clone + 'static>(self, behaviour: B) -> Self::Output {
        Ok(self
            .inner
            .visit(Decohering::new(behaviour, self.parameters, self.onset)?))
    }
}

/// The update of a cracked point: the crack's tangent to the caller, the frozen bulk state,
/// and the onset record (margin, indicator) kept from the step where the crack started.
fn cracked_update<S>(
    cu: CrackUpdate,
    tangents: &mut Tangents<'_>,
    bulk: S,
    plastic_dissipation: f64,
    (onset_margin, onset_indicator): (f64, f64),
) -> Update<DecoheringState<S>> {
    if let Some(t) = &cu.tangent {
        tangents.fill(t);
    }
    let effective_traction = cu.crack.effective_traction(&cu.stress);
    Update {
        plastic_dissipation,
        decohesion_dissipation: cu.dissipation,
        creep_dissipation: 0.0,
        state: DecoheringState {
            bulk,
            crack: Some(cu.crack),
            stress: cu.stress,
            onset_margin,
            onset_indicator,
            effective_traction,
        },
    }
}

/// The crack's variables of a decohering behaviour, after the bulk's.
pub const CRACK_VARIABLES: [&str; 5] = [
    "opening",
    "sliding",
    "effective_traction",
    "crack_started",
    "crack_separated",
];

/// Iterations allowed to locate the onset fraction within a step.
const ONSET_ITERATIONS: usize = 80;

impl<B: Behaviour, O: OnsetCriterion> Behaviour for Decohering<B, O> {
    type State = DecoheringState<B::State>;

    fn elasticity(&self) -> &IsotropicElasticity {
        self.bulk.elasticity()
    }

    fn stress_scale(&self) -> f64 {
        self.bulk.stress_scale()
    }

    fn initial_state(&self) -> Self::State {
        let bulk = self.bulk.initial_state();
        let stress = self.bulk.stress(&bulk);
        let c = self.bulk.elasticity().stiffness();
        let check = self
            .onset
            .check(
                self.bulk.elasticity(),
                &self.parameters,
                &stress,
                Some(&c),
                Some(&c),
            )
            .ok();
        DecoheringState {
            bulk,
            crack: None,
            stress,
            onset_margin: check.map_or(1.0, |c| c.margin),
            onset_indicator: check.map_or(0.0, |c| c.indicator),
            effective_traction: check.map_or(0.0, |c| c.effective_traction),
        }
    }

    fn update(
        &self,
        state: &Self::State,
        increment: &impl AsIncrement,
        mut tangents: Tangents<'_>,
    ) -> Result<Update<Self::State>, MaterialError> {
        let increment = increment.as_increment();
        let strain_increment = &increment.strain;
        if !tensor::is_finite(strain_increment) {
            return Err(MaterialError::NonFinite("strain increment"));
        }
        let elasticity = self.bulk.elasticity();
        let request = tangents.request();
        let want_tangent = request.consistent || request.continuum;
        let le = self.parameters.effective_length;
        if let Some(crack) = &state.crack {
            let cu = crack_update(
                elasticity,
                crack,
                &state.stress,
                strain_increment,
                le,
                want_tangent,
            )?;
            return Ok(cracked_update(
                cu,
                &mut tangents,
                state.bulk.clone(),
                0.0,
                (state.onset_margin, state.onset_indicator),
            ));
        }

        // The bulk tangents the caller or the criterion needs, in local storage: the onset
        // screen reads them before we know whether they are the caller's answer.
        let bulk_request = self.bulk_request(request);
        let mut best_tangents = TangentStore::default();
        let (full, check) =
            self.bulk_piece(state, &increment, 1.0, bulk_request, &mut best_tangents)?;
        if check.margin > 0.0 {
            best_tangents.copy_to(&mut tangents);
            let stress = self.bulk.stress(&full.state);
            return Ok(Update {
                plastic_dissipation: full.plastic_dissipation,
                decohesion_dissipation: 0.0,
                creep_dissipation: full.creep_dissipation,
                state: DecoheringState {
                    bulk: full.state,
                    crack: None,
                    stress,
                    onset_margin: check.margin,
                    onset_indicator: check.indicator,
                    effective_traction: check.effective_traction,
                },
            });
        }

        let (onset_update, best_tangents, a_hi) = self.onset_in_step(
            state,
            &increment,
            bulk_request,
            (full, check, best_tangents),
        )?;
        let onset_stress = self.bulk.stress(&onset_update.state);
        // n and m only now, once per crack.
        let onset_check = self.onset.check(
            elasticity,
            &self.parameters,
            &onset_stress,
            best_tangents.consistent.as_ref(),
            best_tangents.continuum.as_ref(),
        )?;
        let crack = self.start_crack(&onset_stress, &onset_check)?;
        let rest = (1.0 - a_hi) * strain_increment;
        let cu = crack_update(elasticity, &crack, &onset_stress, &rest, le, want_tangent)?;
        Ok(cracked_update(
            cu,
            &mut tangents,
            onset_update.state,
            onset_update.plastic_dissipation,
            (onset_check.margin, onset_check.indicator),
        ))
    }

    fn stress(&self, state: &Self::State) -> Mandel {
        state.stress
    }

    /// The bulk's variables, then `opening`, `sliding`, `effective_traction`,
    /// `crack_started` and `crack_separated` (1 or 0).
    fn variables(&self) -> Vec<String> {
        let mut v = self.bulk.variables();
        v.extend(CRACK_VARIABLES.iter().map(|s| s.to_string()));
        v
    }

    fn variable_count(&self) -> usize {
        self.bulk.variable_count() + CRACK_VARIABLES.len()
    }

    fn variable(&self, state: &Self::State, index: usize) -> f64 {
        let n = self.bulk.variable_count();
        if index < n {
            return self.bulk.variable(&state.bulk, index);
        }
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        match index - n {
            0 => state.opening(),
            1 => state.sliding(),
            2 => state.effective_traction(),
            3 => flag(state.crack.is_some()),
            4 => flag(state.crack.as_ref().is_some_and(|c| c.separated)),
            _ => f64::NAN,
        }
    }

    fn dissipation_channels(&self) -> &'static [DissipationChannel] {
        &[DissipationChannel::Plastic, DissipationChannel::Decohesion]
    }

    /// The bulk's: the waves before a crack opens run in the bulk.
    fn spall_wave_speed(&self, density: f64) -> f64 {
        self.bulk.spall_wave_speed(density)
    }

    fn set_effective_length(&mut self, length: f64) {
        self.parameters.effective_length = length;
        self.bulk.set_effective_length(length);
    }

    fn failed(&self, state: &Self::State) -> bool {
        state
            .crack
            .as_ref()
            .map_or(self.bulk.failed(&state.bulk), |c| c.separated)
    }

    fn failure(&self, state: &Self::State) -> Option<&'static str> {
        // once a crack has started, the bulk is frozen elastic and cannot fail
        match state.crack {
            None => self.bulk.failure(&state.bulk),
            Some(_) => None,
        }
    }

    fn stored_energy(&self, state: &Self::State) -> f64 {
        match state.crack {
            None => self.bulk.stored_energy(&state.bulk),
            Some(_) => self.bulk.elasticity().stored_energy(&state.stress),
        }
    }

    fn effects(&self) -> Vec<&'static str> {
        let mut e = self.bulk.effects();
        e.push("decohesion");
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastic::Elastic;
    use crate::tensor;
    use approx::assert_relative_eq;

    fn point(le: f64) -> Decohering<Elastic, PrescribedOnset> {
        Decohering::new(
            Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap()),
            DecohesionParameters {
                normal_strength: 5e8,
                shear_strength: 5e8,
                opening_energy: 2.5e4,
                shear_energy: 2.5e4,
                effective_length: le,
                jump_direction: JumpDirection::FixedMode,
            },
            PrescribedOnset {
                normal: Vector3::x(),
            },
        )
        .unwrap()
    }

    #[test]
    fn decohering_works() {
        let p = point(0.01);
        let s0 = p.initial_state();
        assert_eq!(s0.effective_traction(), 0.0);
        // One step straight past onset: the step is split at τ_n = τ_n0.
        let e0 = 5e8 / p.elasticity().p_wave();
        let de = tensor::from_components([1.5 * e0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut d = Mandel4::zeros();
        let u = p.update(&s0, &de, Tangents::consistent(&mut d)).unwrap();
        let crack = u.state.crack.as_ref().unwrap();
        // the softening branch of the crack: the tangent D11 is negative (S_m L_e > 0)
        assert!(d[(0, 0)] < 0.0, "{}", d[(0, 0)]);
        assert_eq!(crack.law.normal_strength, 5e8);
        assert!(u.state.opening() > 0.0 && u.state.sliding() == 0.0);
        // Closed form of D.5 at e = 1.5 e0 (S_m L_e = 100).
        let m = p.elasticity().p_wave();
        let expected = 5e8 * (1.0 - 100.0 * 1.5 * e0) / (1.0 - 100.0 * 5e8 / m);
        assert_relative_eq!(u.state.stress[0], expected, max_relative = 1e-10);
        assert_relative_eq!(
            u.state.effective_traction(),
            expected / 5e8,
            max_relative = 1e-10
        );
        assert!(u.decohesion_dissipation > 0.0 && u.plastic_dissipation == 0.0);
        assert_eq!(p.effects(), vec!["decohesion"]);
    }

    struct Effects;
    impl BehaviourVisitor for Effects {
        type Output = Vec<&'static str>;
        fn visit<B: Behaviour + Clone + 'static>(self, behaviour: B) -> Self::Output {
            behaviour.effects()
        }
    }

    #[test]
    fn with_decohesion_works() {
        let p = point(0.01);
        let wrap = WithDecohesion {
            parameters: p.parameters,
            onset: p.onset,
            inner: Effects,
        };
        assert_eq!(wrap.visit(p.bulk).unwrap(), vec!["decohesion"]);
        let bad = WithDecohesion {
            parameters: DecohesionParameters {
                effective_length: -1.0,
                ..p.parameters
            },
            onset: p.onset,
            inner: Effects,
        };
        assert_eq!(bad.visit(p.bulk).unwrap_err().name, "effective_length");
    }

    #[test]
    fn decohering_handles_errors() {
        // L_e above the mode-I snap-back limit: refused at onset, never integrated.
        let p = point(0.06);
        let de = tensor::from_components([3e-3, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let err = p
            .update(&p.initial_state(), &de, Tangents::NONE)
            .unwrap_err();
        assert!(matches!(
            err,
            MaterialError::SnapBack {
                limit: "mode I",
                ..
            }
        ));
        let nan = tensor::from_components([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(p.update(&p.initial_state(), &nan, Tangents::NONE).is_err());
        let bad = DecohesionParameters {
            opening_energy: 0.0,
            ..point(0.01).parameters
        };
        assert!(Decohering::new(
            point(0.01).bulk,
            bad,
            PrescribedOnset {
                normal: Vector3::x()
            }
        )
        .is_err());
    }
}
