//! The GTN behaviour: state, the effect-generic model type and its [`Behaviour`] update
//! (theory A.5–A.7).
//!
//! # After failure
//! A point fails when f* would reach 0.985 f_u within a step (or a softening matrix would reach
//! σ_y < 10⁻³ σ_0). From then on it is "rubble" without cohesion or friction:
//!
//! ```text
//! θ_{n+1} = θ_n + tr Δε,   θ_n = σ_m,n/K + g_n,   g = ln((1 − f_fail)/(1 − f)) ≥ 0 (the opening)
//! θ ≥ 0 (open):   σ = 0,          f = 1 − (1 − f_fail) e^{−θ}
//! θ < 0 (closed): σ = K θ I,      f = f_fail
//! ```
//!
//! so it carries no tension and no shear, but re-closed rubble resists compression elastically
//! (what the MPM needs so that a failed particle neither crashes nor interpenetrates).
//! f_fail is the porosity at f* = 0.985 f_u. The opening is remembered through f, so a gap must
//! close before compression is transmitted. The opening strain saturates at θ = 30 (f < 1).
//!
//! # Compaction
//! f never goes negative. A step that compacts f below 1e-100 closes the voids: f = 0 exactly and
//! the point is von Mises from then on (without nucleation). A compressive step whose porous
//! solution would keep f < 1e-20 is integrated as void closure plus von Mises (nucleation
//! suppressed in that step). Nucleation acts in tensile steps only (σ_m,tr > 0).
//!
//! # Energy
//! `plastic_dissipation` is σ_{n+1}:Δε_p = σ_m Δε_v + q Δε_q ≥ 0 for a return; the failing step
//! reports the released elastic energy (see [`Gtn`]'s `fail`), failed rubble dissipates nothing.

use super::hardening::{HardeningLaw, LinearHardening, NoHardening};
use super::parameters::GtnParameters;
use super::porosity::{
    ultimate_porosity, ChuNeedleman, CoalescenceLaw, NoCoalescence, NoNucleation, NucleationLaw,
    TvergaardNeedleman, FAILURE_FRACTION,
};
use super::return_map::{self, ExpPair, Return, Trial};
use super::tangent;
use super::yield_function::YieldTerms;
use crate::elasticity::IsotropicElasticity;
use crate::error::{MaterialError, ParameterError};
use crate::material::{AsIncrement, Behaviour, DissipationChannel, Tangents, Update};
use crate::tensor::{self, Mandel, Mandel4};

/// Largest opening volumetric strain remembered by a failed point (keeps f < 1 in f64).
const MAX_OPENING: f64 = 30.0;

/// Σ_{k≥2} 1/(2k)! = cosh 1 − 3/2, rounded up: the remainder bound of cosh below.
const COSH_TAIL: f64 = 0.043_081;

/// The elastic-trial test Φ(σ_tr) ≤ 0 (theory A.5 step 2), usually without any `exp`.
///
/// ```text
/// Φ ≤ 0  ⇔  2 q1 f* cosh x ≤ 1 + q3 f*² − (q/σ_y)² =: r,   x = 3 q2 σ_m/(2σ_y)
/// |x| ≤ 1:  1 + x²/2 + x⁴/24 ≤ cosh x ≤ 1 + x²/2 + (cosh 1 − 3/2) x⁴
/// ```
/// Most trials of a run are far from the surface, and the two Taylor bounds decide them
/// exactly; `cosh` (a quarter of an elastic update) is evaluated only in the sliver between
/// the bounds and for |x| > 1. Beyond |x| = 700 the cosh term alone exceeds 1e300·f*, so the
/// trial is outside unless f* = 0 (von Mises), which is tested without the cosh term.
/// `u2` is (q/σ_y)², so the elastic path needs no square root either.
///
/// Where cosh x is evaluated, as (e^x + e^{−x})/2, the pair e^{±x} is returned too: the
/// return map starts from it (see [`ExpPair`]).
#[inline]
fn trial_is_elastic(
    q1: f64,
    q2: f64,
    q3: f64,
    sm: f64,
    u2: f64,
    sy: f64,
    fs: f64,
) -> (bool, Option<ExpPair>) {
    if fs <= 0.0 {
        return (u2 <= 1.0, None);
    }
    let x = 1.5 * q2 * sm / sy;
    let c = 2.0 * q1 * fs;
    let r = 1.0 + q3 * fs * fs - u2;
    let x2 = x * x;
    if x2 <= 1.0 {
        let lower = 1.0 + x2 * (0.5 + x2 / 24.0);
        let upper = 1.0 + x2 * (0.5 + COSH_TAIL * x2);
        if c * upper <= r {
            return (true, None);
        }
        if c * lower > r {
            return (false, None);
        }
    }
    if x.abs() > 700.0 {
        let t = YieldTerms::new(q1, q2, q3, sm, u2.sqrt() * sy, sy, fs);
        return (t.phi_ratio <= 0.0, None);
    }
    let exp_x = x.exp();
    let pair = ExpPair {
        x,
        exp_x,
        exp_minus_x: 1.0 / exp_x,
    };
    (c * 0.5 * (pair.exp_x + pair.exp_minus_x) <= r, Some(pair))
}

