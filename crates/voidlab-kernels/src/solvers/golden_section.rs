//! Golden-section search for the minimum of a unimodal function on an interval.
//!
//! Kiefer, "Sequential minimax search for a maximum", Proc. AMS 4 (1953) 502–506: the two
//! interior points divide the interval in the golden ratio, so each step reuses one of them
//! and shrinks the interval by 1/φ ≈ 0.618 for one evaluation.

/// 1/φ = (√5 − 1)/2, correctly rounded.
pub const INVERSE_GOLDEN_RATIO: f64 = 0.618_033_988_749_894_8;

/// The interval of a golden-section search and its two interior points, `a < c < d < b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Left end.
    pub a: f64,
    /// Right end.
    pub b: f64,
    /// Left interior point, `b − (b − a)/φ`.
    pub c: f64,
    /// f(c).
    pub fc: f64,
    /// Right interior point, `a + (b − a)/φ`.
    pub d: f64,
    /// f(d).
    pub fd: f64,
}

impl Section {
    /// The lower of the two interior points and its value (`d` on a tie).
    pub fn lowest(&self) -> (f64, f64) {
        if self.fc < self.fd {
            (self.c, self.fc)
        } else {
            (self.d, self.fd)
        }
    }
}

/// Golden-section search for the minimum of f on `[a, b]`, until `done(section)` or
/// `max_iterations` steps (one evaluation each, after the first two).
///
/// ```text
/// c = b − (b − a)/φ,   d = a + (b − a)/φ,   φ = (1 + √5)/2
/// f(c) < f(d):  [a, b] ← [a, d],  d ← c,  c ← b − (b − a)/φ
/// else:         [a, b] ← [c, b],  c ← d,  d ← a + (b − a)/φ
/// ```
/// Returns the final section; [`Section::lowest`] is the estimate of the minimum. An error of
/// f ends the search. Source: Kiefer (1953).
///
/// # Examples
///
/// ```
/// use voidlab_kernels::solvers::golden_section;
///
/// // (x − 0.3)² on [0, 1]: the minimum is at 0.3
/// let s = golden_section(
///     |x| Ok::<_, ()>((x - 0.3) * (x - 0.3)),
///     0.0,
///     1.0,
///     |s| s.b - s.a <= 1e-10,
///     200,
/// )
/// .unwrap();
/// let (x, value) = s.lowest();
/// assert!((x - 0.3).abs() <= 1e-10 && value <= 1e-20);
/// ```
pub fn golden_section<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    a: f64,
    b: f64,
    mut done: impl FnMut(&Section) -> bool,
    max_iterations: usize,
) -> Result<Section, E> {
    let (mut a, mut b) = (a, b);
    let mut c = b - INVERSE_GOLDEN_RATIO * (b - a);
    let mut d = a + INVERSE_GOLDEN_RATIO * (b - a);
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    for _ in 0..max_iterations {
        if done(&Section { a, b, c, fc, d, fd }) {
            break;
        }
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - INVERSE_GOLDEN_RATIO * (b - a);
            fc = f(c)?;
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + INVERSE_GOLDEN_RATIO * (b - a);
            fd = f(d)?;
        }
    }
    Ok(Section { a, b, c, fc, d, fd })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn golden_section_works() {
        // cos on [2, 4]: minimum at π, 1/φ per evaluation
        let mut calls = 0;
        let s = golden_section(
            |x: f64| {
                calls += 1;
                Ok::<_, ()>(x.cos())
            },
            2.0,
            4.0,
            |s| s.b - s.a <= 1e-8,
            200,
        )
        .unwrap();
        let (x, value) = s.lowest();
        assert!((x - std::f64::consts::PI).abs() <= 1e-8, "{s:?}");
        assert!((value + 1.0).abs() <= 1e-15);
        assert!(s.a < s.c && s.c < s.d && s.d < s.b);
        // 2 · 0.618^k ≤ 1e-8 after k = 40 steps, plus the first two points
        assert_eq!(calls, 42);
        assert!((INVERSE_GOLDEN_RATIO - 0.5 * (5f64.sqrt() - 1.0)).abs() <= f64::EPSILON);
    }

    #[test]
    fn golden_section_handles_errors() {
        // the first error of f is returned
        let e = golden_section(
            |x| if x > 0.5 { Err(x) } else { Ok(x) },
            0.0,
            1.0,
            |_| false,
            10,
        );
        assert_eq!(e, Err(INVERSE_GOLDEN_RATIO));
        // no steps: the first section comes back
        let s = golden_section(Ok::<f64, ()>, 0.0, 1.0, |_| true, 10).unwrap();
        assert_eq!((s.a, s.b), (0.0, 1.0));
        assert_eq!(s.lowest().0, s.c);
    }
}
