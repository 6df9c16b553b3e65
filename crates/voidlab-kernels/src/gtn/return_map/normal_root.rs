//! The scalar route of the reduced return: R2 = 0 solved for q, which leaves the normality
//! residual h(Δε_v) on the yield surface, solved by Halley's method (theory A.5).

use super::porosity_update::{explicit_porosity, porosity_curvature};
use super::reduced::Reduced;
use super::trial::ExpPair;
use super::TOLERANCE;
use crate::elementary;
use crate::gtn::porosity::CoalescenceLaw;

/// Iteration limit of [`Reduced::normal_root`] (Halley needs 2 or 3 from Δε_v = 0).
const NORMAL_ROOT_ITERATIONS: usize = 8;
/// Largest relative step of [`Reduced::normal_root`] taken as its last one.
const NORMAL_ROOT_STEP: f64 = 1e-4;
/// The point on the yield surface at one Δε_v (see [`Reduced::surface`]).
pub(super) struct Surface {
    /// Porosity f and df/dΔε_v.
    pub(super) f: f64,
    pub(super) df: f64,
    /// f* and κ = df*/df.
    pub(super) fs: f64,
    pub(super) kappa: f64,
    /// cosh x and sinh x.
    pub(super) ch: f64,
    pub(super) sh: f64,
    /// 1/D, D = 1 + q3 f*² − 2 q1 f* cosh x = (q/σ_y)².
    pub(super) inv_d: f64,
    /// q = σ_y √D.
    pub(super) q: f64,
    /// Δε_q = (q_tr − q)/(3G).
    pub(super) deq: f64,
}

/// A root of the scalar normality equation (see [`Reduced::normal_root`]).
pub(super) struct NormalRoot {
    pub(super) dev: f64,
    pub(super) surface: Surface,
}

/// The normality residual h at one Δε_v and its derivatives (see [`Reduced::normal_eval`]).
pub(super) struct NormalEval {
    /// h.
    pub(super) h: f64,
    /// dh/dΔε_v.
    pub(super) d_h: f64,
    /// d²h/dΔε_v².
    pub(super) d2_h: f64,
    /// Magnitude of the terms of h, with the rounding floor of Δε_q.
    pub(super) scale: f64,
    /// dΔε_q/dΔε_v.
    pub(super) d_deq: f64,
    /// dq/dD = σ_y/(2√D).
    pub(super) q_d: f64,
}

impl<C: CoalescenceLaw> Reduced<'_, C> {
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
    pub(super) fn surface(&self, dev: f64, anchor: ExpPair) -> Option<Surface> {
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
    pub(super) fn normal_eval(&self, dev: f64, p: &Surface) -> Option<NormalEval> {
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
    pub(super) fn normal_root(&self) -> Option<NormalRoot> {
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
    pub(super) fn normal_sensitivity(&self, root: &NormalRoot) -> Option<[[f64; 2]; 2]> {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gtn::return_map::reduced::solve2;
    use crate::gtn::return_map::Trial;
    use crate::gtn::test_support::{seed_steel, uniform};
    use crate::gtn::{
        Coalescence, Gtn, GtnParameters, NoCoalescence, NoHardening, NoNucleation, PorosityUpdate,
        TvergaardNeedleman,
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
