//! The local solve for the jump increment at a decohering crack (theory D.4).
//!
//! Both options work in traction space: a jump increment `Δ[u]` relaxes the trial traction by
//!
//! ```text
//! τ = τ_tr − A^e(n) Δ[u] / L_e,   A^e(n) = G I + (λ + G) n⊗n        (theory A.1, D.4)
//! ```
//! and the increment is fixed by the decohesion condition `τ_e(τ) = g(ū + Δū)`.

use super::softening::LinearSoftening;
use super::traction::{effective_traction, effective_traction_gradient, Traction};
use crate::elasticity::IsotropicElasticity;
use crate::error::MaterialError;
use crate::solvers::{bracketed_newton, ScalarRoot};
use nalgebra::{Matrix3, Vector3};

/// The cohesive law of one crack: strengths and softening after onset.
///
/// ```text
/// τ_e = sqrt((<τ_n>/τ_n0)² + (τ_t/τ_t0)²),   g(ū) = max(0, 1 − S_m ū),   ū̇ = [u̇]_n + b |[u̇]_t|
/// ```
/// Source: theory D.2, D.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CohesiveLaw {
    /// Normal strength τ_n0 (Pa).
    pub normal_strength: f64,
    /// Shear strength τ_t0 (Pa).
    pub shear_strength: f64,
    /// Softening slope S_m (1/m).
    pub softening_slope: f64,
    /// Mode-mixity parameter b.
    pub mixity: f64,
}

impl CohesiveLaw {
    /// Effective traction `τ_e` of a traction with this law's strengths (theory D.2).
    pub fn effective_traction(&self, traction: &Traction) -> f64 {
        effective_traction(traction, self.normal_strength, self.shear_strength)
    }

    /// The softening function of this law.
    pub fn softening(&self) -> LinearSoftening {
        LinearSoftening {
            slope: self.softening_slope,
        }
    }
}

/// Result of the local jump solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JumpSolution {
    /// Jump increment `Δ[u]` (m).
    pub jump_increment: Vector3<f64>,
    /// Traction at the end of the solve, `τ_tr − A^e Δ[u]/L_e` (Pa).
    pub traction: Vector3<f64>,
    /// Effective separation increment `Δū` (m).
    pub separation_increment: f64,
    /// True when the softening reached `g = 0` (full separation) in this solve.
    pub separated: bool,
    /// True when the separation was forced: no jump along the fixed mode m could bring the
    /// traction back to the surface (mixed loading, option F only).
    pub forced: bool,
    /// `dΔ[u]/dτ_tr` at the solution (zero when separated or elastic).
    pub jacobian: Matrix3<f64>,
    /// Iterations of the scalar solve.
    pub iterations: usize,
}

impl JumpSolution {
    fn elastic(trial: &Vector3<f64>) -> Self {
        Self {
            jump_increment: Vector3::zeros(),
            traction: *trial,
            separation_increment: 0.0,
            separated: false,
            forced: false,
            jacobian: Matrix3::zeros(),
            iterations: 0,
        }
    }
}

/// Tolerance on the dimensionless decohesion residual `τ_e − g`.
const RESIDUAL_TOLERANCE: f64 = 1e-14;
/// Evaluations of the bracketed Newton iteration at most.
const NEWTON_ITERATIONS: usize = 200;

