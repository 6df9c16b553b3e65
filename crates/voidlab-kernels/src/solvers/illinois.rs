//! Bracketed scalar root finding by the Illinois variant of regula falsi.
//!
//! Dowell & Jarratt, "A modified regula falsi method for computing the root of an equation",
//! BIT 11 (1971) 168–174: superlinear (order ≈ 1.44) on a smooth g, and never leaves the
//! bracket, so it keeps the guarantee of bisection at a fraction of its evaluations.

use std::convert::Infallible;
use std::ops::ControlFlow;

/// A sign-change bracket `[a, b]` of g, with g(a) and g(b) of opposite signs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// Left end.
    pub a: f64,
    /// g(a) (halved by the Illinois rule when this end is kept twice).
    pub ga: f64,
    /// Right end.
    pub b: f64,
    /// g(b) (halved by the Illinois rule when this end is kept twice).
    pub gb: f64,
}

/// One evaluation of g inside the bracket, with what the caller computed along with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample<S> {
    /// The point x.
    pub x: f64,
    /// g(x).
    pub g: f64,
    /// The caller's state at x (a stress update, a start for Newton, …).
    pub state: S,
}

/// How an Illinois search ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    /// The bracket at the end (`a = b` after an exact zero).
    pub bracket: Bracket,
    /// Evaluations of g, including the ones that failed.
    pub iterations: usize,
    /// True if the caller's `keep` stopped the search.
    pub stopped: bool,
}

/// Shrinks a sign-change bracket of g by Illinois regula falsi until `done(a, b)` or
/// `max_iterations` evaluations of g.
///
/// ```text
/// c = (a g(b) − b g(a))/(g(b) − g(a))    (bisection if c is not strictly inside)
/// replace the end whose g has the sign of g(c); if the same end was kept twice in a row,
/// halve the g value stored at the other end (Illinois)
/// ```
/// An exact zero g(c) = 0 closes the bracket at c. Source: Dowell & Jarratt (1971).
///
/// # Examples
///
/// ```
/// use voidlab_kernels::solvers::{illinois, Bracket};
///
/// // x³ − 2 on [0, 2]: the root is 2^(1/3)
/// let bracket = Bracket { a: 0.0, ga: -2.0, b: 2.0, gb: 6.0 };
/// let r = illinois(|x| x * x * x - 2.0, bracket, |a, b| b - a <= 1e-14, 100);
/// let root = 2f64.cbrt();
/// assert!(r.a <= root && root <= r.b && r.b - r.a <= 1e-14);
/// ```
pub fn illinois(
    mut g: impl FnMut(f64) -> f64,
    bracket: Bracket,
    done: impl Fn(f64, f64) -> bool,
    max_iterations: usize,
) -> Bracket {
    let search = illinois_keeping(
        |x| Ok::<_, Infallible>(Some((g(x), ()))),
        bracket,
        |r| done(r.a, r.b),
        max_iterations,
        |_, _| ControlFlow::Continue(()),
    );
    match search {
        Ok(s) => s.bracket,
        Err(never) => match never {},
    }
}

