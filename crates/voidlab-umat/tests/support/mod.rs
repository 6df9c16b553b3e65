//! Calls of the UMAT and VUMAT entry points from Rust with the Fortran conventions, and the
//! kernel's own update along the same paths (shared by the test binaries).
#![allow(dead_code)]

use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::{dispatch, Coalescence, GtnParameters, Nucleation};
use voidlab_kernels::material::{Behaviour, BehaviourVisitor, Tangents};
use voidlab_kernels::tensor::{from_components, to_components, Mandel};
use voidlab_umat::UmatFn;

/// PROPS: E, ν, σ0, H, q1, q2, q3, f0, f_c, f_F, f_N, ε_N, s_N.
pub const STEEL: [f64; 13] = [
    210e9, 0.3, 300e6, 0.0, 1.5, 1.0, 2.25, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0,
];

/// STEEL with hardening, coalescence (f_c = 0.04, f_F = 0.12) and nucleation.
pub fn all_effects() -> [f64; 13] {
    let mut p = STEEL;
    p[3] = 1e9;
    p[8..].copy_from_slice(&[0.04, 0.12, 0.04, 0.1, 0.05]);
    p
}

/// The kernel parameters of a PROPS card, built here independently of the crate's mapping.
pub fn kernel_parameters(props: &[f64; 13]) -> GtnParameters {
    let el = IsotropicElasticity::new(props[0], props[1]).unwrap();
    let mut p = GtnParameters::gurson(el, props[2], props[7]);
    p.hardening_modulus = props[3];
    (p.q1, p.q2, p.q3) = (props[4], props[5], props[6]);
    if props[8] != 0.0 || props[9] != 0.0 {
        p.coalescence = Some(Coalescence {
            critical_porosity: props[8],
            failure_porosity: props[9],
        });
    }
    if props[10] != 0.0 {
        p.nucleation = Some(Nucleation {
            volume_fraction: props[10],
            mean_strain: props[11],
            deviation: props[12],
        });
    }
    p
}

/// One kernel state along a path: tensor stress [11, 22, 33, 23, 13, 12], f, ε_M, failed.
#[derive(Debug, Clone, Copy)]
pub struct KernelPoint {
    pub stress: [f64; 6],
    pub porosity: f64,
    pub matrix_plastic_strain: f64,
    pub failed: bool,
}

/// The kernel's update along the tensor-strain increments `steps` ([11, 22, 33, 23, 13, 12]).
pub fn kernel_path(props: &[f64; 13], steps: &[[f64; 6]]) -> Vec<KernelPoint> {
    struct Path<'a>(&'a [[f64; 6]]);
    impl BehaviourVisitor for Path<'_> {
        type Output = Vec<KernelPoint>;
        fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Self::Output {
            let mut s = b.initial_state();
            let mut out = Vec::new();
            for de in self.0 {
                s = b
                    .update(&s, &from_components(*de), Tangents::NONE)
                    .unwrap()
                    .state;
                out.push(KernelPoint {
                    stress: to_components(&b.stress(&s)),
                    porosity: b.variable(&s, 0),
                    matrix_plastic_strain: b.variable(&s, 1),
                    failed: b.failed(&s),
                });
            }
            out
        }
    }
    dispatch(kernel_parameters(props), Path(steps)).unwrap()
}

/// `n` equal steps of a straight path to the tensor strain `end` ([11, 22, 33, 23, 13, 12]).
pub fn straight(end: [f64; 6], n: usize) -> Vec<[f64; 6]> {
    vec![end.map(|e| e / n as f64); n]
}

/// A UMAT material point held by the caller: the arrays the host owns.
#[derive(Debug, Clone)]
pub struct UmatPoint {
    pub ntens: usize,
    pub stress: Vec<f64>,
    pub statev: Vec<f64>,
    pub ddsdde: Vec<f64>,
    pub stran: Vec<f64>,
    pub sse: f64,
    pub spd: f64,
    pub scd: f64,
    pub pnewdt: f64,
    pub time: [f64; 2],
    /// The hidden CMNAME length passed after the last argument (the Fortran convention).
    pub cmname_len: usize,
}

