//! Symmetric second-order and minor-symmetric fourth-order tensors in Mandel notation.
//!
//! ```text
//! a_M = [a11, a22, a33, √2 a23, √2 a13, √2 a12]      (order 11, 22, 33, 23, 13, 12)
//! a : b = a_M · b_M,     (C : a)_M = C_M a_M,     C_M[I][J] = w_I w_J C_ijkl,   w = (1,1,1,√2,√2,√2)
//! ```
//!
//! The Mandel basis is orthonormal, so double contractions are dot products, the
//! symmetric fourth-order identity is the 6×6 identity and inverses are tensor inverses
//! (theory A.1). Components passed in and out of this module are *tensor* components
//! (ε12, not the engineering shear γ12 = 2ε12).

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// A symmetric second-order tensor (stress, strain) as a Mandel 6-vector.
pub type Mandel = Vector6<f64>;
/// A fourth-order tensor with minor symmetries (stiffness, tangent) as a Mandel 6×6 matrix.
pub type Mandel4 = Matrix6<f64>;

/// √2, the Mandel weight of the shear slots.
pub const SQRT2: f64 = std::f64::consts::SQRT_2;

/// Index pairs (i, j) of the six Mandel slots, order 11, 22, 33, 23, 13, 12.
pub const MANDEL_PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// Mandel weights `w = (1, 1, 1, √2, √2, √2)`.
pub const MANDEL_WEIGHTS: [f64; 6] = [1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2];

/// Component names in Mandel slot order, as used in case files and CSV columns.
pub const COMPONENT_NAMES: [&str; 6] = ["11", "22", "33", "23", "13", "12"];

/// Mandel slot of the tensor component (i, j) (zero-based, either order).
#[inline]
pub fn slot(i: usize, j: usize) -> usize {
    match (i.min(j), i.max(j)) {
        (0, 0) => 0,
        (1, 1) => 1,
        (2, 2) => 2,
        (1, 2) => 3,
        (0, 2) => 4,
        (0, 1) => 5,
        _ => panic!("tensor index out of range: ({i}, {j})"),
    }
}

/// Builds a Mandel vector from tensor components `[a11, a22, a33, a23, a13, a12]`.
///
/// ```text
/// a_M = [a11, a22, a33, √2 a23, √2 a13, √2 a12]
/// ```
#[inline]
pub fn from_components(c: [f64; 6]) -> Mandel {
    Mandel::new(c[0], c[1], c[2], SQRT2 * c[3], SQRT2 * c[4], SQRT2 * c[5])
}

/// Tensor components `[a11, a22, a33, a23, a13, a12]` of a Mandel vector.
#[inline]
pub fn to_components(a: &Mandel) -> [f64; 6] {
    [a[0], a[1], a[2], a[3] / SQRT2, a[4] / SQRT2, a[5] / SQRT2]
}

/// Tensor component `a_ij` of a Mandel vector.
#[inline]
pub fn component(a: &Mandel, i: usize, j: usize) -> f64 {
    let s = slot(i, j);
    a[s] / MANDEL_WEIGHTS[s]
}

/// The second-order identity `I`, `I_M = [1, 1, 1, 0, 0, 0]`.
#[inline]
pub fn identity() -> Mandel {
    Mandel::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0)
}

