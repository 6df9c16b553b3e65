//! Decohesion parameters, derived softening constants and the local snap-back limits
//! (theory D.3, D.4).

use crate::elasticity::IsotropicElasticity;
use crate::error::{check_range, MaterialError, ParameterError};
use crate::solvers::golden_section;
use nalgebra::Vector3;
use std::convert::Infallible;

/// Golden-section steps of the associated snap-back limit at most: 2h/φ⁶⁰ is below rounding.
const GOLDEN_SECTION_STEPS: usize = 60;

/// Direction of the displacement jump while decohering (theory D.2).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum JumpDirection {
    /// The seed's fixed mode (F): `[u̇] = Δu̇ m`, `Δu̇ ≥ 0`, with m frozen at onset (from the
    /// bifurcation analysis, or the associated direction at a prescribed onset).
    #[default]
    FixedMode,
    /// Associated flow (A): `[u̇] = λ̇ ∂(τ_e²)/∂τ`.
    Associated,
}

/// Material input of the decohesion law (SI units).
///
/// ```text
/// S_m = τ_n0 / (2 G_I),   b = (τ_t0/τ_n0)(G_I/G_II)        (theory D.3)
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecohesionParameters {
    /// Normal strength τ_n0 (Pa).
    pub normal_strength: f64,
    /// Shear strength τ_t0 (Pa).
    pub shear_strength: f64,
    /// Mode-I fracture energy G_I (J/m²).
    pub opening_energy: f64,
    /// Mode-II fracture energy G_II (J/m²).
    pub shear_energy: f64,
    /// Effective length `L_e = V_m/A_dc` (m) of the material point (point runs).
    pub effective_length: f64,
    /// Jump direction while decohering.
    pub jump_direction: JumpDirection,
}

impl DecohesionParameters {
    /// Checks that strengths, energies and the effective length are finite and positive.
    ///
    /// ```text
    /// τ_n0 > 0, τ_t0 > 0, G_I > 0, G_II > 0, L_e > 0
    /// ```
    pub fn validate(&self) -> Result<(), ParameterError> {
        let inf = f64::INFINITY;
        check_range(
            "normal_strength",
            self.normal_strength,
            0.0,
            false,
            inf,
            false,
        )?;
        check_range(
            "shear_strength",
            self.shear_strength,
            0.0,
            false,
            inf,
            false,
        )?;
        check_range(
            "opening_energy",
            self.opening_energy,
            0.0,
            false,
            inf,
            false,
        )?;
        check_range("shear_energy", self.shear_energy, 0.0, false, inf, false)?;
        check_range(
            "effective_length",
            self.effective_length,
            0.0,
            false,
            inf,
            false,
        )?;
        Ok(())
    }

    /// Softening slope from the opening energy (theory D.3).
    ///
    /// ```text
    /// S_m = τ_n0 / (2 G_I)     (1/m)
    /// ```
    pub fn softening_slope(&self) -> f64 {
        self.normal_strength / (2.0 * self.opening_energy)
    }

    /// Mode-mixity parameter chosen so that pure sliding dissipates G_II (theory D.3).
    ///
    /// ```text
    /// b = (τ_t0/τ_n0)(G_I/G_II)
    /// ```
    pub fn mixity(&self) -> f64 {
        (self.shear_strength / self.normal_strength) * (self.opening_energy / self.shear_energy)
    }

    /// Strength ratio `r = τ_t0/τ_n0`, kept when the strengths are rescaled at a bifurcation
    /// onset (theory D.4, recommendation).
    pub fn strength_ratio(&self) -> f64 {
        self.shear_strength / self.normal_strength
    }

    /// Pure-mode snap-back limits of L_e with the input strengths (theory D.4).
    ///
    /// ```text
    /// mode I:  L_e < M/(τ_n0 S_m) = 2 M G_I/τ_n0²      mode II: L_e < G/(b τ_t0 S_m) = 2 G G_II/τ_t0²
    /// ```
    /// Returns `(mode I limit, mode II limit)` in metres.
    pub fn snap_back_limits(&self, elasticity: &IsotropicElasticity) -> (f64, f64) {
        (
            2.0 * elasticity.p_wave() * self.opening_energy / self.normal_strength.powi(2),
            2.0 * elasticity.shear() * self.shear_energy / self.shear_strength.powi(2),
        )
    }
}

fn check_law(
    tau_n0: f64,
    tau_t0: f64,
    s_m: f64,
    b: f64,
    effective_length: f64,
) -> Result<(), ParameterError> {
    let inf = f64::INFINITY;
    check_range("normal_strength", tau_n0, 0.0, false, inf, false)?;
    check_range("shear_strength", tau_t0, 0.0, false, inf, false)?;
    check_range("softening_slope", s_m, 0.0, false, inf, false)?;
    check_range("mixity", b, 0.0, false, inf, false)?;
    check_range("effective_length", effective_length, 0.0, false, inf, false)?;
    Ok(())
}

