//! Porosity laws: ultimate porosity f_u, Tvergaard–Needleman f* and Chu–Needleman
//! nucleation, as compile-time-selected laws (theory A.2, A.4).
//!
//! An absent effect is a zero-sized type whose methods are constants, so the return map
//! instantiated with it contains no coalescence or nucleation code at all.

use super::parameters::{Coalescence, GtnParameters, Nucleation, StressNucleation};

/// Fraction of f_u that f* may reach inside the return map; beyond it the point has failed.
///
/// ```text
/// f* ≤ 0.985 f_u      (MFront uses the same 98.5 % guard, theory A.4 "Safeguards")
/// ```
pub const FAILURE_FRACTION: f64 = 0.985;

/// Ultimate porosity f_u: the smaller root of `1 − 2 q1 f + q3 f² = 0` (theory A.2).
///
/// ```text
/// f_u = (q1 − sqrt(q1² − q3))/q3 = 1/(q1 + sqrt(q1² − q3))     (= 1/q1 when q3 = q1²)
/// ```
/// The second form avoids cancellation. Not the larger root (a documented pitfall).
pub fn ultimate_porosity(q1: f64, q3: f64) -> f64 {
    1.0 / (q1 + (q1 * q1 - q3).max(0.0).sqrt())
}

/// Effective porosity f* of a porosity f (theory A.2); f* = f without coalescence.
///
/// ```text
/// f* = f (f ≤ f_c),  f_c + κ (f − f_c) (f_c < f < f_F),  f_u (f ≥ f_F)
/// ```
pub fn effective_porosity(params: &GtnParameters, f: f64) -> f64 {
    let fu = ultimate_porosity(params.q1, params.q3);
    match &params.coalescence {
        None => f,
        Some(c) => TvergaardNeedleman::new(*c, fu).effective(f).0,
    }
}

/// A law f ↦ f* (theory A.2).
pub trait CoalescenceLaw: Copy + Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Whether the law is the identity (compile-time constant).
    const ACTIVE: bool;
    /// `(f*, κ = df*/df)`.
    fn effective(&self, f: f64) -> (f64, f64);
    /// The porosity f whose effective porosity is `fs` (inverse of f* on its increasing branch).
    fn porosity_of(&self, fs: f64) -> f64;
}

/// No coalescence: f* = f.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoCoalescence;

impl CoalescenceLaw for NoCoalescence {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn effective(&self, f: f64) -> (f64, f64) {
        (f, 1.0)
    }
    #[inline(always)]
    fn porosity_of(&self, fs: f64) -> f64 {
        fs
    }
}

/// Tvergaard–Needleman f* with its slope κ (theory A.2).
///
/// ```text
/// κ = (f_u − f_c)/(f_F − f_c)
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TvergaardNeedleman {
    /// f_c.
    pub critical_porosity: f64,
    /// f_F.
    pub failure_porosity: f64,
    /// κ.
    pub acceleration: f64,
    /// f_u.
    pub ultimate_porosity: f64,
}

impl TvergaardNeedleman {
    /// Builds the law from the case parameters and f_u.
    pub fn new(c: Coalescence, ultimate: f64) -> Self {
        Self {
            critical_porosity: c.critical_porosity,
            failure_porosity: c.failure_porosity,
            acceleration: (ultimate - c.critical_porosity)
                / (c.failure_porosity - c.critical_porosity),
            ultimate_porosity: ultimate,
        }
    }
}

impl CoalescenceLaw for TvergaardNeedleman {
    const ACTIVE: bool = true;
    #[inline]
    fn effective(&self, f: f64) -> (f64, f64) {
        if f <= self.critical_porosity {
            (f, 1.0)
        } else if f < self.failure_porosity {
            (
                self.critical_porosity + self.acceleration * (f - self.critical_porosity),
                self.acceleration,
            )
        } else {
            (self.ultimate_porosity, 0.0)
        }
    }
    #[inline]
    fn porosity_of(&self, fs: f64) -> f64 {
        if fs <= self.critical_porosity {
            fs
        } else {
            self.critical_porosity + (fs - self.critical_porosity) / self.acceleration
        }
    }
}

