//! The scalar fallback of the full return: a secant, then an Illinois iteration on ε_M around
//! the robust reduced return at frozen (σ_y, ΔF) (theory A.5, R3).

use std::convert::Infallible;
use std::ops::ControlFlow;

use nalgebra::Vector3;

use super::reduced::solve_reduced;
use super::trial::{Return, Trial};
use crate::gtn::behaviour::Gtn;
use crate::gtn::hardening::HardeningLaw;
use crate::gtn::parameters::PorosityUpdate;
use crate::gtn::porosity::{CoalescenceLaw, NucleationLaw};
use crate::solvers::{self, Bracket};

/// What the scalar fallback on ε_M ([`picard`]) found.
pub(super) enum MatrixStrainRoot {
    /// A start (Δε_v, Δε_q, ε_M) for the full Newton iteration.
    Found(Vector3<f64>),
    /// g(ε_M) > 0 on all of [ε_M,n, ε_M,max]: the implicit step has no solution.
    NoneBelowSofteningBound,
    /// An inner reduced return failed, or the iteration did not settle.
    Failed,
}

/// Tolerance on g(ε_M) and on the bracket width at ε_M.
fn tolerance(em: f64) -> f64 {
    1e-13 * (1.0 + em.abs())
}

/// Fixed-point start for the full system: alternate the reduced 2×2 return at frozen
/// (σ_y, ΔF) with the updates of ε_M (R3) and of the nucleated fraction.
///
/// ```text
/// (Δε_v, Δε_q, f)_k = reduced(σ_y(ε_M,k), ΔF_k),   ε_M,k+1 = ε_M,n + W_k/((1 − f_k) σ_y(ε_M,k))
/// ΔF = F(ε_M) − F(ε_M,n) (exponential)  or  A(ε_M)(ε_M − ε_M,n) (backward Euler)
/// ```
/// The root of g(ε_M) = G(ε_M) − ε_M is sought by a secant iteration, and where that leaves
/// [ε_M,n, ε_M,max] by Illinois regula falsi on a bracket.
pub(super) fn picard<H, C, N>(
    model: &Gtn<H, C, N>,
    trial: &Trial,
    nucleating: bool,
    em_max: f64,
) -> MatrixStrainRoot
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    let p = &model.params;
    // G(ε_M): one reduced return at frozen (σ_y(ε_M), ΔF(ε_M)), then R3 for the new ε_M
    let map = |em: f64| -> Option<(f64, Vector3<f64>)> {
        let sy = model.hardening.flow_stress(p.yield_stress, em);
        let nucleated = match p.porosity_update {
            _ if !nucleating => 0.0,
            _ if model.nucleation.stress_controlled() => 0.0,
            PorosityUpdate::Exponential => {
                model.nucleation.primitive(em) - model.nucleation.primitive(trial.em)
            }
            PorosityUpdate::BackwardEuler => model.nucleation.rate(em) * (em - trial.em),
        };
        let Ok(Return::Plastic(mut pr)) = solve_reduced(model, trial, sy, nucleated, false) else {
            return None;
        };
        if nucleating && model.nucleation.stress_controlled() {
            // ΔF(Σ) at the reduced return's σ_m, by fixed-point iteration on ΔF
            let f_sigma_n = model.nucleation.stress_primitive(trial.sigma_max);
            let mut previous = 0.0;
            for _ in 0..50 {
                let sigma = sy + pr.sm;
                let nucleated = if sigma > trial.sigma_max {
                    model.nucleation.stress_primitive(sigma) - f_sigma_n
                } else {
                    0.0
                };
                if (nucleated - previous).abs() <= 1e-14 * (nucleated.abs() + trial.f) {
                    break;
                }
                previous = nucleated;
                let Ok(Return::Plastic(next)) = solve_reduced(model, trial, sy, nucleated, false)
                else {
                    return None;
                };
                pr = next;
            }
        }
        // not clamped to the softening bound: a clamped G(ε_M,max) = ε_M,max would be a false
        // root of g there (a 20,000-case property run found a step that Newton then could not
        // solve, `NotConverged` instead of `NoSolution`)
        let next = trial.em + (pr.sm * pr.dev + pr.q * pr.deq) / ((1.0 - pr.f) * sy);
        Some((next, Vector3::new(pr.dev, pr.deq, em)))
    };
    let Some((first, y_first)) = map(trial.em) else {
        return MatrixStrainRoot::Failed;
    };
    let g_first = first - trial.em;
    if g_first.abs() <= tolerance(trial.em) {
        return MatrixStrainRoot::Found(y_first);
    }
    if let Some(y) = secant(&map, trial.em, g_first, first, em_max) {
        return MatrixStrainRoot::Found(y);
    }
    regula_falsi(&map, trial.em, g_first, em_max)
}

