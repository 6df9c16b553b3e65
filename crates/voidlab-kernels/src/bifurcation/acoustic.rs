//! The acoustic (localization) tensor of a Mandel tangent, its determinant, gradient and
//! null vector (theory A.1, C.1, C.6).

use crate::elasticity::IsotropicElasticity;
use crate::tensor::{Mandel4, MANDEL_WEIGHTS};
use nalgebra::{Matrix3, Matrix3x6, Matrix6, Vector3, SVD};

/// The 6×3 "n-matrix" of theory A.1 (Voigt order 11, 22, 33, 23, 13, 12), transposed.
///
/// ```text
/// Nvᵀ = [[n1, 0, 0, 0, n3, n2], [0, n2, 0, n3, 0, n1], [0, 0, n3, n2, n1, 0]]
/// ```
fn n_matrix_transposed(n: &Vector3<f64>) -> Matrix3x6<f64> {
    Matrix3x6::new(
        n[0], 0.0, 0.0, 0.0, n[2], n[1], //
        0.0, n[1], 0.0, n[2], 0.0, n[0], //
        0.0, 0.0, n[2], n[1], n[0], 0.0,
    )
}

/// Tensor components `D_IJ = D_M[I][J] / (w_I w_J)` of a Mandel matrix (Voigt pairs, unscaled).
pub(crate) fn tensor_components(tangent: &Mandel4) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| tangent[(i, j)] / (MANDEL_WEIGHTS[i] * MANDEL_WEIGHTS[j]))
}

/// Acoustic tensor of a fourth-order tangent for the plane of normal `n` (theory C.1, A.1).
///
/// ```text
/// A_ik(n) = n_j D_ijkl n_l = (Nvᵀ W⁻¹ D_M W⁻¹ Nv)_ik,   W = diag(1, 1, 1, √2, √2, √2)
/// ```
///
/// `D_M` need not be symmetric (non-associated or algorithmic tangents); then `A` is not
/// symmetric either. `n` is used as given (it is not normalised), so `A` is quadratic in `n`.
pub fn acoustic_tensor(tangent: &Mandel4, normal: &Vector3<f64>) -> Matrix3<f64> {
    // W⁻¹ folded into the n-matrix: its shear rows carry 1/√2.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let (x, y, z) = (normal[0], normal[1], normal[2]);
    let nt = Matrix3x6::new(
        x,
        0.0,
        0.0,
        0.0,
        h * z,
        h * y, //
        0.0,
        y,
        0.0,
        h * z,
        0.0,
        h * x, //
        0.0,
        0.0,
        z,
        h * y,
        h * x,
        0.0,
    );
    nt * tangent * nt.transpose()
}

/// Determinant of the acoustic tensor of the unit normal `n / |n|`, relative to the elastic one
/// (theory C.6).
///
/// ```text
/// g(n) = det A(n̂) / det A^e(n̂),   det A^e = G² (λ + 2G)  (the same for every n̂)
/// ```
///
/// Equals 1 for the elastic tangent and changes sign at loss of ellipticity. A zero or
/// non-finite normal gives NaN.
pub fn det_ratio(
    tangent: &Mandel4,
    elasticity: &IsotropicElasticity,
    normal: &Vector3<f64>,
) -> f64 {
    let length = normal.norm();
    if !(length.is_finite() && length > 0.0) {
        return f64::NAN;
    }
    acoustic_tensor(tangent, &(normal / length)).determinant() / elasticity.acoustic_determinant()
}

/// Adjugate (transposed cofactor matrix) of a 3×3 matrix, `adj(A) A = det(A) I`.
///
/// ```text
/// adj(A)_ij = (−1)^(i+j) M_ji   (M_ji: minor of A without row j and column i)
/// ```
pub(crate) fn adjugate(a: &Matrix3<f64>) -> Matrix3<f64> {
    let c = |r0: usize, r1: usize, c0: usize, c1: usize| {
        a[(r0, c0)] * a[(r1, c1)] - a[(r0, c1)] * a[(r1, c0)]
    };
    Matrix3::new(
        c(1, 2, 1, 2),
        -c(0, 2, 1, 2),
        c(0, 1, 1, 2),
        -c(1, 2, 0, 2),
        c(0, 2, 0, 2),
        -c(0, 1, 0, 2),
        c(1, 2, 0, 1),
        -c(0, 2, 0, 1),
        c(0, 1, 0, 1),
    )
}

/// Gradient of `det A(n)` with respect to the (unnormalised) normal, through the adjugate
/// (theory C.6, step 2), so that it stays finite where `det A = 0`.
///
/// ```text
/// ∂ det A/∂n_p = adj(A)_ki ∂A_ik/∂n_p = adj(A)_ki (D_ipkl + D_ilkp) n_l
/// ```
///
/// Project it with `(I − n⊗n)` for the gradient on the unit sphere.
pub fn det_gradient(tangent: &Mandel4, normal: &Vector3<f64>) -> Vector3<f64> {
    let adj = adjugate(&acoustic_tensor(tangent, normal));
    let d = tensor_components(tangent);
    // ∂A/∂n_p = E_pᵀ D Nv + Nvᵀ D E_p, with E_p = ∂Nv/∂n_p (constant 0/1 patterns).
    let nt = n_matrix_transposed(normal);
    let mut gradient = Vector3::zeros();
    for p in 0..3 {
        let mut e = Vector3::zeros();
        e[p] = 1.0;
        let et = n_matrix_transposed(&e);
        let da = et * d * nt.transpose() + nt * d * et.transpose();
        // tr(adj(A) dA) = Σ adj_ki dA_ik
        gradient[p] = (adj * da).trace();
    }
    gradient
}