/// Fixed-mode (F) return: `Δ[u] = Δu m` with `Δu ≥ 0` (theory D.4, option F).
///
/// ```text
/// τ(Δu) = τ_tr − Δu A^e m / L_e,    A^e m = G m + (λ+G)(m·n) n
/// F(Δu) = τ_e(τ(Δu)) − g(ū + κ_m Δu) = 0,    κ_m = m·n + b |m − (m·n) n|
/// dΔu/dτ_tr = v / (v·A^e m/L_e − S_m κ_m),   v = ∂τ_e/∂τ
/// ```
/// F is convex in Δu, so the first root lies left of the minimiser of F. If F is still
/// decreasing when `g` reaches 0, the solve stops at full separation (`separated = true`,
/// `Δu = (1/S_m − ū)/κ_m`). If F has an interior minimum above 0 (the traction has drifted
/// so that no jump along m reaches the shrinking surface, possible in mixed loading near the
/// end of softening) the crack separates too, flagged `forced`. `m` must be a unit vector
/// with `m·n ≥ 0`.
#[allow(clippy::too_many_arguments)]
pub fn fixed_mode_return(
    elasticity: &IsotropicElasticity,
    law: &CohesiveLaw,
    normal: &Vector3<f64>,
    mode: &Vector3<f64>,
    trial_traction: &Vector3<f64>,
    separation: f64,
    effective_length: f64,
) -> Result<JumpSolution, MaterialError> {
    let softening = law.softening();
    let mn = mode.dot(normal);
    let kappa = mn + law.mixity * (mode - mn * normal).norm();
    let w = (elasticity.shear() * mode + (elasticity.lame() + elasticity.shear()) * mn * normal)
        / effective_length;
    let traction_at = |du: f64| Traction::from_vector(&(trial_traction - du * w), normal);
    let residual = |du: f64| {
        law.effective_traction(&traction_at(du)) - softening.strength(separation + kappa * du)
    };
    if residual(0.0) <= RESIDUAL_TOLERANCE {
        return Ok(JumpSolution::elastic(trial_traction));
    }
    let du_max = ((softening.full_separation() - separation) / kappa).max(0.0);
    let slope = law.softening_slope * kappa;
    let derivative = |du: f64| {
        let v = effective_traction_gradient(
            &traction_at(du),
            normal,
            law.normal_strength,
            law.shear_strength,
        );
        -v.dot(&w) + slope
    };
    // F is convex in Δu (a norm of an affine traction minus an affine strength), so the first
    // root, if any, lies before the minimiser of F; without a root the crack separates.
    let mut hi = du_max;
    if residual(hi) > 0.0 && derivative(hi) > 0.0 {
        let (mut a, mut b) = (0.0, du_max);
        for _ in 0..200 {
            let mid = 0.5 * (a + b);
            if derivative(mid) > 0.0 {
                b = mid;
            } else {
                a = mid;
            }
            if b - a <= 4.0 * f64::EPSILON * du_max {
                break;
            }
        }
        hi = b;
        if residual(hi) > 0.0 {
            // F has an interior minimum above zero: no jump along m brings the traction back
            // to the shrinking surface (mixed loading near the end of softening). The crack
            // cannot hold the traction: it separates (reported as a forced separation).
            return Ok(JumpSolution {
                jump_increment: hi * mode,
                traction: trial_traction - hi * w,
                separation_increment: (softening.full_separation() - separation).max(0.0),
                separated: true,
                forced: true,
                jacobian: Matrix3::zeros(),
                iterations: 1,
            });
        }
    }
    if residual(hi) > 0.0 {
        return Ok(JumpSolution {
            jump_increment: du_max * mode,
            traction: trial_traction - du_max * w,
            separation_increment: kappa * du_max,
            separated: true,
            forced: false,
            jacobian: Matrix3::zeros(),
            iterations: 1,
        });
    }
    let root = bracketed_newton(
        |du| (residual(du), derivative(du)),
        0.0,
        hi,
        RESIDUAL_TOLERANCE,
        NEWTON_ITERATIONS,
        "decohesion fixed-mode return",
    )?;
    let (du, iterations) = (root.x, root.iterations);
    let t = traction_at(du);
    let v = effective_traction_gradient(&t, normal, law.normal_strength, law.shear_strength);
    let denominator = v.dot(&w) - slope;
    let jacobian = if denominator != 0.0 {
        mode * (v / denominator).transpose()
    } else {
        Matrix3::zeros()
    };
    Ok(JumpSolution {
        jump_increment: du * mode,
        traction: t.vector(normal),
        separation_increment: kappa * du,
        separated: false,
        forced: false,
        jacobian,
        iterations,
    })
}

