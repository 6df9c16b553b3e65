//! Component orders of the Abaqus interfaces and their conversion to Mandel notation.
//!
//! ```text
//! Mandel (kernel):   a_M = [a11, a22, a33, √2 a23, √2 a13, √2 a12]
//! UMAT, NTENS = 6:   [11, 22, 33, 12, 13, 23]        NTENS = 4 (NDI 3, NSHR 1): [11, 22, 33, 12]
//! VUMAT, 3D:         [11, 22, 33, 12, 23, 31]        ndir 3, nshr 1:            [11, 22, 33, 12]
//! ```
//! Stresses are tensor components everywhere. UMAT strains (STRAN, DSTRAN) carry the
//! engineering shear γ_ij = 2 ε_ij, VUMAT strains (strainInc) the tensor shear ε_ij. So a
//! shear slot converts as
//!
//! ```text
//! σ_M = √2 σ_ij,   ε_M = √2 ε_ij = γ_ij/√2,   DDSDDE_kl = ∂σ_k/∂γ_l = (1/w_a) D_M[a][b] (1/√2)
//! ```
//! for UMAT component k in Mandel slot a and shear component l in slot b (a normal column l has
//! factor 1 in place of 1/√2). The elastic shear entry is then G, as Abaqus expects.

use voidlab_kernels::tensor::{Mandel, Mandel4, MANDEL_WEIGHTS, SQRT2};

use crate::input::InputError;

/// The order of the components of one interface: the Mandel slot of each component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    slots: &'static [usize],
}

/// UMAT with NTENS = 6: 11, 22, 33, 12, 13, 23 (also the order of STATEV 3–8).
pub const UMAT_3D: Layout = Layout {
    slots: &[0, 1, 2, 5, 4, 3],
};

/// UMAT with NTENS = 4 (plane strain, axisymmetric) and VUMAT with nshr = 1: 11, 22, 33, 12.
pub const PLANE: Layout = Layout {
    slots: &[0, 1, 2, 5],
};

/// VUMAT in 3D: 11, 22, 33, 12, 23, 31.
pub const VUMAT_3D: Layout = Layout {
    slots: &[0, 1, 2, 5, 3, 4],
};

/// Whether a Mandel slot is a shear slot.
#[inline]
fn is_shear(slot: usize) -> bool {
    slot >= 3
}

impl Layout {
    /// The layout of a UMAT call, from NDI, NSHR and NTENS.
    ///
    /// # Errors
    /// Any other layout than (3, 3, 6) or (3, 1, 4); plane stress (NDI = 2) is not supported.
    pub fn umat(ndi: i32, nshr: i32, ntens: i32) -> Result<Self, InputError> {
        match (ndi, nshr, ntens) {
            (3, 3, 6) => Ok(UMAT_3D),
            (3, 1, 4) => Ok(PLANE),
            _ => Err(InputError(format!(
                "NDI = {ndi}, NSHR = {nshr}, NTENS = {ntens} is not supported: allowed are \
                 NDI = 3, NSHR = 3, NTENS = 6 (3D) and NDI = 3, NSHR = 1, NTENS = 4 \
                 (plane strain, axisymmetric)"
            ))),
        }
    }

    /// The layout of a VUMAT call, from ndir and nshr.
    ///
    /// # Errors
    /// Any other layout than (3, 3) or (3, 1).
    pub fn vumat(ndir: i32, nshr: i32) -> Result<Self, InputError> {
        match (ndir, nshr) {
            (3, 3) => Ok(VUMAT_3D),
            (3, 1) => Ok(PLANE),
            _ => Err(InputError(format!(
                "ndir = {ndir}, nshr = {nshr} is not supported: allowed are ndir = 3, nshr = 3 \
                 (3D) and ndir = 3, nshr = 1 (plane strain, axisymmetric)"
            ))),
        }
    }

    /// The number of components.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Always false: every layout has components.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// A stress (tensor components in this order) as a Mandel vector; absent slots are 0.
    pub fn stress_to_mandel(&self, s: &[f64]) -> Mandel {
        let mut m = Mandel::zeros();
        for (k, &a) in self.slots.iter().enumerate() {
            m[a] = s[k] * MANDEL_WEIGHTS[a];
        }
        m
    }

    /// The tensor components, in this order, of a Mandel stress.
    pub fn stress_from_mandel(&self, m: &Mandel, s: &mut [f64]) {
        for (k, &a) in self.slots.iter().enumerate() {
            s[k] = m[a] / MANDEL_WEIGHTS[a];
        }
    }

