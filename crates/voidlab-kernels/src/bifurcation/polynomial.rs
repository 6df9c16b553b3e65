//! `det A(n)` as an explicit homogeneous sextic polynomial in the normal (theory C.6).
//!
//! Each entry of `A(n)` is a quadratic form in `n`, so `det A(n)` is a homogeneous polynomial
//! of degree 6 with 28 coefficients. Building it once per tangent (about 500 multiply-adds)
//! gives exact values, gradients and Hessians at ~100 flops per point, which makes a Newton
//! method on the unit sphere cheap and quadratically convergent.
//!
//! Homogeneous polynomials of degree d are stored densely in the order
//! `for a in 0..=d { for b in 0..=d−a { n1^a n2^b n3^(d−a−b) } }`, i.e. at index
//! `a(2d+3−a)/2 + b`.

use crate::tensor::{Mandel4, MANDEL_WEIGHTS};
use nalgebra::{Matrix3, Vector3};

/// Index of the monomial `n1^a n2^b n3^(d−a−b)` in a dense homogeneous polynomial of degree d.
const fn index(d: usize, a: usize, b: usize) -> usize {
    a * (2 * d + 3 - a) / 2 + b
}

/// Exponents (a, b) of every monomial of degree `D`, in storage order.
const fn exponents<const D: usize, const N: usize>() -> [(usize, usize); N] {
    let mut out = [(0, 0); N];
    let mut a = 0;
    while a <= D {
        let mut b = 0;
        while b <= D - a {
            out[index(D, a, b)] = (a, b);
            b += 1;
        }
        a += 1;
    }
    out
}

const E4: [(usize, usize); 15] = exponents::<4, 15>();
const E5: [(usize, usize); 21] = exponents::<5, 21>();

/// Compile-time exponent table of degree `D` (evaluated once per monomorphisation).
struct Table<const D: usize, const N: usize>;

impl<const D: usize, const N: usize> Table<D, N> {
    const EXPONENTS: [(usize, usize); N] = exponents::<D, N>();
}

/// Compile-time product index table: term t1 of degree `D1` times term t2 of degree `D2`.
struct ProductTable<const D1: usize, const N1: usize, const D2: usize, const N2: usize>;

impl<const D1: usize, const N1: usize, const D2: usize, const N2: usize>
    ProductTable<D1, N1, D2, N2>
{
    const INDEX: [[usize; N2]; N1] = {
        let e1 = exponents::<D1, N1>();
        let e2 = exponents::<D2, N2>();
        let mut out = [[0; N2]; N1];
        let mut i = 0;
        while i < N1 {
            let mut j = 0;
            while j < N2 {
                out[i][j] = index(D1 + D2, e1[i].0 + e2[j].0, e1[i].1 + e2[j].1);
                j += 1;
            }
            i += 1;
        }
        out
    };
}

/// Product of a degree-`D1` and a degree-`D2` polynomial (coefficients in storage order).
fn multiply<const D1: usize, const N1: usize, const D2: usize, const N2: usize, const N: usize>(
    p: &[f64; N1],
    q: &[f64; N2],
) -> [f64; N] {
    let table = &ProductTable::<D1, N1, D2, N2>::INDEX;
    let mut r = [0.0; N];
    for (x, row) in p.iter().zip(table.iter()) {
        for (y, &t) in q.iter().zip(row.iter()) {
            r[t] += x * y;
        }
    }
    r
}

/// Partial derivative `∂p/∂n_var` of a degree-`D` polynomial (degree `D − 1`, `M` terms).
fn derivative<const D: usize, const N: usize, const M: usize>(
    p: &[f64; N],
    var: usize,
) -> [f64; M] {
    let mut r = [0.0; M];
    for (x, &(a, b)) in p.iter().zip(Table::<D, N>::EXPONENTS.iter()) {
        let c = D - a - b;
        match var {
            0 if a > 0 => r[index(D - 1, a - 1, b)] += a as f64 * x,
            1 if b > 0 => r[index(D - 1, a, b - 1)] += b as f64 * x,
            2 if c > 0 => r[index(D - 1, a, b)] += c as f64 * x,
            _ => {}
        }
    }
    r
}

