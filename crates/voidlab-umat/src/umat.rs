//! The Abaqus/Standard UMAT entry points `umat_` and `UMAT`.
//!
//! ```text
//! SUBROUTINE UMAT(STRESS, STATEV, DDSDDE, SSE, SPD, SCD, RPL, DDSDDT, DRPLDE, DRPLDT,
//!                 STRAN, DSTRAN, TIME, DTIME, TEMP, DTEMP, PREDEF, DPRED, CMNAME,
//!                 NDI, NSHR, NTENS, NSTATV, PROPS, NPROPS, COORDS, DROT, PNEWDT,
//!                 CELENT, DFGRD0, DFGRD1, NOEL, NPT, LAYER, KSPT, JSTEP, KINC)
//! CHARACTER*80 CMNAME   (its length is passed by value after the last argument)
//! ```
//! Every argument is passed by reference. One call integrates the increment DSTRAN from the
//! stress STRESS and the state STATEV with the kernel's GTN update (theory A.5) and returns
//!
//! ```text
//! STRESS ← σ_{n+1},  STATEV ← (f, ε_M, ε_p, status),  DDSDDE ← ∂Δσ/∂Δε (consistent, A.6),
//! SSE ← ½ σ_{n+1}:C⁻¹:σ_{n+1},  SPD ← SPD + σ_{n+1}:Δε_p,  SCD ← 0
//! ```
//! The plastic strain in STATEV is rotated by DROT (`ε_p ← R ε_p Rᵀ`) before the increment;
//! the stress is rotated by the host. RPL, DDSDDT, DRPLDE and DRPLDT (thermal coupling) are
//! not written. PNEWDT is left alone on success, set to 0.25 when the input is bad (PROPS,
//! NSTATV, NTENS, STATEV, DSTRAN; one message on stderr) and to 0.5 when the kernel's update
//! returns an error (its return map does not converge or has no root, or STRESS is not
//! finite); either way nothing else is written. The CMNAME length is never read, so a host
//! that passes only the 37 arguments (MOOSE) is served as well. Nothing unwinds across the C boundary: a panic is
//! caught and treated as bad input.

use std::panic::{catch_unwind, AssertUnwindSafe};

use voidlab_kernels::error::MaterialError;
use voidlab_kernels::gtn::{CoalescenceLaw, Gtn, HardeningLaw, NucleationLaw};
use voidlab_kernels::material::Increment;
use voidlab_kernels::tensor::{self, Mandel, Mandel4};

use crate::components::Layout;
use crate::input::{report_once, InputError};
use crate::model::{with_gtn, GtnTask};
use crate::point::{integrate, Integration, Point, Status, Step};

/// PNEWDT returned for bad input.
pub const PNEWDT_BAD_INPUT: f64 = 0.25;
/// PNEWDT returned when the return map fails.
pub const PNEWDT_NOT_CONVERGED: f64 = 0.5;

/// The type of [`umat_`] and [`UMAT`] as a function pointer (the Abaqus UMAT ABI with the
/// gfortran convention of the hidden CMNAME length, a `usize` after the last argument).
pub type UmatFn = unsafe extern "C" fn(
    *mut f64,   // STRESS(NTENS)
    *mut f64,   // STATEV(NSTATV)
    *mut f64,   // DDSDDE(NTENS, NTENS)
    *mut f64,   // SSE
    *mut f64,   // SPD
    *mut f64,   // SCD
    *mut f64,   // RPL
    *mut f64,   // DDSDDT(NTENS)
    *mut f64,   // DRPLDE(NTENS)
    *mut f64,   // DRPLDT
    *const f64, // STRAN(NTENS)
    *const f64, // DSTRAN(NTENS)
    *const f64, // TIME(2)
    *const f64, // DTIME
    *const f64, // TEMP
    *const f64, // DTEMP
    *const f64, // PREDEF
    *const f64, // DPRED
    *const u8,  // CMNAME (80 characters)
    *const i32, // NDI
    *const i32, // NSHR
    *const i32, // NTENS
    *const i32, // NSTATV
    *const f64, // PROPS(NPROPS)
    *const i32, // NPROPS
    *const f64, // COORDS(3)
    *const f64, // DROT(3, 3)
    *mut f64,   // PNEWDT
    *const f64, // CELENT
    *const f64, // DFGRD0(3, 3)
    *const f64, // DFGRD1(3, 3)
    *const i32, // NOEL
    *const i32, // NPT
    *const i32, // LAYER
    *const i32, // KSPT
    *const i32, // JSTEP(4)
    *const i32, // KINC
    usize,      // hidden length of CMNAME
);

/// Why a call wrote nothing but PNEWDT.
enum Refusal {
    /// Bad input: reported once, PNEWDT = 0.25.
    Input(InputError),
    /// The return map failed: PNEWDT = 0.5.
    Material,
}

impl From<InputError> for Refusal {
    fn from(e: InputError) -> Self {
        Refusal::Input(e)
    }
}

