//! GTN material parameters and their validation (theory A.2, A.4).

use crate::elasticity::IsotropicElasticity;
use crate::error::{check_range, ParameterError};

use super::porosity::ultimate_porosity;

/// How the growth term `df = (1 − f) dε_v` is integrated over a step (theory A.4).
///
/// ```text
/// Exponential:   1 − f = (1 − f_n) exp(−Δε_v) − [F(ε_M) − F(ε_M,n)]      (exact for the growth ODE)
/// BackwardEuler: f − f_n − (1 − f) Δε_v − A(ε_M) Δε_M = 0                 (Aravas 1987, first order)
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PorosityUpdate {
    /// Exact exponential integration of the growth term (theory decision, default).
    #[default]
    Exponential,
    /// Implicit (backward) Euler, as in Aravas (1987) and MFront's references.
    BackwardEuler,
}

/// Tvergaard–Needleman accelerated coalescence (theory A.2).
///
/// ```text
/// f* = f                      f ≤ f_c
/// f* = f_c + κ (f − f_c)      f_c < f < f_F,   κ = (f_u − f_c)/(f_F − f_c)
/// f* = f_u                    f ≥ f_F
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coalescence {
    /// Critical porosity f_c at which coalescence starts.
    pub critical_porosity: f64,
    /// Porosity f_F at which the point fails (f* = f_u).
    pub failure_porosity: f64,
}

/// Chu–Needleman strain-controlled nucleation (theory A.4), active in tensile steps only
/// (trial mean stress σ_m,tr > 0, the documented option of theory A.4): voids nucleated under
/// compression would be closed by the same step.
///
/// ```text
/// A(ε_M) = f_N/(s_N √(2π)) exp(−½ ((ε_M − ε_N)/s_N)²),   F(ε_M) = (f_N/2) erf((ε_M − ε_N)/(s_N √2))
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nucleation {
    /// Volume fraction of void-nucleating particles f_N.
    pub volume_fraction: f64,
    /// Mean matrix strain of nucleation ε_N.
    pub mean_strain: f64,
    /// Standard deviation s_N (> 0).
    pub deviation: f64,
}

/// Chu–Needleman stress-controlled nucleation (Chu & Needleman 1980; Needleman & Tvergaard
/// 1984), active in tensile steps only (σ_m,tr > 0), as the strain-controlled law.
///
/// ```text
/// ḟ_nucl = B(Σ) Σ̇,   Σ = σ_y + σ_m,   B(Σ) = f_N/(s_N √(2π)) exp(−½ ((Σ − σ_N)/s_N)²)
/// only while Σ exceeds its history maximum Σ*:   Δf_nucl = F(Σ_{n+1}) − F(Σ*_n),
/// F(Σ) = (f_N/2) erf((Σ − σ_N)/(s_N √2)),   Σ*_0 = σ_0 (the stress-free state)
/// ```
/// The nucleated fraction is a function of the history maximum Σ*, so it is integrated
/// exactly by any step size, and a stress cycle below Σ* nucleates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressNucleation {
    /// Volume fraction of void-nucleating particles f_N.
    pub volume_fraction: f64,
    /// Mean nucleation stress σ_N (Pa), on Σ = σ_y + σ_m.
    pub mean_stress: f64,
    /// Standard deviation s_N (Pa, > 0).
    pub deviation: f64,
}

/// All parameters of the GTN model (SI units).
///
/// ```text
/// Φ = (q/σ_y)² + 2 q1 f* cosh(3 q2 σ_m/(2 σ_y)) − 1 − q3 f*²,   σ_y = σ_0 + H ε_M
/// ```
/// Source: theory A.2 (yield function), A.4 (evolution).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GtnParameters {
    /// Isotropic elasticity of the porous aggregate.
    pub elasticity: IsotropicElasticity,
    /// Initial matrix flow stress σ_0 (Pa).
    pub yield_stress: f64,
    /// Linear matrix hardening modulus H = dσ_y/dε_M (Pa); negative means softening.
    pub hardening_modulus: f64,
    /// Tvergaard's q1.
    pub q1: f64,
    /// Tvergaard's q2.
    pub q2: f64,
    /// Tvergaard's q3.
    pub q3: f64,
    /// Initial porosity f_0.
    pub porosity: f64,
    /// Optional coalescence (f*); `None` means f* = f.
    pub coalescence: Option<Coalescence>,
    /// Optional strain-controlled nucleation; `None` means none.
    pub nucleation: Option<Nucleation>,
    /// Optional stress-controlled nucleation (exclusive with `nucleation`); `None` means none.
    pub stress_nucleation: Option<StressNucleation>,
    /// Growth-term integration.
    pub porosity_update: PorosityUpdate,
}

