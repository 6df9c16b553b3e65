//! Newton's method for a scalar root, safeguarded by a sign-change bracket.
//!
//! Dennis & Schnabel, *Numerical Methods for Unconstrained Optimization and Nonlinear
//! Equations* (1983), §2.5 (the hybrid of Newton's method and bisection): every evaluation
//! shrinks the bracket, and a Newton step that leaves it is replaced by bisection, so the
//! iteration converges quadratically near a simple root and never diverges.

use crate::error::MaterialError;

/// A root found by [`bracketed_newton`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarRoot {
    /// The root x.
    pub x: f64,
    /// Evaluations of f.
    pub iterations: usize,
}

/// Newton's method on a bracket `[lo, hi]` with `f(lo) > 0 ≥ f(hi)`, from `x = lo`.
///
/// ```text
/// |f(x)| ≤ tolerance                          →  x is the root
/// f(x) > 0: lo ← x,  else hi ← x;   hi − lo ≤ 4 ε |hi|  →  x is the root
/// x ← x − f(x)/f'(x)  if strictly inside (lo, hi),  else (lo + hi)/2
/// ```
/// `f` returns `(f(x), f'(x))`. Failures are typed: a non-finite f is
/// [`MaterialError::NonFinite`], no root within `max_iterations` evaluations is
/// [`MaterialError::NotConverged`] with the last f, both naming `solver`. Source: Dennis &
/// Schnabel (1983), §2.5.
///
/// # Examples
///
/// ```
/// use voidlab_kernels::solvers::bracketed_newton;
///
/// // 2 − x² on [0, 2] (positive at 0, negative at 2): the root is √2
/// let root = bracketed_newton(|x| (2.0 - x * x, -2.0 * x), 0.0, 2.0, 1e-15, 200, "example")
///     .unwrap();
/// assert!((root.x - 2f64.sqrt()).abs() <= 1e-15);
/// assert!(root.iterations < 10);
/// ```
pub fn bracketed_newton(
    mut f: impl FnMut(f64) -> (f64, f64),
    mut lo: f64,
    mut hi: f64,
    tolerance: f64,
    max_iterations: usize,
    solver: &'static str,
) -> Result<ScalarRoot, MaterialError> {
    let mut x = lo;
    let mut last = f64::INFINITY;
    for it in 1..=max_iterations {
        let (fx, dfx) = f(x);
        if !fx.is_finite() {
            return Err(MaterialError::NonFinite(solver));
        }
        last = fx;
        if fx.abs() <= tolerance {
            return Ok(ScalarRoot { x, iterations: it });
        }
        if fx > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        if hi - lo <= 4.0 * f64::EPSILON * hi.abs().max(f64::MIN_POSITIVE) {
            return Ok(ScalarRoot { x, iterations: it });
        }
        let newton = x - fx / dfx;
        x = if newton.is_finite() && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    Err(MaterialError::NotConverged {
        solver,
        iterations: max_iterations,
        residual: last,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bracketed_newton_works() {
        // a flat start (f' = 0 at lo) falls back to bisection, then converges
        let r = bracketed_newton(
            |x| (1.0 - x * x * x, -3.0 * x * x),
            0.0,
            3.0,
            1e-15,
            200,
            "t",
        )
        .unwrap();
        assert!((r.x - 1.0).abs() <= 1e-15, "{r:?}");
        // a root at rounding level ends on the collapsed bracket
        let r = bracketed_newton(|x| (0.5 - x, 0.0), 0.0, 1.0, 0.0, 200, "t").unwrap();
        assert!((r.x - 0.5).abs() <= 1e-15);
    }

    #[test]
    fn bracketed_newton_handles_errors() {
        assert_eq!(
            bracketed_newton(|_| (f64::NAN, 1.0), 0.0, 1.0, 1e-15, 200, "nan"),
            Err(MaterialError::NonFinite("nan"))
        );
        let e = bracketed_newton(|x| (1.0 - x, -1.0), 0.0, 1e6, 0.0, 1, "short").unwrap_err();
        assert!(matches!(
            e,
            MaterialError::NotConverged {
                solver: "short",
                iterations: 1,
                ..
            }
        ));
    }
}
