//! Safeguarded Newton iteration for small fixed-size nonlinear systems.
//!
//! Dennis & Schnabel, *Numerical Methods for Unconstrained Optimization and Nonlinear
//! Equations* (Prentice-Hall, 1983), §6.3: the Newton step of the linearised system, taken in
//! full when it decreases a merit function enough (Armijo's condition) and halved until it
//! does; an iteration that cannot move further but sits within a looser tolerance has reached
//! its rounding floor and is accepted as converged.

use nalgebra::{Const, DimMin, SMatrix, SVector};

/// Fraction of the predicted decrease of the merit function that a step must achieve
/// (Armijo's constant, Dennis & Schnabel's α = 10⁻⁴).
pub const SUFFICIENT_DECREASE: f64 = 1e-4;

/// Tolerances and limits of [`newton`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Convergence tolerance handed to [`NewtonSystem::converged`].
    pub tolerance: f64,
    /// The looser tolerance accepted when the iteration stalls at its rounding floor.
    pub stall_tolerance: f64,
    /// Newton iterations at most.
    pub max_iterations: usize,
    /// Step halvings per iteration at most.
    pub max_backtracks: usize,
}

/// A point of the line search, as built and evaluated by [`NewtonSystem::trial`].
#[derive(Debug, Clone, PartialEq)]
pub enum TrialPoint<const N: usize, E> {
    /// The bounded point and its evaluation: the solver applies the descent test.
    Evaluated(SVector<f64, N>, E),
    /// The system knows this point to be the root to rounding (a full step in the quadratic
    /// regime): the iteration ends here without evaluating it.
    Root(SVector<f64, N>, E),
    /// The bounds map the step back onto the current iterate: shorter steps would land there
    /// too, so the line search ends.
    Stuck,
}

/// A system `R(x) = 0` of N unknowns for [`newton`]: the model supplies the residuals, the
/// Newton direction in its own variables and the bounds of its unknowns; the solver supplies
/// the iteration, the backtracking line search, stall detection and the iteration limits.
pub trait NewtonSystem<const N: usize> {
    /// The residuals, the Jacobian and whatever else one evaluation yields.
    type Evaluation;
    /// The Newton correction at an iterate, with what the line search needs of its frame.
    type Direction;

    /// Evaluates the system at `x` (the start).
    fn evaluate(&mut self, x: &SVector<f64, N>) -> Self::Evaluation;

    /// Whether an evaluation satisfies `tolerance`.
    fn converged(&self, evaluation: &Self::Evaluation, tolerance: f64) -> bool;

    /// The merit function of the line search at an evaluation (a norm of the residuals).
    fn merit(&self, evaluation: &Self::Evaluation) -> f64;

    /// The merit of a trial point, compared with [`Self::merit`] of the current iterate.
    /// Default: [`Self::merit`] of the trial.
    fn trial_merit(&self, trial: &Self::Evaluation, _current: &Self::Evaluation) -> f64 {
        self.merit(trial)
    }

    /// The Newton direction at `x`; `None` if the linearised system is singular.
    fn direction(
        &mut self,
        x: &SVector<f64, N>,
        evaluation: &Self::Evaluation,
    ) -> Option<Self::Direction>;

    /// Whether the correction is below the rounding floor of `x` (no step can improve it).
    fn negligible(&self, x: &SVector<f64, N>, direction: &Self::Direction) -> bool;

    /// The point `alpha` of the way along the direction, kept within the bounds of the
    /// unknowns, and its evaluation.
    fn trial(
        &mut self,
        x: &SVector<f64, N>,
        evaluation: &Self::Evaluation,
        direction: &Self::Direction,
        alpha: f64,
    ) -> TrialPoint<N, Self::Evaluation>;

    /// Told when a step of length `alpha` along `direction` is accepted. Default: nothing.
    fn accepted(&mut self, _direction: &Self::Direction, _alpha: f64) {}
}

/// Why [`newton`] stopped short of its tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NewtonStall {
    /// The linearised system was singular.
    SingularJacobian,
    /// No step length passed the descent test.
    NoDescent,
    /// The iteration limit was reached.
    IterationLimit,
}

/// A converged iterate.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonRoot<const N: usize, E> {
    /// The root.
    pub x: SVector<f64, N>,
    /// Its evaluation.
    pub evaluation: E,
    /// Newton iterations spent.
    pub iterations: usize,
}

