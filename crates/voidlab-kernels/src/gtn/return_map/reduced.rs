//! The reduced return (no hardening, no nucleation): the 2×2 system in (Δε_v, Δε_q) at a
//! fixed flow stress, and its safeguarded Newton iteration (theory A.5).

use nalgebra::{Matrix2, Vector2};

use super::closed_voids::closed_voids;
use super::dilute_voids::{dilute_voids, Dilute};
use super::multiplier_bracket::bracket_reduced;
use super::porosity_update::{explicit_porosity, log_step, volumetric_of_porosity};
use super::residuals::{yield_residuals, LINEAR_YIELD_RESIDUAL};
use super::trial::{Plastic, Return, Trial};
use super::{
    FAILED_FS_FRACTION, LOG_POROSITY_FRACTION, MAX_ITERATIONS, NEWTON, POROSITY_FLOOR_FRACTION,
    QUADRATIC_REGIME,
};
use crate::error::MaterialError;
use crate::gtn::behaviour::Gtn;
use crate::gtn::hardening::HardeningLaw;
use crate::gtn::parameters::PorosityUpdate;
use crate::gtn::porosity::{CoalescenceLaw, NucleationLaw};
use crate::solvers::{self, NewtonSystem, TrialPoint};

/// The 2×2 system in (Δε_v, Δε_q) at a fixed flow stress `sy` and a fixed nucleated
/// fraction `nucleated` (0 without nucleation): Newton from (0, 0); if that fails, a
/// bracketing solve on the plastic multiplier (see [`bracket_reduced`](super::multiplier_bracket::bracket_reduced)) followed by Newton.
pub(super) fn solve_reduced<H, C, N>(
    model: &Gtn<H, C, N>,
    trial: &Trial,
    sy: f64,
    nucleated: f64,
    want_sensitivity: bool,
) -> Result<Return, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    let mut sys = Reduced::new(model, trial, sy, nucleated);
    // the consistent tangent needs the Jacobian at the root itself
    sys.confirm_root = want_sensitivity;
    if let Some(closed) = closed_voids(&sys, false) {
        return Ok(closed);
    }
    let mut outcome = match dilute_voids(&sys) {
        Dilute::Solved(dilute) => return Ok(dilute),
        // no root near f_n: only the bracket reaches the relaxed branch
        Dilute::PastFold => Err(sys.eval(0.0, 0.0)),
        Dilute::No => {
            let root = sys.normal_root();
            if let Some(root) = &root {
                // on the surface and in the quadratic regime: no confirming 2×2 evaluation
                // (as in `newton`); the sensitivities come from the scalar equation
                let sensitivity = if want_sensitivity {
                    sys.normal_sensitivity(root)
                } else {
                    None
                };
                if sensitivity.is_some() || !want_sensitivity {
                    let p = &root.surface;
                    return Ok(sys.plastic(root.dev, p.deq, p.f, sensitivity));
                }
            }
            let (dev0, deq0) = root.map_or_else(|| sys.radial_start(), |r| (r.dev, r.surface.deq));
            let outcome = sys.newton(dev0, deq0);
            if outcome.is_err() && (dev0, deq0) != (0.0, 0.0) {
                sys.newton(0.0, 0.0)
            } else {
                outcome
            }
        }
    };
    if outcome.is_err() {
        match bracket_reduced(&sys) {
            Some((dev, deq)) => outcome = sys.newton(dev, deq),
            // no root below the f* cap: tension has opened the voids to failure
            None if trial.sm > 0.0 => return Ok(Return::Failed { em: trial.em }),
            // no root with f* > 0 in compression: the voids close within the step
            None => {
                return closed_voids(&sys, true).ok_or(MaterialError::NotConverged {
                    solver: "gtn return map (2x2 bracket)",
                    iterations: MAX_ITERATIONS,
                    residual: f64::NAN,
                })
            }
        }
    }
    let (dev, deq, e) = match outcome {
        Ok(v) => v,
        Err(e) => {
            if e.fs >= FAILED_FS_FRACTION * model.cap_effective {
                return Ok(Return::Failed { em: trial.em });
            }
            // compaction stalled against f ≥ 0: the porous solution needs f below rounding,
            // i.e. the voids close within the step
            if trial.sm < 0.0 && e.f <= 1e-3 * trial.f {
                if let Some(closed) = closed_voids(&sys, true) {
                    return Ok(closed);
                }
            }
            return Err(MaterialError::NotConverged {
                solver: "gtn return map (2x2)",
                iterations: MAX_ITERATIONS,
                residual: e.r.amax(),
            });
        }
    };
    let sensitivity = if want_sensitivity {
        let singular = MaterialError::NonFinite("gtn consistent tangent (singular 2x2 Jacobian)");
        let column = |c: usize| solve2(&e.j, &(-e.b.column(c).into_owned()));
        let (Some(s0), Some(s1)) = (column(0), column(1)) else {
            return Err(singular);
        };
        let s = Matrix2::from_columns(&[s0, s1]);
        Some([[s[(0, 0)], s[(0, 1)]], [s[(1, 0)], s[(1, 1)]]])
    } else {
        None
    };
    Ok(sys.plastic(dev, deq, e.f, sensitivity))
}