/// The Abaqus UMAT (see the module documentation), under the name gfortran gives
/// `SUBROUTINE UMAT`.
///
/// The host guarantees that every pointer refers to an array of the size the Abaqus
/// interface gives it (STRESS and DSTRAN: NTENS; DDSDDE: NTENS²; STATEV: NSTATV; PROPS:
/// NPROPS; DROT: 9); a null pointer among the arguments the routine reads is refused as bad
/// input. The routine is an `extern "C" fn`, so it also coerces to [`UmatFn`].
#[no_mangle]
#[allow(clippy::too_many_arguments, clippy::not_unsafe_ptr_arg_deref)]
pub extern "C" fn umat_(
    stress: *mut f64,
    statev: *mut f64,
    ddsdde: *mut f64,
    sse: *mut f64,
    spd: *mut f64,
    scd: *mut f64,
    _rpl: *mut f64,
    _ddsddt: *mut f64,
    _drplde: *mut f64,
    _drpldt: *mut f64,
    _stran: *const f64,
    dstran: *const f64,
    time: *const f64,
    dtime: *const f64,
    _temp: *const f64,
    _dtemp: *const f64,
    _predef: *const f64,
    _dpred: *const f64,
    _cmname: *const u8,
    ndi: *const i32,
    nshr: *const i32,
    ntens: *const i32,
    nstatv: *const i32,
    props: *const f64,
    nprops: *const i32,
    _coords: *const f64,
    drot: *const f64,
    pnewdt: *mut f64,
    _celent: *const f64,
    _dfgrd0: *const f64,
    _dfgrd1: *const f64,
    _noel: *const i32,
    _npt: *const i32,
    _layer: *const i32,
    _kspt: *const i32,
    _jstep: *const i32,
    _kinc: *const i32,
    _cmname_len: usize,
) {
    let args = Args {
        stress,
        statev,
        ddsdde,
        sse,
        spd,
        scd,
        dstran,
        time,
        dtime,
        ndi,
        nshr,
        ntens,
        nstatv,
        props,
        nprops,
        drot,
    };
    // SAFETY: the host passes arrays of the sizes the interface gives them (see above).
    let outcome = catch_unwind(AssertUnwindSafe(|| unsafe { args.run() }));
    let (message, ratio) = match outcome {
        Ok(Ok(())) => return,
        Ok(Err(Refusal::Input(e))) => (Some(e.0), PNEWDT_BAD_INPUT),
        Ok(Err(Refusal::Material)) => (None, PNEWDT_NOT_CONVERGED),
        Err(_) => (
            Some("internal error in the GTN UMAT; the increment is refused".to_string()),
            PNEWDT_BAD_INPUT,
        ),
    };
    if let Some(m) = message {
        report_once(&format!(
            "{m}; the increment is refused (PNEWDT = {ratio}, nothing else is written)"
        ));
    }
    if !pnewdt.is_null() {
        // SAFETY: PNEWDT is a scalar the host owns.
        unsafe { *pnewdt = ratio };
    }
}

/// The Abaqus UMAT under its upper-case name, as hosts that call `UMAT` (CalculiX's
/// `@ABAQUS_<LIB>_UMAT` materials) look it up; the same routine as [`umat_`].
#[no_mangle]
#[allow(
    non_snake_case,
    clippy::too_many_arguments,
    clippy::not_unsafe_ptr_arg_deref
)]
pub extern "C" fn UMAT(
    stress: *mut f64,
    statev: *mut f64,
    ddsdde: *mut f64,
    sse: *mut f64,
    spd: *mut f64,
    scd: *mut f64,
    rpl: *mut f64,
    ddsddt: *mut f64,
    drplde: *mut f64,
    drpldt: *mut f64,
    stran: *const f64,
    dstran: *const f64,
    time: *const f64,
    dtime: *const f64,
    temp: *const f64,
    dtemp: *const f64,
    predef: *const f64,
    dpred: *const f64,
    cmname: *const u8,
    ndi: *const i32,
    nshr: *const i32,
    ntens: *const i32,
    nstatv: *const i32,
    props: *const f64,
    nprops: *const i32,
    coords: *const f64,
    drot: *const f64,
    pnewdt: *mut f64,
    celent: *const f64,
    dfgrd0: *const f64,
    dfgrd1: *const f64,
    noel: *const i32,
    npt: *const i32,
    layer: *const i32,
    kspt: *const i32,
    jstep: *const i32,
    kinc: *const i32,
    cmname_len: usize,
) {
    umat_(
        stress, statev, ddsdde, sse, spd, scd, rpl, ddsddt, drplde, drpldt, stran, dstran, time,
        dtime, temp, dtemp, predef, dpred, cmname, ndi, nshr, ntens, nstatv, props, nprops, coords,
        drot, pnewdt, celent, dfgrd0, dfgrd1, noel, npt, layer, kspt, jstep, kinc, cmname_len,
    );
}

/// The arguments a call reads or writes.
struct Args {
    stress: *mut f64,
    statev: *mut f64,
    ddsdde: *mut f64,
    sse: *mut f64,
    spd: *mut f64,
    scd: *mut f64,
    dstran: *const f64,
    time: *const f64,
    dtime: *const f64,
    ndi: *const i32,
    nshr: *const i32,
    ntens: *const i32,
    nstatv: *const i32,
    props: *const f64,
    nprops: *const i32,
    drot: *const f64,
}