/// Associated (A) return: `[u̇] = λ̇ ∂(τ_e²)/∂τ` (theory D.4, option A).
///
/// With `α = 2Δλ/L_e` each mode is a radial return:
///
/// ```text
/// τ_n = τ_n,tr/(1 + α M/τ_n0²)   (τ_n,tr > 0; else τ_n = τ_n,tr, no opening)
/// τ_t = τ_t,tr/(1 + α G/τ_t0²)
/// Δ[u] = L_e α ( <τ_n> n/τ_n0² + τ_t(vec)/τ_t0² ),   Δū = Δ[u]_n + b |Δ[u]_t|
/// F(α) = τ_e − g(ū + Δū) = 0
/// ```
/// Full separation within the solve happens iff `ū + L_e(<τ_n,tr>/M + b τ_t,tr/G) ≥ 1/S_m`
/// (the residual decreases and is still `τ_e > 0` when `g` reaches 0).
pub fn associated_return(
    elasticity: &IsotropicElasticity,
    law: &CohesiveLaw,
    normal: &Vector3<f64>,
    trial_traction: &Vector3<f64>,
    separation: f64,
    effective_length: f64,
) -> Result<JumpSolution, MaterialError> {
    let softening = law.softening();
    let le = effective_length;
    let trial = Traction::from_vector(trial_traction, normal);
    if law.effective_traction(&trial) - softening.strength(separation) <= RESIDUAL_TOLERANCE {
        return Ok(JumpSolution::elastic(trial_traction));
    }
    let ray = AssociatedRay::new(elasticity, law, &trial, le);
    let remaining = softening.full_separation() - separation;
    let reachable = le
        * (trial.normal.max(0.0) / elasticity.p_wave()
            + law.mixity * ray.shear_tr / elasticity.shear());
    let (alpha, iterations, separated) = if reachable >= remaining {
        let root = ray.separation(remaining)?;
        (root.x, root.iterations, true)
    } else {
        let root = ray.decohesion(law.softening_slope, separation)?;
        (root.x, root.iterations, false)
    };
    let p = ray.at(alpha);
    let (tn0, tt0) = (ray.tn0, ray.tt0);
    let jump_increment = le * alpha * (p.x / tn0 * normal + p.at * trial.shear / (tt0 * tt0));
    let traction = Traction {
        normal: if ray.opening {
            p.an * trial.normal
        } else {
            trial.normal
        },
        shear: p.at * trial.shear,
    };
    let jacobian = if separated {
        Matrix3::zeros()
    } else {
        ray.jacobian(&trial, normal, alpha, &p, law.softening_slope)
    };
    Ok(JumpSolution {
        jump_increment,
        traction: traction.vector(normal),
        separation_increment: if separated { remaining } else { p.dubar },
        separated,
        forced: false,
        jacobian,
        iterations,
    })
}

/// The ray of the associated return: both modes relax radially with `α = 2Δλ/L_e`
/// (see [`associated_return`]), in the normalised tractions `x = <τ_n>/τ_n0`, `y = |τ_t|/τ_t0`.
struct AssociatedRay {
    tn0: f64,
    tt0: f64,
    /// Mode-mixity parameter b.
    b: f64,
    le: f64,
    /// M/τ_n0² and G/τ_t0².
    kn: f64,
    kt: f64,
    /// Whether the trial traction opens the crack (τ_n,tr > 0).
    opening: bool,
    /// x and y of the trial traction, and |τ_t,tr| with its direction.
    xtr: f64,
    ytr: f64,
    shear_tr: f64,
    t_hat: Vector3<f64>,
}