/// Local snap-back check for the fixed-mode jump `[u] = Δu m` (theory D.4).
///
/// The residual `F(Δu) = τ_e(Δu) − g(ū + κ_m Δu)` must decrease (the elastic unloading of the
/// point must be faster than the softening). Along the traction direction that the mode m
/// relaxes, `(x, y) ∝ (m·n, |m_t|)`, this gives
///
/// ```text
/// L_e < L_lim = ( M (m·n)²/τ_n0 + G |m_t|²/τ_t0 ) / ( S_m κ_m ),
/// κ_m = m·n + b |m_t|,   m_t = m − (m·n) n,   M = λ + 2G
/// m = n:  L_lim = M/(τ_n0 S_m) = 2 M G_I/τ_n0²       m ⟂ n:  L_lim = G/(b τ_t0 S_m) = 2 G G_II/τ_t0²
/// ```
/// Returns [`MaterialError::SnapBack`] naming the limit (`"mode I"`, `"mode II"` or
/// `"mixed mode"`) and its value when `L_e ≥ L_lim`.
#[allow(clippy::too_many_arguments)]
pub fn snap_back_check(
    elasticity: &IsotropicElasticity,
    tau_n0: f64,
    tau_t0: f64,
    s_m: f64,
    b: f64,
    effective_length: f64,
    mode: &Vector3<f64>,
    normal: &Vector3<f64>,
) -> Result<(), MaterialError> {
    check_law(tau_n0, tau_t0, s_m, b, effective_length)?;
    let (n_norm, m_norm) = (normal.norm(), mode.norm());
    if !(n_norm.is_finite() && m_norm.is_finite() && n_norm > 0.0 && m_norm > 0.0) {
        return Err(MaterialError::NonFinite("crack normal or mode"));
    }
    let n = normal / n_norm;
    let m = mode / m_norm;
    let mn = m.dot(&n).abs();
    let mt = (m - m.dot(&n) * n).norm();
    let kappa = mn + b * mt;
    let limit_value = (elasticity.p_wave() * mn * mn / tau_n0
        + elasticity.shear() * mt * mt / tau_t0)
        / (s_m * kappa);
    let limit = if mt <= 1e-12 {
        "mode I"
    } else if mn <= 1e-12 {
        "mode II"
    } else {
        "mixed mode"
    };
    if effective_length < limit_value {
        Ok(())
    } else {
        Err(MaterialError::SnapBack {
            limit,
            limit_value,
            value: effective_length,
        })
    }
}

