//! The full return (hardening and/or nucleation): the 3×3 system in (Δε_v, Δε_q, ε_M) and the
//! fallbacks around its Newton iteration (theory A.5).

use nalgebra::{Matrix3, Matrix3x2, Vector3};

use super::closed_voids::closed_full;
use super::multiplier_bracket::bracket_reduced;
use super::picard::{picard, MatrixStrainRoot};
use super::porosity_update::{explicit_porosity, log_step, volumetric_of_porosity};
use super::reduced::{solve_reduced, Reduced};
use super::residuals::yield_residuals;
use super::trial::{Plastic, Return, Trial};
use super::{
    FAILED_FS_FRACTION, LOG_POROSITY_FRACTION, MAX_ITERATIONS, NEWTON, POROSITY_FLOOR_FRACTION,
};
use crate::error::MaterialError;
use crate::gtn::behaviour::Gtn;
use crate::gtn::hardening::{HardeningLaw, MIN_FLOW_STRESS_FRACTION};
use crate::gtn::parameters::PorosityUpdate;
use crate::gtn::porosity::{CoalescenceLaw, NucleationLaw};
use crate::solvers::{self, NewtonSystem, TrialPoint};

/// Residuals and Jacobian of the full system at one iterate.
pub(super) struct FullEval {
    r: Vector3<f64>,
    m: [f64; 3],
    j: Matrix3<f64>,
    b: Matrix3x2<f64>,
    f: f64,
    f_dev: f64,
    f_em: f64,
    fs: f64,
    kappa: f64,
    sy: f64,
}

/// The outcome of one Newton iteration of the full system: the root, or the last iterate.
// The iterate is returned by value on purpose: boxing it would allocate in the hot loop.
type Outcome = Result<(Vector3<f64>, FullEval), (Vector3<f64>, FullEval)>;

/// The full 3×3 system of one step.
struct Full<'a, H, C, N> {
    model: &'a Gtn<H, C, N>,
    trial: Trial,
    nucleating: bool,
    k: f64,
    g: f64,
    q: [f64; 3],
    update: PorosityUpdate,
    pinned: bool,
    deq_max: f64,
    /// Hardening modulus H.
    h: f64,
    /// The softening bound: σ_y(ε_M,max) = 10⁻³ σ_0 (∞ without softening).
    em_max: f64,
    /// F(ε_M,n), the nucleation primitive at the start.
    f_nucl_n: f64,
    /// Whether nucleation is stress-controlled (F_σ of the history maximum Σ*).
    stress_control: bool,
    /// F_σ(Σ*_n), the stress-controlled nucleation primitive at the start.
    f_sigma_n: f64,
    dev_lo: f64,
    dev_hi: f64,
}

/// The Newton correction of the full system at one iterate.
struct FullDirection {
    /// (Δ ln f or Δ(Δε_v), Δ(Δε_q), Δε_M).
    step: Vector3<f64>,
    /// Whether the first unknown is ln f (strong compaction, see [`LOG_POROSITY_FRACTION`]).
    log_f: bool,
}