/// One point of the [`AssociatedRay`]: the relaxation factors, x(α), y(α), Δū(α) and their
/// α-derivatives.
struct RayPoint {
    an: f64,
    at: f64,
    x: f64,
    y: f64,
    dx: f64,
    dy: f64,
    dubar: f64,
    ddubar: f64,
}

impl AssociatedRay {
    fn new(elasticity: &IsotropicElasticity, law: &CohesiveLaw, trial: &Traction, le: f64) -> Self {
        let (tn0, tt0) = (law.normal_strength, law.shear_strength);
        let shear_tr = trial.shear.norm();
        Self {
            tn0,
            tt0,
            b: law.mixity,
            le,
            kn: elasticity.p_wave() / (tn0 * tn0),
            kt: elasticity.shear() / (tt0 * tt0),
            opening: trial.normal > 0.0,
            xtr: trial.normal.max(0.0) / tn0,
            ytr: shear_tr / tt0,
            shear_tr,
            t_hat: if shear_tr > 0.0 {
                trial.shear / shear_tr
            } else {
                Vector3::zeros()
            },
        }
    }

    /// x(α), y(α), Δū(α) and their α-derivatives.
    ///
    /// ```text
    /// x = x_tr/(1 + α k_n),   y = y_tr/(1 + α k_t),   Δū = L_e α (x/τ_n0 + b y/τ_t0)
    /// ```
    fn at(&self, alpha: f64) -> RayPoint {
        let (tn0, tt0, b, le) = (self.tn0, self.tt0, self.b, self.le);
        let an = 1.0 / (1.0 + alpha * self.kn);
        let at = 1.0 / (1.0 + alpha * self.kt);
        let x = an * self.xtr;
        let y = at * self.ytr;
        let dx = -x * an * self.kn;
        let dy = -y * at * self.kt;
        let dubar = le * alpha * (x / tn0 + b * y / tt0);
        let ddubar = le * ((x / tn0 + b * y / tt0) + alpha * (dx / tn0 + b * dy / tt0));
        RayPoint {
            an,
            at,
            x,
            y,
            dx,
            dy,
            dubar,
            ddubar,
        }
    }

    /// Full separation within the solve: the α with Δū(α) = 1/S_m − ū (Δū increases with α).
    fn separation(&self, remaining: f64) -> Result<ScalarRoot, MaterialError> {
        let hi = self.bracket(
            |a| remaining - self.at(a).dubar,
            "decohesion associated separation bracket",
        )?;
        bracketed_newton(
            |a| {
                let s = self.at(a);
                (remaining - s.dubar, -s.ddubar)
            },
            0.0,
            hi,
            1e-15 * remaining.max(f64::MIN_POSITIVE),
            NEWTON_ITERATIONS,
            "decohesion associated separation",
        )
    }

    /// The return onto the shrinking surface: the root α of F(α) = τ_e(α) − (1 − S_m (ū + Δū)).
    fn decohesion(&self, slope: f64, separation: f64) -> Result<ScalarRoot, MaterialError> {
        let residual = |a: f64| {
            let s = self.at(a);
            let te = s.x.hypot(s.y);
            let f = te - (1.0 - slope * (separation + s.dubar));
            let dte = if te > 0.0 {
                (s.x * s.dx + s.y * s.dy) / te
            } else {
                0.0
            };
            (f, dte + slope * s.ddubar)
        };
        let hi = self.bracket(|a| residual(a).0, "decohesion associated bracket")?;
        bracketed_newton(
            residual,
            0.0,
            hi,
            RESIDUAL_TOLERANCE,
            NEWTON_ITERATIONS,
            "decohesion associated return",
        )
    }

