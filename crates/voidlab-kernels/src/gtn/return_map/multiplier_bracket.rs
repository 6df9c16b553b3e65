//! The robust start of the reduced return: a bracket on the plastic multiplier along the
//! normality ray, where Φ changes sign (theory A.5).

use super::porosity_update::{explicit_porosity, volumetric_of_porosity};
use super::reduced::Reduced;
use crate::gtn::porosity::CoalescenceLaw;
use crate::solvers::{self, Bracket};

impl<C: CoalescenceLaw> Reduced<'_, C> {
    /// Δε_v on the normality ray of multiplier μ (see [`bracket_reduced`]), by a bracketed
    /// Newton on ψ(Δε_v) = ln|Δε_v| − ln(μ c f*) − ln|sinh x| (monotone, overflow-free).
    pub(super) fn normal_volumetric(&self, mu: f64) -> f64 {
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
        let r = solvers::illinois(
            psi,
            Bracket {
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
pub(super) fn bracket_reduced<C: CoalescenceLaw>(sys: &Reduced<'_, C>) -> Option<(f64, f64)> {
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
    let r = solvers::illinois(
        |ln_mu| phi(ln_mu.exp()).0,
        Bracket {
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
