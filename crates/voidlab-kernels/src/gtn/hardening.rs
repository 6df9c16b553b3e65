//! Matrix flow-stress laws σ_y(ε_M), selected at compile time (theory A.4, A.5).

/// Smallest flow stress, as a fraction of σ_0, that a softening matrix may reach inside the
/// return map; a step that needs less has softened the matrix away and fails the point.
pub const MIN_FLOW_STRESS_FRACTION: f64 = 1e-3;

/// A matrix flow-stress law.
pub trait HardeningLaw: Copy + Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Whether σ_y depends on ε_M (compile-time constant).
    const ACTIVE: bool;
    /// σ_y(ε_M).
    fn flow_stress(&self, yield_stress: f64, em: f64) -> f64;
    /// σ_y' = dσ_y/dε_M.
    fn modulus(&self) -> f64;
}

/// Perfect plasticity of the matrix: σ_y = σ_0.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoHardening;

impl HardeningLaw for NoHardening {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn flow_stress(&self, yield_stress: f64, _em: f64) -> f64 {
        yield_stress
    }
    #[inline(always)]
    fn modulus(&self) -> f64 {
        0.0
    }
}

/// Linear hardening (H > 0) or softening (H < 0).
///
/// ```text
/// σ_y = σ_0 + H ε_M
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearHardening {
    /// H (Pa).
    pub modulus: f64,
}

impl HardeningLaw for LinearHardening {
    const ACTIVE: bool = true;
    #[inline]
    fn flow_stress(&self, yield_stress: f64, em: f64) -> f64 {
        yield_stress + self.modulus * em
    }
    #[inline]
    fn modulus(&self) -> f64 {
        self.modulus
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hardening_works() {
        let h = LinearHardening { modulus: -2e9 };
        assert_eq!(h.flow_stress(2e8, 0.05), 1e8);
        assert_eq!(h.modulus(), -2e9);
        assert_eq!(NoHardening.flow_stress(2e8, 10.0), 2e8);
    }

    #[test]
    fn hardening_handles_errors() {
        // a softening law may formally go negative; the return map bounds ε_M before that
        let h = LinearHardening { modulus: -2e9 };
        assert!(h.flow_stress(2e8, 0.2) < 0.0);
        assert!(h.flow_stress(2e8, 0.099) > MIN_FLOW_STRESS_FRACTION * 2e8);
    }
}