/// Residuals and Jacobian of the reduced system at one iterate.
// 128 bytes: LLVM copies values up to that size inline, larger ones through `memcpy`.
pub(super) struct ReducedEval {
    /// (R1, R2), R2 linear or logarithmic (see [`LINEAR_YIELD_RESIDUAL`]).
    pub(super) r: Vector2<f64>,
    /// Φ/(1 + q3 f*²).
    pub(super) phi_ratio: f64,
    /// Magnitude of the terms of R1 (R2's is 1).
    pub(super) m1: f64,
    pub(super) j: Matrix2<f64>,
    pub(super) b: Matrix2<f64>,
    pub(super) f: f64,
    pub(super) f_dev: f64,
    pub(super) fs: f64,
}

const _: () = assert!(std::mem::size_of::<ReducedEval>() <= 128);

impl ReducedEval {
    pub(super) fn converged(&self, tol: f64) -> bool {
        self.r[0].abs() <= tol * self.m1 && self.r[1].abs() <= tol
    }

    /// Whether R2 is Φ/(1 + q3 f*²) (else its logarithm, see [`LINEAR_YIELD_RESIDUAL`]).
    pub(super) fn linear(&self) -> bool {
        self.phi_ratio.abs() <= LINEAR_YIELD_RESIDUAL
    }

    /// |R| with R2 in the linear (`true`) or logarithmic form, so that the line search
    /// compares iterates in one form.
    pub(super) fn norm_as(&self, linear: bool) -> f64 {
        let r2 = if self.linear() == linear {
            self.r[1]
        } else if linear {
            self.phi_ratio
        } else {
            self.phi_ratio.ln_1p()
        };
        (self.r[0] * self.r[0] + r2 * r2).sqrt()
    }
}

/// The reduced 2×2 system of one step.
pub(super) struct Reduced<'a, C: CoalescenceLaw> {
    pub(super) coalescence: &'a C,
    pub(super) k: f64,
    pub(super) g: f64,
    pub(super) q: [f64; 3],
    pub(super) update: PorosityUpdate,
    pub(super) trial: Trial,
    pub(super) sy: f64,
    pub(super) nucleated: f64,
    pub(super) pinned: bool,
    pub(super) deq_max: f64,
    pub(super) dev_lo: f64,
    pub(super) dev_hi: f64,
    pub(super) cap_porosity: f64,
    /// Evaluate at the root even in the quadratic regime (see `newton`).
    pub(super) confirm_root: bool,
}