/// True when every component is finite (no NaN, no ±∞).
///
/// Without short-circuit: six independent exponent tests and an `and`, which the compiler
/// keeps branch-free on the kernels' hot paths (`all` stops at the first failure, one branch
/// per component).
#[inline]
pub fn is_finite(a: &Mandel) -> bool {
    a.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// Trace `tr a = a11 + a22 + a33`.
#[inline]
pub fn trace(a: &Mandel) -> f64 {
    a[0] + a[1] + a[2]
}

/// Mean (hydrostatic) part `tr a / 3`; for a stress, the mean stress `σ_m`, positive in tension.
#[inline]
pub fn mean(a: &Mandel) -> f64 {
    trace(a) / 3.0
}

/// Deviator `dev a = a − (tr a / 3) I`.
#[inline]
pub fn deviator(a: &Mandel) -> Mandel {
    let m = mean(a);
    Mandel::new(a[0] - m, a[1] - m, a[2] - m, a[3], a[4], a[5])
}

/// Double contraction `a : b`.
#[inline]
pub fn double_dot(a: &Mandel, b: &Mandel) -> f64 {
    a.dot(b)
}

/// Frobenius norm `|a| = sqrt(a : a)`.
#[inline]
pub fn norm(a: &Mandel) -> f64 {
    a.norm()
}

/// Von Mises equivalent `q = sqrt(3/2 s : s)` with `s = dev a`.
#[inline]
pub fn von_mises(a: &Mandel) -> f64 {
    (1.5 * deviator(a).norm_squared()).sqrt()
}

/// Dyadic product `a ⊗ b` (fourth order): `(a ⊗ b) : c = a (b : c)`.
#[inline]
pub fn dyad(a: &Mandel, b: &Mandel) -> Mandel4 {
    a * b.transpose()
}

/// Symmetric fourth-order identity `I_s` (the 6×6 identity in Mandel form).
#[inline]
pub fn identity4() -> Mandel4 {
    Mandel4::identity()
}

/// Volumetric projector `P_vol = (1/3) I ⊗ I`.
#[inline]
pub fn volumetric_projector() -> Mandel4 {
    let i = identity();
    dyad(&i, &i) / 3.0
}

/// Deviatoric projector `P_dev = I_s − (1/3) I ⊗ I`.
#[inline]
pub fn deviatoric_projector() -> Mandel4 {
    identity4() - volumetric_projector()
}

/// Full 3×3 matrix of a Mandel vector.
#[inline]
pub fn to_matrix3(a: &Mandel) -> Matrix3<f64> {
    let c = to_components(a);
    Matrix3::new(c[0], c[5], c[4], c[5], c[1], c[3], c[4], c[3], c[2])
}

/// Mandel vector of the symmetric part of a 3×3 matrix.
#[inline]
pub fn from_matrix3(m: &Matrix3<f64>) -> Mandel {
    let s = 0.5 * (m + m.transpose());
    from_components([
        s[(0, 0)],
        s[(1, 1)],
        s[(2, 2)],
        s[(1, 2)],
        s[(0, 2)],
        s[(0, 1)],
    ])
}

/// Symmetrised dyad of two vectors, `sym(a ⊗ b) = (a ⊗ b + b ⊗ a)/2`, as a Mandel vector.
#[inline]
pub fn sym_dyad(a: &Vector3<f64>, b: &Vector3<f64>) -> Mandel {
    from_matrix3(&(a * b.transpose()))
}

/// Traction `t = σ · n` of a symmetric tensor on the plane with normal `n`.
#[inline]
pub fn traction(a: &Mandel, n: &Vector3<f64>) -> Vector3<f64> {
    to_matrix3(a) * n
}

/// Full fourth-order array `D_ijkl` of a Mandel matrix: `D_ijkl = D_M[I][J] / (w_I w_J)`.
pub fn to_full4(d: &Mandel4) -> [[[[f64; 3]; 3]; 3]; 3] {
    let mut full = [[[[0.0; 3]; 3]; 3]; 3];
    for (ii, &(i, j)) in MANDEL_PAIRS.iter().enumerate() {
        for (jj, &(k, l)) in MANDEL_PAIRS.iter().enumerate() {
            let v = d[(ii, jj)] / (MANDEL_WEIGHTS[ii] * MANDEL_WEIGHTS[jj]);
            for (p, q) in [(i, j), (j, i)] {
                for (r, s) in [(k, l), (l, k)] {
                    full[p][q][r][s] = v;
                }
            }
        }
    }
    full
}

/// Mandel matrix of a full fourth-order array, averaging over the minor symmetries.
pub fn from_full4(full: &[[[[f64; 3]; 3]; 3]; 3]) -> Mandel4 {
    let mut d = Mandel4::zeros();
    for (ii, &(i, j)) in MANDEL_PAIRS.iter().enumerate() {
        for (jj, &(k, l)) in MANDEL_PAIRS.iter().enumerate() {
            let avg =
                0.25 * (full[i][j][k][l] + full[j][i][k][l] + full[i][j][l][k] + full[j][i][l][k]);
            d[(ii, jj)] = avg * MANDEL_WEIGHTS[ii] * MANDEL_WEIGHTS[jj];
        }
    }
    d
}

/// Rotation `R a Rᵀ` of a symmetric tensor.
pub fn rotate(a: &Mandel, r: &Matrix3<f64>) -> Mandel {
    from_matrix3(&(r * to_matrix3(a) * r.transpose()))
}

/// Mandel matrix `Q` of the rotation `R`, such that `rotate(a, R) = Q a` and
/// `D' = Q D Qᵀ` rotates a fourth-order tensor (`Q` is orthogonal).
pub fn rotation4(r: &Matrix3<f64>) -> Mandel4 {
    let mut q = Mandel4::zeros();
    for j in 0..6 {
        let mut e = Mandel::zeros();
        e[j] = 1.0;
        q.set_column(j, &rotate(&e, r));
    }
    q
}

/// Principal values of a symmetric tensor, sorted descending (`a1 ≥ a2 ≥ a3`).
pub fn principal_values(a: &Mandel) -> [f64; 3] {
    let e = to_matrix3(a).symmetric_eigenvalues();
    let mut v = [e[0], e[1], e[2]];
    v.sort_by(|x, y| y.total_cmp(x));
    v
}

/// Central differences of a strain-to-stress map around `strain`, one Mandel strain
/// component at a time: the finite-difference reference for consistent tangents.
///
/// ```text
/// D_:j ≈ (σ(ε + h e_j) − σ(ε − h e_j)) / (2h),   j = 1 … 6 (Mandel basis e_j)
/// ```
/// The first error of `stress` is returned (a point that fails in a neighbour has no
/// tangent to compare).
pub fn central_differences<E>(
    mut stress: impl FnMut(&Mandel) -> Result<Mandel, E>,
    strain: &Mandel,
    h: f64,
) -> Result<Mandel4, E> {
    let mut d = Mandel4::zeros();
    for j in 0..6 {
        let mut e = Mandel::zeros();
        e[j] = h;
        let up = stress(&(strain + e))?;
        let down = stress(&(strain - e))?;
        d.set_column(j, &((up - down) / (2.0 * h)));
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample() -> Mandel {
        from_components([1.0, -2.0, 0.5, 0.3, -0.7, 1.1])
    }

    #[test]
    fn is_finite_works() {
        let mut a = from_components([1e300, -1e300, 1e300, 1e300, 0.0, -3.0]);
        assert!(is_finite(&a));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            a[4] = bad;
            assert!(!is_finite(&a));
        }
        a[4] = f64::INFINITY;
        a[5] = f64::NEG_INFINITY;
        assert!(!is_finite(&a));
    }

    #[test]
    fn components_round_trip_works() {
        let c = [1.0, -2.0, 0.5, 0.3, -0.7, 1.1];
        let a = from_components(c);
        assert_eq!(to_components(&a), c);
        assert_relative_eq!(component(&a, 2, 1), 0.3);
        assert_relative_eq!(component(&a, 0, 1), 1.1);
    }

    #[test]
    fn double_dot_matches_full_contraction_works() {
        let a = sample();
        let b = from_components([0.2, 0.4, -1.0, 2.0, 0.1, -0.3]);
        let (ma, mb) = (to_matrix3(&a), to_matrix3(&b));
        let full: f64 = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| ma[(i, j)] * mb[(i, j)])
            .sum();
        assert_relative_eq!(double_dot(&a, &b), full, epsilon = 1e-14);
        assert_relative_eq!(from_matrix3(&ma), a, epsilon = 1e-15);
    }

    #[test]
    fn invariants_work() {
        let a = sample();
        assert_relative_eq!(trace(&deviator(&a)), 0.0, epsilon = 1e-15);
        let s = deviator(&a);
        assert_relative_eq!(von_mises(&a), (1.5 * double_dot(&s, &s)).sqrt());
        let uni = from_components([3.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_relative_eq!(von_mises(&uni), 3.0, epsilon = 1e-14);
        let p = principal_values(&a);
        assert_relative_eq!(p[0] + p[1] + p[2], trace(&a), epsilon = 1e-13);
        assert!(p[0] >= p[1] && p[1] >= p[2]);
    }

    #[test]
    fn projectors_work() {
        let a = sample();
        assert_relative_eq!(deviatoric_projector() * a, deviator(&a), epsilon = 1e-14);
        assert_relative_eq!(
            volumetric_projector() * a,
            mean(&a) * identity(),
            epsilon = 1e-14
        );
    }

    #[test]
    fn full4_round_trip_works() {
        let mut d = Mandel4::zeros();
        for i in 0..6 {
            for j in 0..6 {
                d[(i, j)] = (i * 7 + j * 3) as f64 - 10.0;
            }
        }
        let full = to_full4(&d);
        assert_relative_eq!(from_full4(&full), d, epsilon = 1e-13);
        // (D:a)_ij = D_ijkl a_kl
        let a = sample();
        let ma = to_matrix3(&a);
        let mut out = Matrix3::zeros();
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    for l in 0..3 {
                        out[(i, j)] += full[i][j][k][l] * ma[(k, l)];
                    }
                }
            }
        }
        assert_relative_eq!(from_matrix3(&out), d * a, epsilon = 1e-12);
    }

    #[test]
    fn rotation_works() {
        let r = *nalgebra::Rotation3::from_euler_angles(0.3, -0.8, 1.2).matrix();
        let a = sample();
        let q = rotation4(&r);
        assert_relative_eq!(q * a, rotate(&a, &r), epsilon = 1e-13);
        assert_relative_eq!(q.transpose() * q, Mandel4::identity(), epsilon = 1e-13);
        assert_relative_eq!(von_mises(&rotate(&a, &r)), von_mises(&a), epsilon = 1e-13);
    }

    #[test]
    fn sym_dyad_and_traction_work() {
        let n = Vector3::new(0.0, 0.6, 0.8);
        let m = Vector3::new(1.0, 0.0, 0.0);
        let s = sym_dyad(&m, &n);
        assert_relative_eq!(component(&s, 0, 1), 0.3, epsilon = 1e-15);
        assert_relative_eq!(double_dot(&s, &s), 0.5, epsilon = 1e-15);
        let t = traction(&sample(), &n);
        assert_relative_eq!(t, to_matrix3(&sample()) * n, epsilon = 1e-15);
    }

    #[test]
    fn central_differences_works() {
        // A linear map is differenced exactly; a quadratic one to O(h²) (here exactly, since
        // the central difference of a quadratic has no error term).
        let c = volumetric_projector() * 3.0 + deviatoric_projector() * 2.0;
        let d = central_differences(|e| Ok::<_, ()>(c * e), &sample(), 1e-3).unwrap();
        assert_relative_eq!(d, c, epsilon = 1e-12);
        let q = |e: &Mandel| Ok::<_, ()>(e.component_mul(e));
        let d = central_differences(q, &sample(), 1e-4).unwrap();
        assert_relative_eq!(d, Mandel4::from_diagonal(&(2.0 * sample())), epsilon = 1e-9);
    }

    #[test]
    fn central_differences_handles_errors() {
        // The map's error is passed on, from the first failing neighbour.
        let mut calls = 0;
        let e = central_differences(
            |e: &Mandel| {
                calls += 1;
                if e[2] > 0.6 {
                    Err(e[2])
                } else {
                    Ok(*e)
                }
            },
            &sample(),
            0.2,
        )
        .unwrap_err();
        assert_relative_eq!(e, 0.7);
        assert_eq!(calls, 5);
    }

    #[test]
    #[should_panic]
    fn slot_handles_errors() {
        slot(3, 0);
    }
}
