//! Aravas-type implicit return map of the GTN model (theory A.5).
//!
//! Two instantiations, chosen at compile time by the laws of the behaviour:
//!
//! * **reduced** (no hardening, no nucleation — the seed case and the MPM hot loop): f is an
//!   explicit function of Δε_v (exponential `f = 1 − (1−f_n) e^{−Δε_v}` or backward Euler
//!   `f = (f_n + Δε_v)/(1 + Δε_v)`) and σ_y is constant, so the system is 2×2 in
//!   (Δε_v, Δε_q); ε_M follows from R3 afterwards. In tension (0 ≤ x_tr ≤ 30) R2 is first
//!   solved for q exactly, which leaves one scalar equation in Δε_v on the yield surface,
//!   solved by Halley's method (`Reduced::normal_root`); the 2×2 Newton is its fallback;
//! * **full** (hardening and/or nucleation): R4 makes f explicit in (Δε_v, ε_M), so the
//!   system is 3×3 in (Δε_v, Δε_q, ε_M) (theory A.5's 4×4 with f eliminated).
//!
//! ```text
//! σ_m = σ_m,tr − K Δε_v,   q = q_tr − 3G Δε_q,   σ_y = σ_y(ε_M),   f* = f*(f)
//! R1 = σ_y (Δε_v Φ_q − Δε_q Φ_m)/S = 2 Δε_v p − (3/2) q2 Δε_q ŝ
//! R2 = ln S − ln(1 + q3 f*²)                                         (⇔ Φ = 0)
//! R3 = (1 − f)(ε_M − ε_M,n) − (σ_m Δε_v + q Δε_q)/σ_y
//! R4 = f − f_n + (1 − f_n) expm1(−Δε_v) − [F(ε_M) − F(ε_M,n)]      (exponential)
//!    = f − f_n − (1 − f) Δε_v − A(ε_M)(ε_M − ε_M,n)                  (backward Euler)
//! ```
//!
//! R1 and R2 are theory A.5's residuals divided by S (see `yield_function`), which has the same
//! zero set and the same solution sensitivities, but stays finite for any trial state.
//! The Newton iteration is safeguarded: a backtracking line search on |R|, and bounds
//! 0 ≤ Δε_q ≤ q_tr/(3G), f ≥ 0 (approached geometrically), f* ≤ 0.985 f_u, ε_M ≥ ε_M,n and
//! σ_y ≥ 10⁻³ σ_0. A step whose solution lies beyond f* = 0.985 f_u (or beyond the softening
//! bound) fails the point instead of returning a stress.

use nalgebra::{Matrix2, Matrix3, Matrix3x2, Vector2, Vector3};

use super::behaviour::Gtn;
use super::hardening::{HardeningLaw, MIN_FLOW_STRESS_FRACTION};
use super::parameters::PorosityUpdate;
use super::porosity::{CoalescenceLaw, NucleationLaw};
use super::yield_function::YieldTerms;
use crate::error::MaterialError;
use crate::{elementary, roots};

/// Newton iteration limit.
const MAX_ITERATIONS: usize = 100;
/// Relative residual tolerance (relative to the magnitude of the terms of each residual).
const TOLERANCE: f64 = 1e-13;
/// Relative residual accepted when the line search can no longer reduce |R| (rounding floor).
const STALL_TOLERANCE: f64 = 1e-9;
/// Relative residual below which the Newton iteration is in its quadratic regime.
const QUADRATIC_REGIME: f64 = 1e-7;
/// Iteration limit of [`Reduced::normal_root`] (Halley needs 2 or 3 from Δε_v = 0).
const NORMAL_ROOT_ITERATIONS: usize = 8;
/// Largest relative step of [`Reduced::normal_root`] taken as its last one.
const NORMAL_ROOT_STEP: f64 = 1e-4;
/// Geometric approach factor towards the bound f ≥ 0.
const POROSITY_FLOOR_FRACTION: f64 = 0.1;
/// Below this fraction of f_n the Newton iteration switches to ln f (strong compaction); above
/// it Δε_v is the better-conditioned unknown and costs fewer transcendental functions.
///
/// The gate is also what keeps R1's relative test attainable. In ln f, Δε_v is recovered from
/// f (and from ΔF(ε_M) with nucleation), so it carries an absolute rounding of about
/// ε (f + |ΔF| + A |ε_M|). In a growth step, Δε_v ≪ f: for the MPM reproducer (f = 4.7e-6,
/// Δε_v = 3.9e-13) that is a relative error of 1e-6 in Δε_v. R1 then stalls at 4e-9 of its
/// magnitude, against a 1e-13 tolerance. That was the `NotConverged` at residual 2e-16 of the
/// kernel of d8db63f. Below ½ f_n, |Δε_v| ≳ ½ f_n ≥ f and the recovery is exact to rounding.
/// Nucleation acts only in tensile steps, where f ≥ f_n, so it never meets the ln f branch.
const LOG_POROSITY_FRACTION: f64 = 0.5;

/// Stress-controlled nucleation below this porosity in a step is deferred (see [`solve`]):
/// the Gaussian tail of F_σ is resolved only to ~f_N ε there, and a point at f = 0 would
/// otherwise carry voids of 1e-18 whose growth is pure rounding.
pub(crate) const NEGLIGIBLE_NUCLEATION: f64 = 1e-15;

/// The elastic trial state of a step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trial {
    /// σ_m,tr.
    pub sm: f64,
    /// q_tr.
    pub q: f64,
    /// ε_M,n.
    pub em: f64,
    /// f_n.
    pub f: f64,
    /// Σ*_n, the history maximum of σ_y + σ_m (stress-controlled nucleation only).
    pub sigma_max: f64,
    /// e^{±x} at x = 3 q2 σ_m,tr/(2σ_y,n), where the elastic test evaluated them.
    pub exp_pair: Option<ExpPair>,
}

/// e^x and e^{−x} at one x: the return map steps e^{±x} from them along its iterates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ExpPair {
    /// x.
    pub x: f64,
    /// e^x.
    pub exp_x: f64,
    /// e^{−x}.
    pub exp_minus_x: f64,
}

/// A converged plastic return.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plastic {
    /// Δε_v.
    pub dev: f64,
    /// Δε_q.
    pub deq: f64,
    /// ε_M,n+1.
    pub em: f64,
    /// f_n+1.
    pub f: f64,
    /// σ_m,n+1.
    pub sm: f64,
    /// q_n+1.
    pub q: f64,
    /// σ_y(ε_M,n+1).
    pub sy: f64,
    /// f*(f_n+1).
    pub fs: f64,
    /// κ = df*/df at f_n+1.
    pub kappa: f64,
    /// Whether nucleation acted in this step (tensile steps only).
    pub nucleating: bool,
    /// Stress-controlled nucleation rate B(Σ_{n+1}) when Σ_{n+1} is the new history maximum
    /// (the rate the continuum tangent continues with), else 0.
    pub stress_rate: f64,
    /// `[[dΔε_v/dσ_m,tr, dΔε_v/dq_tr], [dΔε_q/dσ_m,tr, dΔε_q/dq_tr]]` (theory A.6), if requested.
    pub sensitivity: Option<[[f64; 2]; 2]>,
}

/// Result of the return map.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Return {
    /// A converged plastic state.
    Plastic(Plastic),
    /// The step drives f* beyond 0.985 f_u (or σ_y to zero): the point fails.
    Failed {
        /// ε_M reached when the failure was detected.
        em: f64,
    },
}

/// Below this |Φ/(1 + q3 f*²)| the reduced iteration takes R2 = Φ/(1 + q3 f*²) itself.
///
/// It has the same root as the logarithmic R2 = ln(1 + Φ/(1 + q3 f*²)), the same value to
/// second order and the same Jacobian row up to the factor 1 + Φ/(1 + q3 f*²), and needs no
/// logarithm: every iterate of a typical step is below it, which saved five `ln` per plastic
/// update. Far outside, R2 stays the overflow-free logarithm that makes Newton global.
const LINEAR_YIELD_RESIDUAL: f64 = 0.5;

/// Residuals R1, R2, their magnitudes and their partials in (σ_m, q, σ_y, f*).
struct YieldResiduals {
    r1: f64,
    m1: f64,
    d1: [f64; 4],
    d2: [f64; 4],
    terms: YieldTerms,
}

#[inline]
#[allow(clippy::too_many_arguments)]
fn yield_residuals(
    q1: f64,
    q2: f64,
    q3: f64,
    dev: f64,
    deq: f64,
    sm: f64,
    q: f64,
    sy: f64,
    fs: f64,
) -> YieldResiduals {
    let t = YieldTerms::new(q1, q2, q3, sm, q, sy, fs);
    let dl = t.d_ln_s(q2);
    let ds = t.d_s_hat(q2, &dl);
    let dp = t.d_p(&dl);
    let r1 = 2.0 * dev * t.p - 1.5 * q2 * deq * t.s_hat;
    // The last term is a floor for pure shear, where R1 = 2Δε_v p alone and its relative
    // size cannot shrink below rounding. It is ŝ's cosh twin, so it resolves Δε_v to 1e-16 of
    // the growth scale f* Δε_q, not of Δε_q: an absolute floor accepted Δε_v = 0 for every
    // f ≲ 1e-16 sinh x, and voids that small never grew (docs/notes/gtn.md, "Tiny porosity").
    let m1 = (2.0 * dev * t.p).abs()
        + (1.5 * q2 * deq * t.s_hat).abs()
        + 1e-3 * (1.5 * q2 * deq * t.c_hat).abs();
    let mut d1 = [0.0; 4];
    for k in 0..4 {
        d1[k] = 2.0 * dev * dp[k] - 1.5 * q2 * deq * ds[k];
    }
    let d2 = [
        dl[0],
        dl[1],
        dl[2],
        dl[3] - 2.0 * q3 * fs / (1.0 + q3 * fs * fs),
    ];
    YieldResiduals {
        r1,
        m1,
        d1,
        d2,
        terms: t,
    }
}

