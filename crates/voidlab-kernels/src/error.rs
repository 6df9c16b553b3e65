//! Typed errors of the material kernels.
//!
//! Kernels never print and never panic on bad input: they return one of these, and the
//! layers above (driver, MPM, CLI) add the file and key the value came from.

use std::fmt;

/// A material or model parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterError {
    /// Parameter name as written in case files (`young`, `poisson`, `porosity`, ...).
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// The allowed range in words, e.g. `(0, inf)` or `(-1, 0.5)`.
    pub allowed: String,
}

impl ParameterError {
    /// Builds an error for `name = value` with the allowed range `allowed`.
    pub fn new(name: &'static str, value: f64, allowed: impl Into<String>) -> Self {
        Self {
            name,
            value,
            allowed: allowed.into(),
        }
    }
}

/// A number as a message shows it: plain where that is short, in exponent form for very
/// large or small magnitudes (`1e300`, not three hundred digits).
pub fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` = {} is outside the allowed range {}",
            self.name,
            show(self.value),
            self.allowed
        )
    }
}

impl std::error::Error for ParameterError {}

/// Checks that `value` is finite and inside the interval given by `lo`, `hi` (open or closed ends).
///
/// ```text
/// lo_closed: value >= lo  (else value > lo);  hi_closed: value <= hi  (else value < hi)
/// ```
pub fn check_range(
    name: &'static str,
    value: f64,
    lo: f64,
    lo_closed: bool,
    hi: f64,
    hi_closed: bool,
) -> Result<(), ParameterError> {
    let lo_ok = if lo_closed { value >= lo } else { value > lo };
    let hi_ok = if hi_closed { value <= hi } else { value < hi };
    if value.is_finite() && lo_ok && hi_ok {
        Ok(())
    } else {
        let fmt_bound = |v: f64| {
            if v.is_infinite() {
                if v > 0.0 {
                    "inf".to_string()
                } else {
                    "-inf".to_string()
                }
            } else {
                format!("{v}")
            }
        };
        let allowed = format!(
            "{}{}, {}{}",
            if lo_closed { "[" } else { "(" },
            fmt_bound(lo),
            fmt_bound(hi),
            if hi_closed { "]" } else { ")" }
        );
        Err(ParameterError::new(name, value, allowed))
    }
}

/// Failure of a constitutive update.
#[derive(Debug, Clone, PartialEq)]
pub enum MaterialError {
    /// A parameter is out of range.
    Parameter(ParameterError),
    /// The local Newton iteration did not converge.
    NotConverged {
        /// Which solve failed (e.g. `"gtn return map"`).
        solver: &'static str,
        /// Iterations spent.
        iterations: usize,
        /// Final scaled residual.
        residual: f64,
    },
    /// The implicit equations of the step have no solution (a smaller increment may have one).
    NoSolution {
        /// Which solve found no root (e.g. `"gtn return map (3x3)"`).
        solver: &'static str,
        /// Why no root exists, in the model's words.
        reason: &'static str,
    },
    /// The input (strain increment or state) holds NaN or infinity.
    NonFinite(&'static str),
    /// The behaviour asks for a smaller increment (a UMAT that sets `PNEWDT < 1`); the
    /// drivers cut the increment as after a failed return.
    CutRequested {
        /// Who asks (e.g. `"UMAT"`).
        by: &'static str,
        /// The suggested ratio of the new to the current increment (`PNEWDT`).
        factor: f64,
    },
    /// The decohesion element length is above the local snap-back limit (theory D.4).
    SnapBack {
        /// The limit that is exceeded (`"mode I"` or `"mode II"`).
        limit: &'static str,
        /// The limit value of L_e (m).
        limit_value: f64,
        /// The given L_e (m).
        value: f64,
    },
}

impl fmt::Display for MaterialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MaterialError::Parameter(p) => write!(f, "{p}"),
            MaterialError::NotConverged { solver, iterations, residual } => {
                write!(f, "{solver} did not converge in {iterations} iterations (residual {residual:.3e})")
            }
            MaterialError::NoSolution { solver, reason } => {
                write!(f, "{solver} has no solution: {reason}; cut the increment")
            }
            MaterialError::NonFinite(what) => write!(f, "non-finite value in {what}"),
            MaterialError::CutRequested { by, factor } => {
                write!(f, "{by} asks for a smaller increment (PNEWDT = {factor}); cut the increment")
            }
            MaterialError::SnapBack { limit, limit_value, value } => write!(
                f,
                "local snap-back: effective_length L_e = {value:.6e} m exceeds the {limit} limit {limit_value:.6e} m \
                 (theory D.4: L_e < 2 M G_I / tau_n0^2, L_e < 2 G G_II / tau_t0^2); use a smaller L_e, a larger fracture energy or a lower strength"
            ),
        }
    }
}

impl std::error::Error for MaterialError {}

impl From<ParameterError> for MaterialError {
    fn from(p: ParameterError) -> Self {
        MaterialError::Parameter(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_range_works() {
        assert!(check_range("x", 0.5, 0.0, false, 1.0, false).is_ok());
        assert!(check_range("x", 0.0, 0.0, true, 1.0, false).is_ok());
    }

    #[test]
    fn check_range_handles_errors() {
        let e = check_range("poisson", 0.5, -1.0, false, 0.5, false).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`poisson` = 0.5 is outside the allowed range (-1, 0.5)"
        );
        assert!(check_range("young", f64::NAN, 0.0, false, f64::INFINITY, false).is_err());
        assert!(check_range("young", f64::INFINITY, 0.0, false, f64::INFINITY, false).is_err());
        let e = check_range("young", -1.0, 0.0, false, f64::INFINITY, false).unwrap_err();
        assert!(e.to_string().contains("(0, inf)"));
    }
}