/// State of a GTN material point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GtnState {
    /// Stress σ (Pa). The plastic strain is not stored: with the additive small-strain split it
    /// is ε_p = ε − C⁻¹:σ, and every caller holds ε (for a failed point that is all strain that
    /// is not elastic). Keeping the state minimal keeps an `Update` below the 128 bytes that
    /// are copied inline, which was a quarter of an elastic update.
    pub stress: Mandel,
    /// Matrix equivalent plastic strain ε_M.
    pub matrix_plastic_strain: f64,
    /// Porosity f.
    pub porosity: f64,
    /// True once the point has failed (see the module documentation).
    pub failed: bool,
    /// History maximum Σ* of Σ = σ_y + σ_m over the nucleating steps (stress-controlled
    /// nucleation, [`crate::gtn::StressNucleation`]); σ_0 in the virgin state. Other laws leave
    /// it unchanged.
    pub nucleation_stress: f64,
}

// An update is copied inline only up to 128 bytes (see `GtnState::stress`).
const _: () = assert!(std::mem::size_of::<Update<GtnState>>() <= 128);

/// A law that can be built from [`GtnParameters`] when the parameters ask for it.
pub trait FromParameters: Sized {
    /// The law, or an error when the parameters do not match this instantiation.
    fn from_parameters(params: &GtnParameters) -> Result<Self, ParameterError>;
}

impl FromParameters for NoHardening {
    fn from_parameters(p: &GtnParameters) -> Result<Self, ParameterError> {
        if p.hardening_modulus == 0.0 {
            Ok(NoHardening)
        } else {
            Err(ParameterError::new(
                "hardening_modulus",
                p.hardening_modulus,
                "[0, 0] for the non-hardening instantiation",
            ))
        }
    }
}

impl FromParameters for LinearHardening {
    fn from_parameters(p: &GtnParameters) -> Result<Self, ParameterError> {
        Ok(LinearHardening {
            modulus: p.hardening_modulus,
        })
    }
}

impl FromParameters for NoCoalescence {
    fn from_parameters(p: &GtnParameters) -> Result<Self, ParameterError> {
        match p.coalescence {
            None => Ok(NoCoalescence),
            Some(c) => Err(ParameterError::new(
                "critical_porosity",
                c.critical_porosity,
                "absent for the instantiation without coalescence",
            )),
        }
    }
}

impl FromParameters for TvergaardNeedleman {
    fn from_parameters(p: &GtnParameters) -> Result<Self, ParameterError> {
        match p.coalescence {
            Some(c) => Ok(TvergaardNeedleman::new(c, ultimate_porosity(p.q1, p.q3))),
            None => Err(ParameterError::new(
                "critical_porosity",
                f64::NAN,
                "present for the instantiation with coalescence",
            )),
        }
    }
}

impl FromParameters for NoNucleation {
    fn from_parameters(p: &GtnParameters) -> Result<Self, ParameterError> {
        let fraction = p
            .nucleation
            .map(|n| n.volume_fraction)
            .or(p.stress_nucleation.map(|n| n.volume_fraction));
        match fraction {
            None => Ok(NoNucleation),
            Some(f) => Err(ParameterError::new(
                "volume_fraction",
                f,
                "absent for the instantiation without nucleation",
            )),
        }
    }
}

impl FromParameters for ChuNeedleman {
    fn from_parameters(p: &GtnParameters) -> Result<Self, ParameterError> {
        match (p.nucleation, p.stress_nucleation) {
            (Some(n), None) => Ok(ChuNeedleman::Strain(n)),
            (None, Some(n)) => Ok(ChuNeedleman::Stress(n)),
            (Some(_), Some(n)) => Err(ParameterError::new(
                "mean_stress",
                n.mean_stress,
                "absent when mean_strain is given (one nucleation law)",
            )),
            (None, None) => Err(ParameterError::new(
                "volume_fraction",
                f64::NAN,
                "present for the instantiation with nucleation",
            )),
        }
    }
}