impl<'a, C: CoalescenceLaw> Reduced<'a, C> {
    pub(super) fn new<H, N>(
        model: &'a Gtn<H, C, N>,
        trial: &Trial,
        sy: f64,
        nucleated: f64,
    ) -> Self {
        let p = &model.params;
        let update = p.porosity_update;
        Self {
            coalescence: &model.coalescence,
            k: model.bulk,
            g: model.shear,
            q: [p.q1, p.q2, p.q3],
            update,
            trial: *trial,
            sy,
            nucleated,
            pinned: trial.q == 0.0,
            deq_max: trial.q / (3.0 * model.shear),
            dev_lo: (trial.sm / model.bulk).min(0.0),
            dev_hi: (trial.sm / model.bulk).max(0.0),
            cap_porosity: model.cap_porosity,
            confirm_root: false,
        }
    }

    /// Newton's start: the radial return onto the surface at the trial mean stress, then
    /// Δε_v from normality there (R1 = 0).
    ///
    /// ```text
    /// D = 1 + q3 f*² − 2 q1 f* cosh x_tr,   q = σ_y √D,   Δε_q = (q_tr − q)/(3G),
    /// Δε_v = (3/4) q2 Δε_q ŝ/p = (3/2) q1 q2 f* sinh x_tr σ_y Δε_q / q
    /// ```
    ///
    /// Exact for f* = 0 (von Mises); at low triaxiality R2 is then already of order Δε_v, which
    /// saves the first one or two Newton iterations from the trial state (0, 0). In
    /// compaction (x < 0), near the hydrostatic apex (D ≤ ¼) or far outside (x > 30) the start
    /// is the trial state.
    #[inline]
    pub(super) fn radial_start(&self) -> (f64, f64) {
        let [q1, q2, q3] = self.q;
        let x = 1.5 * q2 * self.trial.sm / self.sy;
        if self.pinned || !(0.0..=30.0).contains(&x) {
            return (0.0, 0.0);
        }
        let radial = |x: f64, f: f64| -> Option<(f64, f64)> {
            let (fs, _) = self.coalescence.effective(f.max(0.0));
            let e = x.exp();
            let (ch, sh) = (0.5 * (e + 1.0 / e), 0.5 * (e - 1.0 / e));
            let d = 1.0 + q3 * fs * fs - 2.0 * q1 * fs * ch;
            if d <= 0.25 {
                return None;
            }
            let q = self.sy * d.sqrt();
            let deq = ((self.trial.q - q) / (3.0 * self.g)).clamp(0.0, self.deq_max);
            let dev = 1.5 * q1 * q2 * fs * sh * self.sy * deq / q;
            Some((dev.clamp(self.dev_lo, self.dev_hi), deq))
        };
        let Some((dev, deq)) = radial(x, self.trial.f) else {
            return (0.0, 0.0);
        };
        // one fixed-point pass with σ_m and f at that Δε_v
        let (f, _) = explicit_porosity(self.update, self.trial.f, self.nucleated, dev);
        let x1 = 1.5 * q2 * (self.trial.sm - self.k * dev) / self.sy;
        radial(x1, f).unwrap_or((dev, deq))
    }

    /// The plastic return at a root (Δε_v, Δε_q) with porosity f; ε_M from R3.
    pub(super) fn plastic(
        &self,
        dev: f64,
        deq: f64,
        f: f64,
        sensitivity: Option<[[f64; 2]; 2]>,
    ) -> Return {
        let sm = self.trial.sm - self.k * dev;
        let q = (self.trial.q - 3.0 * self.g * deq).max(0.0);
        let (fs, kappa) = self.coalescence.effective(f.max(0.0));
        Return::Plastic(Plastic {
            dev,
            deq,
            em: self.trial.em + (sm * dev + q * deq) / ((1.0 - f) * self.sy),
            f,
            sm,
            q,
            sy: self.sy,
            fs,
            kappa,
            nucleating: false,
            stress_rate: 0.0,
            sensitivity,
        })
    }

