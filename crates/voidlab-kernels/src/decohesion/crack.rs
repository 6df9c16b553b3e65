//! The crack inside a material point after onset: unloading, contact, decohesion and full
//! separation (theory D.1, D.4).
//!
//! ```text
//! σ_{n+1} = σ_n + C : (Δε − sym(Δ[u] ⊗ n)/L_e),   τ = σ·n
//! ```
//! Rules (theory "Decisions" and D.4; the contact and unloading rules are voidlab's choices):
//! * inside the surface (`τ_e < g(ū)`) the inelastic jump is frozen: elastic unloading and
//!   reloading along the same line, and decohesion resumes at the stress where it stopped;
//! * contact: the opening never becomes negative. Under compression an open crack closes at
//!   zero normal traction (no work) until the opening is zero, after which the point carries
//!   compression with the full elastic stiffness; on reloading the crack reopens at zero
//!   traction up to its inelastic opening (`closure` is what is left to reopen);
//! * after full separation (`g = 0`) the jump is free: zero traction in tension and shear,
//!   frictionless contact (compression transmitted, no shear) once the opening closes.

use super::parameters::JumpDirection;
use super::return_map::{associated_return, fixed_mode_return, CohesiveLaw};
use crate::elasticity::IsotropicElasticity;
use crate::error::MaterialError;
use crate::tensor::{self, Mandel, Mandel4};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// State of the crack of one material point.
#[derive(Debug, Clone, PartialEq)]
pub struct Crack {
    /// Unit normal n of the crack plane.
    pub normal: Vector3<f64>,
    /// Unit jump direction m of the fixed mode (`m·n ≥ 0`); for the associated option, the
    /// direction at onset (informative only).
    pub mode: Vector3<f64>,
    /// Jump direction rule while decohering.
    pub direction: JumpDirection,
    /// Strengths and softening of this crack (set at onset).
    pub law: CohesiveLaw,
    /// Displacement jump `[u]` (m); its normal part (the opening) is never negative.
    pub jump: Vector3<f64>,
    /// Part of the inelastic opening currently closed by contact (m, ≥ 0).
    pub closure: f64,
    /// Effective separation `ū = ∫ ([u̇]_n + b |[u̇]_t|)` (m), monotone.
    pub separation: f64,
    /// True once `g(ū) = 0`: the faces are free (or in frictionless contact).
    pub separated: bool,
}

/// What the crack did during a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrackRegime {
    /// Jump frozen: elastic unloading or reloading.
    Elastic,
    /// The faces moved at zero normal traction (closing or reopening the inelastic opening).
    Contact,
    /// The crack is closed (zero opening) and carries compression.
    Closed,
    /// The jump grew on the decohesion surface.
    Decohering,
    /// Full separation was reached in this step.
    Separating,
    /// Full separation forced in this step: the fixed mode m could no longer bring the
    /// traction back to the shrinking decohesion surface (mixed loading, option F).
    ForcedSeparation,
    /// Fully separated, open and traction-free.
    Separated,
    /// Fully separated and closed: compression only, no shear.
    SeparatedContact,
}

/// Result of [`crack_update`].
#[derive(Debug, Clone, PartialEq)]
pub struct CrackUpdate {
    /// Stress at the end of the step.
    pub stress: Mandel,
    /// Crack at the end of the step.
    pub crack: Crack,
    /// Decohesion dissipation increment per unit volume (J/m³), see [`crack_update`].
    pub dissipation: f64,
    /// Consistent tangent `dσ_{n+1}/dε_{n+1}` of the regime at the end of the step.
    pub tangent: Option<Mandel4>,
    /// What the crack did.
    pub regime: CrackRegime,
}

impl Crack {
    /// A fresh crack at onset (zero jump). `n` and `m` are normalised, `m` is flipped so that
    /// `m·n ≥ 0` (the fixed mode opens, theory D.2: `Δu̇ ≥ 0`).
    pub fn new(
        normal: &Vector3<f64>,
        mode: &Vector3<f64>,
        direction: JumpDirection,
        law: CohesiveLaw,
    ) -> Result<Self, MaterialError> {
        let (nn, mm) = (normal.norm(), mode.norm());
        if !(nn.is_finite() && mm.is_finite() && nn > 0.0 && mm > 0.0) {
            return Err(MaterialError::NonFinite("crack normal or mode"));
        }
        let n = normal / nn;
        let mut m = mode / mm;
        if m.dot(&n) < 0.0 {
            m = -m;
        }
        Ok(Self {
            normal: n,
            mode: m,
            direction,
            law,
            jump: Vector3::zeros(),
            closure: 0.0,
            separation: 0.0,
            separated: false,
        })
    }

