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

impl Homogeneous {
    /// Partial derivative with respect to `n_var` (degree drops by one).
    fn derivative(&self, var: usize) -> Self {
        let mut r = Self::zero(self.degree.saturating_sub(1));
        for a in 0..=self.degree {
            for b in 0..=self.degree - a {
                let c = self.degree - a - b;
                let x = self.c[a][b];
                match var {
                    0 if a > 0 => r.c[a - 1][b] += a as f64 * x,
                    1 if b > 0 => r.c[a][b - 1] += b as f64 * x,
                    2 if c > 0 => r.c[a][b] += c as f64 * x,
                    _ => {}
                }
            }
        }
        r
    }

    /// Coefficients flattened in (a, b) order (the layout of `derivatives`).
    fn flatten<const N: usize>(&self) -> [f64; N] {
        let mut out = [0.0; N];
        let mut t = 0;
        for a in 0..=self.degree {
            for b in 0..=self.degree - a {
                out[t] = self.c[a][b];
                t += 1;
            }
        }
        out
    }
}

/// The acoustic determinant `det A(n)` of one tangent as a sextic form, divided by a scale so
/// that its largest coefficient has magnitude 1 (this makes every tolerance scale-free).
///
/// ```text
/// det A(n) = scale · p(n),   p(n) = Σ_{a+b≤6} c_ab n1^a n2^b n3^(6−a−b)
/// A_ik(n) = Σ_{j,l} D_ijkl n_j n_l
/// ```
///
/// Values come from the 3×3 determinant of the quadratic entries (cheapest); gradients and
/// Hessians from the precomputed derivative polynomials of `p`.
#[derive(Debug, Clone)]
pub(crate) struct DeterminantForm {
    /// `A_ik(n) · scale^(−1/3)` as coefficients of (n1², n2², n3², n2n3, n1n3, n1n2), row-major ik.
    entries: [[f64; 6]; 9],
    gradient: [[f64; 21]; 3],
    hessian: [[f64; 15]; 6],
    /// `det A(n) = scale · p(n)`; 0 for a zero tangent.
    pub scale: f64,
}

/// Index pairs of the Hessian's upper triangle.
const HESSIAN_PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

impl DeterminantForm {
    /// Builds the sextic of `det A(n)` for a Mandel tangent (any, symmetric or not).
    pub fn new(tangent: &Mandel4) -> Self {
        let full = to_full4(tangent);
        let mut quadratic = [[Homogeneous::zero(2); 3]; 3];
        for (i, row) in quadratic.iter_mut().enumerate() {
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
        let a = &quadratic;
        let minor = |r0: usize, r1: usize, c0: usize, c1: usize| {
            a[r0][c0].mul(&a[r1][c1]).sub(&a[r0][c1].mul(&a[r1][c0]))
        };
        let mut det = a[0][0]
            .mul(&minor(1, 2, 1, 2))
            .sub(&a[0][1].mul(&minor(1, 2, 0, 2)))
            .add(&a[0][2].mul(&minor(1, 2, 0, 1)));
        let scale = det.c.iter().flatten().fold(0.0_f64, |m, c| m.max(c.abs()));
        let normalised = scale > 0.0 && scale.is_finite();
        if normalised {
            det.c.iter_mut().flatten().for_each(|c| *c /= scale);
        }
        let entry_scale = if normalised {
            scale.cbrt().recip()
        } else {
            1.0
        };
        // Monomial slots of (n1², n2², n3², n2n3, n1n3, n1n2) in the dense [a][b] layout.
        let slots = [(2, 0), (0, 2), (0, 0), (0, 1), (1, 0), (1, 1)];
        let mut entries = [[0.0; 6]; 9];
        for i in 0..3 {
            for k in 0..3 {
                for (m, &(pa, pb)) in slots.iter().enumerate() {
                    entries[3 * i + k][m] = quadratic[i][k].c[pa][pb] * entry_scale;
                }
            }
        }
        let first: [Homogeneous; 3] = std::array::from_fn(|v| det.derivative(v));
        Self {
            entries,
            gradient: std::array::from_fn(|v| first[v].flatten::<21>()),
            hessian: std::array::from_fn(|h| {
                let (q, r) = HESSIAN_PAIRS[h];
                first[q].derivative(r).flatten::<15>()
            }),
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
    #[inline]
    pub fn value(&self, n: &Vector3<f64>) -> f64 {
        let (x, y, z) = (n[0], n[1], n[2]);
        let mono = [x * x, y * y, z * z, y * z, x * z, x * y];
        let a: [f64; 9] = std::array::from_fn(|e| {
            let c = &self.entries[e];
            c[0] * mono[0]
                + c[1] * mono[1]
                + c[2] * mono[2]
                + c[3] * mono[3]
                + c[4] * mono[4]
                + c[5] * mono[5]
        });
        a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6])
            + a[2] * (a[3] * a[7] - a[4] * a[6])
    }

    /// Scaled value, gradient and Hessian of the sextic at `n` (Euclidean derivatives in R³).
    pub fn derivatives(&self, n: &Vector3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let p = Self::powers(n);
        let mut quartic = [0.0; 15];
        let mut quintic = [0.0; 21];
        let mut t = 0;
        for a in 0..=4 {
            for b in 0..=4 - a {
                quartic[t] = p[0][a] * p[1][b] * p[2][4 - a - b];
                t += 1;
            }
        }
        t = 0;
        for a in 0..=5 {
            for b in 0..=5 - a {
                quintic[t] = p[0][a] * p[1][b] * p[2][5 - a - b];
                t += 1;
            }
        }
        let dot = |c: &[f64], m: &[f64]| c.iter().zip(m).map(|(x, y)| x * y).sum::<f64>();
        let gradient = Vector3::new(
            dot(&self.gradient[0], &quintic),
            dot(&self.gradient[1], &quintic),
            dot(&self.gradient[2], &quintic),
        );
        let mut hessian = Matrix3::zeros();
        for (h, &(q, r)) in HESSIAN_PAIRS.iter().enumerate() {
            let value = dot(&self.hessian[h], &quartic);
            hessian[(q, r)] = value;
            hessian[(r, q)] = value;
        }
        (self.value(n), gradient, hessian)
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
            assert_relative_eq!(
                g * form.scale,
                det_gradient(&d, &n),
                max_relative = 1e-11,
                epsilon = 1e-9
            );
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