/// The GTN behaviour with its optional effects compiled in (`LinearHardening`,
/// `TvergaardNeedleman`, `ChuNeedleman`) or out (`NoHardening`, `NoCoalescence`,
/// `NoNucleation`, zero-sized). Build it with [`Gtn::new`] or [`super::dispatch`].
///
/// ```text
/// Φ = (q/σ_y)² + 2 q1 f* cosh(3 q2 σ_m/(2σ_y)) − 1 − q3 f*² ≤ 0      (theory A.2)
/// ```
///
/// # Examples
/// A hydrostatic stretch far past yield: the voids grow, the point dissipates, and the end
/// state lies on the yield surface Φ = 2 q1 f cosh(3 q2 σ_m/(2σ_0)) − 1 − q3 f² = 0 (Gurson's
/// model without hardening; q = 0 under pure dilatation).
/// ```
/// use voidlab_kernels::elasticity::IsotropicElasticity;
/// use voidlab_kernels::gtn::{Gtn, GtnParameters};
/// use voidlab_kernels::material::{Behaviour, Tangents};
/// use voidlab_kernels::tensor::{from_components, Mandel4};
///
/// let (s0, f0) = (207e6, 0.01);
/// let p = GtnParameters::gurson(IsotropicElasticity::new(207e9, 0.3).unwrap(), s0, f0);
/// let gtn: Gtn = Gtn::new(p).unwrap();
/// let mut d = Mandel4::zeros();
/// let stretch = from_components([0.01, 0.01, 0.01, 0.0, 0.0, 0.0]);
/// let up = gtn.update(&gtn.initial_state(), &stretch, Tangents::consistent(&mut d)).unwrap();
/// let f = gtn.porosity(&up.state);
/// let sm = gtn.stress(&up.state).fixed_rows::<3>(0).sum() / 3.0;
/// let phi = 2.0 * f * (1.5 * sm / s0).cosh() - 1.0 - f * f;
/// assert!(f > f0 && up.plastic_dissipation > 0.0);
/// assert!(phi.abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Gtn<H = NoHardening, C = NoCoalescence, N = NoNucleation> {
    pub(crate) params: GtnParameters,
    pub(crate) hardening: H,
    pub(crate) coalescence: C,
    pub(crate) nucleation: N,
    pub(crate) bulk: f64,
    pub(crate) shear: f64,
    pub(crate) stiffness: Mandel4,
    /// 0.985 f_u, the largest f* a converged step may reach.
    pub(crate) cap_effective: f64,
    /// f_fail: the porosity whose f* is `cap_effective`.
    pub(crate) cap_porosity: f64,
}

impl<H, C, N> Gtn<H, C, N>
where
    H: HardeningLaw + FromParameters,
    C: CoalescenceLaw + FromParameters,
    N: NucleationLaw + FromParameters,
{
    /// Validates `params` and builds this instantiation; fails if the parameters ask for an
    /// effect the instantiation leaves out (or the reverse for coalescence and nucleation).
    pub fn new(params: GtnParameters) -> Result<Self, ParameterError> {
        params.validate()?;
        let coalescence = C::from_parameters(&params)?;
        let cap_effective = FAILURE_FRACTION * ultimate_porosity(params.q1, params.q3);
        Ok(Self {
            hardening: H::from_parameters(&params)?,
            coalescence,
            nucleation: N::from_parameters(&params)?,
            bulk: params.elasticity.bulk(),
            shear: params.elasticity.shear(),
            stiffness: params.elasticity.stiffness(),
            cap_effective,
            cap_porosity: coalescence.porosity_of(cap_effective),
            params,
        })
    }
}

/// The internal variables of the GTN behaviour, in the order of `Behaviour::variables`.
pub const GTN_VARIABLES: [&str; 2] = ["porosity", "matrix_plastic_strain"];

impl<H, C, N> Gtn<H, C, N> {
    /// The void volume fraction f of a state.
    pub fn porosity(&self, state: &GtnState) -> f64 {
        state.porosity
    }

    /// The matrix equivalent plastic strain ε_M of a state.
    pub fn matrix_plastic_strain(&self, state: &GtnState) -> f64 {
        state.matrix_plastic_strain
    }

    /// The parameters.
    pub fn parameters(&self) -> &GtnParameters {
        &self.params
    }