    /// Opening `[u]·n` (m), never negative.
    pub fn opening(&self) -> f64 {
        self.jump.dot(&self.normal)
    }

    /// Sliding `|[u] − ([u]·n) n|` (m).
    pub fn sliding(&self) -> f64 {
        (self.jump - self.opening() * self.normal).norm()
    }

    /// Effective traction `τ_e` of a stress with this crack's strengths (theory D.2).
    pub fn effective_traction(&self, stress: &Mandel) -> f64 {
        self.law
            .effective_traction(&super::traction::decompose(stress, &self.normal))
    }

    /// Current normalised strength `g(ū)`.
    pub fn strength(&self) -> f64 {
        if self.separated {
            0.0
        } else {
            self.law.softening().strength(self.separation)
        }
    }
}

/// `B` with `B e_k = C : sym(e_k ⊗ n)`, so that `Δσ = −B Δ[u]/L_e` and `Δτ_tr = Bᵀ Δε`.
fn jump_stiffness(elasticity: &IsotropicElasticity, n: &Vector3<f64>) -> SMatrix<f64, 6, 3> {
    let mut b = SMatrix::<f64, 6, 3>::zeros();
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = 1.0;
        let col = elasticity.lame() * n[k] * tensor::identity()
            + 2.0 * elasticity.shear() * tensor::sym_dyad(&e, n);
        b.set_column(k, &col);
    }
    b
}

/// Free (traction-free or frictionless-contact) jump increment of a separated crack.
///
/// ```text
/// open:    Δ[u] = L_e (A^e)⁻¹ τ_tr,  (A^e)⁻¹ = (1/G)[I − n⊗n/(2(1−ν))]        (τ = 0)
/// contact: Δ[u] = −w n + L_e τ_t,tr/G                                     (τ = τ_n n, τ_n ≤ 0)
/// ```
fn free_jump(
    elasticity: &IsotropicElasticity,
    n: &Vector3<f64>,
    opening: f64,
    trial: &Vector3<f64>,
    le: f64,
) -> (Vector3<f64>, Matrix3<f64>, bool) {
    let g = elasticity.shear();
    let nn = n * n.transpose();
    let tn = trial.dot(n);
    if opening + le * tn / elasticity.p_wave() >= 0.0 {
        let ae_inv = (Matrix3::identity() - nn / (2.0 * (1.0 - elasticity.poisson()))) / g;
        (le * ae_inv * trial, le * ae_inv, true)
    } else {
        let p = Matrix3::identity() - nn;
        (-opening * n + le / g * (p * trial), le / g * p, false)
    }
}

/// One strain increment of a point whose bulk is elastic and which carries a crack.
///
/// ```text
/// σ_tr = σ_n + C:Δε,   τ_tr = σ_tr·n
/// contact:      w ≥ 0; closing/reopening at τ_n = 0 within [0, w + closure]
/// decohesion:   τ_e(τ_tr) > g(ū)  →  Δ[u] from the return map (D.4, option F or A)
/// separated:    Δ[u] free (τ = 0), or frictionless contact
/// σ_{n+1} = σ_tr − C:sym(Δ[u]⊗n)/L_e
/// dissipation = ½ (τ_n + τ_{n+1}) · Δ[u]_dc / L_e   (per unit volume)
/// D = C − B J Bᵀ/L_e,   J = dΔ[u]/dτ_tr,   B e_k = C:sym(e_k⊗n)
/// ```
/// `Δ[u]_dc` is the jump grown by decohesion, including the free release in the step that
/// reaches full separation; moving the faces in contact at zero normal traction, or a
/// separated crack's free faces, does no work and is excluded. With the trapezoidal traction
/// average `∫σ:dε` (trapezoid) = stored + dissipated holds step by step while the crack
/// decoheres or separates; the dissipation is second-order accurate (exact for linear
/// softening on a fixed traction ray, except in the step that reaches separation).
/// Source: theory D.1, D.4; dissipation D.2.
pub fn crack_update(
    elasticity: &IsotropicElasticity,
    crack: &Crack,
    stress: &Mandel,
    strain_increment: &Mandel,
    effective_length: f64,
    tangent: bool,
) -> Result<CrackUpdate, MaterialError> {
    if !tensor::is_finite(strain_increment) {
        return Err(MaterialError::NonFinite("strain increment"));
    }
    if !tensor::is_finite(stress) {
        return Err(MaterialError::NonFinite("stress"));
    }
    if !(effective_length.is_finite() && effective_length > 0.0) {
        return Err(MaterialError::Parameter(crate::error::ParameterError::new(
            "effective_length",
            effective_length,
            "(0, inf)",
        )));
    }
    let le = effective_length;
    let n = crack.normal;
    let tau_start = tensor::traction(stress, &n);
    let sigma_trial = stress + elasticity.stress(strain_increment);
    let trial = tensor::traction(&sigma_trial, &n);
    let step = if crack.separated {
        separated_step(elasticity, crack, &trial, le)
    } else {
        bonded_step(elasticity, crack, &trial, le)?
    };

    let total = step.jump_free + step.jump_dc;
    // C : sym(Δ[u] ⊗ n) / L_e, without forming the 6×6 stiffness on the hot path.
    let new_stress = if total == Vector3::zeros() {
        sigma_trial
    } else {
        sigma_trial - elasticity.stress(&tensor::sym_dyad(&total, &n)) / le
    };
    let tau_end = tensor::traction(&new_stress, &n);
    let dissipation = 0.5 * (tau_start + tau_end).dot(&step.jump_dc) / le;
    if !tensor::is_finite(&new_stress) || !dissipation.is_finite() {
        return Err(MaterialError::NonFinite("crack update"));
    }
    let tangent = tangent.then(|| {
        let b = jump_stiffness(elasticity, &n);
        elasticity.stiffness() - b * step.jacobian * b.transpose() / le
    });
    Ok(CrackUpdate {
        stress: new_stress,
        crack: step.next,
        dissipation,
        tangent,
        regime: step.regime,
    })
}

