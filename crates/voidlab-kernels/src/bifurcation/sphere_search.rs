//! Global minimum of `det A(n) / det A^e` over the unit hemisphere (theory C.6).
//!
//! ```text
//! 1. sample p(n) = det A(n)/scale at FIBONACCI_POINTS Fibonacci points of the hemisphere z > 0;
//! 2. keep the best CANDIDATES samples that are ≥ CANDIDATE_SEPARATION_DEG apart (as planes);
//! 3. refine each by Newton on the sphere with the exact sextic p(n):
//!      g_t = Tᵀ ∇p,   H_t = Tᵀ ∇²p T − 6 p I₂     (T: tangent basis at n, Euler: n·∇p = 6p)
//!      s = −Σ_i (g_t·v_i) / max(|λ_i|, ε) v_i  (saddle-free),  |s| ≤ trust radius,
//!      n ← (n + T s)/|n + T s|,  accepted if p decreases, else the radius shrinks
//! 4. report the lowest refined point, its direct det A ratio and the null vector of A(n).
//! ```
//!
//! Everything is deterministic, and all tolerances act on the sextic normalised by its largest
//! coefficient, so multiplying the tangent by a constant does not change `n` or `m`.

use super::polynomial::DeterminantForm;
use super::{is_finite, Localization};
use crate::elasticity::IsotropicElasticity;
use crate::tensor::Mandel4;
use nalgebra::{Matrix3, Vector2, Vector3};
use std::sync::OnceLock;

/// Number of Fibonacci points on the hemisphere in the coarse sampling (spacing ≈ 11°).
pub const FIBONACCI_POINTS: usize = 200;
/// Number of distinct coarse minima that are refined.
pub const CANDIDATES: usize = 3;
/// Minimum angle between two refined starting planes (degrees).
pub const CANDIDATE_SEPARATION_DEG: f64 = 20.0;
/// Newton iterations per candidate, at most.
const MAX_ITERATIONS: usize = 40;
/// Newton stops once an accepted step is shorter than this (radians); the error in the
/// minimum value is then of order the curvature times its square.
const STEP_TOLERANCE: f64 = 1e-7;
/// Curvatures below this (relative to the largest sextic coefficient) are treated as flat.
const CURVATURE_FLOOR: f64 = 1e-8;
/// Sample values within this fraction of the sample range count as ties (broken by index),
/// so that degenerate minima (cones) give the same member after round-off-level changes.
const TIE_FRACTION: f64 = 1e-9;

/// `n` Fibonacci points on the hemisphere `z > 0`, uniform in area.
///
/// ```text
/// z_i = (i + ½)/n,   φ_i = i · π(3 − √5),   n_i = (√(1−z_i²) cos φ_i, √(1−z_i²) sin φ_i, z_i)
/// ```
pub fn fibonacci_hemisphere(n: usize) -> impl Iterator<Item = Vector3<f64>> {
    let (cg, sg) = golden_rotation();
    let count = n.max(1) as f64;
    (0..n).scan((1.0_f64, 0.0_f64), move |(c, s), i| {
        let z = (i as f64 + 0.5) / count;
        let r = (1.0 - z * z).sqrt();
        let point = Vector3::new(r * *c, r * *s, z);
        (*c, *s) = (*c * cg - *s * sg, *s * cg + *c * sg);
        Some(point)
    })
}

/// `(cos, sin)` of the golden angle `π(3 − √5)`; the azimuths follow by rotation (a
/// recurrence instead of cos/sin per point; the drift over a few hundred steps is ~1e-14).
fn golden_rotation() -> (f64, f64) {
    let golden = std::f64::consts::PI * (3.0 - 5.0_f64.sqrt());
    (golden.cos(), golden.sin())
}