impl UmatPoint {
    /// A virgin point (status 0) with `nstatv` state variables.
    pub fn new(ntens: usize, nstatv: usize) -> Self {
        Self {
            ntens,
            stress: vec![0.0; ntens],
            statev: vec![0.0; nstatv],
            ddsdde: vec![0.0; ntens * ntens],
            stran: vec![0.0; ntens],
            sse: 0.0,
            spd: 0.0,
            scd: 0.0,
            pnewdt: 1.0,
            time: [0.0, 0.0],
            cmname_len: 80,
        }
    }

    /// One call of `f` with the increment `dstran` (engineering shears, UMAT order), made as
    /// gfortran calls `SUBROUTINE UMAT`: every argument by reference, CMNAME an 80-character
    /// blank-padded buffer, its length by value after the last argument.
    pub fn call_with(&mut self, f: UmatFn, props: &[f64], dstran: &[f64], ndi: i32, nshr: i32) {
        let mut cmname = [b' '; 80];
        for (c, b) in cmname.iter_mut().zip(b"VOIDLAB_GTN") {
            *c = *b;
        }
        let (mut rpl, mut ddsddt, mut drplde, mut drpldt) = (0.0, [0.0; 6], [0.0; 6], 0.0);
        let (dtime, temp, dtemp, predef, dpred) = (1.0, 293.0, 0.0, [0.0], [0.0]);
        let ntens = self.ntens as i32;
        let nstatv = self.statev.len() as i32;
        let nprops = props.len() as i32;
        let coords = [0.0; 3];
        let drot = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let (celent, dfgrd0, dfgrd1) = (1.0, drot, drot);
        let (noel, npt, layer, kspt, jstep, kinc) = (1, 1, 1, 1, [1, 1, 0, 0], 1);
        // SAFETY: every array has the size the interface gives it.
        unsafe {
            f(
                self.stress.as_mut_ptr(),
                self.statev.as_mut_ptr(),
                self.ddsdde.as_mut_ptr(),
                &mut self.sse,
                &mut self.spd,
                &mut self.scd,
                &mut rpl,
                ddsddt.as_mut_ptr(),
                drplde.as_mut_ptr(),
                &mut drpldt,
                self.stran.as_ptr(),
                dstran.as_ptr(),
                self.time.as_ptr(),
                &dtime,
                &temp,
                &dtemp,
                predef.as_ptr(),
                dpred.as_ptr(),
                cmname.as_ptr(),
                &ndi,
                &nshr,
                &ntens,
                &nstatv,
                props.as_ptr(),
                &nprops,
                coords.as_ptr(),
                drot.as_ptr(),
                &mut self.pnewdt,
                &celent,
                dfgrd0.as_ptr(),
                dfgrd1.as_ptr(),
                &noel,
                &npt,
                &layer,
                &kspt,
                jstep.as_ptr(),
                &kinc,
                self.cmname_len,
            );
        }
        if self.pnewdt >= 1.0 {
            for (e, d) in self.stran.iter_mut().zip(dstran) {
                *e += d;
            }
            self.time[0] += dtime;
            self.time[1] += dtime;
        }
    }

    /// One 3D or plane (NTENS = 4) call of `umat_`.
    pub fn call(&mut self, props: &[f64], dstran: &[f64]) {
        let nshr = if self.ntens == 4 { 1 } else { 3 };
        self.call_with(voidlab_umat::umat_, props, dstran, 3, nshr);
    }
}

/// A tensor strain increment [11, 22, 33, 23, 13, 12] in UMAT order with engineering shears.
pub fn umat_increment(de: &[f64; 6]) -> [f64; 6] {
    [de[0], de[1], de[2], 2.0 * de[5], 2.0 * de[4], 2.0 * de[3]]
}

/// A UMAT-order stress [11, 22, 33, 12, 13, 23] in the order [11, 22, 33, 23, 13, 12].
pub fn from_umat_order(s: &[f64]) -> [f64; 6] {
    [s[0], s[1], s[2], s[5], s[4], s[3]]
}

/// max |a − b| / max(max |b|, floor).
pub fn relative_error(a: &[f64], b: &[f64], floor: f64) -> f64 {
    let scale = b.iter().fold(floor, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// A Mandel vector's tensor components (re-exported for the tests).
pub fn components(m: &Mandel) -> [f64; 6] {
    to_components(m)
}