impl YieldResiduals {
    /// R2 in the logarithmic form, ln S − ln(1 + q3 f*²) (theory A.5's R2 over S).
    #[inline]
    fn r2_log(&self) -> f64 {
        self.terms.r_phi()
    }
}

/// Porosity as an explicit function of Δε_v at a fixed nucleated fraction ΔF, with df/dΔε_v.
///
/// ```text
/// exponential:    f = f_n − (1 − f_n) expm1(−Δε_v) + ΔF,   f' = (1 − f_n) e^{−Δε_v}
/// backward Euler: f = (f_n + Δε_v + ΔF)/(1 + Δε_v),        f' = (1 − f_n − ΔF)/(1 + Δε_v)²
/// ```
#[inline]
fn explicit_porosity(update: PorosityUpdate, fn_: f64, nucleated: f64, dev: f64) -> (f64, f64) {
    match update {
        PorosityUpdate::Exponential => {
            let growth = (1.0 - fn_) * elementary::exp_m1(-dev);
            (fn_ - growth + nucleated, (1.0 - fn_) + growth)
        }
        PorosityUpdate::BackwardEuler => {
            let d = 1.0 + dev;
            (
                (fn_ + dev + nucleated) / d,
                (1.0 - fn_ - nucleated) / (d * d),
            )
        }
    }
}

/// d²f/dΔε_v² of [`explicit_porosity`], given f' = df/dΔε_v there.
///
/// ```text
/// exponential:    f'' = −f'
/// backward Euler: f'' = −2 f'/(1 + Δε_v)
/// ```
#[inline]
fn porosity_curvature(update: PorosityUpdate, dev: f64, df: f64) -> f64 {
    match update {
        PorosityUpdate::Exponential => -df,
        PorosityUpdate::BackwardEuler => -2.0 * df / (1.0 + dev),
    }
}

/// Inverse of [`explicit_porosity`]: the Δε_v that gives porosity f.
#[inline]
fn volumetric_of_porosity(update: PorosityUpdate, fn_: f64, nucleated: f64, f: f64) -> f64 {
    match update {
        // ln_1p keeps a small growth part accurate when f and ΔF nearly cancel
        PorosityUpdate::Exponential => (-fn_).ln_1p() - (nucleated - f).ln_1p(),
        PorosityUpdate::BackwardEuler => (f - fn_ - nucleated) / (1.0 - f),
    }
}

/// A Newton step in ln f: f_new = exp(ln f + Δ ln f).
///
/// Out of line on purpose: inlined, LLVM hoists the (speculatable) `ln` above the branch that
/// chooses the ln f iteration, and every Newton iteration paid for a logarithm it did not use.
#[cold]
#[inline(never)]
fn log_step(f: f64, d_ln_f: f64) -> f64 {
    (f.ln() + d_ln_f).exp()
}

/// Solves the 2×2 system `a x = b` by Cramer's rule (None when singular or non-finite).
#[inline]
fn solve2(a: &Matrix2<f64>, b: &Vector2<f64>) -> Option<Vector2<f64>> {
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    let x = Vector2::new(
        (b[0] * a[(1, 1)] - a[(0, 1)] * b[1]) / det,
        (a[(0, 0)] * b[1] - a[(1, 0)] * b[0]) / det,
    );
    (det != 0.0 && x.iter().all(|v| v.is_finite())).then_some(x)
}

/// Solves the return map from a trial state known to be outside the yield surface.
///
/// `pinned` (q_tr = 0): Δε_q is fixed at 0 and R1 is replaced by Δε_q = 0 (theory A.5 special case).
pub(crate) fn solve<H, C, N>(
    model: &Gtn<H, C, N>,
    trial: &Trial,
    want_sensitivity: bool,
) -> Result<Return, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    // Nucleation acts in tensile steps only (σ_m,tr > 0, theory A.4's documented option):
    // voids nucleated under compression would be closed by the same step.
    // Stress control: the nucleation a step can bring is about F_σ(Σ_tr) − F_σ(Σ*), with
    // Σ_tr = σ_y(ε_M,n) + σ_m,tr (Σ_{n+1} ≤ Σ_tr without hardening, since Δε_v ≥ 0 in
    // tension). Below NEGLIGIBLE_NUCLEATION the step is solved without it; Σ* then stays, so
    // the fraction is deferred to a later step, not lost.
    let negligible = N::ACTIVE && model.nucleation.stress_controlled() && {
        let sy = model
            .hardening
            .flow_stress(model.params.yield_stress, trial.em);
        model.nucleation.stress_primitive(sy + trial.sm)
            - model.nucleation.stress_primitive(trial.sigma_max)
            <= NEGLIGIBLE_NUCLEATION
    };
    let nucleating = N::ACTIVE && trial.sm > 0.0 && !negligible;
    if !nucleating && trial.f == 0.0 {
        // Without nucleation f ≡ 0 solves the growth ODE exactly; the implicit system also
        // admits a spurious f > 0 root for large steps, so take the von Mises branch directly.
        radial_return(model, trial)
    } else if H::ACTIVE || nucleating {
        solve_full(model, trial, nucleating, want_sensitivity)
    } else {
        solve_reduced(
            model,
            trial,
            model.params.yield_stress,
            0.0,
            want_sensitivity,
        )
    }
}