/// The coarse sampling points, computed once: an immutable, deterministic table (like a
/// quadrature rule), shared read-only by all threads. Generating them per call (a square root
/// per point) costs about as much as evaluating the determinants.
fn sample_points() -> &'static [Vector3<f64>; FIBONACCI_POINTS] {
    static POINTS: OnceLock<[Vector3<f64>; FIBONACCI_POINTS]> = OnceLock::new();
    POINTS.get_or_init(|| {
        let mut points = [Vector3::zeros(); FIBONACCI_POINTS];
        for (slot, n) in points
            .iter_mut()
            .zip(fibonacci_hemisphere(FIBONACCI_POINTS))
        {
            *slot = n;
        }
        points
    })
}

/// Orthonormal tangent basis at the unit vector `n`, deterministic.
fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let k = (0..3)
        .min_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
        .unwrap_or(0);
    let mut e = Vector3::zeros();
    e[k] = 1.0;
    let t1 = n.cross(&e).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

/// Modified Newton step on the sphere from value `v`, gradient `g`, Hessian `h` of the sextic.
fn newton_step(
    n: &Vector3<f64>,
    v: f64,
    g: &Vector3<f64>,
    h: &Matrix3<f64>,
    radius: f64,
) -> (Vector3<f64>, f64) {
    let (t1, t2) = tangent_basis(n);
    let gt = Vector2::new(t1.dot(g), t2.dot(g));
    let (a, b, c) = (
        t1.dot(&(h * t1)) - 6.0 * v,
        t1.dot(&(h * t2)),
        t2.dot(&(h * t2)) - 6.0 * v,
    );
    // Eigen-decomposition of the symmetric 2×2 [[a, b], [b, c]] (no trigonometry).
    let mean = 0.5 * (a + c);
    let half = 0.5 * (a - c);
    let spread = half.hypot(b);
    // Eigenvector of the larger eigenvalue: (half + spread, b) or (b, spread − half), whichever
    // is better conditioned.
    let upper = if half >= 0.0 {
        Vector2::new(half + spread, b)
    } else {
        Vector2::new(b, spread - half)
    };
    let upper = if upper.norm() > 0.0 {
        upper.normalize()
    } else {
        Vector2::x()
    };
    let lower = Vector2::new(-upper.y, upper.x);
    let mut s = Vector2::zeros();
    for (lambda, dir) in [(mean - spread, lower), (mean + spread, upper)] {
        // Saddle-free Newton: divide by |λ|, so negative curvature still gives descent, but a
        // direction with no slope (along a cone of equal minima) gives no step.
        s -= gt.dot(&dir) / lambda.abs().max(CURVATURE_FLOOR) * dir;
    }
    let length = s.norm();
    if length > radius {
        s *= radius / length;
    }
    let trial = (n + t1 * s[0] + t2 * s[1]).normalize();
    (trial, s.norm())
}

/// Newton refinement of one starting normal; returns the normal, its scaled value and the
/// number of evaluations.
fn refine(form: &DeterminantForm, start: &Vector3<f64>) -> (Vector3<f64>, f64, usize) {
    let mut n = *start;
    let (mut v, mut g, mut h) = form.derivatives(&n);
    let mut evaluations = 1;
    let mut radius = 0.3;
    for _ in 0..MAX_ITERATIONS {
        let (trial, length) = newton_step(&n, v, &g, &h, radius);
        if length == 0.0 || !length.is_finite() {
            break;
        }
        let (tv, tg, th) = form.derivatives(&trial);
        evaluations += 1;
        if tv <= v {
            n = trial;
            (v, g, h) = (tv, tg, th);
            if length < STEP_TOLERANCE {
                break;
            }
            radius = (2.0 * length).max(radius).min(0.5);
        } else {
            radius = 0.25 * length;
            if radius < STEP_TOLERANCE {
                break;
            }
        }
    }
    (n, v, evaluations)
}

