//! Softening of the decohesion surface with the effective separation ū (theory D.2).

/// Linear softening of the normalised strength with the effective separation ū.
///
/// ```text
/// g(ū) = max(0, 1 − S_m ū),   separation complete at ū = 1/S_m
/// ```
/// Source: theory D.2 (and the seed's `τbar² = 2 S_m ū − S_m² ū²`, the same surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSoftening {
    /// Softening slope S_m (1/m).
    pub slope: f64,
}

impl LinearSoftening {
    /// Normalised strength `g(ū) = max(0, 1 − S_m ū)`.
    pub fn strength(&self, separation: f64) -> f64 {
        (1.0 - self.slope * separation).max(0.0)
    }

    /// Slope `dg/dū = −S_m` while `g > 0` (0 once separated).
    pub fn derivative(&self, separation: f64) -> f64 {
        if self.slope * separation < 1.0 {
            -self.slope
        } else {
            0.0
        }
    }

    /// Effective separation at full separation, `ū_f = 1/S_m`.
    pub fn full_separation(&self) -> f64 {
        1.0 / self.slope
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strength_works() {
        let s = LinearSoftening { slope: 1e4 };
        assert_eq!(s.strength(0.0), 1.0);
        assert!((s.strength(5e-5) - 0.5).abs() < 1e-15);
        assert_eq!(s.strength(2e-4), 0.0);
        assert_eq!(s.derivative(0.0), -1e4);
        assert_eq!(s.derivative(1e-3), 0.0);
        assert_eq!(s.full_separation(), 1e-4);
    }

    #[test]
    fn strength_handles_errors() {
        // Beyond full separation the strength stays zero instead of going negative.
        let s = LinearSoftening { slope: 1.0 };
        assert_eq!(s.strength(10.0), 0.0);
        assert_eq!(s.strength(f64::INFINITY), 0.0);
    }
}
