//! Exact minimum of `det A(n)/det A^e` over in-plane normals `n = (cos t, sin t, 0)`
//! (theory C.6, 2-D closed form).
//!
//! `det A(n)` is a homogeneous sextic in `n`, so along the unit circle it is a trigonometric
//! polynomial in `φ = 2t` with harmonics 0…3 (theory C.6 writes the plane-strain 2×2 case,
//! harmonics 0…2; the full 3×3 determinant adds the third harmonic):
//!
//! ```text
//! g(t) = c0 + Σ_{k=1..3} (a_k cos 2kt + b_k sin 2kt)          (DFT of 12 samples t_j = jπ/12)
//! g'(t) = Σ_k 2k (−a_k sin 2kt + b_k cos 2kt) = 0
//! x = tan t:  e^{2ikt} (1+x²)^k = (1+ix)^{2k}
//!   ⇒ R(x) = Σ_k 2k (1+x²)^{3−k} [ −a_k Im (1+ix)^{2k} + b_k Re (1+ix)^{2k} ] = 0   (real, degree ≤ 6)
//! ```
//!
//! The real parts of all roots of `R` (companion matrix), polished by Newton on `g'`, together
//! with `t = π/2` (the root at x = ∞) and the samples, contain every stationary point; the
//! lowest directly evaluated determinant among them is the minimum.

use super::{det_ratio, is_finite, Localization};
use crate::elasticity::IsotropicElasticity;
use crate::tensor::Mandel4;
use nalgebra::{Matrix6, Vector3};

/// Number of equally spaced samples on t ∈ [0, π) for the harmonic coefficients (≥ 7 needed).
const SAMPLES: usize = 12;

fn in_plane(t: f64) -> Vector3<f64> {
    let (s, c) = t.sin_cos();
    Vector3::new(c, s, 0.0)
}

/// Harmonic coefficients `(c0, [a1, a2, a3], [b1, b2, b3])` of `g(t)`.
fn harmonics(samples: &[f64; SAMPLES]) -> (f64, [f64; 3], [f64; 3]) {
    let n = SAMPLES as f64;
    let c0 = samples.iter().sum::<f64>() / n;
    let mut a = [0.0; 3];
    let mut b = [0.0; 3];
    for k in 1..=3 {
        for (j, g) in samples.iter().enumerate() {
            let phi = std::f64::consts::TAU * (k * j) as f64 / n;
            a[k - 1] += 2.0 / n * g * phi.cos();
            b[k - 1] += 2.0 / n * g * phi.sin();
        }
    }
    (c0, a, b)
}