/// The general system (hardening and/or nucleation). With f explicit in (Δε_v, ε_M) through
/// R4 — exponential `f = f_n − (1−f_n) expm1(−Δε_v) + F(ε_M) − F(ε_M,n)`, backward Euler
/// `f = (f_n + Δε_v + A(ε_M) Δε_M)/(1 + Δε_v)` — it is 3×3 in (Δε_v, Δε_q, ε_M); the Jacobian
/// is theory A.5's with the f column folded in by the chain rule.
///
/// The steps: the reduced return at σ_y(ε_M,n) predicts, Newton corrects; the growth branch of
/// nucleating voids, the smaller root of a softening R3 and the scalar fallback on ε_M
/// ([`picard`]) take over where Newton stops at the wrong point; a stalled compaction may be
/// the closed-void state.
pub(super) fn solve_full<H, C, N>(
    model: &Gtn<H, C, N>,
    trial: &Trial,
    nucleating: bool,
    want_sensitivity: bool,
) -> Result<Return, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    let full = Full::new(model, trial, nucleating);
    let sy_n = model
        .hardening
        .flow_stress(model.params.yield_stress, trial.em);
    let (y0, predictor_failed) = full.predictor(sy_n);
    let mut outcome = full.newton(y0);
    // In tension with f > 0 and Δε_q > 0 a root has Δε_v = (3/2) q2 Δε_q ŝ/(2p) > 0 strictly, so
    // an accepted iterate at Δε_v = 0 passed the tolerance only (R1's floor is 1e-16 Δε_q).
    let clamped_at_zero = |o: &Outcome| match o {
        Ok((y, e)) => y[0] <= 0.0 && y[1] > 0.0 && e.f > 0.0,
        Err(_) => true,
    };
    if nucleating && clamped_at_zero(&outcome) {
        outcome = full.growth_branch(&y0, outcome);
    }
    outcome = full.smaller_root(sy_n, outcome)?;
    let mut no_root = false;
    if outcome.is_err() {
        // Fallback: secant iteration on ε_M around the robust reduced solve, then Newton.
        match picard(model, trial, nucleating, full.em_max) {
            MatrixStrainRoot::Found(y1) => outcome = full.newton(y1),
            MatrixStrainRoot::NoneBelowSofteningBound => no_root = true,
            MatrixStrainRoot::Failed => {}
        }
    }
    match outcome {
        Ok((y, e)) => full.plastic(&y, &e, want_sensitivity),
        Err((y, e)) => full.stalled(&y, &e, predictor_failed, no_root, want_sensitivity),
    }
}