/// The jump of one step: the crack after it, the jump moved at zero work (contact, free
/// faces) and the jump grown by decohesion, `dΔ[u]/dτ_tr` and the regime.
struct JumpStep {
    next: Crack,
    jump_free: Vector3<f64>,
    jump_dc: Vector3<f64>,
    jacobian: Matrix3<f64>,
    regime: CrackRegime,
}

/// A separated crack: the free jump from the trial traction (see [`free_jump`]).
fn separated_step(
    elasticity: &IsotropicElasticity,
    crack: &Crack,
    trial: &Vector3<f64>,
    le: f64,
) -> JumpStep {
    let n = crack.normal;
    let mut next = crack.clone();
    let (dj, jacobian, open) = free_jump(elasticity, &n, crack.opening(), trial, le);
    next.jump += dj;
    if !open {
        next.jump -= next.opening() * n; // exactly closed, no round-off gap
    }
    JumpStep {
        next,
        jump_free: dj,
        jump_dc: Vector3::zeros(),
        jacobian,
        regime: if open {
            CrackRegime::Separated
        } else {
            CrackRegime::SeparatedContact
        },
    }
}

/// A crack that still carries traction: contact first (the faces move at zero normal
/// traction within [0, opening + closure]), then the decohesion return map (option F or A)
/// from the traction that leaves; a return that reaches full separation frees the whole
/// step's jump.
fn bonded_step(
    elasticity: &IsotropicElasticity,
    crack: &Crack,
    trial: &Vector3<f64>,
    le: f64,
) -> Result<JumpStep, MaterialError> {
    let n = crack.normal;
    let m_mod = elasticity.p_wave();
    let mut next = crack.clone();
    let mut jump_free = Vector3::zeros();
    let mut jacobian = Matrix3::zeros();
    let w = crack.opening();
    let tn = trial.dot(&n);
    let dw_zero = le * tn / m_mod;
    let dw = if tn < 0.0 && w > 0.0 {
        dw_zero.max(-w)
    } else if tn > 0.0 && crack.closure > 0.0 {
        dw_zero.min(crack.closure)
    } else {
        0.0
    };
    let mut tau = *trial;
    let mut contact_regime = None;
    if dw != 0.0 {
        jump_free = dw * n;
        next.closure -= dw;
        next.jump += jump_free;
        tau -= m_mod * dw / le * n;
        if dw == dw_zero {
            jacobian = le / m_mod * n * n.transpose();
            contact_regime = Some(CrackRegime::Contact);
        } else if dw == -w {
            next.jump -= next.opening() * n; // exactly zero opening, no round-off gap
            next.closure = crack.closure + w;
            contact_regime = Some(CrackRegime::Closed);
        }
    } else if w <= 0.0 && tn < 0.0 {
        contact_regime = Some(CrackRegime::Closed);
    }
    let solution = match crack.direction {
        JumpDirection::FixedMode => fixed_mode_return(
            elasticity,
            &crack.law,
            &n,
            &crack.mode,
            &tau,
            crack.separation,
            le,
        )?,
        JumpDirection::Associated => {
            associated_return(elasticity, &crack.law, &n, &tau, crack.separation, le)?
        }
    };
    if solution.jump_increment == Vector3::zeros() {
        return Ok(JumpStep {
            next,
            jump_free,
            jump_dc: Vector3::zeros(),
            jacobian,
            regime: contact_regime.unwrap_or(CrackRegime::Elastic),
        });
    }
    let mut jump_dc = solution.jump_increment;
    next.jump += jump_dc;
    next.separation = crack.separation + solution.separation_increment;
    let regime = if solution.separated {
        // Full separation within the step: from here the faces are free, so the
        // whole step's jump is the free jump from the trial traction.
        next.separated = true;
        next.separation = crack.law.softening().full_separation();
        next.jump -= jump_dc;
        let (dj, jac, open) = free_jump(elasticity, &n, next.opening(), &tau, le);
        jump_dc = dj;
        next.jump += dj;
        if !open {
            next.jump -= next.opening() * n;
        }
        jacobian = jac;
        if solution.forced {
            CrackRegime::ForcedSeparation
        } else {
            CrackRegime::Separating
        }
    } else {
        jacobian = solution.jacobian;
        CrackRegime::Decohering
    };
    Ok(JumpStep {
        next,
        jump_free,
        jump_dc,
        jacobian,
        regime,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn crack(direction: JumpDirection, mode: Vector3<f64>) -> (IsotropicElasticity, Crack) {
        let el = IsotropicElasticity::new(207e9, 0.3).unwrap();
        let law = CohesiveLaw {
            normal_strength: 5e8,
            shear_strength: 4e8,
            softening_slope: 1e4,
            mixity: 1.2,
        };
        (
            el,
            Crack::new(&Vector3::x(), &mode, direction, law).unwrap(),
        )
    }

    fn fd_tangent(
        el: &IsotropicElasticity,
        cr: &Crack,
        s: &Mandel,
        de: &Mandel,
        le: f64,
    ) -> Mandel4 {
        tensor::central_differences(
            |e| crack_update(el, cr, s, e, le, false).map(|u| u.stress),
            de,
            1e-9,
        )
        .unwrap()
    }

    #[test]
    fn crack_update_works() {
        // Start on the surface in mixed tension + shear, then decohere: tangent vs central FD.
        for direction in [JumpDirection::FixedMode, JumpDirection::Associated] {
            let (el, cr) = crack(direction, Vector3::new(0.9, 0.3, 0.1));
            let s = tensor::from_components([4.0e8, 1.7e8, 1.7e8, 0.0, 0.3e8, 1.5e8]);
            let de = tensor::from_components([5e-4, 0.0, 0.0, 0.0, 2e-5, 1e-4]);
            let u = crack_update(&el, &cr, &s, &de, 0.002, true).unwrap();
            assert_eq!(u.regime, CrackRegime::Decohering);
            assert!(u.dissipation > 0.0);
            assert_relative_eq!(
                u.crack.effective_traction(&u.stress),
                u.crack.strength(),
                epsilon = 1e-12
            );
            let fd = fd_tangent(&el, &cr, &s, &de, 0.002);
            let d = u.tangent.unwrap();
            assert!(
                (d - fd).norm() <= 1e-6 * el.young(),
                "{direction:?}: {}",
                (d - fd).norm()
            );
        }
    }

    #[test]
    fn crack_update_handles_errors() {
        let (el, cr) = crack(JumpDirection::FixedMode, Vector3::x());
        let s = Mandel::zeros();
        let nan = tensor::from_components([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(crack_update(&el, &cr, &s, &nan, 0.002, false).is_err());
        assert!(crack_update(&el, &cr, &s, &Mandel::zeros(), -1.0, false).is_err());
        // Compression on a closed virgin crack: elastic, no opening, no dissipation.
        let de = tensor::from_components([-1e-3, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let u = crack_update(&el, &cr, &s, &de, 0.002, true).unwrap();
        assert_eq!(u.regime, CrackRegime::Closed);
        assert_eq!(u.crack.opening(), 0.0);
        assert_eq!(u.dissipation, 0.0);
        assert_relative_eq!(u.tangent.unwrap(), el.stiffness());
        assert_relative_eq!(u.stress[0], -1e-3 * el.p_wave(), max_relative = 1e-14);
    }
}