/// Local snap-back check for the associated jump direction (theory D.4, option A).
///
/// With `(x, y) = τ_e (cos θ, sin θ)` the residual of the associated return decreases when
///
/// ```text
/// L_e < L_lim(θ) = ( M cos²θ/τ_n0² + G sin²θ/τ_t0² ) / ( S_m (cos θ/τ_n0 + b sin θ/τ_t0) )
/// ```
/// for every traction direction θ ∈ [0, π/2]; the check uses the minimum over θ (θ = 0 gives
/// the mode I limit of D.4, θ = π/2 the mode II limit).
pub fn snap_back_check_associated(
    elasticity: &IsotropicElasticity,
    tau_n0: f64,
    tau_t0: f64,
    s_m: f64,
    b: f64,
    effective_length: f64,
) -> Result<(), MaterialError> {
    check_law(tau_n0, tau_t0, s_m, b, effective_length)?;
    let a = elasticity.p_wave() / (tau_n0 * tau_n0);
    let bb = elasticity.shear() / (tau_t0 * tau_t0);
    let p = 1.0 / tau_n0;
    let q = b / tau_t0;
    let lim = |t: f64| {
        let (s, c) = t.sin_cos();
        (a * c * c + bb * s * s) / (s_m * (p * c + q * s))
    };
    // Dense sampling, then golden-section refinement around the best sample (to rounding).
    let half_pi = std::f64::consts::FRAC_PI_2;
    let samples = 720;
    let h = half_pi / samples as f64;
    let (mut best_t, mut best) = (0.0, lim(0.0));
    for i in 1..=samples {
        let t = i as f64 * h;
        let v = lim(t);
        if v < best {
            best = v;
            best_t = t;
        }
    }
    let (lo, hi) = ((best_t - h).max(0.0), (best_t + h).min(half_pi));
    let section = golden_section(
        |t| Ok::<_, Infallible>(lim(t)),
        lo,
        hi,
        |s| s.b - s.a <= 4.0 * f64::EPSILON * half_pi,
        GOLDEN_SECTION_STEPS,
    );
    let (t, value) = match section {
        Ok(s) => s.lowest(),
        Err(never) => match never {},
    };
    if value < best {
        best = value;
        best_t = t;
    }
    let limit = if best_t <= 1e-9 {
        "mode I"
    } else if best_t >= half_pi - 1e-9 {
        "mode II"
    } else {
        "mixed mode"
    };
    if effective_length < best {
        Ok(())
    } else {
        Err(MaterialError::SnapBack {
            limit,
            limit_value: best,
            value: effective_length,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn theory_example() -> (IsotropicElasticity, DecohesionParameters) {
        // Theory D.5: τ_n0 = 5000 bar, S_m = 100/cm, L_e = 1 cm, G_I = 25 bar·cm.
        (
            IsotropicElasticity::new(207e9, 0.3).unwrap(),
            DecohesionParameters {
                normal_strength: 5e8,
                shear_strength: 5e8,
                opening_energy: 2.5e4,
                shear_energy: 2.5e4,
                effective_length: 0.01,
                jump_direction: JumpDirection::FixedMode,
            },
        )
    }

    #[test]
    fn parameters_works() {
        let (e, p) = theory_example();
        p.validate().unwrap();
        assert_relative_eq!(p.softening_slope(), 1e4, max_relative = 1e-15);
        assert_relative_eq!(p.mixity(), 1.0);
        let (l1, l2) = p.snap_back_limits(&e);
        assert_relative_eq!(l1, e.p_wave() / (5e8 * 1e4), max_relative = 1e-14);
        assert_relative_eq!(l2, e.shear() / (5e8 * 1e4), max_relative = 1e-14);
        let n = Vector3::x();
        snap_back_check(&e, 5e8, 5e8, 1e4, 1.0, 0.01, &n, &n).unwrap();
        // The fixed-mode limit reduces to the D.4 closed forms in the pure modes.
        let err = snap_back_check(&e, 5e8, 5e8, 1e4, 1.0, 0.06, &n, &n).unwrap_err();
        match err {
            MaterialError::SnapBack {
                limit,
                limit_value,
                value,
            } => {
                assert_eq!(limit, "mode I");
                assert_relative_eq!(limit_value, l1, max_relative = 1e-14);
                assert_eq!(value, 0.06);
            }
            other => panic!("unexpected {other:?}"),
        }
        let err = snap_back_check(&e, 5e8, 5e8, 1e4, 2.0, 0.02, &Vector3::y(), &n).unwrap_err();
        match err {
            MaterialError::SnapBack {
                limit, limit_value, ..
            } => {
                assert_eq!(limit, "mode II");
                assert_relative_eq!(limit_value, l2 / 2.0, max_relative = 1e-14);
            }
            other => panic!("unexpected {other:?}"),
        }
        // Associated: the minimum over directions is never above either pure-mode limit.
        let err = snap_back_check_associated(&e, 5e8, 5e8, 1e4, 1.0, 1.0).unwrap_err();
        match err {
            MaterialError::SnapBack { limit_value, .. } => {
                assert!(limit_value <= l1.min(l2) * (1.0 + 1e-12));
                assert!(limit_value > 0.5 * l2);
            }
            other => panic!("unexpected {other:?}"),
        }
        snap_back_check_associated(&e, 5e8, 5e8, 1e4, 1.0, 0.005).unwrap();
    }

    #[test]
    fn parameters_handles_errors() {
        let (e, p) = theory_example();
        for (name, q) in [
            (
                "normal_strength",
                DecohesionParameters {
                    normal_strength: 0.0,
                    ..p
                },
            ),
            (
                "shear_strength",
                DecohesionParameters {
                    shear_strength: -1.0,
                    ..p
                },
            ),
            (
                "opening_energy",
                DecohesionParameters {
                    opening_energy: f64::NAN,
                    ..p
                },
            ),
            (
                "shear_energy",
                DecohesionParameters {
                    shear_energy: 0.0,
                    ..p
                },
            ),
            (
                "effective_length",
                DecohesionParameters {
                    effective_length: f64::INFINITY,
                    ..p
                },
            ),
        ] {
            assert_eq!(q.validate().unwrap_err().name, name);
        }
        let n = Vector3::x();
        assert!(matches!(
            snap_back_check(&e, 5e8, 5e8, 1e4, 1.0, -1.0, &n, &n),
            Err(MaterialError::Parameter(_))
        ));
        assert!(matches!(
            snap_back_check(&e, 5e8, 5e8, 1e4, 1.0, 0.01, &Vector3::zeros(), &n),
            Err(MaterialError::NonFinite(_))
        ));
    }
}