impl<'a, H, C, N> Full<'a, H, C, N>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    fn new(model: &'a Gtn<H, C, N>, trial: &Trial, nucleating: bool) -> Self {
        let p = &model.params;
        let (k, g) = (model.bulk, model.shear);
        let h = model.hardening.modulus();
        Self {
            model,
            trial: *trial,
            nucleating,
            k,
            g,
            q: [p.q1, p.q2, p.q3],
            update: p.porosity_update,
            pinned: trial.q == 0.0,
            deq_max: trial.q / (3.0 * g),
            h,
            em_max: if h < 0.0 {
                (MIN_FLOW_STRESS_FRACTION - 1.0) * p.yield_stress / h
            } else {
                f64::INFINITY
            },
            f_nucl_n: model.nucleation.primitive(trial.em),
            stress_control: model.nucleation.stress_controlled(),
            f_sigma_n: model.nucleation.stress_primitive(trial.sigma_max),
            dev_lo: (trial.sm / k).min(0.0),
            dev_hi: (trial.sm / k).max(0.0),
        }
    }

    /// Nucleated fraction ΔF(Δε_v, ε_M) of the chosen update, with dΔF/dΔε_v and dΔF/dε_M.
    ///
    /// ```text
    /// strain control:  F(ε_M) − F(ε_M,n)  (exponential)  or  A(ε_M)(ε_M − ε_M,n)  (BE)
    /// stress control:  F_σ(Σ) − F_σ(Σ*) if Σ = σ_y(ε_M) + σ_m,tr − K Δε_v > Σ*, else 0
    ///                  (exact in both updates: F_σ is a function of the maximum)
    /// ```
    fn nucleated(&self, dev: f64, em: f64) -> (f64, f64, f64) {
        if !self.nucleating {
            return (0.0, 0.0, 0.0);
        }
        let nucleation = &self.model.nucleation;
        if self.stress_control {
            let sigma = self
                .model
                .hardening
                .flow_stress(self.model.params.yield_stress, em)
                + self.trial.sm
                - self.k * dev;
            if sigma <= self.trial.sigma_max {
                return (0.0, 0.0, 0.0);
            }
            let b = nucleation.stress_rate(sigma);
            return (
                nucleation.stress_primitive(sigma) - self.f_sigma_n,
                -self.k * b,
                self.h * b,
            );
        }
        match self.update {
            PorosityUpdate::Exponential => (
                nucleation.primitive(em) - self.f_nucl_n,
                0.0,
                nucleation.rate(em),
            ),
            PorosityUpdate::BackwardEuler => {
                let a = nucleation.rate(em);
                let dem = em - self.trial.em;
                (a * dem, 0.0, a + nucleation.rate_derivative(em) * dem)
            }
        }
    }

    /// The residuals and Jacobian at `y`. `f_given` carries f directly when the iteration runs
    /// in ln f, avoiding the cancellation of f = f_n − (1 − f_n) expm1(−Δε_v) + ΔF when the
    /// voids nearly close.
    fn eval_with(&self, y: &Vector3<f64>, f_given: Option<f64>) -> FullEval {
        let (model, trial) = (self.model, &self.trial);
        let (k, g, h) = (self.k, self.g, self.h);
        let [q1, q2, q3] = self.q;
        let (dev, deq, em) = (y[0], y[1], y[2]);
        let sy = model.hardening.flow_stress(model.params.yield_stress, em);
        let (nuc, dnuc_dev, dnuc_em) = self.nucleated(dev, em);
        let (f_explicit, f_dev_growth) = explicit_porosity(self.update, trial.f, nuc, dev);
        let f = f_given.unwrap_or(f_explicit);
        // ∂f/∂ΔF of the update: 1 (exponential) or 1/(1 + Δε_v) (backward Euler)
        let f_nuc = match self.update {
            PorosityUpdate::Exponential => 1.0,
            PorosityUpdate::BackwardEuler => 1.0 / (1.0 + dev),
        };
        let f_dev = f_dev_growth + f_nuc * dnuc_dev;
        let f_em = f_nuc * dnuc_em;
        // ∂f/∂σ_m,tr at fixed (Δε_v, ε_M): stress-controlled nucleation only
        // (dΔF/dσ_m,tr = −(dΔF/dΔε_v)/K)
        let f_smtr = -f_nuc * dnuc_dev / k;
        let (fs, kappa) = model.coalescence.effective(f.max(0.0));
        let (kd, ke, ks) = if f > 0.0 {
            (kappa * f_dev, kappa * f_em, kappa * f_smtr)
        } else {
            (0.0, 0.0, 0.0)
        };
        let sm = trial.sm - k * dev;
        let q = (trial.q - 3.0 * g * deq).max(0.0);
        let yr = yield_residuals(q1, q2, q3, dev, deq, sm, q, sy, fs);
        let dem = em - trial.em;
        let work = sm * dev + q * deq;
        let r3 = (1.0 - f) * dem - work / sy;
        // ε_M − ε_M,n is rounded relative to ε_M itself: include it in the magnitude
        let m3 = (1.0 - f) * (em.abs() + trial.em.abs()) + work.abs() / sy;
        let (r1, m1, row1, b1) = if self.pinned {
            (deq, deq.abs(), [0.0, 1.0, 0.0], [0.0, 0.0])
        } else {
            (
                yr.r1,
                yr.m1,
                [
                    2.0 * yr.terms.p - k * yr.d1[0] + yr.d1[3] * kd,
                    -1.5 * q2 * yr.terms.s_hat - 3.0 * g * yr.d1[1],
                    yr.d1[2] * h + yr.d1[3] * ke,
                ],
                [yr.d1[0] + yr.d1[3] * ks, yr.d1[1]],
            )
        };
        #[rustfmt::skip]
        let j = Matrix3::new(
            row1[0], row1[1], row1[2],
            -k * yr.d2[0] + yr.d2[3] * kd, -3.0 * g * yr.d2[1], yr.d2[2] * h + yr.d2[3] * ke,
            -(sm - k * dev) / sy - f_dev * dem, -(q - 3.0 * g * deq) / sy,
            (1.0 - f) + work * h / (sy * sy) - f_em * dem,
        );
        #[rustfmt::skip]
        let b = Matrix3x2::new(
            b1[0], b1[1],
            yr.d2[0] + yr.d2[3] * ks, yr.d2[1],
            -dev / sy - f_smtr * dem, -deq / sy,
        );
        FullEval {
            r: Vector3::new(r1, yr.r2_log(), r3),
            m: [m1, 1.0, m3],
            j,
            b,
            f,
            f_dev,
            f_em,
            fs,
            kappa,
            sy,
        }
    }

    /// The shared safeguarded Newton iteration from `y0`.
    #[allow(clippy::result_large_err)] // see `Outcome`
    fn newton(&self, y0: Vector3<f64>) -> Outcome {
        match solvers::newton(&mut FullNewton(self), y0, &NEWTON) {
            Ok(root) => Ok((root.x, root.evaluation)),
            Err(failure) => Err((failure.x, failure.evaluation)),
        }
    }

    /// Predictor: the reduced 2×2 return at σ_y(ε_M,n) without nucleation, which is robust for
    /// any trial state; the full Newton then only corrects for hardening and nucleation. Also
    /// whether that return already fails the point: growth alone at the initial flow stress
    /// fails it, and nucleation (more voids) and softening (less strength) can only fail it
    /// sooner.
    fn predictor(&self, sy_n: f64) -> (Vector3<f64>, bool) {
        let trial = &self.trial;
        let mut y0 = Vector3::new(0.0, 0.0, trial.em);
        let predictor = solve_reduced(self.model, trial, sy_n, 0.0, false);
        let predictor_failed = matches!(predictor, Ok(Return::Failed { .. })) && self.h <= 0.0;
        if let Ok(Return::Plastic(pr)) = predictor {
            // (a closed-void predictor is only a start: hardening can keep the voids open)
            let em = (trial.em + (pr.sm * pr.dev + pr.q * pr.deq) / ((1.0 - pr.f) * sy_n))
                .min(self.em_max);
            y0 = Vector3::new(pr.dev, pr.deq, em);
        }
        (y0, predictor_failed)
    }

    /// Growth branch: with f_n ≈ 0 and a nucleated ΔF ≪ 1 at high triaxiality, the
    /// linearised growth Δε_v ∝ Δε_q sinh(x) f exceeds f itself, so the only admissible root
    /// is the one where the voids have grown until σ_m relaxed. The point Δε_v = 0, f = ΔF
    /// (the predictor `y0`) is a stationary point of the iteration clamped by normality, not a
    /// root. The bracket on the plastic multiplier finds the growth root directly; if it
    /// fails, the clamped iterate (within tolerance) is kept.
    #[allow(clippy::result_large_err)] // see `Outcome`
    fn growth_branch(&self, y0: &Vector3<f64>, outcome: Outcome) -> Outcome {
        let (model, trial) = (self.model, &self.trial);
        let (k, g) = (self.k, self.g);
        let em = y0[2];
        let sy = model.hardening.flow_stress(model.params.yield_stress, em);
        let sys = Reduced::new(model, trial, sy, self.nucleated(y0[0], em).0);
        if let Some((dev, deq, e)) =
            bracket_reduced(&sys).and_then(|(dev, deq)| sys.newton(dev, deq).ok())
        {
            let work = (trial.sm - k * dev) * dev + (trial.q - 3.0 * g * deq).max(0.0) * deq;
            let em = (trial.em + work / ((1.0 - e.f) * sy)).min(self.em_max);
            let growth = self.newton(Vector3::new(dev, deq, em));
            if growth.is_ok() || outcome.is_err() {
                return growth;
            }
        }
        outcome
    }

    /// With a softening matrix R3, (1 − f)(ε_M − ε_M,n) σ_y(ε_M) = W, has two roots, and the
    /// solution is the smaller one, which the step reaches continuously from ε_M,n. Newton may
    /// converge to the larger, on the falling side of the parabola, σ_y,n + 2H Δε_M < 0 (a
    /// 100,000-case property run found one: ε_M = 0.325 instead of 0.224, with a tangent 87 %
    /// off the differences of its neighbours). [`picard`] then brackets the smaller root.
    fn smaller_root(&self, sy_n: f64, outcome: Outcome) -> Result<Outcome, MaterialError> {
        let (h, em_n) = (self.h, self.trial.em);
        let past_top = |o: &Outcome| {
            h < 0.0 && matches!(o, Ok((y, _)) if sy_n + 2.0 * h * (y[2] - em_n) < 0.0)
        };
        if !past_top(&outcome) {
            return Ok(outcome);
        }
        match picard(self.model, &self.trial, self.nucleating, self.em_max) {
            MatrixStrainRoot::Found(y1) => {
                let smaller = self.newton(y1);
                if smaller.is_ok() && !past_top(&smaller) {
                    return Ok(smaller);
                }
            }
            MatrixStrainRoot::NoneBelowSofteningBound => {
                return Err(MaterialError::NoSolution {
                    solver: "gtn return map (3x3)",
                    reason: "the softening matrix cannot absorb the plastic work of this \
                             increment (R3 has no root below the top of its parabola)",
                });
            }
            MatrixStrainRoot::Failed => {}
        }
        Ok(outcome)
    }

    /// The verdict on an iteration that stalled at (y, e): the closed-void state in a
    /// compaction whose porous solution keeps negligible voids, a failed point at the f* cap
    /// or the softening bound, else a typed error.
    fn stalled(
        &self,
        y: &Vector3<f64>,
        e: &FullEval,
        predictor_failed: bool,
        no_root: bool,
        want_sensitivity: bool,
    ) -> Result<Return, MaterialError> {
        let (model, trial) = (self.model, &self.trial);
        let [q1, q2, _] = self.q;
        // compaction stalled: accept the closed-void state when the porosity a porous
        // solution would keep there is negligible (f ≈ (1 − (q/σ_y)²)/(2 q1 cosh x) < 1e-20)
        // or the iteration had already driven the voids practically shut
        if trial.sm < 0.0 {
            let dev = volumetric_of_porosity(self.update, trial.f, 0.0, 0.0);
            match closed_full(model, trial, dev, want_sensitivity)? {
                Return::Failed { em } if em.is_nan() => {}
                Return::Plastic(pl) => {
                    let u = pl.q / pl.sy;
                    let x = 1.5 * q2 * pl.sm / pl.sy;
                    let f_equiv = (1.0 - u * u).max(0.0) / (2.0 * q1 * x.cosh());
                    if f_equiv < 1e-20 || e.f <= 1e-3 * trial.f || e.f < 1e-20 {
                        return Ok(Return::Plastic(pl));
                    }
                }
                r => return Ok(r),
            }
        }
        let at_cap = e.fs >= FAILED_FS_FRACTION * model.cap_effective;
        let at_softening_bound = y[2] >= self.em_max * (1.0 - 1e-12);
        if at_cap || at_softening_bound || predictor_failed {
            return Ok(Return::Failed { em: y[2] });
        }
        if no_root {
            return Err(MaterialError::NoSolution {
                solver: "gtn return map (3x3)",
                reason: "the softening matrix cannot absorb the plastic work of this increment \
                         (R3 has no root below the softening bound)",
            });
        }
        Err(MaterialError::NotConverged {
            solver: "gtn return map (3x3)",
            iterations: MAX_ITERATIONS,
            residual: e.r.amax(),
        })
    }

    /// The plastic return at the root (y, e), with the sensitivities −J⁻¹B if asked for.
    fn plastic(
        &self,
        y: &Vector3<f64>,
        e: &FullEval,
        want_sensitivity: bool,
    ) -> Result<Return, MaterialError> {
        let sensitivity = if want_sensitivity {
            let s = e.j.lu().solve(&(-e.b)).ok_or(MaterialError::NonFinite(
                "gtn consistent tangent (singular 3x3 Jacobian)",
            ))?;
            Some([[s[(0, 0)], s[(0, 1)]], [s[(1, 0)], s[(1, 1)]]])
        } else {
            None
        };
        let trial = &self.trial;
        Ok(Return::Plastic(Plastic {
            dev: y[0],
            deq: y[1],
            em: y[2],
            f: e.f.max(0.0),
            sm: trial.sm - self.k * y[0],
            q: (trial.q - 3.0 * self.g * y[1]).max(0.0),
            sy: e.sy,
            fs: e.fs,
            kappa: e.kappa,
            nucleating: self.nucleating,
            stress_rate: {
                let sigma = e.sy + trial.sm - self.k * y[0];
                if self.nucleating && self.stress_control && sigma > trial.sigma_max {
                    self.model.nucleation.stress_rate(sigma)
                } else {
                    0.0
                }
            },
            sensitivity,
        }))
    }
}