    /// The upper end of a bracket of g from `1/max(k_n, k_t)` by doubling, until g ≤ 0.
    fn bracket(&self, g: impl Fn(f64) -> f64, solver: &'static str) -> Result<f64, MaterialError> {
        let mut hi = 1.0 / self.kn.max(self.kt);
        let mut doublings = 0;
        while g(hi) > 0.0 {
            hi *= 2.0;
            doublings += 1;
            if doublings > 2000 {
                return Err(MaterialError::NotConverged {
                    solver,
                    iterations: doublings,
                    residual: g(hi),
                });
            }
        }
        Ok(hi)
    }

    /// `dΔ[u]/dτ_tr` at the root α, by implicit differentiation of F(α; τ_tr) = 0:
    ///
    /// ```text
    /// dΔ[u]/dτ_tr = ∂Δ[u]/∂τ_tr|_α − (∂Δ[u]/∂α) ⊗ (∂F/∂τ_tr)/(∂F/∂α)
    /// ```
    fn jacobian(
        &self,
        trial: &Traction,
        normal: &Vector3<f64>,
        alpha: f64,
        p: &RayPoint,
        slope: f64,
    ) -> Matrix3<f64> {
        let (tn0, tt0, b, le) = (self.tn0, self.tt0, self.b, self.le);
        let RayPoint {
            an, at, x, y, dx, ..
        } = *p;
        let nn = normal * normal.transpose();
        let te = x.hypot(y);
        let dx_dtr = if self.opening {
            an / tn0 * normal
        } else {
            Vector3::zeros()
        };
        let dy_dtr = at / tt0 * self.t_hat;
        let dte_da = if te > 0.0 {
            (x * dx + y * p.dy) / te
        } else {
            0.0
        };
        let df_da = dte_da + slope * p.ddubar;
        let df_dtr = if te > 0.0 {
            (x * dx_dtr + y * dy_dtr) / te
        } else {
            Vector3::zeros()
        } + slope * le * alpha * (dx_dtr / tn0 + b * dy_dtr / tt0);
        let du_dtr_fixed = le
            * alpha
            * (if self.opening { an / (tn0 * tn0) } else { 0.0 } * nn
                + at / (tt0 * tt0) * (Matrix3::identity() - nn));
        let dat = -at * at * self.kt;
        let du_da = le * (x / tn0 * normal + at * trial.shear / (tt0 * tt0))
            + le * alpha * (dx / tn0 * normal + dat * trial.shear / (tt0 * tt0));
        du_dtr_fixed - du_da * (df_dtr / df_da).transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn setup() -> (IsotropicElasticity, CohesiveLaw) {
        (
            IsotropicElasticity::new(207e9, 0.3).unwrap(),
            CohesiveLaw {
                normal_strength: 5e8,
                shear_strength: 4e8,
                softening_slope: 1e4,
                mixity: 1.5,
            },
        )
    }

    fn fd_jacobian(
        solve: impl Fn(&Vector3<f64>) -> Vector3<f64>,
        t: &Vector3<f64>,
    ) -> Matrix3<f64> {
        let mut j = Matrix3::zeros();
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = 1e-4 * t.norm();
            let d = (solve(&(t + e)) - solve(&(t - e))) / (2.0 * e[k]);
            j.set_column(k, &d);
        }
        j
    }

    #[test]
    fn fixed_mode_return_works() {
        let (el, law) = setup();
        let n = Vector3::x();
        let m = Vector3::new(0.8, 0.6, 0.0);
        let trial = Vector3::new(4.6e8, 1.2e8, 0.3e8);
        let ubar = 2e-5;
        let s = fixed_mode_return(&el, &law, &n, &m, &trial, ubar, 0.002).unwrap();
        assert!(!s.separated);
        let t = Traction::from_vector(&s.traction, &n);
        // On the decohesion surface at the new separation.
        assert_relative_eq!(
            law.effective_traction(&t),
            1.0 - 1e4 * (ubar + s.separation_increment),
            epsilon = 1e-13
        );
        // The traction is relaxed by A^e Δ[u]/L_e.
        let ae = el.shear() * Matrix3::identity() + (el.lame() + el.shear()) * n * n.transpose();
        assert_relative_eq!(
            s.traction,
            trial - ae * s.jump_increment / 0.002,
            max_relative = 1e-12
        );
        let fd = fd_jacobian(
            |tr| {
                fixed_mode_return(&el, &law, &n, &m, tr, ubar, 0.002)
                    .unwrap()
                    .jump_increment
            },
            &trial,
        );
        assert_relative_eq!(s.jacobian, fd, max_relative = 1e-6, epsilon = 1e-20);
    }