/// Unit null vector (failure mode) `m` of the acoustic tensor: the right singular vector of its
/// smallest singular value, with the sign fixed by `m·n ≥ 0` (theory C.1, C.6 step 3).
///
/// ```text
/// A(n) m ≈ 0,   |m| = 1,   m·n ≥ 0   (canonical sign when |m·n| ≤ 1e-8)
/// ```
///
/// For a symmetric `A` this is the eigenvector of the eigenvalue of smallest magnitude.
/// Returns `None` if `A` is not finite.
pub fn null_vector(acoustic: &Matrix3<f64>, normal: &Vector3<f64>) -> Option<Vector3<f64>> {
    if !acoustic.iter().all(|v| v.is_finite()) {
        return None;
    }
    let scale = acoustic.amax();
    if scale == 0.0 {
        return Some(canonical_sign(normal));
    }
    let svd = SVD::try_new(acoustic / scale, false, true, 1e-15, 200)?;
    let v_t = svd.v_t?;
    let k = (0..3)
        .min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))
        .unwrap_or(0);
    let m: Vector3<f64> = v_t.row(k).transpose();
    let along = m.dot(normal);
    // Below 1e-8 the sign of m·n is round-off (shear bands have m·n = 0): use the canonical sign.
    Some(if along > 1e-8 {
        m
    } else if along < -1e-8 {
        -m
    } else {
        canonical_sign(&m)
    })
}

/// The deterministic representative of `±v`: the first component with `|v_i| > 1e-12 |v|` is
/// positive (n and −n describe the same plane).
///
/// ```text
/// v ↦ sign(v_k) v,   k = first i with |v_i| > 1e-12 |v|
/// ```
pub fn canonical_sign(v: &Vector3<f64>) -> Vector3<f64> {
    let threshold = 1e-12 * v.amax();
    match v.iter().find(|c| c.abs() > threshold) {
        Some(&c) if c < 0.0 => -v,
        _ => *v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::to_full4;
    use approx::assert_relative_eq;

    fn nonsymmetric_tangent() -> Mandel4 {
        Mandel4::from_fn(|i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 4.0 + if i == j { 20.0 } else { 0.0 }
        })
    }

    #[test]
    fn acoustic_tensor_works() {
        // Elastic: A^e = G I + (λ+G) n⊗n (theory A.1), determinant G²(λ+2G).
        let el = IsotropicElasticity::new(2.0e11, 0.3).unwrap();
        let n = Vector3::new(0.3, -0.5, 0.8).normalize();
        let a = acoustic_tensor(&el.stiffness(), &n);
        let expected =
            el.shear() * Matrix3::identity() + (el.lame() + el.shear()) * n * n.transpose();
        assert_relative_eq!(a, expected, max_relative = 1e-14, epsilon = 1e-3);
        assert_relative_eq!(det_ratio(&el.stiffness(), &el, &n), 1.0, epsilon = 1e-13);
        // Non-symmetric D: compare with the explicit 81-component contraction.
        let d = nonsymmetric_tangent();
        let full = to_full4(&d);
        let mut direct = Matrix3::zeros();
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    for l in 0..3 {
                        direct[(i, k)] += n[j] * full[i][j][k][l] * n[l];
                    }
                }
            }
        }
        assert_relative_eq!(acoustic_tensor(&d, &n), direct, epsilon = 1e-12);
    }

    #[test]
    fn det_gradient_works() {
        // Central differences of det A(n) in R³ (not on the sphere).
        let d = nonsymmetric_tangent();
        let n = Vector3::new(0.2, 0.7, -0.4);
        let g = det_gradient(&d, &n);
        let h = 1e-6;
        for p in 0..3 {
            let mut e = Vector3::zeros();
            e[p] = h;
            let fd = (acoustic_tensor(&d, &(n + e)).determinant()
                - acoustic_tensor(&d, &(n - e)).determinant())
                / (2.0 * h);
            assert_relative_eq!(g[p], fd, max_relative = 1e-7, epsilon = 1e-8);
        }
        let a = acoustic_tensor(&d, &n);
        assert_relative_eq!(
            adjugate(&a) * a,
            a.determinant() * Matrix3::identity(),
            epsilon = 1e-9
        );
    }

    #[test]
    fn null_vector_works() {
        // A = G I + (λ+G) n⊗n − a⊗b/h built singular: its null vector is found.
        let n = Vector3::new(0.6, 0.0, 0.8);
        let m = Vector3::new(1.0, 2.0, -0.5).normalize();
        let u = Vector3::new(0.0, 1.0, 0.0);
        let a = Matrix3::identity() - m * m.transpose() + u * n.transpose() * 0.3;
        // a m = m − m + 0.3 u (n·m): make n·m irrelevant by projecting u out.
        let a = a - (a * m) * m.transpose();
        let found = null_vector(&a, &n).unwrap();
        assert_relative_eq!((a * found).norm(), 0.0, epsilon = 1e-14);
        assert!(found.dot(&n) >= 0.0);
        assert_relative_eq!(found.norm(), 1.0, epsilon = 1e-14);
    }

    #[test]
    fn null_vector_handles_errors() {
        let n = Vector3::new(0.0, 0.0, 1.0);
        let mut a = Matrix3::identity();
        a[(1, 2)] = f64::NAN;
        assert!(null_vector(&a, &n).is_none());
        assert_eq!(null_vector(&Matrix3::zeros(), &n), Some(n));
        let el = IsotropicElasticity::new(1.0, 0.25).unwrap();
        assert!(det_ratio(&el.stiffness(), &el, &Vector3::zeros()).is_nan());
        assert_eq!(
            canonical_sign(&Vector3::new(0.0, -1.0, 2.0)),
            Vector3::new(0.0, 1.0, -2.0)
        );
    }
}