/// The last iterate of a Newton iteration that did not converge.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonFailure<const N: usize, E> {
    /// The last accepted iterate.
    pub x: SVector<f64, N>,
    /// Its evaluation.
    pub evaluation: E,
    /// Newton iterations spent.
    pub iterations: usize,
    /// Why the iteration stopped.
    pub stall: NewtonStall,
}

/// Safeguarded Newton iteration on `system` from `x0`.
///
/// ```text
/// J(x_k) Δ = −R(x_k)                        (the system's direction, in its own variables)
/// x_{k+1} = P(x_k + α Δ),  α = 1, ½, ¼, …    (P: the system's bounds)
/// accepted if  m(x_{k+1}) ≤ (1 − 10⁻⁴ α) m(x_k)  or  x_{k+1} converged      (Armijo)
/// converged:   R within `tolerance`, or Δ below rounding and R within `stall_tolerance`
/// ```
/// An iteration that ends otherwise (singular J, no descent, iteration limit) is still
/// accepted if its last iterate is within `stall_tolerance`. Source: Dennis & Schnabel
/// (1983), §6.3 (backtracking line search).
///
/// # Examples
///
/// ```
/// use nalgebra::{Matrix2, Vector2};
/// use voidlab_kernels::solvers::{newton, NewtonSettings, SmoothSystem};
///
/// // x² + y² = 4, x y = 1 from (2, 0.5): the root has x² = 2 + √3
/// let mut system = SmoothSystem(|v: &Vector2<f64>| {
///     let (x, y) = (v[0], v[1]);
///     (
///         Vector2::new(x * x + y * y - 4.0, x * y - 1.0),
///         Matrix2::new(2.0 * x, 2.0 * y, y, x),
///     )
/// });
/// let settings = NewtonSettings {
///     tolerance: 1e-14,
///     stall_tolerance: 1e-10,
///     max_iterations: 50,
///     max_backtracks: 30,
/// };
/// let root = newton(&mut system, Vector2::new(2.0, 0.5), &settings).unwrap();
/// let (x, y) = (root.x[0], root.x[1]);
/// assert!((x * x - (2.0 + 3f64.sqrt())).abs() <= 1e-13);
/// assert!((x * y - 1.0).abs() <= 1e-14);
/// ```
pub fn newton<const N: usize, S: NewtonSystem<N>>(
    system: &mut S,
    x0: SVector<f64, N>,
    settings: &NewtonSettings,
) -> Result<NewtonRoot<N, S::Evaluation>, NewtonFailure<N, S::Evaluation>> {
    let mut x = x0;
    let mut e = system.evaluate(&x);
    let mut iterations = 0;
    let mut ok = system.converged(&e, settings.tolerance);
    let mut stall = NewtonStall::IterationLimit;
    while !ok && iterations < settings.max_iterations {
        iterations += 1;
        let Some(d) = system.direction(&x, &e) else {
            stall = NewtonStall::SingularJacobian;
            break;
        };
        if system.negligible(&x, &d) && system.converged(&e, settings.stall_tolerance) {
            ok = true;
            break;
        }
        let merit = system.merit(&e);
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..settings.max_backtracks {
            match system.trial(&x, &e, &d, alpha) {
                TrialPoint::Stuck => break,
                TrialPoint::Root(root, evaluation) => {
                    return Ok(NewtonRoot {
                        x: root,
                        evaluation,
                        iterations,
                    })
                }
                TrialPoint::Evaluated(xn, en) => {
                    if system.trial_merit(&en, &e) <= (1.0 - SUFFICIENT_DECREASE * alpha) * merit
                        || system.converged(&en, settings.tolerance)
                    {
                        system.accepted(&d, alpha);
                        x = xn;
                        e = en;
                        accepted = true;
                        break;
                    }
                }
            }
            alpha *= 0.5;
        }
        if !accepted {
            stall = NewtonStall::NoDescent;
            break;
        }
        ok = system.converged(&e, settings.tolerance);
    }
    if ok || system.converged(&e, settings.stall_tolerance) {
        Ok(NewtonRoot {
            x,
            evaluation: e,
            iterations,
        })
    } else {
        Err(NewtonFailure {
            x,
            evaluation: e,
            iterations,
            stall,
        })
    }
}

/// An unbounded smooth system given by a function `x ↦ (R(x), J(x))`, for [`newton`].
///
/// ```text
/// Δ = −J⁻¹ R (LU),   merit |R|₂,   converged |R|∞ ≤ tolerance,   no bounds
/// ```
#[derive(Debug, Clone, Copy)]
pub struct SmoothSystem<F>(pub F);