/// A nucleation law (theory A.4): strain-controlled (a rate in ε_M) or stress-controlled (a
/// primitive in Σ = σ_y + σ_m, see [`StressNucleation`]).
pub trait NucleationLaw: Copy + Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Whether nucleation is present (compile-time constant).
    const ACTIVE: bool;
    /// Rate A(ε_M) = dF/dε_M (0 for a stress-controlled law).
    fn rate(&self, em: f64) -> f64;
    /// dA/dε_M.
    fn rate_derivative(&self, em: f64) -> f64;
    /// Primitive F(ε_M), so that the nucleated fraction is F(ε_M) − F(ε_M,n).
    fn primitive(&self, em: f64) -> f64;
    /// Whether the law is controlled by Σ = σ_y + σ_m instead of ε_M.
    #[inline(always)]
    fn stress_controlled(&self) -> bool {
        false
    }
    /// Stress-controlled rate B(Σ) = dF_σ/dΣ (0 for a strain-controlled law).
    #[inline(always)]
    fn stress_rate(&self, _sigma: f64) -> f64 {
        0.0
    }
    /// Stress-controlled primitive F_σ(Σ): the nucleated fraction is F_σ(Σ) − F_σ(Σ*).
    #[inline(always)]
    fn stress_primitive(&self, _sigma: f64) -> f64 {
        0.0
    }
}

/// No nucleation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoNucleation;

impl NucleationLaw for NoNucleation {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn rate(&self, _em: f64) -> f64 {
        0.0
    }
    #[inline(always)]
    fn rate_derivative(&self, _em: f64) -> f64 {
        0.0
    }
    #[inline(always)]
    fn primitive(&self, _em: f64) -> f64 {
        0.0
    }
}

/// Chu–Needleman Gaussian nucleation, controlled by ε_M (theory A.4) or by Σ = σ_y + σ_m
/// (Chu & Needleman 1980, the stress-controlled form).
///
/// ```text
/// strain:  A(ε_M) = f_N/(s_N √(2π)) exp(−½ z²),  z = (ε_M − ε_N)/s_N,  dA/dε_M = −A z/s_N,
///          F(ε_M) = (f_N/2) erf(z/√2)
/// stress:  B(Σ) = f_N/(s_N √(2π)) exp(−½ z²),    z = (Σ − σ_N)/s_N,
///          F_σ(Σ) = (f_N/2) erf(z/√2)
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChuNeedleman {
    /// Strain-controlled.
    Strain(Nucleation),
    /// Stress-controlled.
    Stress(StressNucleation),
}

/// The Gaussian density f_N/(s √(2π)) exp(−½ ((x − m)/s)²) and its primitive (f_N/2) erf(·).
#[inline]
fn gaussian(fraction: f64, mean: f64, deviation: f64, x: f64) -> (f64, f64) {
    let z = (x - mean) / deviation;
    (
        fraction / (deviation * (2.0 * std::f64::consts::PI).sqrt()) * (-0.5 * z * z).exp(),
        0.5 * fraction * libm::erf(z / std::f64::consts::SQRT_2),
    )
}

