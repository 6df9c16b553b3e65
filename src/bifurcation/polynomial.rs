//! `det A(n)` as an explicit homogeneous sextic polynomial in the normal (theory C.6).
//!
//! Each entry of `A(n)` is a quadratic form in `n`, so `det A(n)` is a homogeneous polynomial
//! of degree 6 with 28 coefficients. Building it once per tangent (a few hundred flops) gives
//! exact values, gradients and Hessians at ~100 flops per point, which makes a Newton method
//! on the unit sphere cheap and quadratically convergent.

use crate::tensor::{to_full4, Mandel4};
use nalgebra::{Matrix3, Vector3};

/// A homogeneous polynomial of degree ≤ 6 in (n1, n2, n3), dense in the exponents of n1, n2.
///
/// ```text
/// p(n) = Σ_{a+b ≤ d} c[a][b] n1^a n2^b n3^(d−a−b)
/// ```
#[derive(Debug, Clone, Copy)]
struct Homogeneous {
    degree: usize,
    c: [[f64; 7]; 7],
}

impl Homogeneous {
    fn zero(degree: usize) -> Self {
        Self {
            degree,
            c: [[0.0; 7]; 7],
        }
    }

    fn mul(&self, other: &Self) -> Self {
        let mut r = Self::zero(self.degree + other.degree);
        for a1 in 0..=self.degree {
            for b1 in 0..=self.degree - a1 {
                let x = self.c[a1][b1];
                if x == 0.0 {
                    continue;
                }
                for a2 in 0..=other.degree {
                    for b2 in 0..=other.degree - a2 {
                        r.c[a1 + a2][b1 + b2] += x * other.c[a2][b2];
                    }
                }
            }
        }
        r
    }

    fn sub(&self, other: &Self) -> Self {
        let mut r = *self;
        for a in 0..7 {
            for b in 0..7 {
                r.c[a][b] -= other.c[a][b];
            }
        }
        r
    }

    fn add(&self, other: &Self) -> Self {
        let mut r = *self;
        for a in 0..7 {
            for b in 0..7 {
                r.c[a][b] += other.c[a][b];
            }
        }
        r
    }
}

/// The acoustic determinant `det A(n)` of one tangent as a sextic form, divided by a scale so
/// that its largest coefficient has magnitude 1 (this makes every tolerance scale-free).
///
/// ```text
/// det A(n) = scale · Σ_{t=1..28} c_t n1^a_t n2^b_t n3^c_t,   a_t + b_t + c_t = 6
/// A_ik(n) = Σ_{j,l} D_ijkl n_j n_l
/// ```
#[derive(Debug, Clone)]
pub(crate) struct DeterminantForm {
    coefficients: [f64; 28],
    exponents: [[usize; 3]; 28],
    /// `det A(n) = scale · value(n)`; 0 for a zero tangent.
    pub scale: f64,
}

impl DeterminantForm {
    /// Builds the sextic of `det A(n)` for a Mandel tangent (any, symmetric or not).
    pub fn new(tangent: &Mandel4) -> Self {
        let full = to_full4(tangent);
        let mut entries = [[Homogeneous::zero(2); 3]; 3];
        for (i, row) in entries.iter_mut().enumerate() {
            for (k, entry) in row.iter_mut().enumerate() {
                for j in 0..3 {
                    for l in 0..3 {
                        let mut e = [0usize; 3];
                        e[j] += 1;
                        e[l] += 1;
                        entry.c[e[0]][e[1]] += full[i][j][k][l];
                    }
                }
            }
        }
        let a = &entries;
        let minor = |r0: usize, r1: usize, c0: usize, c1: usize| {
            a[r0][c0].mul(&a[r1][c1]).sub(&a[r0][c1].mul(&a[r1][c0]))
        };
        let det = a[0][0]
            .mul(&minor(1, 2, 1, 2))
            .sub(&a[0][1].mul(&minor(1, 2, 0, 2)))
            .add(&a[0][2].mul(&minor(1, 2, 0, 1)));
        let mut coefficients = [0.0; 28];
        let mut exponents = [[0usize; 3]; 28];
        let mut t = 0;
        for a_exp in 0..=6 {
            for b_exp in 0..=6 - a_exp {
                coefficients[t] = det.c[a_exp][b_exp];
                exponents[t] = [a_exp, b_exp, 6 - a_exp - b_exp];
                t += 1;
            }
        }
        let scale = coefficients.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
        if scale > 0.0 && scale.is_finite() {
            coefficients.iter_mut().for_each(|c| *c /= scale);
        }
        Self {
            coefficients,
            exponents,
            scale,
        }
    }