/// Global minimum of `det A(n)/det A^e` over all unit normals (theory C.6).
///
/// ```text
/// det_ratio = min_{|n|=1} det A(n) / (G²(λ+2G)),   A_ik = n_j D_ijkl n_l
/// ```
///
/// Works for non-symmetric tangents. A tangent with a non-finite entry gives a NaN ratio.
/// Cost: `FIBONACCI_POINTS` sample evaluations plus a few Newton iterations per candidate
/// (typically ~230 evaluations in total, against 32,400 for a 1° latitude–longitude grid).
///
/// # Examples
/// The elastic tangent is strongly elliptic (ratio 1 on every normal). An isotropic tangent
/// D = λ' 1⊗1 + 2μ' I whose P-wave modulus λ' + 2μ' vanishes has A(n) = (λ' + μ') n⊗n + μ' 1,
/// so det A(n) = μ'² (λ' + 2μ') = 0 on every normal, with the opening mode m = n.
/// ```
/// use voidlab_kernels::bifurcation::search;
/// use voidlab_kernels::elasticity::IsotropicElasticity;
/// use voidlab_kernels::tensor::Mandel4;
///
/// let c = IsotropicElasticity::new(200e9, 0.3).unwrap();
/// assert!((search(&c.stiffness(), &c).det_ratio - 1.0).abs() < 1e-12);
/// let mu = c.shear();
/// let mut d = Mandel4::identity() * (2.0 * mu);
/// for i in 0..3 {
///     for j in 0..3 {
///         d[(i, j)] -= 2.0 * mu;
///     }
/// }
/// let onset = search(&d, &c);
/// assert!(onset.det_ratio.abs() < 1e-12);
/// assert!(onset.opening_fraction() > 1.0 - 1e-9);
/// ```
pub fn search(tangent: &Mandel4, elasticity: &IsotropicElasticity) -> Localization {
    if !is_finite(tangent) {
        return Localization::undefined(0);
    }
    let form = DeterminantForm::new(tangent);
    if form.scale == 0.0 {
        return Localization::at_normal(tangent, elasticity, &Vector3::x(), 1);
    }
    let mut samples = [(0.0_f64, Vector3::zeros()); FIBONACCI_POINTS];
    for (slot, n) in samples.iter_mut().zip(sample_points().iter()) {
        *slot = (form.value(n), *n);
    }
    let mut evaluations = FIBONACCI_POINTS;
    let (low, high) = samples
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (v, _)| {
            (lo.min(*v), hi.max(*v))
        });
    let tie = TIE_FRACTION * (high - low).max(f64::MIN_POSITIVE);
    let separation = CANDIDATE_SEPARATION_DEG.to_radians().cos();

    let mut starts: [Option<Vector3<f64>>; CANDIDATES] = [None; CANDIDATES];
    let mut blocked = [false; FIBONACCI_POINTS];
    for start in starts.iter_mut() {
        let best = samples
            .iter()
            .zip(blocked.iter())
            .filter(|(_, &b)| !b)
            .fold(f64::INFINITY, |m, ((v, _), _)| m.min(*v));
        if !best.is_finite() {
            break;
        }
        // First (lowest index) free sample within the tie band of the best free value.
        let Some(k) = (0..FIBONACCI_POINTS).find(|&i| !blocked[i] && samples[i].0 <= best + tie)
        else {
            break;
        };
        let chosen = samples[k].1;
        *start = Some(chosen);
        for (b, (_, n)) in blocked.iter_mut().zip(samples.iter()) {
            *b |= chosen.dot(n).abs() >= separation;
        }
    }

    let mut best: Option<(Vector3<f64>, f64)> = None;
    for start in starts.iter().flatten() {
        let (n, v, used) = refine(&form, start);
        evaluations += used;
        // Earlier candidates win ties, so a cone of equal minima gives a stable member.
        if best.is_none_or(|(_, bv)| v < bv - 1e-13) {
            best = Some((n, v));
        }
    }
    let normal = best.map_or(Vector3::x(), |(n, _)| n);
    Localization::at_normal(tangent, elasticity, &normal, evaluations + 1)
}

