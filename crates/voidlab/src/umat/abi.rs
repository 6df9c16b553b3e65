//! The Abaqus/Standard UMAT calling convention and the conversions at its boundary.
//!
//! ```text
//! SUBROUTINE UMAT(STRESS, STATEV, DDSDDE, SSE, SPD, SCD, RPL, DDSDDT, DRPLDE, DRPLDT,
//!                 STRAN, DSTRAN, TIME, DTIME, TEMP, DTEMP, PREDEF, DPRED, CMNAME,
//!                 NDI, NSHR, NTENS, NSTATV, PROPS, NPROPS, COORDS, DROT, PNEWDT,
//!                 CELENT, DFGRD0, DFGRD1, NOEL, NPT, LAYER, KSPT, JSTEP, KINC)
//! ```
//! All 37 arguments are passed by reference (Fortran), reals as `f64`, integers as `i32`;
//! `CHARACTER*80 CMNAME` adds its length as a hidden `size_t` after the last argument
//! (gfortran ≥ 8, ifort). `JSTEP(4)` of recent releases is `KSTEP` of older ones: its first
//! entry is the step number.
//!
//! Components are ordered 11, 22, 33, 12, 13, 23 (NDI = 3 direct, NSHR shear), strains carry
//! the engineering shear γ_ij = 2 ε_ij, stresses the tensor components, and `DDSDDE(NTENS,
//! NTENS)` is column-major with `DDSDDE(i, j) = ∂Δσ_i/∂Δε_j` over engineering shear. voidlab's
//! kernels use Mandel components (order 11, 22, 33, 23, 13, 12, shear slots × √2), so:
//!
//! ```text
//! ε_M[m(a)] = w_a ε_a,   w = 1 (direct), 1/√2 (engineering shear γ = √2 ε_M)
//! σ_M[m(a)] = v_a σ_a,   v = 1 (direct), √2 (shear)
//! D_M[m(a), m(b)] = v_a c_b DDSDDE(a, b),   c = 1 (direct), √2 (shear): ∂γ/∂ε_M = √2
//! ```
//! with m = (0, 1, 2, 5, 4, 3) the Mandel slot of each UMAT component.

use voidlab_kernels::tensor::{Mandel, Mandel4, SQRT2};

/// The UMAT entry point: 37 arguments by reference, then the hidden length of CMNAME (the
/// one type of `crates/voidlab-umat`, whose `umat_` a case reaches as `@voidlab_umat`).
pub use voidlab_umat::UmatFn;

/// The declared length of CMNAME (`CHARACTER*80`).
pub const CMNAME_LEN: usize = 80;

/// The Mandel slot of each UMAT component 11, 22, 33, 12, 13, 23.
pub const MANDEL_SLOT: [usize; 6] = [0, 1, 2, 5, 4, 3];

/// The factor that turns a UMAT strain component into its Mandel one (1, or 1/√2 for γ).
fn strain_weight(a: usize) -> f64 {
    if a < 3 {
        1.0
    } else {
        std::f64::consts::FRAC_1_SQRT_2
    }
}

/// The factor that turns a UMAT stress component into its Mandel one (1, or √2 for shear).
fn stress_weight(a: usize) -> f64 {
    if a < 3 {
        1.0
    } else {
        SQRT2
    }
}

/// A Mandel strain as the UMAT's first `ntens` components (engineering shear).
pub fn strain_to_umat(eps: &Mandel, ntens: usize) -> [f64; 6] {
    std::array::from_fn(|a| {
        if a < ntens {
            eps[MANDEL_SLOT[a]] / strain_weight(a)
        } else {
            0.0
        }
    })
}

/// A Mandel stress as the UMAT's first `ntens` components (tensor components).
pub fn stress_to_umat(sigma: &Mandel, ntens: usize) -> [f64; 6] {
    std::array::from_fn(|a| {
        if a < ntens {
            sigma[MANDEL_SLOT[a]] / stress_weight(a)
        } else {
            0.0
        }
    })
}