impl NucleationLaw for ChuNeedleman {
    const ACTIVE: bool = true;
    #[inline]
    fn rate(&self, em: f64) -> f64 {
        match self {
            Self::Strain(n) => gaussian(n.volume_fraction, n.mean_strain, n.deviation, em).0,
            Self::Stress(_) => 0.0,
        }
    }
    #[inline]
    fn rate_derivative(&self, em: f64) -> f64 {
        match self {
            Self::Strain(n) => {
                let z = (em - n.mean_strain) / n.deviation;
                -self.rate(em) * z / n.deviation
            }
            Self::Stress(_) => 0.0,
        }
    }
    #[inline]
    fn primitive(&self, em: f64) -> f64 {
        match self {
            Self::Strain(n) => gaussian(n.volume_fraction, n.mean_strain, n.deviation, em).1,
            Self::Stress(_) => 0.0,
        }
    }
    #[inline]
    fn stress_controlled(&self) -> bool {
        matches!(self, Self::Stress(_))
    }
    #[inline]
    fn stress_rate(&self, sigma: f64) -> f64 {
        match self {
            Self::Stress(n) => gaussian(n.volume_fraction, n.mean_stress, n.deviation, sigma).0,
            Self::Strain(_) => 0.0,
        }
    }
    #[inline]
    fn stress_primitive(&self, sigma: f64) -> f64 {
        match self {
            Self::Stress(n) => gaussian(n.volume_fraction, n.mean_stress, n.deviation, sigma).1,
            Self::Strain(_) => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ultimate_porosity_works() {
        assert_relative_eq!(
            ultimate_porosity(1.5, 2.25),
            1.0 / 1.5,
            max_relative = 1e-15
        );
        assert_relative_eq!(ultimate_porosity(1.0, 1.0), 1.0, max_relative = 1e-15);
        // smaller root of 1 − 2 q1 f + q3 f² for q1 = 2, q3 = 3: f = (2 − 1)/3
        let fu = ultimate_porosity(2.0, 3.0);
        assert_relative_eq!(fu, 1.0 / 3.0, max_relative = 1e-15);
        assert!((1.0 - 2.0 * 2.0 * fu + 3.0 * fu * fu).abs() < 1e-15);
    }

    #[test]
    fn tvergaard_needleman_works() {
        let fu = ultimate_porosity(1.5, 2.25);
        let law = TvergaardNeedleman::new(
            Coalescence {
                critical_porosity: 0.15,
                failure_porosity: 0.25,
            },
            fu,
        );
        assert_eq!(law.effective(0.1), (0.1, 1.0));
        let (fs, k) = law.effective(0.2);
        assert_relative_eq!(k, (fu - 0.15) / 0.1, max_relative = 1e-14);
        assert_relative_eq!(fs, 0.15 + k * 0.05, max_relative = 1e-14);
        assert_relative_eq!(law.porosity_of(fs), 0.2, max_relative = 1e-14);
        assert_eq!(law.effective(0.25).0, fu);
        assert_eq!(law.effective(0.3), (fu, 0.0));
    }

    #[test]
    fn chu_needleman_works() {
        let law = ChuNeedleman::Strain(Nucleation {
            volume_fraction: 0.04,
            mean_strain: 0.3,
            deviation: 0.1,
        });
        // F' = A and A' by central differences
        for em in [0.0, 0.2, 0.3, 0.55] {
            let h = 1e-6;
            let fd = (law.primitive(em + h) - law.primitive(em - h)) / (2.0 * h);
            assert_relative_eq!(fd, law.rate(em), max_relative = 1e-8);
            let fd = (law.rate(em + h) - law.rate(em - h)) / (2.0 * h);
            assert!((fd - law.rate_derivative(em)).abs() < 1e-7 * law.rate(0.3));
        }
        assert_relative_eq!(
            law.primitive(10.0) - law.primitive(-10.0),
            0.04,
            max_relative = 1e-12
        );
        assert!(!law.stress_controlled());
        assert_eq!(
            (law.stress_rate(1e9), law.stress_primitive(1e9)),
            (0.0, 0.0)
        );
        // stress control: F_σ' = B by central differences, total f_N
        let law = ChuNeedleman::Stress(StressNucleation {
            volume_fraction: 0.04,
            mean_stress: 1.2e9,
            deviation: 0.1e9,
        });
        assert!(law.stress_controlled());
        for s in [0.9e9, 1.1e9, 1.2e9, 1.45e9] {
            let h = 1e3;
            let fd = (law.stress_primitive(s + h) - law.stress_primitive(s - h)) / (2.0 * h);
            assert_relative_eq!(fd, law.stress_rate(s), max_relative = 1e-7);
        }
        assert_relative_eq!(
            law.stress_rate(1.2e9),
            0.04 / (0.1e9 * (2.0 * std::f64::consts::PI).sqrt()),
            max_relative = 1e-14
        );
        assert_relative_eq!(
            law.stress_primitive(1e11) - law.stress_primitive(-1e11),
            0.04,
            max_relative = 1e-12
        );
        assert_eq!((law.rate(0.3), law.primitive(0.3)), (0.0, 0.0));
    }

    #[test]
    fn laws_handle_errors() {
        // beyond f_F the effective porosity saturates at f_u with zero slope, never above
        let law = TvergaardNeedleman::new(
            Coalescence {
                critical_porosity: 0.0,
                failure_porosity: 0.1,
            },
            1.0,
        );
        assert_eq!(law.effective(5.0), (1.0, 0.0));
        assert!(law.effective(f64::NAN).0.is_nan() || law.effective(f64::NAN).0 == 1.0);
        assert_eq!(NoNucleation.primitive(1e300), 0.0);
    }
}
