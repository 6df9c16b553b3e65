//! Bracketed scalar root finding shared by the kernels.
//!
//! The Illinois variant of regula falsi (Dowell & Jarratt, BIT 11, 1971): superlinear
//! (order ≈ 1.44) on a smooth g, and never leaves the bracket, so it keeps the guarantee of
//! bisection at a fraction of its evaluations.

/// A sign-change bracket `[a, b]` of g, with g(a) and g(b) of opposite signs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// Left end.
    pub a: f64,
    /// g(a).
    pub ga: f64,
    /// Right end.
    pub b: f64,
    /// g(b).
    pub gb: f64,
}

/// Shrinks a sign-change bracket by Illinois regula falsi until `done(a, b)` or
/// `max_iterations` evaluations of g.
///
/// ```text
/// c = (a g(b) − b g(a))/(g(b) − g(a))    (bisection if c is not strictly inside)
/// replace the end whose g has the sign of g(c); if the same end was kept twice in a row,
/// halve the g value stored at the other end (Illinois)
/// ```
/// An exact zero g(c) = 0 closes the bracket at c.
pub fn illinois(
    mut g: impl FnMut(f64) -> f64,
    mut bracket: Bracket,
    done: impl Fn(f64, f64) -> bool,
    max_iterations: usize,
) -> Bracket {
    let Bracket {
        mut a,
        mut ga,
        mut b,
        mut gb,
    } = bracket;
    let mut side = 0i8;
    for _ in 0..max_iterations {
        if done(a, b) {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        if !(c.is_finite() && c > a && c < b) {
            c = 0.5 * (a + b);
            if !(c > a && c < b) {
                break;
            }
        }
        let gc = g(c);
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
    bracket = Bracket { a, ga, b, gb };
    bracket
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
}