/// Secant iteration on g(ε_M) = G(ε_M) − ε_M from ε_M,n and G(ε_M,n) (the plain fixed point
/// can contract slowly when nucleated voids feed compaction work back into ε_M); `None` when
/// it leaves [ε_M,n, ε_M,max] or an inner return fails.
fn secant(
    map: &impl Fn(f64) -> Option<(f64, Vector3<f64>)>,
    em_n: f64,
    g_first: f64,
    first: f64,
    em_max: f64,
) -> Option<Vector3<f64>> {
    let (mut x0, mut g0) = (em_n, g_first);
    let mut x1 = first;
    for _ in 0..30 {
        let (gx, y) = map(x1)?;
        let g1 = gx - x1;
        if g1.abs() <= tolerance(x1) {
            return Some(y);
        }
        let slope = (g1 - g0) / (x1 - x0);
        let x2 = x1 - g1 / slope;
        if !(slope.is_finite() && slope != 0.0 && x2.is_finite() && x2 >= em_n && x2 <= em_max) {
            return None;
        }
        (x0, g0, x1) = (x1, g1, x2);
    }
    None
}

/// Illinois regula falsi on the bracket [ε_M,n, ε_up]: g(ε_M,n) = W/((1−f)σ_y) ≥ 0 and g
/// falls below zero once σ_y Δε_M exceeds the plastic work (or the step cannot be solved).
fn regula_falsi(
    map: &impl Fn(f64) -> Option<(f64, Vector3<f64>)>,
    em_n: f64,
    g_first: f64,
    em_max: f64,
) -> MatrixStrainRoot {
    let g_at = |x: f64| -> (f64, Option<Vector3<f64>>) {
        match map(x) {
            Some((gx, y)) => (gx - x, Some(y)),
            None => (-1.0, None),
        }
    };
    let mut width = g_first.max(1e-12);
    let (mut b, mut gb);
    loop {
        b = (em_n + 2.0 * width).min(em_max);
        gb = g_at(b).0;
        if gb < 0.0 || b >= em_max {
            break;
        }
        width *= 4.0;
        if width > 1e6 {
            return MatrixStrainRoot::Failed;
        }
    }
    if gb >= 0.0 {
        // At the softening bound σ_y → 10⁻³ σ_0, so g > 0 there: a softening matrix has a root
        // only where g dips below zero in between (two roots, the smaller is the solution).
        match lowest_point(&g_at, em_n, em_max) {
            Some((x, gx)) if gx < 0.0 => (b, gb) = (x, gx),
            Some(_) => return MatrixStrainRoot::NoneBelowSofteningBound,
            None => return MatrixStrainRoot::Failed,
        }
    }
    // the start at the sample where g or the bracket is within the tolerance
    let mut found = None;
    let _ = solvers::illinois_keeping(
        |x| Ok::<_, Infallible>(Some(g_at(x))),
        Bracket {
            a: em_n,
            ga: g_first,
            b,
            gb,
        },
        |_| false,
        200,
        |s, before| {
            if s.g.abs() <= tolerance(s.x) || (before.b - before.a) <= tolerance(s.x) {
                found = Some(s.state);
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    );
    match found {
        Some(Some(y)) => MatrixStrainRoot::Found(y),
        _ => MatrixStrainRoot::Failed,
    }
}

/// Golden-section search for the lowest point of g on [a, b] (to 10⁻⁹ of the interval).
///
/// ```text
/// (1 − f) σ_y(ε_M) (ε_M − ε_M,n) = W  ⇔  g(ε_M) = 0;  with linear softening the left side is a
/// concave parabola in ε_M, so g has one interior minimum and two roots or none
/// ```
///
/// Returns the lowest point, stopping early at the first g < 0 (a bracket is all that is
/// needed), or `None` when an inner return fails.
fn lowest_point(
    g_at: &impl Fn(f64) -> (f64, Option<Vector3<f64>>),
    a: f64,
    b: f64,
) -> Option<(f64, f64)> {
    let g = |x: f64| -> Result<f64, ()> {
        let (gx, y) = g_at(x);
        y.map(|_| gx).ok_or(())
    };
    let width = b - a;
    let section = solvers::golden_section(
        g,
        a,
        b,
        |s| !(s.b - s.a > 1e-9 * width && s.fc >= 0.0 && s.fd >= 0.0),
        200,
    )
    .ok()?;
    Some(section.lowest())
}