    /// The Δε_v at which f* reaches its cap (growth beyond it fails the point).
    pub(super) fn dev_cap(&self) -> f64 {
        volumetric_of_porosity(self.update, self.trial.f, self.nucleated, self.cap_porosity)
    }

    #[inline]
    pub(super) fn eval(&self, dev: f64, deq: f64) -> ReducedEval {
        let porosity = explicit_porosity(self.update, self.trial.f, self.nucleated, dev);
        self.eval_with(dev, deq, porosity)
    }

    /// `porosity` is (f, df/dΔε_v) at `dev`: the line search has it already, and in the
    /// ln f iteration it carries f directly (no cancellation in
    /// f = f_n − (1 − f_n) expm1(−Δε_v) when the voids nearly close).
    #[inline]
    pub(super) fn eval_with(&self, dev: f64, deq: f64, porosity: (f64, f64)) -> ReducedEval {
        let [q1, q2, q3] = self.q;
        let (k, g) = (self.k, self.g);
        let (f, df) = porosity;
        let (fs, kappa) = self.coalescence.effective(f.max(0.0));
        let sm = self.trial.sm - k * dev;
        let q = (self.trial.q - 3.0 * g * deq).max(0.0);
        let y = yield_residuals(q1, q2, q3, dev, deq, sm, q, self.sy, fs);
        let dfs = kappa * df;
        let (r1, m1, row1, b1) = if self.pinned {
            (deq, deq.abs(), [0.0, 1.0], [0.0, 0.0])
        } else {
            (
                y.r1,
                y.m1,
                [
                    2.0 * y.terms.p - k * y.d1[0] + y.d1[3] * dfs,
                    -1.5 * q2 * y.terms.s_hat - 3.0 * g * y.d1[1],
                ],
                [y.d1[0], y.d1[1]],
            )
        };
        let linear = y.terms.phi_ratio.abs() <= LINEAR_YIELD_RESIDUAL;
        // d(Φ/(1 + q3 f*²)) = (1 + Φ/(1 + q3 f*²)) d(ln S − ln(1 + q3 f*²))
        let (r2, w) = if linear {
            (y.terms.phi_ratio, 1.0 + y.terms.phi_ratio)
        } else {
            (y.r2_log(), 1.0)
        };
        ReducedEval {
            r: Vector2::new(r1, r2),
            phi_ratio: y.terms.phi_ratio,
            m1,
            j: Matrix2::new(
                row1[0],
                row1[1],
                w * (-k * y.d2[0] + y.d2[3] * dfs),
                w * (-3.0 * g * y.d2[1]),
            ),
            b: Matrix2::new(b1[0], b1[1], w * y.d2[0], w * y.d2[1]),
            f,
            f_dev: df,
            fs,
        }
    }

    /// Safeguarded Newton from (dev, deq) (the shared [`solvers::newton`] on [`ReducedNewton`]);
    /// `Err` carries the last iterate when it fails.
    // The iterate is returned by value on purpose: boxing it would allocate in the hot loop.
    #[allow(clippy::result_large_err)]
    #[inline]
    pub(super) fn newton(
        &self,
        dev0: f64,
        deq0: f64,
    ) -> Result<(f64, f64, ReducedEval), ReducedEval> {
        let mut system = ReducedNewton {
            sys: self,
            last_step: None,
        };
        match solvers::newton(&mut system, Vector2::new(dev0, deq0), &NEWTON) {
            Ok(root) => Ok((root.x[0], root.x[1], root.evaluation)),
            Err(failure) => Err(failure.evaluation),
        }
    }
}

/// One Newton iteration of the reduced system: the system, and the relative size of the
/// last full Newton step (`None` before the first), which estimates the convergence constant.
pub(super) struct ReducedNewton<'s, 'a, C: CoalescenceLaw> {
    sys: &'s Reduced<'a, C>,
    last_step: Option<f64>,
}