/// Refuses a null pointer.
fn required<T>(p: *const T, name: &str) -> Result<*const T, InputError> {
    if p.is_null() {
        Err(InputError(format!("{name} is a null pointer")))
    } else {
        Ok(p)
    }
}

/// A count argument, refused if negative.
///
/// # Safety
/// `p` is null or points to an `i32`.
unsafe fn count(p: *const i32, name: &str) -> Result<usize, InputError> {
    let v = *required(p, name)?;
    usize::try_from(v).map_err(|_| InputError(format!("{name} = {v} is negative")))
}

impl Args {
    /// Reads the input, integrates, and writes the output only if everything succeeded.
    ///
    /// # Safety
    /// The pointers refer to arrays of the interface's sizes, or are null.
    unsafe fn run(&self) -> Result<(), Refusal> {
        for (p, name) in [
            (self.stress.cast_const(), "STRESS"),
            (self.statev, "STATEV"),
            (self.ddsdde, "DDSDDE"),
            (self.sse, "SSE"),
            (self.spd, "SPD"),
            (self.scd, "SCD"),
            (self.dstran, "DSTRAN"),
            (self.time, "TIME"),
            (self.dtime, "DTIME"),
            (self.props, "PROPS"),
        ] {
            required(p, name)?;
        }
        let layout = Layout::umat(
            *required(self.ndi, "NDI")?,
            *required(self.nshr, "NSHR")?,
            *required(self.ntens, "NTENS")?,
        )?;
        let n = layout.len();
        let props = std::slice::from_raw_parts(self.props, count(self.nprops, "NPROPS")?);
        let params = crate::props::parameters(props)?;
        let nstatv = count(self.nstatv, "NSTATV")?;
        crate::point::check_nstatv(nstatv)?;
        let statev = std::slice::from_raw_parts_mut(self.statev, nstatv);
        let stress = std::slice::from_raw_parts_mut(self.stress, n);
        let dstran = std::slice::from_raw_parts(self.dstran, n);
        let mut point = Point::read(layout.stress_to_mandel(stress), statev)?;
        if !self.drot.is_null() && point.status != Status::Uninitialised {
            let r = std::slice::from_raw_parts(self.drot, 9);
            point.plastic_strain = rotate(&point.plastic_strain, r);
        }
        let strain = layout.engineering_strain_to_mandel(dstran);
        if !tensor::is_finite(&strain) {
            return Err(InputError("DSTRAN holds a NaN or an infinity".into()).into());
        }
        let increment = Increment::new(strain, *self.time.add(1), *self.dtime);
        let (step, tangent) = with_gtn(
            params,
            UmatStep {
                point: &point,
                increment: &increment,
            },
        )
        .map_err(|e| InputError(format!("PROPS: {e}")))?
        .map_err(|_| Refusal::Material)?;
        layout.stress_from_mandel(&step.point.stress, stress);
        step.point.write(statev);
        let ddsdde = std::slice::from_raw_parts_mut(self.ddsdde, n * n);
        layout.ddsdde_from_mandel(&tangent, ddsdde);
        *self.sse = step.stored_energy;
        *self.spd += step.dissipation;
        *self.scd = 0.0;
        Ok(())
    }
}

/// `R a Rᵀ` of a Mandel tensor, R given column-major (DROT).
fn rotate(a: &Mandel, drot: &[f64]) -> Mandel {
    let mut r = tensor::to_matrix3(&Mandel::zeros());
    for j in 0..3 {
        for i in 0..3 {
            r[(i, j)] = drot[i + 3 * j];
        }
    }
    tensor::rotate(a, &r)
}

/// One UMAT increment with a concrete GTN behaviour: the step and its consistent tangent.
struct UmatStep<'a> {
    point: &'a Point,
    increment: &'a Increment,
}

impl GtnTask for UmatStep<'_> {
    type Output = Result<(Step, Mandel4), MaterialError>;

    fn run<H: HardeningLaw, C: CoalescenceLaw, N: NucleationLaw>(
        self,
        gtn: &Gtn<H, C, N>,
    ) -> Self::Output {
        let mut tangent = Mandel4::zeros();
        let step = integrate(
            gtn,
            self.point,
            self.increment,
            Some(&mut tangent),
            Integration::Single,
        )?;
        Ok((step, tangent))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_works() {
        // a quarter turn about 3 swaps the 11 and 22 components
        let drot = [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let a = tensor::from_components([1.0, 2.0, 3.0, 0.0, 0.0, 0.0]);
        let b = rotate(&a, &drot);
        assert!((b - tensor::from_components([2.0, 1.0, 3.0, 0.0, 0.0, 0.0])).norm() < 1e-15);
    }

    #[test]
    fn umat_fn_coerces() {
        let f: UmatFn = umat_;
        let g: UmatFn = UMAT;
        assert_ne!(f as usize, 0);
        assert_ne!(g as usize, 0);
    }
}