/// The 2×2 system in (Δε_v, Δε_q) at a fixed flow stress `sy` and a fixed nucleated
/// fraction `nucleated` (0 without nucleation): Newton from (0, 0); if that fails, a
/// bracketing solve on the plastic multiplier (see [`bracket_reduced`]) followed by Newton.
fn solve_reduced<H, C, N>(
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
struct ReducedEval {
    /// (R1, R2), R2 linear or logarithmic (see [`LINEAR_YIELD_RESIDUAL`]).
    r: Vector2<f64>,
    /// Φ/(1 + q3 f*²).
    phi_ratio: f64,
    /// Magnitude of the terms of R1 (R2's is 1).
    m1: f64,
    j: Matrix2<f64>,
    b: Matrix2<f64>,
    f: f64,
    f_dev: f64,
    fs: f64,
}

const _: () = assert!(std::mem::size_of::<ReducedEval>() <= 128);

impl ReducedEval {
    fn converged(&self, tol: f64) -> bool {
        self.r[0].abs() <= tol * self.m1 && self.r[1].abs() <= tol
    }

    /// Whether R2 is Φ/(1 + q3 f*²) (else its logarithm, see [`LINEAR_YIELD_RESIDUAL`]).
    fn linear(&self) -> bool {
        self.phi_ratio.abs() <= LINEAR_YIELD_RESIDUAL
    }

    /// |R| with R2 in the linear (`true`) or logarithmic form, so that the line search
    /// compares iterates in one form.
    fn norm_as(&self, linear: bool) -> f64 {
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

/// The point on the yield surface at one Δε_v (see [`Reduced::surface`]).
struct Surface {
    /// Porosity f and df/dΔε_v.
    f: f64,
    df: f64,
    /// f* and κ = df*/df.
    fs: f64,
    kappa: f64,
    /// cosh x and sinh x.
    ch: f64,
    sh: f64,
    /// 1/D, D = 1 + q3 f*² − 2 q1 f* cosh x = (q/σ_y)².
    inv_d: f64,
    /// q = σ_y √D.
    q: f64,
    /// Δε_q = (q_tr − q)/(3G).
    deq: f64,
}

/// A root of the scalar normality equation (see [`Reduced::normal_root`]).
struct NormalRoot {
    dev: f64,
    surface: Surface,
}

/// The normality residual h at one Δε_v and its derivatives (see [`Reduced::normal_eval`]).
struct NormalEval {
    /// h.
    h: f64,
    /// dh/dΔε_v.
    d_h: f64,
    /// d²h/dΔε_v².
    d2_h: f64,
    /// Magnitude of the terms of h, with the rounding floor of Δε_q.
    scale: f64,
    /// dΔε_q/dΔε_v.
    d_deq: f64,
    /// dq/dD = σ_y/(2√D).
    q_d: f64,
}

/// The reduced 2×2 system of one step.
struct Reduced<'a, C: CoalescenceLaw> {
    coalescence: &'a C,
    k: f64,
    g: f64,
    q: [f64; 3],
    update: PorosityUpdate,
    trial: Trial,
    sy: f64,
    nucleated: f64,
    pinned: bool,
    deq_max: f64,
    dev_lo: f64,
    dev_hi: f64,
    cap_porosity: f64,
    /// Evaluate at the root even in the quadratic regime (see `newton`).
    confirm_root: bool,
}

impl<'a, C: CoalescenceLaw> Reduced<'a, C> {
    fn new<H, N>(model: &'a Gtn<H, C, N>, trial: &Trial, sy: f64, nucleated: f64) -> Self {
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
    fn radial_start(&self) -> (f64, f64) {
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

    /// The point on the yield surface at Δε_v (theory A.5 with R2 = 0 solved for q).
    ///
    /// ```text
    /// x = (3 q2/(2σ_y))(σ_m,tr − K Δε_v),   f = f(Δε_v) (growth law),   f* = f*(f)
    /// D = 1 + q3 f*² − 2 q1 f* cosh x,   q = σ_y √D,   Δε_q = (q_tr − q)/(3G)
    /// ```
    ///
    /// e^{±x} are stepped from the pair at x_tr, `anchor`:
    /// e^{±x} = e^{±x_tr}(1 + expm1(±(x − x_tr))), with x − x_tr = −K ∂x/∂σ_m,tr Δε_v small in a
    /// step, so that no `exp` is evaluated. `None` where q(Δε_v) is not safely
    /// defined: D ≤ ¼ (near the hydrostatic apex), q > q_tr, or f* beyond its cap.
    #[inline(always)]
    fn surface(&self, dev: f64, anchor: ExpPair) -> Option<Surface> {
        let [q1, q2, q3] = self.q;
        let (f, df) = explicit_porosity(self.update, self.trial.f, self.nucleated, dev);
        let (fs, kappa) = self.coalescence.effective(f.max(0.0));
        let dx = -1.5 * q2 * self.k / self.sy;
        let e = anchor.exp_x + anchor.exp_x * elementary::exp_m1(dx * dev);
        let ei = anchor.exp_minus_x + anchor.exp_minus_x * elementary::exp_m1(-dx * dev);
        let (ch, sh) = (0.5 * (e + ei), 0.5 * (e - ei));
        let d = 1.0 + q3 * fs * fs - 2.0 * q1 * fs * ch;
        if d.is_nan() || d <= 0.25 || f > self.cap_porosity {
            return None;
        }
        // 1/D alongside √D: dq/dD = q/(2D) then needs no division after the root
        let inv_d = 1.0 / d;
        let q = self.sy * d.sqrt();
        // a loop invariant: a product on the iteration's critical path instead of a quotient
        let deq = (self.trial.q - q) * (1.0 / (3.0 * self.g));
        (deq >= 0.0).then_some(Surface {
            f,
            df,
            fs,
            kappa,
            ch,
            sh,
            inv_d,
            q,
            deq,
        })
    }

    /// The normality residual h at a point of the yield surface, with its first two
    /// derivatives along the surface (theory A.5's R1 with R2 = 0):
    ///
    /// ```text
    /// h(Δε_v) = Δε_v q − c f* sinh x Δε_q,   c = (3/2) q1 q2 σ_y      (h = (S σ_y/2) R1)
    /// ```
    ///
    /// `None` where h' ≤ 0.
    #[inline(always)]
    fn normal_eval(&self, dev: f64, p: &Surface) -> Option<NormalEval> {
        let [q1, q2, q3] = self.q;
        let c = 1.5 * q1 * q2 * self.sy;
        let inv_three_g = 1.0 / (3.0 * self.g);
        // x' = −K ∂x/∂σ_m,tr; f*' = κ f', f*'' = κ f'' (f* is piecewise linear in f)
        let dx = -1.5 * q2 * self.k / self.sy;
        let (fs, ch, sh) = (p.fs, p.ch, p.sh);
        let dfs = p.kappa * p.df;
        let d2fs = p.kappa * porosity_curvature(self.update, dev, p.df);
        let q_d = 0.5 * p.q * p.inv_d;
        let d_d = 2.0 * q3 * fs * dfs - 2.0 * q1 * (dfs * ch + fs * sh * dx);
        let d2_d = 2.0 * q3 * (dfs * dfs + fs * d2fs)
            - 2.0 * q1 * (d2fs * ch + 2.0 * dfs * sh * dx + fs * ch * dx * dx);
        let d_q = q_d * d_d;
        let d2_q = q_d * d2_d - 0.5 * d_q * d_d * p.inv_d;
        let d_deq = -d_q * inv_three_g;
        let d2_deq = -d2_q * inv_three_g;
        // N = f* sinh x and its derivatives
        let n = fs * sh;
        let d_n = dfs * sh + fs * ch * dx;
        let d2_n = d2fs * sh + 2.0 * dfs * ch * dx + fs * sh * dx * dx;
        let deq = p.deq;
        let h = dev * p.q - c * n * deq;
        let d_h = p.q + dev * d_q - c * (d_n * deq + n * d_deq);
        let d2_h = 2.0 * d_q + dev * d2_q - c * (d2_n * deq + 2.0 * d_n * d_deq + n * d2_deq);
        (d_h > 0.0).then_some(NormalEval {
            h,
            d_h,
            d2_h,
            // the last term is the rounding of Δε_q = (q_tr − q)/(3G) when q ≈ q_tr: a few ulp
            // of q, which no iteration can resolve (nor can the 2×2 system's R2)
            scale: (dev * p.q).abs() + (c * n).abs() * (deq.abs() + 1e-2 * p.q * inv_three_g),
            d_deq,
            q_d,
        })
    }

    /// The root Δε_v of h on the yield surface (see [`Self::normal_eval`]), by Halley's method
    /// from the trial state (Newton's step where Halley's correction exceeds a factor of 2),
    /// with its point on the surface.
    ///
    /// It lands on R2 = 0, so it is the 2×2 system's root to rounding. `None` (the 2×2 Newton
    /// from [`Self::radial_start`] decides) in compaction, at q_tr = 0, for x_tr > 30, where
    /// [`Self::surface`] or [`Self::normal_eval`] refuses an iterate, or when an iterate
    /// leaves the bounds on Δε_v.
    #[inline]
    fn normal_root(&self) -> Option<NormalRoot> {
        let x_tr = 1.5 * self.q[1] * self.trial.sm / self.sy;
        if self.pinned || !(0.0..=30.0).contains(&x_tr) {
            return None;
        }
        // the elastic test's pair when it belongs to this x (σ_y may differ from σ_y,n)
        let anchor = match self.trial.exp_pair {
            Some(pair) if pair.x == x_tr => pair,
            _ => {
                let exp_x = x_tr.exp();
                ExpPair {
                    x: x_tr,
                    exp_x,
                    exp_minus_x: 1.0 / exp_x,
                }
            }
        };
        let mut dev = 0.0;
        let mut last_step = f64::INFINITY;
        for _ in 0..NORMAL_ROOT_ITERATIONS {
            let n = self.normal_eval(dev, &self.surface(dev, anchor)?)?;
            // Halley's step, −2hh'/(2h'² − hh''), where its correction to Newton's is within a
            // factor of 2 (else Newton's)
            let curvature = n.h * n.d2_h;
            let slope2 = n.d_h * n.d_h;
            let halley = curvature.abs() <= slope2;
            let step = if halley {
                -2.0 * n.h * n.d_h / (2.0 * slope2 - curvature)
            } else {
                -n.h / n.d_h
            };
            let next = dev + step;
            if !(self.dev_lo..=self.dev_hi).contains(&next) {
                return None;
            }
            // The error left after a relative step s_k is C s_k³ (Halley) or C s_k² (Newton),
            // with C ≈ s_k/s_{k−1}³ or s_k/s_{k−1}² measured from the last two steps (as in
            // `newton`); below rounding the root is reached. The quotients are formed only for
            // a small step (they would hold up the divider).
            let small = step.abs() <= NORMAL_ROOT_STEP * next.abs();
            if step == 0.0
                || (small && {
                    let rel = step.abs() / next.abs();
                    let last_rel = last_step.abs() / dev.abs().max(f64::MIN_POSITIVE);
                    if halley {
                        rel.powi(4) <= 1e-16 * last_rel.powi(3)
                    } else {
                        rel.powi(3) <= 1e-16 * last_rel.powi(2)
                    }
                })
            {
                return Some(NormalRoot {
                    dev: next,
                    surface: self.surface(next, anchor)?,
                });
            }
            last_step = step;
            dev = next;
        }
        None
    }

    /// d(Δε_v, Δε_q)/d(σ_m,tr, q_tr) at a root Δε_v of h, by implicit differentiation of
    /// h(Δε_v; σ_m,tr, q_tr) = 0 and of Δε_q(Δε_v; σ_m,tr, q_tr) (see [`Self::normal_eval`]):
    ///
    /// ```text
    /// ∂q/∂σ_m,tr = −(σ_y/(2√D)) 2 q1 f* sinh x ∂x/∂σ_m,tr,   ∂Δε_q/∂σ_m,tr = −(∂q/∂σ_m,tr)/(3G)
    /// ∂h/∂σ_m,tr = Δε_v ∂q/∂σ_m,tr − c f* (cosh x ∂x/∂σ_m,tr Δε_q + sinh x ∂Δε_q/∂σ_m,tr)
    /// ∂h/∂q_tr = −c f* sinh x/(3G)
    /// dΔε_v/dt = −(∂h/∂t)/h',   dΔε_q/dt = ∂Δε_q/∂t + Δε_q' dΔε_v/dt
    /// ```
    /// The same matrix as −J⁻¹ B of the 2×2 system at its root, without its evaluation.
    fn normal_sensitivity(&self, root: &NormalRoot) -> Option<[[f64; 2]; 2]> {
        let (dev, p) = (root.dev, &root.surface);
        let n = self.normal_eval(dev, p)?;
        // the evaluation at the root also confirms it
        if n.h.is_nan() || n.h.abs() > TOLERANCE * n.scale {
            return None;
        }
        let [q1, q2, _] = self.q;
        let inv_three_g = 1.0 / (3.0 * self.g);
        let dx_dsm = 1.5 * q2 / self.sy;
        let c_fs = 1.5 * q1 * q2 * self.sy * p.fs;
        let q_sm = -n.q_d * 2.0 * q1 * p.fs * p.sh * dx_dsm;
        let deq_sm = -q_sm * inv_three_g;
        let h_sm = dev * q_sm - c_fs * (p.ch * dx_dsm * p.deq + p.sh * deq_sm);
        let h_q = -c_fs * p.sh * inv_three_g;
        let dev_sm = -h_sm / n.d_h;
        let dev_q = -h_q / n.d_h;
        let s = [
            [dev_sm, dev_q],
            [deq_sm + n.d_deq * dev_sm, inv_three_g + n.d_deq * dev_q],
        ];
        s.iter().flatten().all(|v| v.is_finite()).then_some(s)
    }

    /// The plastic return at a root (Δε_v, Δε_q) with porosity f; ε_M from R3.
    fn plastic(&self, dev: f64, deq: f64, f: f64, sensitivity: Option<[[f64; 2]; 2]>) -> Return {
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
    fn dev_cap(&self) -> f64 {
        volumetric_of_porosity(self.update, self.trial.f, self.nucleated, self.cap_porosity)
    }

    #[inline]
    fn eval(&self, dev: f64, deq: f64) -> ReducedEval {
        let porosity = explicit_porosity(self.update, self.trial.f, self.nucleated, dev);
        self.eval_with(dev, deq, porosity)
    }

    /// `porosity` is (f, df/dΔε_v) at `dev`: the line search has it already, and in the
    /// ln f iteration it carries f directly (no cancellation in
    /// f = f_n − (1 − f_n) expm1(−Δε_v) when the voids nearly close).
    #[inline]
    fn eval_with(&self, dev: f64, deq: f64, porosity: (f64, f64)) -> ReducedEval {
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

    /// Safeguarded Newton from (dev, deq); `Err` carries the last iterate when it fails.
    // The iterate is returned by value on purpose: boxing it would allocate in the hot loop.
    #[allow(clippy::result_large_err)]
    fn newton(&self, dev0: f64, deq0: f64) -> Result<(f64, f64, ReducedEval), ReducedEval> {
        let (mut dev, mut deq) = (dev0, deq0);
        let mut e = self.eval(dev, deq);
        let mut iterations = 0;
        let mut ok = e.converged(TOLERANCE);
        // relative size of the last full Newton step (None before the first)
        let mut last_step: Option<f64> = None;
        while !ok && iterations < MAX_ITERATIONS {
            iterations += 1;
            // with f > 0 iterate in (ln f, Δε_q): near closed voids R1, R2 are nearly linear
            // in ln f, while Δε_v(f) suffers cancellation
            let log_f = e.f > 0.0 && e.f_dev > 0.0 && e.f < LOG_POROSITY_FRACTION * self.trial.f;
            let t = if log_f { e.f / e.f_dev } else { 1.0 };
            let jt = Matrix2::new(e.j[(0, 0)] * t, e.j[(0, 1)], e.j[(1, 0)] * t, e.j[(1, 1)]);
            let Some(step) = solve2(&jt, &(-e.r)) else {
                break;
            };
            // rounding floor: a Newton correction below 1e-14 relative (1e-20 absolute strain)
            // cannot improve the iterate any further
            let floor0 = if log_f {
                1e-14
            } else {
                1e-14 * dev.abs() + 1e-20
            };
            if step[0].abs() <= floor0
                && step[1].abs() <= 1e-14 * deq.abs() + 1e-20
                && e.converged(STALL_TOLERANCE)
            {
                ok = true;
                break;
            }
            let (f_old, r_old) = (e.f, e.r.norm());
            let form = e.linear();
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
            let step_rel = if self.confirm_root {
                f64::INFINITY
            } else {
                (step[0].abs() / dev.abs().max(1e-300)).max(step[1].abs() / deq.abs().max(1e-300))
            };
            let quadratic = !self.confirm_root
                && e.converged(QUADRATIC_REGIME)
                && last_step.is_some_and(|s| step_rel.powi(3) / (s * s) <= 1e-15);
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..40 {
                let qn = if self.pinned {
                    0.0
                } else {
                    (deq + alpha * step[1]).clamp(0.0, self.deq_max)
                };
                // (f, df/dΔε_v) at the new Δε_v when it is known exactly, else None
                let mut known = None;
                let mut dn = if log_f {
                    // f ≤ cap here, so Δε_v ≤ its cap too (f grows with Δε_v)
                    let f_new = log_step(f_old, alpha * step[0]).min(self.cap_porosity);
                    let dn =
                        volumetric_of_porosity(self.update, self.trial.f, self.nucleated, f_new);
                    let (_, df) = explicit_porosity(self.update, self.trial.f, self.nucleated, dn);
                    known = Some((f_new, df));
                    dn
                } else {
                    let dn = dev + alpha * step[0];
                    let porosity = explicit_porosity(self.update, self.trial.f, self.nucleated, dn);
                    if porosity.0 < POROSITY_FLOOR_FRACTION * f_old {
                        // f ≥ 0 approached geometrically
                        volumetric_of_porosity(
                            self.update,
                            self.trial.f,
                            self.nucleated,
                            POROSITY_FLOOR_FRACTION * f_old,
                        )
                    } else if porosity.0 > self.cap_porosity {
                        // f* ≤ cap
                        self.dev_cap()
                    } else {
                        known = Some(porosity);
                        dn
                    }
                };
                // normality: Δε_v has the sign of σ_m,n+1 (that of σ_m,tr)
                let clamped = dn.clamp(self.dev_lo, self.dev_hi);
                if clamped != dn {
                    dn = clamped;
                    known = None;
                }
                // clamped back onto the iterate: shorter steps would land there as well
                if dn == dev && qn == deq {
                    break;
                }
                if alpha == 1.0 && quadratic && !log_f && (self.pinned || qn == deq + step[1]) {
                    if let Some((f, f_dev)) = known {
                        let (fs, _) = self.coalescence.effective(f.max(0.0));
                        return Ok((dn, qn, ReducedEval { f, f_dev, fs, ..e }));
                    }
                }
                let porosity = known.unwrap_or_else(|| {
                    explicit_porosity(self.update, self.trial.f, self.nucleated, dn)
                });
                let en = self.eval_with(dn, qn, porosity);
                if en.norm_as(form) <= (1.0 - 1e-4 * alpha) * r_old || en.converged(TOLERANCE) {
                    last_step = (alpha == 1.0).then_some(step_rel);
                    dev = dn;
                    deq = qn;
                    e = en;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                break;
            }
            ok = e.converged(TOLERANCE);
        }
        if ok || e.converged(STALL_TOLERANCE) {
            Ok((dev, deq, e))
        } else {
            Err(e)
        }
    }

    /// Δε_v on the normality ray of multiplier μ (see [`bracket_reduced`]), by a bracketed
    /// Newton on ψ(Δε_v) = ln|Δε_v| − ln(μ c f*) − ln|sinh x| (monotone, overflow-free).
    fn normal_volumetric(&self, mu: f64) -> f64 {
        let [q1, q2, _] = self.q;
        let (k, sy) = (self.k, self.sy);
        let sm_tr = self.trial.sm;
        if sm_tr == 0.0 {
            return 0.0;
        }
        let sign = sm_tr.signum();
        // |Δε_v| ∈ (0, |σ_m,tr|/K); growth beyond the cap is not admissible
        let mut lo = 0.0_f64;
        let mut hi = (sm_tr / k).abs();
        if sign > 0.0 {
            hi = hi.min(self.dev_cap());
        } else {
            // compaction: keep f ≥ 0
            let floor = volumetric_of_porosity(self.update, self.trial.f, self.nucleated, 0.0);
            hi = hi.min(-floor);
        }
        let c = mu * sy * q1 * q2 / (2.0 * self.g);
        let psi = |a: f64| -> f64 {
            let dev = sign * a;
            let (f, _) = explicit_porosity(self.update, self.trial.f, self.nucleated, dev);
            let (fs, _) = self.coalescence.effective(f.max(0.0));
            let x = (1.5 * q2 * (sm_tr - k * dev) / sy).abs();
            if fs <= 0.0 || x == 0.0 {
                return f64::INFINITY;
            }
            let ln_sinh = x + (-(-2.0 * x).exp()).ln_1p() - std::f64::consts::LN_2;
            a.ln() - (c * fs).ln() - ln_sinh
        };
        let psi_hi = psi(hi);
        if psi_hi <= 0.0 {
            return sign * hi;
        }
        // bisection in log space while the bracket spans decades (ψ is ln-linear there) ...
        let (mut psi_lo, mut psi_hi) = (f64::NEG_INFINITY, psi_hi);
        let mut a = 1e-3 * hi;
        while lo == 0.0 || hi / lo > 4.0 {
            let v = psi(a);
            if v > 0.0 {
                (hi, psi_hi) = (a, v);
            } else {
                (lo, psi_lo) = (a, v);
            }
            a = if lo == 0.0 {
                1e-3 * hi
            } else {
                (lo * hi).sqrt()
            };
            if !(a > lo && a < hi) || hi < f64::MIN_POSITIVE {
                return sign * 0.5 * (lo + hi);
            }
        }
        // ... then regula falsi: a start point only, Newton polishes it
        let r = roots::illinois(
            psi,
            roots::Bracket {
                a: lo,
                ga: psi_lo,
                b: hi,
                gb: psi_hi,
            },
            |lo, hi| hi - lo <= 1e-12 * hi,
            200,
        );
        sign * 0.5 * (r.a + r.b)
    }
}

/// Robust start for the reduced system: bisection on the plastic multiplier.
///
/// For fixed σ_y, normality gives, with μ = 6G Δλ/σ_y²,
///
/// ```text
/// q = q_tr/(1 + μ),   Δε_q = μ q_tr/(3G(1 + μ)),   Δε_v = μ (σ_y q1 q2/(2G)) f*(Δε_v) sinh(x(Δε_v))
/// ```
///
/// and Φ(μ) falls from Φ_trial > 0 at μ = 0 to Φ(origin) < 0 as μ → ∞, so the root is
/// bracketed. Returns `None` when no root exists below the f* cap (the point fails).
fn bracket_reduced<C: CoalescenceLaw>(sys: &Reduced<'_, C>) -> Option<(f64, f64)> {
    let phi = |mu: f64| -> (f64, f64, f64) {
        let dev = sys.normal_volumetric(mu);
        let deq = if sys.pinned {
            0.0
        } else {
            mu * sys.trial.q / (3.0 * sys.g * (1.0 + mu))
        };
        (sys.eval(dev, deq).r[1], dev, deq)
    };
    let (mut lo, mut hi) = (1e-16_f64, 1.0_f64);
    while phi(hi).0 > 0.0 {
        lo = hi;
        hi *= 10.0;
        if hi > 1e300 {
            return None;
        }
    }
    // regula falsi in ln μ (Φ is smooth in it), to the same 1e-6 as bisection needed
    let r = roots::illinois(
        |ln_mu| phi(ln_mu.exp()).0,
        roots::Bracket {
            a: lo.ln(),
            ga: phi(lo).0,
            b: hi.ln(),
            gb: phi(hi).0,
        },
        |a, b| b - a < 1e-6,
        200,
    );
    let hi = r.b.exp();
    let (_, dev, deq) = phi(hi);
    Some((dev, deq))
}

/// A stalled iteration whose f* is within this fraction of the cap is a failure, not an error.
const FAILED_FS_FRACTION: f64 = 1.0 - 1e-9;

/// The general system (hardening and/or nucleation). With f explicit in (Δε_v, ε_M) through
/// R4 — exponential `f = f_n − (1−f_n) expm1(−Δε_v) + F(ε_M) − F(ε_M,n)`, backward Euler
/// `f = (f_n + Δε_v + A(ε_M) Δε_M)/(1 + Δε_v)` — it is 3×3 in (Δε_v, Δε_q, ε_M); the Jacobian
/// is theory A.5's with the f column folded in by the chain rule.
fn solve_full<H, C, N>(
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
    let p = &model.params;
    let (k, g) = (model.bulk, model.shear);
    let (q1, q2, q3) = (p.q1, p.q2, p.q3);
    let update = p.porosity_update;
    let pinned = trial.q == 0.0;
    let deq_max = trial.q / (3.0 * g);
    let h = model.hardening.modulus();
    let em_max = if h < 0.0 {
        (MIN_FLOW_STRESS_FRACTION - 1.0) * p.yield_stress / h
    } else {
        f64::INFINITY
    };
    let f_nucl_n = model.nucleation.primitive(trial.em);
    let stress_control = model.nucleation.stress_controlled();
    let f_sigma_n = model.nucleation.stress_primitive(trial.sigma_max);
    let dev_lo = (trial.sm / k).min(0.0);
    let dev_hi = (trial.sm / k).max(0.0);

    // nucleated fraction ΔF(Δε_v, ε_M) of the chosen update with dΔF/dΔε_v and dΔF/dε_M:
    //   strain control:  F(ε_M) − F(ε_M,n)  (exponential)  or  A(ε_M)(ε_M − ε_M,n)  (BE)
    //   stress control:  F_σ(Σ) − F_σ(Σ*) if Σ = σ_y(ε_M) + σ_m,tr − K Δε_v > Σ*, else 0
    //                    (exact in both updates: F_σ is a function of the maximum)
    let nucleated = |dev: f64, em: f64| -> (f64, f64, f64) {
        if !nucleating {
            return (0.0, 0.0, 0.0);
        }
        if stress_control {
            let sigma = model.hardening.flow_stress(p.yield_stress, em) + trial.sm - k * dev;
            if sigma <= trial.sigma_max {
                return (0.0, 0.0, 0.0);
            }
            let b = model.nucleation.stress_rate(sigma);
            return (
                model.nucleation.stress_primitive(sigma) - f_sigma_n,
                -k * b,
                h * b,
            );
        }
        match update {
            PorosityUpdate::Exponential => (
                model.nucleation.primitive(em) - f_nucl_n,
                0.0,
                model.nucleation.rate(em),
            ),
            PorosityUpdate::BackwardEuler => {
                let a = model.nucleation.rate(em);
                let dem = em - trial.em;
                (a * dem, 0.0, a + model.nucleation.rate_derivative(em) * dem)
            }
        }
    };
    struct Eval {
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
    // `f_given` carries f directly when the iteration runs in ln f, avoiding the cancellation
    // of f = f_n − (1 − f_n) expm1(−Δε_v) + ΔF when the voids nearly close
    let eval_with = |y: &Vector3<f64>, f_given: Option<f64>| -> Eval {
        let (dev, deq, em) = (y[0], y[1], y[2]);
        let sy = model.hardening.flow_stress(p.yield_stress, em);
        let (nuc, dnuc_dev, dnuc_em) = nucleated(dev, em);
        let (f_explicit, f_dev_growth) = explicit_porosity(update, trial.f, nuc, dev);
        let f = f_given.unwrap_or(f_explicit);
        // ∂f/∂ΔF of the update: 1 (exponential) or 1/(1 + Δε_v) (backward Euler)
        let f_nuc = match update {
            PorosityUpdate::Exponential => 1.0,
            PorosityUpdate::BackwardEuler => 1.0 / (1.0 + dev),
        };
        let f_dev = f_dev_growth + f_nuc * dnuc_dev;
        let f_em = f_nuc * dnuc_em;
        // ∂f/∂σ_m,tr at fixed (Δε_v, ε_M): stress-controlled nucleation only (dΔF/dσ_m,tr =
        // −(dΔF/dΔε_v)/K)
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
        let (r1, m1, row1, b1) = if pinned {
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
        Eval {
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
    };
    let eval = |y: &Vector3<f64>| eval_with(y, None);
    let converged = |e: &Eval, tol: f64| -> bool { (0..3).all(|i| e.r[i].abs() <= tol * e.m[i]) };
    // Line-search merit: each residual relative to the magnitude of its terms. R1 is a strain
    // (~Δε_q) while R2 is of order one, so in the plain |R| R2's rounding floor (~1e-12 when
    // q_tr ≫ σ_y) hides an R1 still 1e-9 of its terms away from the root.
    let merit = |e: &Eval| -> f64 {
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
    };

    // The iterate is returned by value on purpose: boxing it would allocate in the hot loop.
    #[allow(clippy::result_large_err)]
    let newton = |y0: Vector3<f64>| -> Result<(Vector3<f64>, Eval), (Vector3<f64>, Eval)> {
        let mut y = y0;
        let mut e = eval(&y);
        let mut iterations = 0;
        let mut ok = converged(&e, TOLERANCE);
        while !ok && iterations < MAX_ITERATIONS {
            iterations += 1;
            // With f > 0 the iteration runs in (ln f, Δε_q, ε_M): near closed voids R1 and R2
            // are nearly linear in ln f, while Δε_v = Δε_v(f, ε_M) suffers cancellation.
            let log_f = e.f > 0.0 && e.f_dev > 0.0 && e.f < LOG_POROSITY_FRACTION * trial.f;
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
            let Some(step) = (e.j * t).lu().solve(&(-e.r)) else {
                break;
            };
            // rounding floor: a Newton correction below 1e-14 relative (1e-20 absolute strain)
            // cannot improve the iterate any further
            let negligible = (0..3).all(|c| {
                let floor = if c == 0 && log_f { 1e-14 } else { 1e-20 };
                step[c].abs() <= 1e-14 * y[c].abs() + floor
            });
            if negligible && converged(&e, STALL_TOLERANCE) {
                ok = true;
                break;
            }
            let (r_old, f_old) = (merit(&e), e.f);
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..40 {
                let mut yn = y + alpha * step;
                yn[1] = if pinned {
                    0.0
                } else {
                    yn[1].clamp(0.0, deq_max)
                };
                yn[2] = yn[2].clamp(trial.em, em_max);
                let nuc = nucleated(yn[0], yn[2]).0;
                let mut f_carried = None;
                if log_f {
                    let f_new = log_step(f_old, alpha * step[0]).min(model.cap_porosity);
                    yn[0] = volumetric_of_porosity(update, trial.f, nuc, f_new);
                    f_carried = Some(f_new);
                } else {
                    // f ≥ 0 approached geometrically
                    let (f_new, _) = explicit_porosity(update, trial.f, nuc, yn[0]);
                    if f_old > 0.0 && f_new < POROSITY_FLOOR_FRACTION * f_old {
                        yn[0] = volumetric_of_porosity(
                            update,
                            trial.f,
                            nuc,
                            POROSITY_FLOOR_FRACTION * f_old,
                        );
                    }
                }
                // f* ≤ cap, and normality: Δε_v has the sign of σ_m,n+1 (that of σ_m,tr)
                let clamped = yn[0]
                    .min(volumetric_of_porosity(
                        update,
                        trial.f,
                        nuc,
                        model.cap_porosity,
                    ))
                    .clamp(dev_lo, dev_hi);
                if clamped != yn[0] {
                    yn[0] = clamped;
                    f_carried = None;
                }
                let en = eval_with(&yn, f_carried);
                if merit(&en) <= (1.0 - 1e-4 * alpha) * r_old || converged(&en, TOLERANCE) {
                    y = yn;
                    e = en;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                break;
            }
            ok = converged(&e, TOLERANCE);
        }
        if ok || converged(&e, STALL_TOLERANCE) {
            Ok((y, e))
        } else {
            Err((y, e))
        }
    };

    // Predictor: the reduced 2×2 return at σ_y(ε_M,n) without nucleation, which is robust for
    // any trial state; the full Newton then only corrects for hardening and nucleation.
    let sy_n = model.hardening.flow_stress(p.yield_stress, trial.em);
    let mut y0 = Vector3::new(0.0, 0.0, trial.em);
    let predictor = solve_reduced(model, trial, sy_n, 0.0, false);
    // growth alone at the initial flow stress already fails the point: nucleation (more voids)
    // and softening (less strength) can only fail it sooner
    let predictor_failed = matches!(predictor, Ok(Return::Failed { .. })) && h <= 0.0;
    if let Ok(Return::Plastic(pr)) = predictor {
        // (a closed-void predictor is only a start: hardening can keep the voids open)
        let em = (trial.em + (pr.sm * pr.dev + pr.q * pr.deq) / ((1.0 - pr.f) * sy_n)).min(em_max);
        y0 = Vector3::new(pr.dev, pr.deq, em);
    }
    let mut outcome = newton(y0);
    let mut no_root = false;
    // In tension with f > 0 and Δε_q > 0 a root has Δε_v = (3/2) q2 Δε_q ŝ/(2p) > 0 strictly, so
    // an accepted iterate at Δε_v = 0 passed the tolerance only (R1's floor is 1e-16 Δε_q).
    let clamped_at_zero = |o: &Result<(Vector3<f64>, Eval), _>| match o {
        Ok((y, e)) => y[0] <= 0.0 && y[1] > 0.0 && e.f > 0.0,
        Err(_) => true,
    };
    if nucleating && clamped_at_zero(&outcome) {
        // Growth branch: with f_n ≈ 0 and a nucleated ΔF ≪ 1 at high triaxiality, the
        // linearised growth Δε_v ∝ Δε_q sinh(x) f exceeds f itself, so the only admissible root
        // is the one where the voids have grown until σ_m relaxed. The point Δε_v = 0, f = ΔF
        // (the predictor) is a stationary point of the iteration clamped by normality, not a
        // root. The bracket on the plastic multiplier finds the growth root directly; if it
        // fails, the clamped iterate (within tolerance) is kept.
        let em = y0[2];
        let sy = model.hardening.flow_stress(p.yield_stress, em);
        let sys = Reduced::new(model, trial, sy, nucleated(y0[0], em).0);
        if let Some((dev, deq, e)) =
            bracket_reduced(&sys).and_then(|(dev, deq)| sys.newton(dev, deq).ok())
        {
            let work = (trial.sm - k * dev) * dev + (trial.q - 3.0 * g * deq).max(0.0) * deq;
            let em = (trial.em + work / ((1.0 - e.f) * sy)).min(em_max);
            let growth = newton(Vector3::new(dev, deq, em));
            if growth.is_ok() || outcome.is_err() {
                outcome = growth;
            }
        }
    }
    // With a softening matrix R3, (1 − f)(ε_M − ε_M,n) σ_y(ε_M) = W, has two roots, and the
    // solution is the smaller one, which the step reaches continuously from ε_M,n. Newton may
    // converge to the larger, on the falling side of the parabola, σ_y,n + 2H Δε_M < 0 (a
    // 100,000-case property run found one: ε_M = 0.325 instead of 0.224, with a tangent 87 %
    // off the differences of its neighbours). `picard` then brackets the smaller root.
    let past_top = |o: &Result<(Vector3<f64>, Eval), _>| {
        h < 0.0 && matches!(o, Ok((y, _)) if sy_n + 2.0 * h * (y[2] - trial.em) < 0.0)
    };
    if past_top(&outcome) {
        match picard(model, trial, nucleating, em_max) {
            MatrixStrainRoot::Found(y1) => {
                let smaller = newton(y1);
                if smaller.is_ok() && !past_top(&smaller) {
                    outcome = smaller;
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
    }
    if outcome.is_err() {
        // Fallback: secant iteration on ε_M around the robust reduced solve, then Newton.
        match picard(model, trial, nucleating, em_max) {
            MatrixStrainRoot::Found(y1) => outcome = newton(y1),
            MatrixStrainRoot::NoneBelowSofteningBound => no_root = true,
            MatrixStrainRoot::Failed => {}
        }
    }
    let (y, e) = match outcome {
        Ok(v) => v,
        Err((y, e)) => {
            // compaction stalled: accept the closed-void state when the porosity a porous
            // solution would keep there is negligible (f ≈ (1 − (q/σ_y)²)/(2 q1 cosh x) < 1e-20)
            // or the iteration had already driven the voids practically shut
            if trial.sm < 0.0 {
                let dev = volumetric_of_porosity(update, trial.f, 0.0, 0.0);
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
            let at_softening_bound = y[2] >= em_max * (1.0 - 1e-12);
            if at_cap || at_softening_bound || predictor_failed {
                return Ok(Return::Failed { em: y[2] });
            }
            if no_root {
                return Err(MaterialError::NoSolution {
                    solver: "gtn return map (3x3)",
                    reason:
                        "the softening matrix cannot absorb the plastic work of this increment \
                             (R3 has no root below the softening bound)",
                });
            }
            return Err(MaterialError::NotConverged {
                solver: "gtn return map (3x3)",
                iterations: MAX_ITERATIONS,
                residual: e.r.amax(),
            });
        }
    };
    let sensitivity = if want_sensitivity {
        let s = e.j.lu().solve(&(-e.b)).ok_or(MaterialError::NonFinite(
            "gtn consistent tangent (singular 3x3 Jacobian)",
        ))?;
        Some([[s[(0, 0)], s[(0, 1)]], [s[(1, 0)], s[(1, 1)]]])
    } else {
        None
    };
    Ok(Return::Plastic(Plastic {
        dev: y[0],
        deq: y[1],
        em: y[2],
        f: e.f.max(0.0),
        sm: trial.sm - k * y[0],
        q: (trial.q - 3.0 * g * y[1]).max(0.0),
        sy: e.sy,
        fs: e.fs,
        kappa: e.kappa,
        nucleating,
        stress_rate: {
            let sigma = e.sy + trial.sm - k * y[0];
            if nucleating && stress_control && sigma > trial.sigma_max {
                model.nucleation.stress_rate(sigma)
            } else {
                0.0
            }
        },
        sensitivity,
    }))
}

/// Porosity below which compacted voids count as closed (f is then set to 0 exactly).
///
/// The exact compressive solution has f > 0 for any finite step, but f decays like
/// exp(−3 q2 |σ_m|/(2σ_y)); at 1e-100 the voids hold less than a googolth of the volume and the
/// hydrostatic limit (≈ 150 σ_y) would soon underflow f.
pub(crate) const CLOSED_POROSITY: f64 = 1e-100;

/// The closed-void branch of compaction (no hardening, no nucleation): when even f = 1e-100
/// cannot bring the trial mean stress onto the surface, the voids close completely within the
/// step and the rest of the step is von Mises.
///
/// ```text
/// |σ_m,tr − K Δε_v,c| > σ_m,lim(1e-100),  Δε_v,c = Δε_v(f = 0)  ⇒  f = 0, σ_m = σ_m,tr − K Δε_v,c,
/// Δε_q = max(0, (q_tr − σ_y)/(3G)),   Δε_M = (σ_m Δε_v,c + q Δε_q)/σ_y
/// ```
///
/// `force` skips the test (used when the bracketing solve finds no root in compression).
/// `sy` and `nucleated` are the frozen flow stress and nucleated fraction of the reduced solve.
fn closed_voids<C: CoalescenceLaw>(sys: &Reduced<'_, C>, force: bool) -> Option<Return> {
    let trial = &sys.trial;
    if trial.sm >= 0.0 {
        return None;
    }
    let [q1, q2, q3] = sys.q;
    let update = sys.update;
    let sy = sys.sy;
    if !force {
        let dev_limit = volumetric_of_porosity(update, trial.f, sys.nucleated, CLOSED_POROSITY);
        let (fs_limit, _) = sys.coalescence.effective(CLOSED_POROSITY);
        let sm_limit = trial.sm - sys.k * dev_limit;
        // removing (almost) all voids must leave the point in compression, outside the
        // porous surface of f = 1e-100; otherwise the root lies at a larger f
        if sm_limit >= 0.0 {
            return None;
        }
        let t = YieldTerms::new(q1, q2, q3, sm_limit, 0.0, sy, fs_limit);
        if t.phi_ratio <= 0.0 {
            return None;
        }
    }
    let model_bulk = sys.k;
    let model_shear = sys.g;
    let dev = volumetric_of_porosity(update, trial.f, sys.nucleated, 0.0);
    let sm = trial.sm - model_bulk * dev;
    if sm >= 0.0 {
        return None;
    }
    let three_g = 3.0 * model_shear;
    let deq = ((trial.q - sy) / three_g).max(0.0);
    let q = trial.q - three_g * deq;
    let (fs, kappa) = sys.coalescence.effective(0.0);
    Some(Return::Plastic(Plastic {
        dev,
        deq,
        em: trial.em + (sm * dev + q * deq) / sy,
        f: 0.0,
        sm,
        q,
        sy,
        fs,
        kappa,
        nucleating: false,
        stress_rate: 0.0,
        sensitivity: Some([
            [0.0, 0.0],
            [0.0, if deq > 0.0 { 1.0 / three_g } else { 0.0 }],
        ]),
    }))
}

/// Largest 2 q1 f cosh x for which the voids are dilute (see [`dilute_voids`]).
const DILUTE_VOIDS: f64 = 1e-18;
/// Largest growth factor c handled by [`dilute_voids`]; beyond it f_{n+1} = f_n/(1 − c) is
/// near the fold at c = 1 and the general solve decides.
const DILUTE_GROWTH: f64 = 0.5;

/// What [`dilute_voids`] found.
enum Dilute {
    /// The dilute closed form.
    Solved(Return),
    /// Dilute voids with c ≥ 1: backward Euler has no root near f_n (its growth f_n/(1 − c)
    /// has passed the fold), so Newton from the trial state cannot converge.
    PastFold,
    /// Not dilute, or near the fold: the general solve decides.
    No,
}

/// The dilute-void branch (no hardening, no nucleation): voids so small that they change the
/// yield function below rounding, 2 q1 f cosh x ≤ 1e-18, leave the stress at von Mises radial
/// return, and normality then makes their growth linear in f (backward Euler in time):
///
/// ```text
/// Δε_q = (q_tr − σ_y)/(3G),   q = σ_y,   c = (3/2) q1 q2 sinh(x_tr) Δε_q
/// Δε_v = c f_{n+1},   f_{n+1} = f_n/(1 − c)      (|c| ≤ ½, f_{n+1} still dilute)
/// ```
///
/// This is the root of the 2×2 system to rounding (its R1 and R4 at S = (q/σ_y)² + O(1e-18)),
/// without the Newton iterations that the compacted voids of a flyer-plate target (f ~ 1e-35,
/// every plastic step of the compressive pulse) would cost; it also resolves Δε_v relative
/// to f, which an absolute tolerance could not.
fn dilute_voids<C: CoalescenceLaw>(sys: &Reduced<'_, C>) -> Dilute {
    let trial = &sys.trial;
    let [q1, q2, _] = sys.q;
    let sy = sys.sy;
    // cosh x ≥ 1: the cheap test first, so that porous points pay one comparison
    if 2.0 * q1 * trial.f > DILUTE_VOIDS || sys.pinned || trial.q <= sy {
        return Dilute::No;
    }
    let x = 1.5 * q2 * trial.sm / sy;
    // |x| ≤ 40 keeps cosh finite and is far beyond any dilute plastic state
    if x.abs() > 40.0 {
        return Dilute::No;
    }
    let cosh = x.cosh();
    if 2.0 * q1 * trial.f * cosh > DILUTE_VOIDS {
        return Dilute::No;
    }
    let three_g = 3.0 * sys.g;
    let deq = (trial.q - sy) / three_g;
    let growth = 1.5 * q1 * q2 * x.sinh();
    let c = growth * deq;
    if c >= 1.0 {
        return Dilute::PastFold;
    }
    if c.abs() > DILUTE_GROWTH {
        return Dilute::No;
    }
    let f = trial.f / (1.0 - c);
    if 2.0 * q1 * f * cosh > DILUTE_VOIDS {
        return Dilute::No;
    }
    let dev = c * f;
    let sm = trial.sm - sys.k * dev;
    let q = sy;
    let (fs, kappa) = sys.coalescence.effective(f);
    // dΔε_v = f_n/(1 − c)² dc,  dc/dσ_m,tr = (3 q2/(2σ_y)) coth(x) c,  dc/dq_tr = growth/(3G)
    let dev_dc = trial.f / ((1.0 - c) * (1.0 - c));
    let dc_dsm = 1.5 * q2 / sy * 1.5 * q1 * q2 * cosh * deq;
    Dilute::Solved(Return::Plastic(Plastic {
        dev,
        deq,
        em: trial.em + (sm * dev + q * deq) / ((1.0 - f) * sy),
        f,
        sm,
        q,
        sy,
        fs,
        kappa,
        nucleating: false,
        stress_rate: 0.0,
        sensitivity: Some([
            [dev_dc * dc_dsm, dev_dc * growth / three_g],
            [0.0, 1.0 / three_g],
        ]),
    }))
}

/// The closed-void branch with hardening (see [`closed_voids`]): the voids close within the
/// step (Δε_v,c fixed); nucleation is suppressed in such a step (its voids would be closed by
/// the same compression); the rest is von Mises with linear hardening, R3 at f = 0:
///
/// ```text
/// W_v = σ_m Δε_v,c,  Δε_M σ_y(ε_M,n + Δε_M) = W_v + q Δε_q,
/// plastic: q = σ_y,n + H Δε_M,  Δε_q = (q_tr − q)/(3G);   elastic deviator: Δε_q = 0
/// ```
/// `NoSolution` when a softening matrix has no root Δ of Δ(σ_y,n + HΔ) = W_v (the step must
/// be cut); `Failed` with a NaN ε_M when closing the voids would leave the point in tension
/// (not a closed-void step), and `Failed` at ε_M when σ_y falls below its floor.
fn closed_full<H, C, N>(
    model: &Gtn<H, C, N>,
    trial: &Trial,
    dev: f64,
    want: bool,
) -> Result<Return, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    let p = &model.params;
    let h = model.hardening.modulus();
    let three_g = 3.0 * model.shear;
    let sy_n = model.hardening.flow_stress(p.yield_stress, trial.em);
    let sm = trial.sm - model.bulk * dev;
    if sm >= 0.0 {
        // closing every void would put the point in tension: not a closed-void step
        return Ok(Return::Failed { em: f64::NAN });
    }
    let wv = sm * dev;
    // deviator elastic: Δ (σ_y,n + H Δ) = W_v
    let disc = sy_n * sy_n + 4.0 * h * wv;
    if disc < 0.0 {
        // A softening matrix cannot absorb this step's compaction work: the implicit step has
        // no root, as in `picard`'s `NoneBelowSofteningBound`. Not a failure of the point:
        // smaller pieces close the voids at a lower |σ_m| and do less work. Cut finely enough,
        // the path either integrates (f = 0) or softens to the floor, where the point fails by
        // the test below (a 20,000-case property run found a step that failed the point here
        // while 2 pieces integrate it).
        return Err(MaterialError::NoSolution {
            solver: "gtn return map (closed voids)",
            reason: "the softening matrix cannot absorb the compaction work of this increment",
        });
    }
    let mut d = 2.0 * wv / (sy_n + disc.sqrt());
    let (mut deq, mut sens) = (0.0, [[0.0, 0.0], [0.0, 0.0]]);
    if trial.q > sy_n + h * d {
        // plastic deviator: g(Δ) = Δ − W_v/(σ_y,n + HΔ) − (q_tr − σ_y,n − HΔ)/(3G) = 0
        for _ in 0..50 {
            let q = sy_n + h * d;
            let g = d - wv / q - (trial.q - q) / three_g;
            let dg = 1.0 + wv * h / (q * q) + h / three_g;
            let step = g / dg;
            d -= step;
            if step.abs() <= 1e-15 * d.abs() {
                break;
            }
        }
        let q = sy_n + h * d;
        deq = (trial.q - q) / three_g;
        let dg = 1.0 + wv * h / (q * q) + h / three_g;
        let dd_dq = 1.0 / (three_g * dg);
        let dd_dsm = dev / (q * dg);
        sens = [
            [0.0, 0.0],
            [-h * dd_dsm / three_g, (1.0 - h * dd_dq) / three_g],
        ];
    }
    let em = trial.em + d;
    let sy = model.hardening.flow_stress(p.yield_stress, em);
    if !(sy >= MIN_FLOW_STRESS_FRACTION * p.yield_stress && deq >= 0.0 && d.is_finite()) {
        return Ok(Return::Failed { em });
    }
    let (fs, kappa) = model.coalescence.effective(0.0);
    Ok(Return::Plastic(Plastic {
        dev,
        deq,
        em,
        f: 0.0,
        sm,
        q: trial.q - three_g * deq,
        sy,
        fs,
        kappa,
        nucleating: false,
        stress_rate: 0.0,
        sensitivity: want.then_some(sens),
    }))
}

/// Fixed-point start for the full system: alternate the reduced 2×2 return at frozen
/// (σ_y, ΔF) with the updates of ε_M (R3) and of the nucleated fraction.
///
/// ```text
/// (Δε_v, Δε_q, f)_k = reduced(σ_y(ε_M,k), ΔF_k),   ε_M,k+1 = ε_M,n + W_k/((1 − f_k) σ_y(ε_M,k))
/// ΔF = F(ε_M) − F(ε_M,n) (exponential)  or  A(ε_M)(ε_M − ε_M,n) (backward Euler)
/// ```
fn picard<H, C, N>(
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
    // secant iteration on g(ε_M) = G(ε_M) − ε_M (the plain fixed point can contract slowly
    // when nucleated voids feed compaction work back into ε_M)
    let tol = |x: f64| 1e-13 * (1.0 + x.abs());
    let Some((first, y_first)) = map(trial.em) else {
        return MatrixStrainRoot::Failed;
    };
    let g_first = first - trial.em;
    if g_first.abs() <= tol(trial.em) {
        return MatrixStrainRoot::Found(y_first);
    }
    let (mut x0, mut g0) = (trial.em, g_first);
    let mut x1 = first;
    for _ in 0..30 {
        let Some((gx, y)) = map(x1) else { break };
        let g1 = gx - x1;
        if g1.abs() <= tol(x1) {
            return MatrixStrainRoot::Found(y);
        }
        let slope = (g1 - g0) / (x1 - x0);
        let x2 = x1 - g1 / slope;
        if !(slope.is_finite() && slope != 0.0 && x2.is_finite() && x2 >= trial.em && x2 <= em_max)
        {
            break;
        }
        (x0, g0, x1) = (x1, g1, x2);
    }
    // Illinois regula falsi on the bracket [ε_M,n, ε_up]: g(ε_M,n) = W/((1−f)σ_y) ≥ 0 and g
    // falls below zero once σ_y Δε_M exceeds the plastic work (or the step cannot be solved)
    let g_at = |x: f64| -> (f64, Option<Vector3<f64>>) {
        match map(x) {
            Some((gx, y)) => (gx - x, Some(y)),
            None => (-1.0, None),
        }
    };
    let (mut a, mut ga) = (trial.em, g_first);
    let mut width = g_first.max(1e-12);
    let (mut b, mut gb);
    loop {
        b = (trial.em + 2.0 * width).min(em_max);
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
        match lowest_point(&g_at, trial.em, em_max) {
            Some((x, gx)) if gx < 0.0 => (b, gb) = (x, gx),
            Some(_) => return MatrixStrainRoot::NoneBelowSofteningBound,
            None => return MatrixStrainRoot::Failed,
        }
    }
    let mut side = 0;
    for _ in 0..200 {
        let c = (a * gb - b * ga) / (gb - ga);
        let c = if c.is_finite() && c > a && c < b {
            c
        } else {
            0.5 * (a + b)
        };
        let (gc, y) = g_at(c);
        if gc.abs() <= tol(c) || (b - a) <= tol(c) {
            return y.map_or(MatrixStrainRoot::Failed, MatrixStrainRoot::Found);
        }
        if gc > 0.0 {
            a = c;
            ga = gc;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = c;
            gb = gc;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    MatrixStrainRoot::Failed
}

/// What the scalar fallback on ε_M ([`picard`]) found.
enum MatrixStrainRoot {
    /// A start (Δε_v, Δε_q, ε_M) for the full Newton iteration.
    Found(Vector3<f64>),
    /// g(ε_M) > 0 on all of [ε_M,n, ε_M,max]: the implicit step has no solution.
    NoneBelowSofteningBound,
    /// An inner reduced return failed, or the iteration did not settle.
    Failed,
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
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let g = |x: f64| -> Option<f64> {
        let (gx, y) = g_at(x);
        y.map(|_| gx)
    };
    let (mut a, mut b) = (a, b);
    let mut c = b - INV_PHI * (b - a);
    let mut d = a + INV_PHI * (b - a);
    let (mut gc, mut gd) = (g(c)?, g(d)?);
    let width = b - a;
    while b - a > 1e-9 * width && gc >= 0.0 && gd >= 0.0 {
        if gc < gd {
            (b, d, gd) = (d, c, gc);
            c = b - INV_PHI * (b - a);
            gc = g(c)?;
        } else {
            (a, c, gc) = (c, d, gd);
            d = a + INV_PHI * (b - a);
            gd = g(d)?;
        }
    }
    Some(if gc < gd { (c, gc) } else { (d, gd) })
}

/// Von Mises radial return, the exact f ≡ 0 branch (theory B.7).
///
/// ```text
/// Δε_q = (q_tr − σ_y(ε_M,n))/(3G + H),  Δε_v = 0,  Δε_M = Δε_q,
/// dΔε_q/dq_tr = 1/(3G + H),  dΔε_q/dσ_m,tr = 0
/// ```
fn radial_return<H, C, N>(model: &Gtn<H, C, N>, trial: &Trial) -> Result<Return, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    let p = &model.params;
    let h = model.hardening.modulus();
    let stiffness = 3.0 * model.shear + h;
    if stiffness <= 0.0 {
        // H ≤ −3G: the local problem has no unique solution (snap-back of the matrix)
        return Ok(Return::Failed { em: trial.em });
    }
    let sy_n = model.hardening.flow_stress(p.yield_stress, trial.em);
    let deq = (trial.q - sy_n) / stiffness;
    let em = trial.em + deq;
    let sy = model.hardening.flow_stress(p.yield_stress, em);
    if sy < MIN_FLOW_STRESS_FRACTION * p.yield_stress {
        return Ok(Return::Failed { em });
    }
    let (fs, kappa) = model.coalescence.effective(0.0);
    Ok(Return::Plastic(Plastic {
        dev: 0.0,
        deq,
        em,
        f: 0.0,
        sm: trial.sm,
        q: sy,
        sy,
        fs,
        kappa,
        nucleating: false,
        stress_rate: 0.0,
        sensitivity: Some([[0.0, 0.0], [0.0, 1.0 / stiffness]]),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gtn::test_support::{seed_steel, uniform};
    use crate::gtn::{
        Coalescence, GtnParameters, NoCoalescence, NoHardening, NoNucleation, TvergaardNeedleman,
    };

    fn params(backward_euler: bool) -> GtnParameters {
        let mut p = seed_steel();
        if backward_euler {
            p.porosity_update = PorosityUpdate::BackwardEuler;
        }
        p
    }

    /// A tensile trial outside the surface: x_tr, f_n and the overshoot of q_tr over the
    /// surface's q at (σ_m,tr, f_n), as a fraction of σ_y.
    fn trial(sy: f64, q2: f64, x: f64, f: f64, over: f64, d: f64) -> Trial {
        Trial {
            sm: x * sy / (1.5 * q2),
            q: sy * (d.max(0.0).sqrt() + over),
            em: 0.0,
            f,
            sigma_max: sy,
            exp_pair: None,
        }
    }

    /// The scalar root against the 2×2 Newton from the radial start (the formulation of theory
    /// A.5 itself), and its sensitivities against central differences of the root and against
    /// −J⁻¹B of the 2×2 system at that root.
    fn check_against_full<C: CoalescenceLaw>(model: &Gtn<NoHardening, C, NoNucleation>) -> usize {
        let p = &model.params;
        let sy = p.yield_stress;
        let mut next = uniform(0x2545_f491_4f6c_dd1d);
        let mut compared = 0;
        for _ in 0..2000 {
            let x = 4.0 * next();
            let f = 10f64.powf(-4.0 + 3.5 * next());
            let over = 10f64.powf(-4.0 + 3.5 * next());
            let (fs, _) = model.coalescence.effective(f);
            let d = 1.0 + p.q3 * fs * fs - 2.0 * p.q1 * fs * x.cosh();
            let t = trial(sy, p.q2, x, f, over, d);
            let sys = Reduced::new(model, &t, sy, 0.0);
            let Some(root) = sys.normal_root() else {
                continue;
            };
            let (dev0, deq0) = sys.radial_start();
            let Ok((dev, deq, e)) = sys.newton(dev0, deq0) else {
                panic!("the 2×2 Newton fails where the scalar root exists: {t:?}");
            };
            let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs().max(1e-300);
            assert!(
                close(root.dev, dev, 1e-11) && close(root.surface.deq, deq, 1e-11),
                "{t:?}: scalar ({:e}, {:e}) vs 2×2 ({dev:e}, {deq:e})",
                root.dev,
                root.surface.deq
            );
            assert!(close(root.surface.f, e.f, 1e-13), "{t:?}");
            let Some(s) = sys.normal_sensitivity(&root) else {
                panic!("{t:?}: the evaluation at the scalar root does not confirm it");
            };
            // central differences of the scalar root itself (independent of both Jacobians),
            // and −J⁻¹B of the 2×2 system (whose cancellation leaves ~1e-8 near q ≈ q_tr)
            let step = 1e-5 * t.sm.abs().max(t.q);
            let root_at = |c: usize, sign: f64| {
                let mut tc = t;
                if c == 0 {
                    tc.sm += sign * step;
                } else {
                    tc.q += sign * step;
                }
                let r = Reduced::new(model, &tc, sy, 0.0).normal_root().unwrap();
                [r.dev, r.surface.deq]
            };
            // c indexes the trial variable in three places (s, B and the differences)
            #[allow(clippy::needless_range_loop)]
            for c in 0..2 {
                let column = solve2(&e.j, &(-e.b.column(c).into_owned())).unwrap();
                let (plus, minus) = (root_at(c, 1.0), root_at(c, -1.0));
                let scale = column.amax();
                for r in 0..2 {
                    let fd = (plus[r] - minus[r]) / (2.0 * step);
                    assert!(
                        (s[r][c] - fd).abs() <= 1e-6 * scale
                            && (s[r][c] - column[r]).abs() <= 1e-6 * scale,
                        "{t:?}: sensitivity ({r}, {c}) {:e} vs differences {fd:e}, 2×2 {:e}",
                        s[r][c],
                        column[r]
                    );
                }
            }
            compared += 1;
        }
        compared
    }

    #[test]
    fn normal_root_works() {
        for backward_euler in [false, true] {
            let plain =
                Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(params(backward_euler))
                    .unwrap();
            assert!(check_against_full(&plain) > 1000);
        }
        // past f_c, where f* = f_c + κ (f − f_c)
        let mut p = params(false);
        p.coalescence = Some(Coalescence {
            critical_porosity: 0.02,
            failure_porosity: 0.25,
        });
        let tn = Gtn::<NoHardening, TvergaardNeedleman, NoNucleation>::new(p).unwrap();
        assert!(check_against_full(&tn) > 500);
    }

    #[test]
    fn normal_root_handles_errors() {
        let model = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(params(false)).unwrap();
        let sy = model.params.yield_stress;
        let none = |t: Trial| Reduced::new(&model, &t, sy, 0.0).normal_root().is_none();
        // compaction, q_tr = 0 (pinned), far outside (x > 30), near the apex (D ≤ ¼)
        assert!(none(trial(sy, 1.0, -1.0, 0.01, 0.1, 1.0)));
        assert!(none(Trial {
            q: 0.0,
            ..trial(sy, 1.0, 1.0, 0.01, 0.0, 0.0)
        }));
        assert!(none(trial(sy, 1.0, 31.0, 0.01, 0.1, 0.0)));
        assert!(none(trial(sy, 1.0, 3.0, 0.1, 0.1, 0.0)));
        // NaN input is refused, not iterated
        assert!(none(Trial {
            f: f64::NAN,
            ..trial(sy, 1.0, 1.0, 0.01, 0.1, 0.9)
        }));
        // a pair that belongs to another x is not used
        let t = trial(sy, 1.0, 2.0, 0.01, 0.05, 1.0 - 0.03 * 2f64.cosh());
        let wrong = Trial {
            exp_pair: Some(ExpPair {
                x: 1.0,
                exp_x: 1f64.exp(),
                exp_minus_x: (-1f64).exp(),
            }),
            ..t
        };
        let a = Reduced::new(&model, &t, sy, 0.0).normal_root().unwrap();
        let b = Reduced::new(&model, &wrong, sy, 0.0).normal_root().unwrap();
        assert_eq!((a.dev, a.surface.deq), (b.dev, b.surface.deq));
    }
}