    /// A strain with engineering shears (UMAT STRAN, DSTRAN) as a Mandel vector:
    /// `ε_M = γ/√2` in the shear slots.
    pub fn engineering_strain_to_mandel(&self, e: &[f64]) -> Mandel {
        let mut m = Mandel::zeros();
        for (k, &a) in self.slots.iter().enumerate() {
            m[a] = if is_shear(a) { e[k] / SQRT2 } else { e[k] };
        }
        m
    }

    /// The components with engineering shears, in this order, of a Mandel strain:
    /// `γ = √2 ε_M` in the shear slots.
    pub fn engineering_strain_from_mandel(&self, m: &Mandel, e: &mut [f64]) {
        for (k, &a) in self.slots.iter().enumerate() {
            e[k] = if is_shear(a) { SQRT2 * m[a] } else { m[a] };
        }
    }

    /// A strain with tensor shears (VUMAT strainInc) as a Mandel vector.
    pub fn tensor_strain_to_mandel(&self, e: &[f64]) -> Mandel {
        self.stress_to_mandel(e)
    }

    /// The Abaqus Jacobian `DDSDDE_kl = ∂σ_k/∂ε_l` (engineering shear columns), column-major
    /// `n × n`, of a Mandel tangent `dσ_M/dε_M`.
    pub fn ddsdde_from_mandel(&self, d: &Mandel4, ddsdde: &mut [f64]) {
        let n = self.len();
        for (l, &b) in self.slots.iter().enumerate() {
            let column = if is_shear(b) { 1.0 / SQRT2 } else { 1.0 };
            for (k, &a) in self.slots.iter().enumerate() {
                ddsdde[k + l * n] = d[(a, b)] / MANDEL_WEIGHTS[a] * column;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use voidlab_kernels::elasticity::IsotropicElasticity;
    use voidlab_kernels::tensor::from_components;

    #[test]
    fn layouts_work() {
        // tensor components [11, 22, 33, 23, 13, 12] = 1 … 6 in each interface's order
        let m = from_components([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let mut s = [0.0; 6];
        UMAT_3D.stress_from_mandel(&m, &mut s);
        assert_eq!(
            s.map(|v| (v * 1e12).round() / 1e12),
            [1.0, 2.0, 3.0, 6.0, 5.0, 4.0]
        );
        VUMAT_3D.stress_from_mandel(&m, &mut s);
        assert_eq!(
            s.map(|v| (v * 1e12).round() / 1e12),
            [1.0, 2.0, 3.0, 6.0, 4.0, 5.0]
        );
        assert!((UMAT_3D.stress_to_mandel(&[1.0, 2.0, 3.0, 6.0, 5.0, 4.0]) - m).norm() < 1e-14);
        // engineering shear is twice the tensor shear
        let mut e = [0.0; 6];
        UMAT_3D.engineering_strain_from_mandel(&m, &mut e);
        assert!((e[3] - 12.0).abs() < 1e-14 && (e[5] - 8.0).abs() < 1e-14);
        assert!((UMAT_3D.engineering_strain_to_mandel(&e) - m).norm() < 1e-14);
        assert!(
            (VUMAT_3D.tensor_strain_to_mandel(&[1.0, 2.0, 3.0, 6.0, 4.0, 5.0]) - m).norm() < 1e-14
        );
        // the plane layout drops 13 and 23
        let p = PLANE.stress_to_mandel(&[1.0, 2.0, 3.0, 6.0]);
        assert_eq!((p[3], p[4]), (0.0, 0.0));
        assert_eq!(Layout::umat(3, 1, 4).unwrap(), PLANE);
        assert_eq!(Layout::vumat(3, 3).unwrap(), VUMAT_3D);
    }

    /// The elastic Jacobian in Abaqus form: λ + 2G on the diagonal, λ off it, G for shear.
    #[test]
    fn ddsdde_from_mandel_works() {
        let el = IsotropicElasticity::new(200e9, 0.3).unwrap();
        let mut j = [0.0; 36];
        UMAT_3D.ddsdde_from_mandel(&el.stiffness(), &mut j);
        let (lame, g) = (el.lame(), el.shear());
        for k in 0..6 {
            for l in 0..6 {
                let expected = match (k, l) {
                    (k, l) if k == l && k < 3 => lame + 2.0 * g,
                    (k, l) if k < 3 && l < 3 => lame,
                    (k, l) if k == l => g,
                    _ => 0.0,
                };
                assert!((j[k + 6 * l] - expected).abs() < 1e-6 * g, "{k} {l}");
            }
        }
    }

    #[test]
    fn layouts_handle_errors() {
        let e = Layout::umat(2, 1, 3).unwrap_err().0;
        assert!(e.contains("NDI = 2") && e.contains("NTENS = 6"), "{e}");
        assert!(Layout::vumat(2, 1).is_err());
    }
}