/// [`illinois`] for callers that keep a state with each evaluation, may fail to evaluate g,
/// or stop on the evaluated point itself.
///
/// Before each evaluation `done(bracket)` may end the search. `g(x)` returns g and the
/// caller's state at x, `Ok(None)` if g cannot be evaluated there, or an error that ends the
/// search. A point where g cannot be evaluated is taken to lie beyond the root: the bracket
/// keeps its lower half `[a, (a + b)/2]` (with the g(b) it had). Every evaluated sample is
/// handed to `keep` together with the bracket before it: the caller keeps the state it wants
/// (for an onset, the one at the new end past the root, g ≤ 0) and may stop the search there
/// (`ControlFlow::Break`). The Illinois update then follows [`illinois`].
///
/// # Examples
///
/// ```
/// use std::ops::ControlFlow;
/// use voidlab_kernels::solvers::{illinois_keeping, Bracket, Sample};
///
/// // The first x past the root of 1 − x² (g ≤ 0), with its state x², kept along the way;
/// // beyond x = 1.5 the function cannot be evaluated.
/// let mut past: Option<Sample<f64>> = None;
/// let search = illinois_keeping(
///     |x| Ok::<_, ()>((x <= 1.5).then(|| (1.0 - x * x, x * x))),
///     Bracket { a: 0.0, ga: 1.0, b: 2.0, gb: -3.0 },
///     |r| r.b - r.a <= 1e-12,
///     200,
///     |s, _| {
///         if s.g <= 0.0 {
///             past = Some(s);
///         }
///         ControlFlow::Continue(())
///     },
/// )
/// .unwrap();
/// let past = past.unwrap();
/// assert!(search.bracket.b - search.bracket.a <= 1e-12);
/// assert_eq!(past.x, search.bracket.b);
/// assert!((past.state - 1.0).abs() <= 1e-11);
/// ```
pub fn illinois_keeping<S, E>(
    mut g: impl FnMut(f64) -> Result<Option<(f64, S)>, E>,
    bracket: Bracket,
    mut done: impl FnMut(&Bracket) -> bool,
    max_iterations: usize,
    mut keep: impl FnMut(Sample<S>, &Bracket) -> ControlFlow<()>,
) -> Result<Search, E> {
    let Bracket {
        mut a,
        mut ga,
        mut b,
        mut gb,
    } = bracket;
    let mut side = 0i8;
    let mut iterations = 0;
    let mut stopped = false;
    while iterations < max_iterations {
        if done(&Bracket { a, ga, b, gb }) {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        if !(c.is_finite() && c > a && c < b) {
            c = 0.5 * (a + b);
            if !(c > a && c < b) {
                break;
            }
        }
        iterations += 1;
        let Some((gc, state)) = g(c)? else {
            b = 0.5 * (a + b);
            continue;
        };
        let before = Bracket { a, ga, b, gb };
        if keep(Sample { x: c, g: gc, state }, &before).is_break() {
            stopped = true;
            break;
        }
        if gc == 0.0 {
            (a, ga, b, gb) = (c, gc, c, gc);
            break;
        }
        if (gc > 0.0) == (ga > 0.0) {
            (a, ga) = (c, gc);
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        } else {
            (b, gb) = (c, gc);
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        }
    }
    Ok(Search {
        bracket: Bracket { a, ga, b, gb },
        iterations,
        stopped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn illinois_works() {
        // x³ − 2 on [0, 2]: root 2^(1/3), in far fewer steps than bisection's 50
        let mut calls = 0;
        let r = illinois(
            |x| {
                calls += 1;
                x * x * x - 2.0
            },
            Bracket {
                a: 0.0,
                ga: -2.0,
                b: 2.0,
                gb: 6.0,
            },
            |a, b| b - a <= 1e-14,
            200,
        );
        let root = 2f64.cbrt();
        assert!(r.a <= root && root <= r.b, "{r:?}");
        assert!(r.b - r.a <= 1e-14);
        assert!(calls < 20, "{calls} evaluations");
        // a decreasing g is bracketed as well
        let r = illinois(
            |x| 1.0 - x,
            Bracket {
                a: 0.0,
                ga: 1.0,
                b: 3.0,
                gb: -2.0,
            },
            |a, b| b - a <= 1e-12,
            100,
        );
        assert_eq!((r.a, r.b), (1.0, 1.0));
    }

    #[test]
    fn illinois_handles_errors() {
        // a non-finite g degrades to bisection and still keeps the bracket
        let r = illinois(
            |x| if x < 0.5 { f64::NAN } else { x - 0.75 },
            Bracket {
                a: 0.0,
                ga: -1.0,
                b: 1.0,
                gb: 0.25,
            },
            |a, b| b - a <= 1e-9,
            200,
        );
        assert!(r.a <= 0.75 && 0.75 <= r.b, "{r:?}");
        // no iterations: the bracket comes back unchanged
        let b0 = Bracket {
            a: 0.0,
            ga: -1.0,
            b: 1.0,
            gb: 1.0,
        };
        assert_eq!(illinois(|x| x, b0, |_, _| false, 0), b0);
    }

    #[test]
    fn illinois_keeping_works() {
        // the state of the last sample past the root (g ≤ 0) is the one at the final b, and
        // `keep` may stop on a sample with the bracket before it
        let bracket = Bracket {
            a: 0.0,
            ga: 2.0,
            b: 2.0,
            gb: -2.0,
        };
        let mut past = None;
        let s = illinois_keeping(
            |x| Ok::<_, ()>(Some((2.0 - x * x, 10.0 * x))),
            bracket,
            |r| r.b - r.a <= 1e-13,
            200,
            |s, _| {
                if s.g <= 0.0 {
                    past = Some((s.x, s.state));
                }
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        let (x, state) = past.unwrap();
        assert_eq!(x, s.bracket.b);
        assert_eq!(state, 10.0 * x);
        assert!(!s.stopped && s.iterations < 40);
        let mut widths = Vec::new();
        let s = illinois_keeping(
            |x| Ok::<_, ()>(Some((2.0 - x * x, ()))),
            bracket,
            |_| false,
            200,
            |sample, before| {
                widths.push(before.b - before.a);
                if sample.g.abs() <= 1e-10 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
        .unwrap();
        assert!(s.stopped);
        assert_eq!(widths.len(), s.iterations);
        assert_eq!(widths[0], 2.0);
    }

    #[test]
    fn illinois_keeping_handles_errors() {
        // a point where g cannot be evaluated halves the bracket from above
        let s = illinois_keeping(
            |x| Ok::<_, ()>((x < 0.9).then_some((0.3 - x, ()))),
            Bracket {
                a: 0.0,
                ga: 0.3,
                b: 4.0,
                gb: -0.1,
            },
            |r| r.b - r.a <= 1e-12,
            200,
            |_, _| ControlFlow::Continue(()),
        )
        .unwrap();
        assert!(s.bracket.a <= 0.3 && 0.3 <= s.bracket.b, "{s:?}");
        // an error of g ends the search
        let e = illinois_keeping(
            |x| if x > 0.1 { Err(x) } else { Ok(Some((1.0, ()))) },
            Bracket {
                a: 0.0,
                ga: 1.0,
                b: 1.0,
                gb: -1.0,
            },
            |_| false,
            10,
            |_, _| ControlFlow::Continue(()),
        );
        assert_eq!(e, Err(0.5));
    }
}