    fn powers(n: &Vector3<f64>) -> [[f64; 7]; 3] {
        let mut p = [[1.0; 7]; 3];
        for (i, row) in p.iter_mut().enumerate() {
            for k in 1..7 {
                row[k] = row[k - 1] * n[i];
            }
        }
        p
    }

    /// Scaled determinant `det A(n) / scale` at any (not necessarily unit) `n`.
    pub fn value(&self, n: &Vector3<f64>) -> f64 {
        let p = Self::powers(n);
        self.coefficients
            .iter()
            .zip(self.exponents.iter())
            .map(|(c, e)| c * p[0][e[0]] * p[1][e[1]] * p[2][e[2]])
            .sum()
    }

    /// Scaled value, gradient and Hessian of the sextic at `n` (Euclidean derivatives in R³).
    pub fn derivatives(&self, n: &Vector3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let p = Self::powers(n);
        // d^k/dx^k x^e = e!/(e−k)! x^(e−k); the table holds x^(e−k) and zero if e < k.
        let pw = |i: usize, e: usize, k: usize| -> f64 {
            if e < k {
                0.0
            } else {
                let f = match k {
                    0 => 1.0,
                    1 => e as f64,
                    _ => (e * (e - 1)) as f64,
                };
                f * p[i][e - k]
            }
        };
        let mut value = 0.0;
        let mut gradient = Vector3::zeros();
        let mut hessian = Matrix3::zeros();
        for (c, e) in self.coefficients.iter().zip(self.exponents.iter()) {
            if *c == 0.0 {
                continue;
            }
            value += c * p[0][e[0]] * p[1][e[1]] * p[2][e[2]];
            for q in 0..3 {
                let mut k = [0usize; 3];
                k[q] = 1;
                gradient[q] += c * pw(0, e[0], k[0]) * pw(1, e[1], k[1]) * pw(2, e[2], k[2]);
                for r in q..3 {
                    let mut k = [0usize; 3];
                    k[q] += 1;
                    k[r] += 1;
                    let h = c * pw(0, e[0], k[0]) * pw(1, e[1], k[1]) * pw(2, e[2], k[2]);
                    hessian[(q, r)] += h;
                    if r != q {
                        hessian[(r, q)] += h;
                    }
                }
            }
        }
        (value, gradient, hessian)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bifurcation::acoustic::{acoustic_tensor, det_gradient};
    use approx::assert_relative_eq;

    fn tangent() -> Mandel4 {
        Mandel4::from_fn(|i, j| ((i * 5 + j * 3) % 7) as f64 - 2.5 + if i == j { 9.0 } else { 0.0 })
    }

    #[test]
    fn determinant_form_works() {
        // Against the direct 3×3 determinant, the adjugate gradient and FD of that gradient.
        let d = tangent();
        let form = DeterminantForm::new(&d);
        for n in [
            Vector3::new(0.3, -0.5, 0.8),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-0.2, 0.9, 0.1),
        ] {
            let direct = acoustic_tensor(&d, &n).determinant();
            let (v, g, h) = form.derivatives(&n);
            assert_relative_eq!(form.value(&n) * form.scale, direct, max_relative = 1e-12);
            assert_relative_eq!(v * form.scale, direct, max_relative = 1e-12);
            assert_relative_eq!(g * form.scale, det_gradient(&d, &n), max_relative = 1e-11, epsilon = 1e-9);
            let step = 1e-6;
            for q in 0..3 {
                let mut e = Vector3::zeros();
                e[q] = step;
                let fd = (det_gradient(&d, &(n + e)) - det_gradient(&d, &(n - e))) / (2.0 * step);
                let col: Vector3<f64> = h.column(q) * form.scale;
                assert_relative_eq!(col, fd, max_relative = 1e-6, epsilon = 1e-4);
            }
            // Euler's theorem for a sextic: n·∇p = 6 p.
            assert_relative_eq!(n.dot(&g), 6.0 * v, max_relative = 1e-12, epsilon = 1e-14);
        }
    }

    #[test]
    fn determinant_form_handles_errors() {
        let zero = DeterminantForm::new(&Mandel4::zeros());
        assert_eq!(zero.scale, 0.0);
        assert_eq!(zero.value(&Vector3::new(1.0, 0.0, 0.0)), 0.0);
        let nan = DeterminantForm::new(&Mandel4::from_element(f64::NAN));
        assert!(nan.value(&Vector3::new(1.0, 0.0, 0.0)).is_nan());
    }
}