/// Monomials of degree `D` at `n` from the power tables, in storage order.
#[inline]
fn monomials<const N: usize>(
    e: &[(usize, usize); N],
    degree: usize,
    p: &[[f64; 7]; 3],
) -> [f64; N] {
    std::array::from_fn(|t| {
        let (a, b) = e[t];
        p[0][a] * p[1][b] * p[2][degree - a - b]
    })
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

/// Monomials of the entries, (n1², n2², n3², n2n3, n1n3, n1n2): index pairs (j, l) of n_j n_l.
const ENTRY_MONOMIALS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

impl DeterminantForm {
    /// Builds the sextic of `det A(n)` for a Mandel tangent (any, symmetric or not).
    pub fn new(tangent: &Mandel4) -> Self {
        // Tensor component D_ijkl from the Mandel matrix.
        let slot = |i: usize, j: usize| crate::tensor::slot(i, j);
        let component = |i: usize, j: usize, k: usize, l: usize| {
            let (s, t) = (slot(i, j), slot(k, l));
            tangent[(s, t)] / (MANDEL_WEIGHTS[s] * MANDEL_WEIGHTS[t])
        };
        // A_ik = Σ_{j≤l} (D_ijkl + D_ilkj [j≠l]) n_j n_l, as degree-2 polynomials in storage order.
        let mut quadratic = [[[0.0; 6]; 3]; 3];
        let mut entries = [[0.0; 6]; 9];
        for i in 0..3 {
            for k in 0..3 {
                for (m, &(j, l)) in ENTRY_MONOMIALS.iter().enumerate() {
                    let c = if j == l {
                        component(i, j, k, j)
                    } else {
                        component(i, j, k, l) + component(i, l, k, j)
                    };
                    entries[3 * i + k][m] = c;
                    let mut e = [0usize; 3];
                    e[j] += 1;
                    e[l] += 1;
                    quadratic[i][k][index(2, e[0], e[1])] = c;
                }
            }
        }
        let a = &quadratic;
        let minor = |r0: usize, r1: usize, c0: usize, c1: usize| -> [f64; 15] {
            let x = multiply::<2, 6, 2, 6, 15>(&a[r0][c0], &a[r1][c1]);
            let y = multiply::<2, 6, 2, 6, 15>(&a[r0][c1], &a[r1][c0]);
            std::array::from_fn(|t| x[t] - y[t])
        };
        let t0 = multiply::<2, 6, 4, 15, 28>(&a[0][0], &minor(1, 2, 1, 2));
        let t1 = multiply::<2, 6, 4, 15, 28>(&a[0][1], &minor(1, 2, 0, 2));
        let t2 = multiply::<2, 6, 4, 15, 28>(&a[0][2], &minor(1, 2, 0, 1));
        let mut det: [f64; 28] = std::array::from_fn(|t| t0[t] - t1[t] + t2[t]);
        let scale = det.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
        let normalised = scale > 0.0 && scale.is_finite();
        if normalised {
            det.iter_mut().for_each(|c| *c /= scale);
            let entry_scale = scale.cbrt().recip();
            entries.iter_mut().flatten().for_each(|c| *c *= entry_scale);
        }
        let gradient: [[f64; 21]; 3] = std::array::from_fn(|v| derivative::<6, 28, 21>(&det, v));
        let hessian = std::array::from_fn(|h| {
            let (q, r) = HESSIAN_PAIRS[h];
            derivative::<5, 21, 15>(&gradient[q], r)
        });
        Self {
            entries,
            gradient,
            hessian,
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
        let quartic = monomials(&E4, 4, &p);
        let quintic = monomials(&E5, 5, &p);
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