impl<const N: usize, F> NewtonSystem<N> for SmoothSystem<F>
where
    F: FnMut(&SVector<f64, N>) -> (SVector<f64, N>, SMatrix<f64, N, N>),
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    type Evaluation = (SVector<f64, N>, SMatrix<f64, N, N>);
    type Direction = SVector<f64, N>;

    fn evaluate(&mut self, x: &SVector<f64, N>) -> Self::Evaluation {
        (self.0)(x)
    }

    fn converged(&self, (r, _): &Self::Evaluation, tolerance: f64) -> bool {
        r.amax() <= tolerance
    }

    fn merit(&self, (r, _): &Self::Evaluation) -> f64 {
        r.norm()
    }

    fn direction(
        &mut self,
        _x: &SVector<f64, N>,
        (r, j): &Self::Evaluation,
    ) -> Option<Self::Direction> {
        j.lu().solve(&(-r))
    }

    fn negligible(&self, x: &SVector<f64, N>, step: &Self::Direction) -> bool {
        step.iter()
            .zip(x.iter())
            .all(|(s, x)| s.abs() <= 4.0 * f64::EPSILON * x.abs())
    }

    fn trial(
        &mut self,
        x: &SVector<f64, N>,
        _evaluation: &Self::Evaluation,
        step: &Self::Direction,
        alpha: f64,
    ) -> TrialPoint<N, Self::Evaluation> {
        let xn = x + alpha * step;
        let en = (self.0)(&xn);
        TrialPoint::Evaluated(xn, en)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1, Vector1, Vector3};

    fn settings() -> NewtonSettings {
        NewtonSettings {
            tolerance: 1e-14,
            stall_tolerance: 1e-10,
            max_iterations: 60,
            max_backtracks: 40,
        }
    }

    #[test]
    fn newton_works() {
        // a 3×3 linear system is solved in one step
        let a = nalgebra::Matrix3::new(4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0);
        let b = Vector3::new(1.0, 2.0, 3.0);
        let mut linear = SmoothSystem(|x: &Vector3<f64>| (a * x - b, a));
        let root = newton(&mut linear, Vector3::zeros(), &settings()).unwrap();
        assert!((a * root.x - b).amax() <= 1e-14);
        assert_eq!(root.iterations, 1);
        // atan x = 0 from x = 3: the full Newton step overshoots to −9.5, the line search
        // keeps the iteration descending
        let mut atan = SmoothSystem(|x: &Vector1<f64>| {
            (
                Vector1::new(x[0].atan()),
                Matrix1::new(1.0 / (1.0 + x[0] * x[0])),
            )
        });
        let root = newton(&mut atan, Vector1::new(3.0), &settings()).unwrap();
        assert!(root.x[0].abs() <= 1e-14, "{root:?}");
    }

    #[test]
    fn newton_handles_errors() {
        // x² + 1 = 0 has no root: no descent at its minimum x = 0 ends the iteration
        let mut none = SmoothSystem(|x: &Vector1<f64>| {
            (Vector1::new(x[0] * x[0] + 1.0), Matrix1::new(2.0 * x[0]))
        });
        let e = newton(&mut none, Vector1::new(1.0), &settings()).unwrap_err();
        assert!(matches!(
            e.stall,
            NewtonStall::NoDescent | NewtonStall::SingularJacobian
        ));
        assert!(e.evaluation.0[0] >= 1.0);
        // a singular Jacobian at the start
        let mut flat = SmoothSystem(|_: &Vector1<f64>| (Vector1::new(1.0), Matrix1::new(0.0)));
        let e = newton(&mut flat, Vector1::new(0.0), &settings()).unwrap_err();
        assert_eq!((e.stall, e.iterations), (NewtonStall::SingularJacobian, 1));
        // the iteration limit
        let limited = NewtonSettings {
            max_iterations: 1,
            ..settings()
        };
        let mut slow = SmoothSystem(|x: &Vector1<f64>| {
            (Vector1::new(x[0].exp() - 1.0), Matrix1::new(x[0].exp()))
        });
        let e = newton(&mut slow, Vector1::new(5.0), &limited).unwrap_err();
        assert_eq!((e.stall, e.iterations), (NewtonStall::IterationLimit, 1));
    }
}