    #[test]
    fn associated_return_works() {
        let (el, law) = setup();
        let n = Vector3::x();
        let trial = Vector3::new(4.6e8, 1.2e8, -0.3e8);
        let ubar = 2e-5;
        let s = associated_return(&el, &law, &n, &trial, ubar, 0.002).unwrap();
        assert!(!s.separated);
        let t = Traction::from_vector(&s.traction, &n);
        assert_relative_eq!(
            law.effective_traction(&t),
            1.0 - 1e4 * (ubar + s.separation_increment),
            epsilon = 1e-13
        );
        let ae = el.shear() * Matrix3::identity() + (el.lame() + el.shear()) * n * n.transpose();
        assert_relative_eq!(
            s.traction,
            trial - ae * s.jump_increment / 0.002,
            max_relative = 1e-12
        );
        // Associated: the jump is parallel to ∂τ_e²/∂τ at the end of the step.
        let v = effective_traction_gradient(&t, &n, 5e8, 4e8);
        assert_relative_eq!(s.jump_increment.normalize(), v.normalize(), epsilon = 1e-12);
        let fd = fd_jacobian(
            |tr| {
                associated_return(&el, &law, &n, tr, ubar, 0.002)
                    .unwrap()
                    .jump_increment
            },
            &trial,
        );
        assert_relative_eq!(s.jacobian, fd, max_relative = 1e-6, epsilon = 1e-20);
    }

    #[test]
    fn return_map_handles_errors() {
        let (el, law) = setup();
        let n = Vector3::x();
        // Inside the surface: no jump.
        let s =
            fixed_mode_return(&el, &law, &n, &n, &Vector3::new(1e8, 0.0, 0.0), 0.0, 0.002).unwrap();
        assert_eq!(s.jump_increment, Vector3::zeros());
        // Compression does not decohere.
        let s =
            associated_return(&el, &law, &n, &Vector3::new(-9e8, 0.0, 0.0), 0.0, 0.002).unwrap();
        assert_eq!(s.jump_increment, Vector3::zeros());
        // A huge trial separates the crack within the solve in both options.
        let big = Vector3::new(1e11, 0.0, 0.0);
        let s = fixed_mode_return(&el, &law, &n, &n, &big, 0.0, 0.002).unwrap();
        assert!(s.separated);
        assert_relative_eq!(s.separation_increment, 1e-4, max_relative = 1e-14);
        let s = associated_return(&el, &law, &n, &big, 0.0, 0.002).unwrap();
        assert!(s.separated);
        assert_relative_eq!(s.jump_increment[0], 1e-4, max_relative = 1e-12);
        // Fixed m = n cannot relax a shear traction above the remaining strength: forced
        // separation, flagged.
        let s = fixed_mode_return(&el, &law, &n, &n, &Vector3::new(6e8, 3e8, 0.0), 5e-5, 0.002)
            .unwrap();
        assert!(s.separated && s.forced);
        let s = fixed_mode_return(&el, &law, &n, &n, &big, 0.0, 0.002).unwrap();
        assert!(s.separated && !s.forced);
        // NaN input is reported, not propagated.
        assert!(matches!(
            fixed_mode_return(
                &el,
                &law,
                &n,
                &n,
                &Vector3::new(f64::NAN, 0.0, 0.0),
                0.0,
                0.002
            ),
            Err(MaterialError::NonFinite(_))
        ));
    }
}