/// The Newton correction of the reduced system at one iterate.
pub(super) struct ReducedDirection {
    /// (Δ ln f or Δ(Δε_v), Δ(Δε_q)).
    step: Vector2<f64>,
    /// Whether the first unknown is ln f (strong compaction, see [`LOG_POROSITY_FRACTION`]).
    log_f: bool,
    /// Relative size of the step (∞ when the root is always confirmed).
    step_rel: f64,
    /// Whether an unclamped full step may be taken without its confirming evaluation.
    quadratic: bool,
}

impl<C: CoalescenceLaw> NewtonSystem<2> for ReducedNewton<'_, '_, C> {
    type Evaluation = ReducedEval;
    type Direction = ReducedDirection;

    #[inline]
    fn evaluate(&mut self, x: &Vector2<f64>) -> ReducedEval {
        self.sys.eval(x[0], x[1])
    }

    #[inline]
    fn converged(&self, e: &ReducedEval, tolerance: f64) -> bool {
        e.converged(tolerance)
    }

    #[inline]
    fn merit(&self, e: &ReducedEval) -> f64 {
        e.r.norm()
    }

    /// |R| with R2 in the current iterate's form, so that the line search compares iterates
    /// in one form.
    #[inline]
    fn trial_merit(&self, trial: &ReducedEval, current: &ReducedEval) -> f64 {
        trial.norm_as(current.linear())
    }

    #[inline]
    fn direction(&mut self, x: &Vector2<f64>, e: &ReducedEval) -> Option<ReducedDirection> {
        let sys = self.sys;
        let (dev, deq) = (x[0], x[1]);
        // with f > 0 iterate in (ln f, Δε_q): near closed voids R1, R2 are nearly linear
        // in ln f, while Δε_v(f) suffers cancellation
        let log_f = e.f > 0.0 && e.f_dev > 0.0 && e.f < LOG_POROSITY_FRACTION * sys.trial.f;
        let t = if log_f { e.f / e.f_dev } else { 1.0 };
        let jt = Matrix2::new(e.j[(0, 0)] * t, e.j[(0, 1)], e.j[(1, 0)] * t, e.j[(1, 1)]);
        let step = solve2(&jt, &(-e.r))?;
        // In the quadratic regime an unclamped full Newton step leaves an error of order
        // |R|² ≤ 1e-14 of the residual magnitudes, below TOLERANCE, so it is accepted
        // without the confirming evaluation (one of the ~5 of a plastic step). Not when
        // the consistent tangent is wanted: the Jacobian of the last evaluated iterate
        // differs from the root's by O(|step|) ≲ 1e-7, which a Richardson check of the
        // tangent and an onset location at 1e-9 of a step do see.
        //
        // |R|² is the error only up to the convergence constant C of e_{k+1} = C e_k², and
        // near failure C reaches 1e3 (an unconfirmed Δε_q 2.5e-11 off, whose variation was
        // 6e-6 of a 400×-softened tangent). C is measured from the last two steps instead,
        // C ≈ |s_k|/|s_{k−1}|², and the step is taken unconfirmed only if C |s_k|² ≤ 1e-15.
        // (a return with the tangent always confirms, so it skips the estimate)
        let step_rel = if sys.confirm_root {
            f64::INFINITY
        } else {
            (step[0].abs() / dev.abs().max(1e-300)).max(step[1].abs() / deq.abs().max(1e-300))
        };
        let quadratic = !sys.confirm_root
            && e.converged(QUADRATIC_REGIME)
            && self
                .last_step
                .is_some_and(|s| step_rel.powi(3) / (s * s) <= 1e-15);
        Some(ReducedDirection {
            step,
            log_f,
            step_rel,
            quadratic,
        })
    }