/// Polynomial product (coefficients in ascending powers).
fn poly_mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; p.len() + q.len() - 1];
    for (i, x) in p.iter().enumerate() {
        for (j, y) in q.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

/// Coefficients (ascending powers of x = tan t) of `R(x) = (1+x²)³ g'(t)`.
fn derivative_polynomial(a: &[f64; 3], b: &[f64; 3]) -> [f64; 7] {
    let mut r = [0.0; 7];
    for k in 1..=3 {
        // (1 + ix)^{2k}: real part from even powers, imaginary from odd powers.
        let m = 2 * k;
        let mut re = vec![0.0; m + 1];
        let mut im = vec![0.0; m + 1];
        let mut binomial = 1.0;
        for p in 0..=m {
            let sign = if (p / 2) % 2 == 0 { 1.0 } else { -1.0 };
            if p % 2 == 0 {
                re[p] = sign * binomial;
            } else {
                im[p] = sign * binomial;
            }
            binomial = binomial * (m - p) as f64 / (p + 1) as f64;
        }
        let mut factor = vec![1.0];
        for _ in 0..(3 - k) {
            factor = poly_mul(&factor, &[1.0, 0.0, 1.0]);
        }
        let inner: Vec<f64> = re
            .iter()
            .zip(im.iter())
            .map(|(r, i)| b[k - 1] * r - a[k - 1] * i)
            .collect();
        for (p, c) in poly_mul(&factor, &inner).iter().enumerate() {
            r[p] += 2.0 * k as f64 * c;
        }
    }
    r
}

/// Real parts of all roots of a real polynomial of degree ≤ 6 (ascending coefficients), from
/// the eigenvalues of its companion matrix; missing leading powers add roots at 0.
fn root_real_parts(r: &[f64; 7]) -> Vec<f64> {
    let scale = r.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if scale == 0.0 {
        return Vec::new();
    }
    let Some(degree) = (0..7).rev().find(|&p| r[p].abs() > 1e-13 * scale) else {
        return Vec::new();
    };
    if degree == 0 {
        return Vec::new();
    }
    // x^{6−d} R(x) / r_d is monic of degree 6.
    let shift = 6 - degree;
    let mut companion = Matrix6::zeros();
    for i in 1..6 {
        companion[(i, i - 1)] = 1.0;
    }
    for p in 0..6 {
        let c = if p >= shift { r[p - shift] } else { 0.0 };
        companion[(p, 5)] = -c / r[degree];
    }
    match nalgebra::linalg::Schur::try_new(companion, f64::EPSILON, 500) {
        Some(schur) => schur.complex_eigenvalues().iter().map(|z| z.re).collect(),
        None => Vec::new(),
    }
}

/// Exact minimum of `det A(n)/det A^e` over `n = (cos t, sin t, 0)` (theory C.6, 2-D method).
///
/// ```text
/// det_ratio = min_t g(t),   g(t) = det A(cos t, sin t, 0) / (G²(λ+2G))
/// ```
///
/// Cost: 12 determinants for the coefficients plus one per stationary point (≤ 20 in all).
/// A tangent with a non-finite entry gives a NaN ratio.
pub fn search_plane(tangent: &Mandel4, elasticity: &IsotropicElasticity) -> Localization {
    if !is_finite(tangent) {
        return Localization::undefined(0);
    }
    let mut samples = [0.0; SAMPLES];
    let mut best = (f64::INFINITY, 0.0);
    for (j, g) in samples.iter_mut().enumerate() {
        let t = std::f64::consts::PI * j as f64 / SAMPLES as f64;
        *g = det_ratio(tangent, elasticity, &in_plane(t));
        if *g < best.0 {
            best = (*g, t);
        }
    }
    let mut evaluations = SAMPLES;
    let (_, a, b) = harmonics(&samples);
    let slope = |t: f64| -> (f64, f64) {
        let mut d1 = 0.0;
        let mut d2 = 0.0;
        for k in 1..=3 {
            let w = 2.0 * k as f64;
            let (s, c) = (w * t).sin_cos();
            d1 += w * (-a[k - 1] * s + b[k - 1] * c);
            d2 -= w * w * (a[k - 1] * c + b[k - 1] * s);
        }
        (d1, d2)
    };
    let mut candidates: Vec<f64> = root_real_parts(&derivative_polynomial(&a, &b))
        .into_iter()
        .map(f64::atan)
        .collect();
    candidates.push(std::f64::consts::FRAC_PI_2);
    for t0 in candidates {
        let mut t = t0;
        for _ in 0..4 {
            let (d1, d2) = slope(t);
            if d2 == 0.0 {
                break;
            }
            let step = d1 / d2;
            if !step.is_finite() || step.abs() > 0.05 {
                break;
            }
            t -= step;
        }
        let g = det_ratio(tangent, elasticity, &in_plane(t));
        evaluations += 1;
        if g < best.0 {
            best = (g, t);
        }
    }
    Localization::at_normal(tangent, elasticity, &in_plane(best.1), evaluations + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn derivative_polynomial_works() {
        // R(tan t) = (1 + tan² t)³ g'(t) for arbitrary harmonics.
        let a = [0.3, -0.7, 0.2];
        let b = [-0.1, 0.4, 0.9];
        let r = derivative_polynomial(&a, &b);
        for t in [0.1, -0.6, 1.2] {
            let x: f64 = f64::tan(t);
            let poly: f64 = r
                .iter()
                .enumerate()
                .map(|(p, c)| c * x.powi(p as i32))
                .sum();
            let direct: f64 = (1..=3)
                .map(|k| {
                    let w = 2.0 * k as f64;
                    w * (-a[k - 1] * (w * t).sin() + b[k - 1] * (w * t).cos())
                })
                .sum();
            assert_relative_eq!(poly, (1.0 + x * x).powi(3) * direct, max_relative = 1e-12);
        }
        // Roots of (x − 1)(x + 2) x^4 padded: real parts contain 1 and −2.
        let roots = root_real_parts(&[0.0, 0.0, 0.0, 0.0, -2.0, 1.0, 1.0]);
        assert!(roots.iter().any(|x| (x - 1.0).abs() < 1e-10));
        assert!(roots.iter().any(|x| (x + 2.0).abs() < 1e-10));
    }

    #[test]
    fn search_plane_works() {
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        let loc = search_plane(&el.stiffness(), &el);
        assert_relative_eq!(loc.det_ratio, 1.0, epsilon = 1e-13);
        // Softened D_2222 by δ (see sphere_search tests): minimum at sin²t = M/(2(λ+G)).
        let (g, lame, m) = (el.shear(), el.lame(), el.p_wave());
        let delta = 0.4 * m;
        let mut d = el.stiffness();
        d[(1, 1)] -= delta;
        let loc = search_plane(&d, &el);
        assert_relative_eq!(
            loc.normal.y.powi(2),
            m / (2.0 * (lame + g)),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            loc.det_ratio,
            1.0 - delta * m / (4.0 * g * (lame + g)),
            epsilon = 1e-14
        );
        // With λ < 0 (ν < 0) the cone closes onto n = e2, the t = 90° root at x = ∞.
        let auxetic = IsotropicElasticity::new(1.0, -0.3).unwrap();
        let mut d = auxetic.stiffness();
        d[(1, 1)] -= delta;
        let loc = search_plane(&d, &auxetic);
        assert_relative_eq!(loc.normal, Vector3::y(), epsilon = 1e-12);
        assert_relative_eq!(
            loc.det_ratio,
            1.0 - delta / auxetic.p_wave(),
            epsilon = 1e-14
        );
    }

    #[test]
    fn search_plane_handles_errors() {
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        assert!(search_plane(&Mandel4::from_element(f64::NAN), &el)
            .det_ratio
            .is_nan());
        assert!(root_real_parts(&[0.0; 7]).is_empty());
        assert!(root_real_parts(&[3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).is_empty());
    }
}