impl GtnParameters {
    /// Tvergaard's calibration of the Gurson model (Tvergaard 1981, theory A.2), otherwise as
    /// [`Self::gurson`]:
    ///
    /// ```text
    /// q1 = 1.5,   q2 = 1,   q3 = q1² = 2.25
    /// ```
    pub fn tvergaard(elasticity: IsotropicElasticity, yield_stress: f64, porosity: f64) -> Self {
        Self {
            q1: 1.5,
            q3: 2.25,
            ..Self::gurson(elasticity, yield_stress, porosity)
        }
    }

    /// Gurson's model (q1 = q2 = q3 = 1) without hardening, coalescence or nucleation.
    pub fn gurson(elasticity: IsotropicElasticity, yield_stress: f64, porosity: f64) -> Self {
        Self {
            elasticity,
            yield_stress,
            hardening_modulus: 0.0,
            q1: 1.0,
            q2: 1.0,
            q3: 1.0,
            porosity,
            coalescence: None,
            nucleation: None,
            stress_nucleation: None,
            porosity_update: PorosityUpdate::Exponential,
        }
    }

    /// Checks every parameter; the error names the offending parameter and its allowed range.
    ///
    /// ```text
    /// σ_0 > 0, H finite, q1 > 0, q2 > 0, 0 < q3 ≤ q1², 0 ≤ f_0 < f_u,
    /// 0 ≤ f_c < f_F, f_c ≤ 1, f_F ≤ 1, f_N ≥ 0, ε_N finite, s_N > 0,
    /// stress control: 0 ≤ f_N < 1, σ_N finite, s_N > 0, and not both nucleation laws
    /// ```
    pub fn validate(&self) -> Result<(), ParameterError> {
        let inf = f64::INFINITY;
        // E and ν are validated by IsotropicElasticity::new; re-check in case of a hand-built value.
        check_range("young", self.elasticity.young(), 0.0, false, inf, false)?;
        check_range(
            "poisson",
            self.elasticity.poisson(),
            -1.0,
            false,
            0.5,
            false,
        )?;
        check_range("yield_stress", self.yield_stress, 0.0, false, inf, false)?;
        check_range(
            "hardening_modulus",
            self.hardening_modulus,
            -inf,
            false,
            inf,
            false,
        )?;
        check_range("q1", self.q1, 0.0, false, inf, false)?;
        check_range("q2", self.q2, 0.0, false, inf, false)?;
        // q3 ≤ q1² keeps a real f_u (the yield surface must close at some porosity).
        check_range("q3", self.q3, 0.0, false, self.q1 * self.q1, true)?;
        let fu = ultimate_porosity(self.q1, self.q3);
        check_range("porosity", self.porosity, 0.0, true, fu, false)?;
        if let Some(c) = &self.coalescence {
            check_range(
                "critical_porosity",
                c.critical_porosity,
                0.0,
                true,
                1.0,
                false,
            )?;
            check_range(
                "failure_porosity",
                c.failure_porosity,
                c.critical_porosity,
                false,
                1.0,
                true,
            )?;
            // f* must not exceed f_u before f_F, so f_c must lie below f_u.
            check_range(
                "critical_porosity",
                c.critical_porosity,
                0.0,
                true,
                fu,
                false,
            )?;
        }
        if let Some(n) = &self.nucleation {
            check_range("volume_fraction", n.volume_fraction, 0.0, true, 1.0, false)?;
            check_range("mean_strain", n.mean_strain, -inf, false, inf, false)?;
            check_range("deviation", n.deviation, 0.0, false, inf, false)?;
        }
        if let Some(n) = &self.stress_nucleation {
            if self.nucleation.is_some() {
                return Err(ParameterError::new(
                    "mean_stress",
                    n.mean_stress,
                    "absent when mean_strain is given (one nucleation law: strain- or stress-controlled)",
                ));
            }
            check_range("volume_fraction", n.volume_fraction, 0.0, true, 1.0, false)?;
            check_range("mean_stress", n.mean_stress, -inf, false, inf, false)?;
            check_range("deviation", n.deviation, 0.0, false, inf, false)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel() -> GtnParameters {
        GtnParameters::gurson(
            IsotropicElasticity::new(2.07e11, 0.3).unwrap(),
            2.07e8,
            0.01,
        )
    }

    #[test]
    fn validate_works() {
        assert!(steel().validate().is_ok());
        let t = GtnParameters::tvergaard(steel().elasticity, 2.07e8, 0.01);
        assert_eq!((t.q1, t.q2, t.q3), (1.5, 1.0, t.q1 * t.q1));
        assert_eq!((t.porosity, t.yield_stress), (0.01, 2.07e8));
        assert!(t.validate().is_ok());
        let mut p = steel();
        p.q1 = 1.5;
        p.q3 = 2.25;
        p.hardening_modulus = -1e9;
        p.coalescence = Some(Coalescence {
            critical_porosity: 0.15,
            failure_porosity: 0.25,
        });
        p.nucleation = Some(Nucleation {
            volume_fraction: 0.04,
            mean_strain: 0.3,
            deviation: 0.1,
        });
        assert!(p.validate().is_ok());
        p.porosity = 0.0;
        assert!(p.validate().is_ok());
    }

    #[test]
    fn validate_handles_errors() {
        type Mutation = Box<dyn Fn(&mut GtnParameters)>;
        let cases: Vec<(Mutation, &str)> = vec![
            (Box::new(|p| p.yield_stress = 0.0), "yield_stress"),
            (Box::new(|p| p.yield_stress = f64::NAN), "yield_stress"),
            (
                Box::new(|p| p.hardening_modulus = f64::INFINITY),
                "hardening_modulus",
            ),
            (Box::new(|p| p.q1 = 0.0), "q1"),
            (Box::new(|p| p.q2 = -1.0), "q2"),
            (Box::new(|p| p.q3 = 1.5), "q3"),
            (Box::new(|p| p.q3 = 0.0), "q3"),
            (Box::new(|p| p.porosity = -1e-3), "porosity"),
            (Box::new(|p| p.porosity = 1.0), "porosity"),
            (Box::new(|p| p.porosity = f64::NAN), "porosity"),
            (
                Box::new(|p| {
                    p.coalescence = Some(Coalescence {
                        critical_porosity: 0.2,
                        failure_porosity: 0.2,
                    })
                }),
                "failure_porosity",
            ),
            (
                Box::new(|p| {
                    p.coalescence = Some(Coalescence {
                        critical_porosity: -0.1,
                        failure_porosity: 0.2,
                    })
                }),
                "critical_porosity",
            ),
            (
                Box::new(|p| {
                    p.nucleation = Some(Nucleation {
                        volume_fraction: 0.04,
                        mean_strain: 0.3,
                        deviation: 0.0,
                    })
                }),
                "deviation",
            ),
            (
                Box::new(|p| {
                    p.nucleation = Some(Nucleation {
                        volume_fraction: 0.04,
                        mean_strain: f64::NAN,
                        deviation: 0.1,
                    })
                }),
                "mean_strain",
            ),
        ];
        for (mutate, name) in cases {
            let mut p = steel();
            mutate(&mut p);
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name, "{e}");
            assert!(!e.allowed.is_empty());
        }
        // q1 = 1.5 with q3 = q1² gives f_u = 1/1.5; f0 = 0.7 is beyond it.
        let mut p = steel();
        p.q1 = 1.5;
        p.q3 = 2.25;
        p.porosity = 0.7;
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "porosity");
        assert!(e.allowed.contains("0.666"), "{}", e.allowed);
    }
}