    /// A Newton correction below 1e-14 relative (1e-20 absolute strain) cannot improve the
    /// iterate any further.
    #[inline]
    fn negligible(&self, x: &Vector2<f64>, d: &ReducedDirection) -> bool {
        let (dev, deq) = (x[0], x[1]);
        let floor0 = if d.log_f {
            1e-14
        } else {
            1e-14 * dev.abs() + 1e-20
        };
        d.step[0].abs() <= floor0 && d.step[1].abs() <= 1e-14 * deq.abs() + 1e-20
    }

    #[inline]
    fn trial(
        &mut self,
        x: &Vector2<f64>,
        e: &ReducedEval,
        d: &ReducedDirection,
        alpha: f64,
    ) -> TrialPoint<2, ReducedEval> {
        let sys = self.sys;
        let (dev, deq) = (x[0], x[1]);
        let (step, log_f, f_old) = (d.step, d.log_f, e.f);
        let qn = if sys.pinned {
            0.0
        } else {
            (deq + alpha * step[1]).clamp(0.0, sys.deq_max)
        };
        // (f, df/dΔε_v) at the new Δε_v when it is known exactly, else None
        let mut known = None;
        let mut dn = if log_f {
            // f ≤ cap here, so Δε_v ≤ its cap too (f grows with Δε_v)
            let f_new = log_step(f_old, alpha * step[0]).min(sys.cap_porosity);
            let dn = volumetric_of_porosity(sys.update, sys.trial.f, sys.nucleated, f_new);
            let (_, df) = explicit_porosity(sys.update, sys.trial.f, sys.nucleated, dn);
            known = Some((f_new, df));
            dn
        } else {
            let dn = dev + alpha * step[0];
            let porosity = explicit_porosity(sys.update, sys.trial.f, sys.nucleated, dn);
            if porosity.0 < POROSITY_FLOOR_FRACTION * f_old {
                // f ≥ 0 approached geometrically
                volumetric_of_porosity(
                    sys.update,
                    sys.trial.f,
                    sys.nucleated,
                    POROSITY_FLOOR_FRACTION * f_old,
                )
            } else if porosity.0 > sys.cap_porosity {
                // f* ≤ cap
                sys.dev_cap()
            } else {
                known = Some(porosity);
                dn
            }
        };
        // normality: Δε_v has the sign of σ_m,n+1 (that of σ_m,tr)
        let clamped = dn.clamp(sys.dev_lo, sys.dev_hi);
        if clamped != dn {
            dn = clamped;
            known = None;
        }
        // clamped back onto the iterate: shorter steps would land there as well
        if dn == dev && qn == deq {
            return TrialPoint::Stuck;
        }
        if alpha == 1.0 && d.quadratic && !log_f && (sys.pinned || qn == deq + step[1]) {
            if let Some((f, f_dev)) = known {
                let (fs, _) = sys.coalescence.effective(f.max(0.0));
                return TrialPoint::Root(Vector2::new(dn, qn), ReducedEval { f, f_dev, fs, ..*e });
            }
        }
        let porosity =
            known.unwrap_or_else(|| explicit_porosity(sys.update, sys.trial.f, sys.nucleated, dn));
        TrialPoint::Evaluated(Vector2::new(dn, qn), sys.eval_with(dn, qn, porosity))
    }

    #[inline]
    fn accepted(&mut self, d: &ReducedDirection, alpha: f64) {
        self.last_step = (alpha == 1.0).then_some(d.step_rel);
    }
}

/// Solves the 2×2 system `a x = b` by Cramer's rule (None when singular or non-finite).
#[inline]
pub(super) fn solve2(a: &Matrix2<f64>, b: &Vector2<f64>) -> Option<Vector2<f64>> {
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    let x = Vector2::new(
        (b[0] * a[(1, 1)] - a[(0, 1)] * b[1]) / det,
        (a[(0, 0)] * b[1] - a[(1, 0)] * b[0]) / det,
    );
    (det != 0.0 && x.iter().all(|v| v.is_finite())).then_some(x)
}