/// Localization analysis for one prescribed normal (normalised here); the 1-D MPM trigger
/// uses `n = e1`. A zero or non-finite normal gives a NaN ratio.
///
/// ```text
/// det_ratio = det A(n̂) / det A^e,   mode = null vector of A(n̂)
/// ```
pub fn evaluate_normal(
    tangent: &Mandel4,
    elasticity: &IsotropicElasticity,
    normal: &Vector3<f64>,
) -> Localization {
    let length = normal.norm();
    let valid_normal = length.is_finite() && length > 0.0;
    if !valid_normal || !is_finite(tangent) {
        return Localization::undefined(0);
    }
    Localization::at_normal(tangent, elasticity, &(normal / length), 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bifurcation::det_ratio;
    use approx::assert_relative_eq;

    #[test]
    fn fibonacci_hemisphere_works() {
        let points: Vec<_> = fibonacci_hemisphere(500).collect();
        assert_eq!(points.len(), 500);
        for p in &points {
            assert_relative_eq!(p.norm(), 1.0, epsilon = 1e-13);
            assert!(p.z > 0.0);
        }
        // Uniform in area: the mean of z over the hemisphere is 1/2, of x and y is 0.
        let mean = points.iter().sum::<Vector3<f64>>() / 500.0;
        assert_relative_eq!(mean.z, 0.5, epsilon = 1e-3);
        assert!(mean.x.abs() < 1e-2 && mean.y.abs() < 1e-2);
    }

    #[test]
    fn search_works() {
        // Elastic: g ≡ 1 (theory C.6 (i)).
        let el = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
        let loc = search(&el.stiffness(), &el);
        assert_relative_eq!(loc.det_ratio, 1.0, epsilon = 1e-12);
        assert_relative_eq!(loc.normal.norm(), 1.0, epsilon = 1e-14);
        assert_relative_eq!(loc.mode.norm(), 1.0, epsilon = 1e-14);
        // Softened D_2222 by δ: A = A^e − δ n2² e2⊗e2, so with x = n2²
        // g = 1 − δ x (M − (λ+G) x)/(G M), minimal on the cone x = M/(2(λ+G)) (< 1 for λ > 0),
        // g_min = 1 − δ M/(4 G (λ+G)).
        let (g, lame, m) = (el.shear(), el.lame(), el.p_wave());
        let delta = 0.5 * m;
        let mut d = el.stiffness();
        d[(1, 1)] -= delta;
        let loc = search(&d, &el);
        assert_relative_eq!(
            loc.det_ratio,
            1.0 - delta * m / (4.0 * g * (lame + g)),
            epsilon = 1e-13
        );
        assert_relative_eq!(loc.normal.y.powi(2), m / (2.0 * (lame + g)), epsilon = 1e-9);
        assert_relative_eq!(
            loc.det_ratio,
            det_ratio(&d, &el, &loc.normal),
            epsilon = 1e-15
        );
        let a = crate::bifurcation::acoustic_tensor(&d, &loc.normal);
        let smallest = a.singular_values().min();
        assert_relative_eq!((a * loc.mode).norm(), smallest, max_relative = 1e-10);
        let fixed = evaluate_normal(&d, &el, &Vector3::new(0.0, 0.0, 2.0));
        assert_relative_eq!(fixed.det_ratio, 1.0, epsilon = 1e-12);
        assert_eq!(fixed.evaluations, 1);
    }

    #[test]
    fn search_handles_errors() {
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        let mut d = el.stiffness();
        d[(2, 4)] = f64::INFINITY;
        assert!(search(&d, &el).det_ratio.is_nan());
        let zero = search(&Mandel4::zeros(), &el);
        assert_eq!(zero.det_ratio, 0.0);
        assert!(zero.normal.iter().all(|v| v.is_finite()));
        assert!(evaluate_normal(&el.stiffness(), &el, &Vector3::zeros())
            .det_ratio
            .is_nan());
        assert!(evaluate_normal(&d, &el, &Vector3::x()).det_ratio.is_nan());
    }
}