/// The UMAT's first `ntens` stress components as a Mandel stress (the others zero).
pub fn stress_from_umat(s: &[f64; 6], ntens: usize) -> Mandel {
    let mut m = Mandel::zeros();
    for a in 0..ntens {
        m[MANDEL_SLOT[a]] = stress_weight(a) * s[a];
    }
    m
}

/// A column-major `DDSDDE(ntens, ntens)` as the Mandel tangent `∂σ_M/∂ε_M` (the rows and
/// columns of the components the UMAT does not have are zero).
pub fn tangent_from_umat(ddsdde: &[f64; 36], ntens: usize) -> Mandel4 {
    let mut d = Mandel4::zeros();
    for b in 0..ntens {
        for a in 0..ntens {
            d[(MANDEL_SLOT[a], MANDEL_SLOT[b])] =
                stress_weight(a) / strain_weight(b) * ddsdde[a + ntens * b];
        }
    }
    d
}

/// CMNAME as the UMAT sees it: the name, blank-padded to 80 characters (longer names are
/// refused by the case validation).
pub fn cmname_buffer(name: &str) -> [u8; CMNAME_LEN] {
    let mut b = [b' '; CMNAME_LEN];
    for (d, s) in b.iter_mut().zip(name.bytes()) {
        *d = s;
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use voidlab_kernels::elasticity::IsotropicElasticity;
    use voidlab_kernels::tensor;

    #[test]
    fn conversions_round_trip_works() {
        let eps = tensor::from_components([1e-3, -2e-4, 3e-4, 4e-4, -5e-4, 6e-4]);
        let u = strain_to_umat(&eps, 6);
        // 11, 22, 33, then engineering 12, 13, 23
        assert_eq!(u[..3], [1e-3, -2e-4, 3e-4]);
        assert_relative_eq!(u[3], 2.0 * 6e-4, max_relative = 1e-15);
        assert_relative_eq!(u[4], 2.0 * -5e-4, max_relative = 1e-15);
        assert_relative_eq!(u[5], 2.0 * 4e-4, max_relative = 1e-15);
        let s = tensor::from_components([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let su = stress_to_umat(&s, 6);
        assert_relative_eq!(su[3], 6.0, max_relative = 1e-15);
        assert_relative_eq!(su[5], 4.0, max_relative = 1e-15);
        let back = stress_from_umat(&su, 6);
        assert_relative_eq!(back, s, max_relative = 1e-15);
    }

    #[test]
    fn tangent_from_umat_works() {
        // Isotropic elasticity in Abaqus form (engineering shear: G on the shear diagonal)
        // must become the Mandel stiffness λ 1⊗1 + 2G I.
        let el = IsotropicElasticity::new(200e9, 0.3).unwrap();
        let (l, g) = (el.lame(), el.shear());
        let mut dd = [0.0; 36];
        for j in 0..6 {
            for i in 0..6 {
                dd[i + 6 * j] = match (i < 3, j < 3) {
                    (true, true) => l + if i == j { 2.0 * g } else { 0.0 },
                    (false, false) if i == j => g,
                    _ => 0.0,
                };
            }
        }
        assert_relative_eq!(
            tangent_from_umat(&dd, 6),
            el.stiffness(),
            max_relative = 1e-15
        );
        // a column-major entry (row 12, column 11) lands in Mandel (12, 11) × √2
        let mut dd = [0.0; 36];
        dd[3] = 1.0;
        let d = tangent_from_umat(&dd, 6);
        assert_relative_eq!(d[(5, 0)], SQRT2, max_relative = 1e-15);
        assert_eq!(d[(0, 5)], 0.0);
    }

    #[test]
    fn cmname_buffer_works() {
        let b = cmname_buffer("J2");
        assert_eq!(&b[..3], b"J2 ");
        assert!(b[2..].iter().all(|c| *c == b' '));
    }
}