    /// f_fail, the porosity at which a point is declared failed (f* = 0.985 f_u).
    pub fn failure_porosity(&self) -> f64 {
        self.cap_porosity
    }
}

impl<H, C, N> Gtn<H, C, N>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    /// The step that fails a point: stress released, the elastic energy it held dissipated.
    ///
    /// ```text
    /// σ_{n+1} = 0,  Δε_p = Δε + C⁻¹σ_n,  D_inc = max(0, ½ σ_n:Δε + ½ σ_n:C⁻¹:σ_n)
    /// ```
    /// D_inc closes the energy balance of the step with the trapezoidal external work; it is
    /// clamped at 0 (second law) in the rare case of a failing increment that does more
    /// negative work than the stored energy, which then shows as a ledger residual.
    fn fail(&self, state: &GtnState, de: &Mandel, em: f64) -> Update<GtnState> {
        let el = &self.params.elasticity;
        let released = el.stored_energy(&state.stress);
        Update {
            state: GtnState {
                stress: Mandel::zeros(),
                matrix_plastic_strain: em.max(state.matrix_plastic_strain),
                porosity: self.cap_porosity.max(state.porosity),
                failed: true,
                nucleation_stress: state.nucleation_stress,
            },
            plastic_dissipation: (0.5 * state.stress.dot(de) + released).max(0.0),
            decohesion_dissipation: 0.0,
            creep_dissipation: 0.0,
        }
    }

    /// Update of a failed point (module documentation, "After failure").
    fn failed_update(
        &self,
        state: &GtnState,
        de: &Mandel,
        mut tangents: Tangents<'_>,
    ) -> Update<GtnState> {
        let k = self.bulk;
        let f_fail = self.cap_porosity;
        let sm_n = tensor::mean(&state.stress);
        let opening = ((1.0 - f_fail) / (1.0 - state.porosity)).ln().max(0.0);
        let theta = (sm_n / k + opening + tensor::trace(de)).min(MAX_OPENING);
        let (sm, f, tangent) = if theta >= 0.0 {
            (0.0, 1.0 - (1.0 - f_fail) * (-theta).exp(), Mandel4::zeros())
        } else {
            let i = tensor::identity();
            (k * theta, f_fail, k * i * i.transpose())
        };
        let stress = sm * tensor::identity();
        let el = &self.params.elasticity;
        let dep = de - el.strain(&(stress - state.stress));
        tangents.fill(&tangent);
        Update {
            state: GtnState {
                stress,
                matrix_plastic_strain: state.matrix_plastic_strain,
                porosity: f,
                failed: true,
                nucleation_stress: state.nucleation_stress,
            },
            plastic_dissipation: stress.dot(&dep),
            decohesion_dissipation: 0.0,
            creep_dissipation: 0.0,
        }
    }
}