/// The full system as the shared Newton iteration sees it.
struct FullNewton<'s, 'a, H, C, N>(&'s Full<'a, H, C, N>);

impl<H, C, N> NewtonSystem<3> for FullNewton<'_, '_, H, C, N>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    type Evaluation = FullEval;
    type Direction = FullDirection;

    fn evaluate(&mut self, y: &Vector3<f64>) -> FullEval {
        self.0.eval_with(y, None)
    }

    fn converged(&self, e: &FullEval, tolerance: f64) -> bool {
        (0..3).all(|i| e.r[i].abs() <= tolerance * e.m[i])
    }

    /// Each residual relative to the magnitude of its terms. R1 is a strain (~Δε_q) while R2
    /// is of order one, so in the plain |R| R2's rounding floor (~1e-12 when q_tr ≫ σ_y) hides
    /// an R1 still 1e-9 of its terms away from the root.
    fn merit(&self, e: &FullEval) -> f64 {
        (0..3)
            .map(|i| {
                let r = if e.m[i] > 0.0 {
                    e.r[i] / e.m[i]
                } else {
                    e.r[i]
                };
                r * r
            })
            .sum::<f64>()
            .sqrt()
    }

    fn direction(&mut self, _y: &Vector3<f64>, e: &FullEval) -> Option<FullDirection> {
        // With f > 0 the iteration runs in (ln f, Δε_q, ε_M): near closed voids R1 and R2
        // are nearly linear in ln f, while Δε_v = Δε_v(f, ε_M) suffers cancellation.
        let log_f = e.f > 0.0 && e.f_dev > 0.0 && e.f < LOG_POROSITY_FRACTION * self.0.trial.f;
        #[rustfmt::skip]
        let t = if log_f {
            Matrix3::new(
                e.f / e.f_dev, 0.0, -e.f_em / e.f_dev,
                0.0, 1.0, 0.0,
                0.0, 0.0, 1.0,
            )
        } else {
            Matrix3::identity()
        };
        let step = (e.j * t).lu().solve(&(-e.r))?;
        Some(FullDirection { step, log_f })
    }

    /// A Newton correction below 1e-14 relative (1e-20 absolute strain) cannot improve the
    /// iterate any further.
    fn negligible(&self, y: &Vector3<f64>, d: &FullDirection) -> bool {
        (0..3).all(|c| {
            let floor = if c == 0 && d.log_f { 1e-14 } else { 1e-20 };
            d.step[c].abs() <= 1e-14 * y[c].abs() + floor
        })
    }

    fn trial(
        &mut self,
        y: &Vector3<f64>,
        e: &FullEval,
        d: &FullDirection,
        alpha: f64,
    ) -> TrialPoint<3, FullEval> {
        let full = self.0;
        let (trial, cap) = (&full.trial, full.model.cap_porosity);
        let (step, f_old) = (d.step, e.f);
        let mut yn = y + alpha * step;
        yn[1] = if full.pinned {
            0.0
        } else {
            yn[1].clamp(0.0, full.deq_max)
        };
        yn[2] = yn[2].clamp(trial.em, full.em_max);
        let nuc = full.nucleated(yn[0], yn[2]).0;
        let mut f_carried = None;
        if d.log_f {
            let f_new = log_step(f_old, alpha * step[0]).min(cap);
            yn[0] = volumetric_of_porosity(full.update, trial.f, nuc, f_new);
            f_carried = Some(f_new);
        } else {
            // f ≥ 0 approached geometrically
            let (f_new, _) = explicit_porosity(full.update, trial.f, nuc, yn[0]);
            if f_old > 0.0 && f_new < POROSITY_FLOOR_FRACTION * f_old {
                yn[0] = volumetric_of_porosity(
                    full.update,
                    trial.f,
                    nuc,
                    POROSITY_FLOOR_FRACTION * f_old,
                );
            }
        }
        // f* ≤ cap, and normality: Δε_v has the sign of σ_m,n+1 (that of σ_m,tr)
        let clamped = yn[0]
            .min(volumetric_of_porosity(full.update, trial.f, nuc, cap))
            .clamp(full.dev_lo, full.dev_hi);
        if clamped != yn[0] {
            yn[0] = clamped;
            f_carried = None;
        }
        TrialPoint::Evaluated(yn, full.eval_with(&yn, f_carried))
    }
}