impl<H, C, N> Behaviour for Gtn<H, C, N>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    type State = GtnState;

    fn elasticity(&self) -> &IsotropicElasticity {
        &self.params.elasticity
    }

    fn stress_scale(&self) -> f64 {
        self.params.yield_stress
    }

    fn initial_state(&self) -> GtnState {
        GtnState {
            stress: Mandel::zeros(),
            matrix_plastic_strain: 0.0,
            porosity: self.params.porosity,
            failed: false,
            nucleation_stress: self.params.yield_stress,
        }
    }

    /// One implicit GTN step (theory A.5): elastic trial, yield check, return map, tangents.
    ///
    /// ```text
    /// σ_tr = σ_n + C:Δε;  Φ(σ_tr) ≤ 0 ⇒ elastic;  else σ = σ_m I + (q/q_tr) s_tr,
    /// Δε_p = Δε_v I/3 + Δε_q N,  D_inc = σ_{n+1}:Δε_p = σ_m Δε_v + q Δε_q
    /// ```
    fn update(
        &self,
        state: &GtnState,
        increment: &impl AsIncrement,
        mut tangents: Tangents<'_>,
    ) -> Result<Update<GtnState>, MaterialError> {
        let de = &increment.as_increment().strain;
        if !tensor::is_finite(de) {
            return Err(MaterialError::NonFinite("strain increment"));
        }
        if !(tensor::is_finite(&state.stress)
            && state.porosity.is_finite()
            && state.matrix_plastic_strain.is_finite())
        {
            return Err(MaterialError::NonFinite("gtn state"));
        }
        if !(0.0..1.0).contains(&state.porosity) {
            return Err(MaterialError::Parameter(ParameterError::new(
                "porosity",
                state.porosity,
                "[0, 1) in a state",
            )));
        }
        if state.failed {
            return Ok(self.failed_update(state, de, tangents));
        }
        let p = &self.params;
        let (k, g) = (self.bulk, self.shear);
        // σ_tr = σ_n + λ tr(Δε) I + 2G Δε (cheaper than the 6×6 product)
        let lame_tr = (k - 2.0 * g / 3.0) * tensor::trace(de);
        let mut stress_tr = state.stress + (2.0 * g) * de;
        for i in 0..3 {
            stress_tr[i] += lame_tr;
        }
        let sm_tr = tensor::mean(&stress_tr);
        let s_tr = tensor::deviator(&stress_tr);
        let q_tr_squared = 1.5 * s_tr.norm_squared();
        let em_n = state.matrix_plastic_strain;
        let f_n = state.porosity;
        let (fs_n, _) = self.coalescence.effective(f_n);
        if fs_n >= self.cap_effective {
            tangents.fill(&Mandel4::zeros());
            return Ok(self.fail(state, de, em_n));
        }
        let sy_n = self.hardening.flow_stress(p.yield_stress, em_n);
        // Stress-controlled nucleation is a function of the history maximum Σ* of σ_y + σ_m:
        // an elastic trial beyond Σ* nucleates F_σ(Σ_tr) − F_σ(Σ*) first, and the yield test
        // sees that porosity (the nucleated voids can make the step plastic).
        let stress_nucleating = N::ACTIVE && self.nucleation.stress_controlled() && sm_tr > 0.0;
        let sigma_tr = sy_n + sm_tr;
        let nucleated_tr = if stress_nucleating && sigma_tr > state.nucleation_stress {
            self.nucleation.stress_primitive(sigma_tr)
                - self.nucleation.stress_primitive(state.nucleation_stress)
        } else {
            0.0
        };
        // below the negligible fraction it is deferred (return_map::NEGLIGIBLE_NUCLEATION)
        let beyond_maximum = nucleated_tr > return_map::NEGLIGIBLE_NUCLEATION;
        let f_trial = if beyond_maximum {
            f_n + nucleated_tr
        } else {
            f_n
        };
        let fs_trial = if !beyond_maximum {
            fs_n
        } else {
            self.coalescence.effective(f_trial).0
        };
        let (elastic, exp_pair) = trial_is_elastic(
            p.q1,
            p.q2,
            p.q3,
            sm_tr,
            q_tr_squared / (sy_n * sy_n),
            sy_n,
            fs_trial,
        );
        if elastic {
            tangents.fill(&self.stiffness);
            return Ok(Update::elastic(GtnState {
                stress: stress_tr,
                porosity: f_trial,
                nucleation_stress: if beyond_maximum {
                    sigma_tr
                } else {
                    state.nucleation_stress
                },
                ..*state
            }));
        }
        let q_tr = q_tr_squared.sqrt();
        let n = if q_tr > 0.0 {
            (1.5 / q_tr) * s_tr
        } else {
            Mandel::zeros()
        };
        let trial = Trial {
            sm: sm_tr,
            q: q_tr,
            em: em_n,
            f: f_n,
            sigma_max: state.nucleation_stress,
            exp_pair,
        };
        let pl = match return_map::solve(self, &trial, tangents.consistent.is_some())? {
            Return::Plastic(pl) => pl,
            Return::Failed { em } => {
                tangents.fill(&Mandel4::zeros());
                return Ok(self.fail(state, de, em));
            }
        };
        let ratio = if q_tr > 0.0 { pl.q / q_tr } else { 0.0 };
        let stress = pl.sm * tensor::identity() + ratio * s_tr;
        if let Some(d) = tangents.consistent {
            tangent::consistent_tangent(k, g, p.q1, p.q2, &n, q_tr, &pl, d)?;
        }
        if let Some(d) = tangents.continuum {
            *d = tangent::continuum_tangent(
                &self.stiffness,
                k,
                g,
                [p.q1, p.q2, p.q3],
                self.hardening.modulus(),
                &self.nucleation,
                &n,
                &pl,
            )?;
        }
        Ok(Update {
            state: GtnState {
                stress,
                matrix_plastic_strain: pl.em,
                // compacted below 1e-100 the voids are closed: von Mises from here on
                porosity: if pl.f < return_map::CLOSED_POROSITY {
                    0.0
                } else {
                    pl.f
                },
                failed: false,
                nucleation_stress: if stress_nucleating && pl.nucleating {
                    state.nucleation_stress.max(pl.sy + pl.sm)
                } else {
                    state.nucleation_stress
                },
            },
            plastic_dissipation: pl.sm * pl.dev + pl.q * pl.deq,
            decohesion_dissipation: 0.0,
            creep_dissipation: 0.0,
        })
    }

    fn stress(&self, state: &GtnState) -> Mandel {
        state.stress
    }

    /// `porosity` (f) and `matrix_plastic_strain` (ε_M).
    fn variables(&self) -> Vec<String> {
        GTN_VARIABLES.iter().map(|s| s.to_string()).collect()
    }

    fn variable_count(&self) -> usize {
        GTN_VARIABLES.len()
    }

    fn variable(&self, state: &GtnState, index: usize) -> f64 {
        match index {
            0 => state.porosity,
            1 => state.matrix_plastic_strain,
            _ => f64::NAN,
        }
    }

    fn dissipation_channels(&self) -> &'static [DissipationChannel] {
        &[DissipationChannel::Plastic]
    }

    /// The plastic wave speed of the matrix in uniaxial strain: a spall zone yields, so the
    /// release from the peak and the tension up to the spall strength run on the plastic
    /// branch (Kanel's form of the acoustic estimate).
    ///
    /// ```text
    /// c = sqrt(M_p/ρ0),   M_p = K + (4/3) G H/(3G + H)     (= K, the bulk speed c_B, for H = 0)
    /// ```
    /// M_p is the uniaxial-strain slope of a dense J2 matrix with linear hardening H (a
    /// compacted target has f ≈ 0); H ≤ −3G has no plastic wave and falls back to c_B.
    fn spall_wave_speed(&self, density: f64) -> f64 {
        let (k, g, h) = (self.bulk, self.shear, self.params.hardening_modulus);
        let mp = if 3.0 * g + h > 0.0 {
            k + 4.0 * g * h / (3.0 * (3.0 * g + h))
        } else {
            k
        };
        (mp.max(0.0) / density).sqrt()
    }

    fn failed(&self, state: &GtnState) -> bool {
        state.failed
    }

    fn failure(&self, state: &GtnState) -> Option<&'static str> {
        state.failed.then_some(
            "the point failed: f* reached 0.985 f_u (the voids coalesced) or the softening \
             matrix lost its strength, so it carries no stress",
        )
    }

    fn effects(&self) -> Vec<&'static str> {
        let mut e = Vec::new();
        if C::ACTIVE {
            e.push("coalescence");
        }
        if N::ACTIVE {
            e.push("nucleation");
        }
        if H::ACTIVE {
            e.push("hardening");
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Taylor-bounded test decides exactly as Φ(σ_tr) ≤ 0 with cosh, away from rounding.
    #[test]
    fn trial_is_elastic_works() {
        let (q1, q2, q3, sy) = (1.5, 1.0, 2.25, 2.07e8);
        let mut next = crate::gtn::test_support::uniform(0x2545_f491_4f6c_dd1d);
        let mut decided = [0usize; 2];
        for _ in 0..200_000 {
            let x = 4.0 * next() - 2.0;
            let fs = 0.3 * next();
            let u2 = 1.2 * next();
            let sm = x * sy / (1.5 * q2);
            let phi = u2 + 2.0 * q1 * fs * x.cosh() - 1.0 - q3 * fs * fs;
            if phi.abs() < 1e-13 {
                continue;
            }
            let (elastic, pair) = trial_is_elastic(q1, q2, q3, sm, u2, sy, fs);
            if let Some(pair) = pair {
                assert_eq!(pair.x, 1.5 * q2 * sm / sy);
                assert!((pair.exp_x * pair.exp_minus_x - 1.0).abs() <= 4.0 * f64::EPSILON);
            }
            assert_eq!(elastic, phi <= 0.0, "x {x} fs {fs} u2 {u2} phi {phi:e}");
            decided[usize::from(elastic)] += 1;
        }
        assert!(decided[0] > 10_000 && decided[1] > 10_000, "{decided:?}");
        // von Mises (f* = 0) and far outside (|x| > 700)
        assert!(trial_is_elastic(q1, q2, q3, 0.0, 0.99, sy, 0.0).0);
        assert!(!trial_is_elastic(q1, q2, q3, 0.0, 1.01, sy, 0.0).0);
        assert!(!trial_is_elastic(q1, q2, q3, 1e11, 0.0, sy, 0.01).0);
    }
}
