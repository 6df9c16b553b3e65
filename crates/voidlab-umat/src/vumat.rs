//! The Abaqus/Explicit VUMAT entry points `vumat_` and `VUMAT`.
//!
//! ```text
//! SUBROUTINE VUMAT(nblock, ndir, nshr, nstatev, nfieldv, nprops, lanneal,
//!   stepTime, totalTime, dt, cmname, coordMp, charLength, props, density, strainInc,
//!   relSpinInc, tempOld, stretchOld, defgradOld, fieldOld, stressOld, stateOld,
//!   enerInternOld, enerInelasOld, tempNew, stretchNew, defgradNew, fieldNew,
//!   stressNew, stateNew, enerInternNew, enerInelasNew)
//! ```
//! A call integrates a block of `nblock` points. Arrays are column-major `(nblock, ·)`:
//! component k of point i is at `i + k·nblock`. Components are ordered 11, 22, 33, 12, 23, 31
//! (ndir = 3, nshr = 3) or 11, 22, 33, 12 (nshr = 1), and strainInc holds tensor shears ε_ij.
//! STATEV uses the UMAT's layout (so a state written by one reads in the other). Each point is
//! integrated by the same kernel update as the UMAT, split into pieces only where the return
//! map fails (the kernel's substepping, which an explicit code needs since it cannot cut its
//! step); then
//!
//! ```text
//! enerInternNew = enerInternOld + ½ (σ_old + σ_new):Δε / ρ,   enerInelasNew = enerInelasOld + σ_new:Δε_p / ρ
//! ```
//! per unit mass. The packaging call (stepTime = totalTime = 0) is elastic: σ_new = σ_old +
//! C:Δε, the state is copied. Annealing (lanneal = 1) is not supported: the call integrates
//! as usual; relSpinInc, stretch and defgrad are not read (the host rotates the stress). Bad input (PROPS, nstatev, layout, a state, ρ ≤ 0) is reported
//! once on stderr; the points concerned then keep their old stress, state and energies, as does
//! a point whose increment fails even at the finest piece.

use std::panic::{catch_unwind, AssertUnwindSafe};

use voidlab_kernels::gtn::{CoalescenceLaw, Gtn, HardeningLaw, NucleationLaw};
use voidlab_kernels::material::{Behaviour, Increment};
use voidlab_kernels::tensor;

use crate::components::Layout;
use crate::input::{report_once, InputError};
use crate::model::{with_gtn, GtnTask};
use crate::point::{integrate, Integration, Point};

/// The type of [`vumat_`] and [`VUMAT`] as a function pointer (the hidden CMNAME length is a
/// `usize` after the last argument).
pub type VumatFn = unsafe extern "C" fn(
    *const i32, // nblock
    *const i32, // ndir
    *const i32, // nshr
    *const i32, // nstatev
    *const i32, // nfieldv
    *const i32, // nprops
    *const i32, // lanneal
    *const f64, // stepTime
    *const f64, // totalTime
    *const f64, // dt
    *const u8,  // cmname
    *const f64, // coordMp(nblock, *)
    *const f64, // charLength(nblock)
    *const f64, // props(nprops)
    *const f64, // density(nblock)
    *const f64, // strainInc(nblock, ndir + nshr)
    *const f64, // relSpinInc(nblock, nshr)
    *const f64, // tempOld(nblock)
    *const f64, // stretchOld(nblock, ndir + nshr)
    *const f64, // defgradOld(nblock, ndir + 2 nshr)
    *const f64, // fieldOld(nblock, nfieldv)
    *const f64, // stressOld(nblock, ndir + nshr)
    *const f64, // stateOld(nblock, nstatev)
    *const f64, // enerInternOld(nblock)
    *const f64, // enerInelasOld(nblock)
    *const f64, // tempNew(nblock)
    *const f64, // stretchNew(nblock, ndir + nshr)
    *const f64, // defgradNew(nblock, ndir + 2 nshr)
    *const f64, // fieldNew(nblock, nfieldv)
    *mut f64,   // stressNew(nblock, ndir + nshr)
    *mut f64,   // stateNew(nblock, nstatev)
    *mut f64,   // enerInternNew(nblock)
    *mut f64,   // enerInelasNew(nblock)
    usize,      // hidden length of cmname
);

/// The Abaqus VUMAT (see the module documentation), under the name gfortran gives
/// `SUBROUTINE VUMAT`.
///
/// The host guarantees that every pointer refers to an array of the size the Abaqus
/// interface gives it; a null pointer among those the routine uses is refused as bad input.
#[no_mangle]
#[allow(clippy::too_many_arguments, clippy::not_unsafe_ptr_arg_deref)]
pub extern "C" fn vumat_(
    nblock: *const i32,
    ndir: *const i32,
    nshr: *const i32,
    nstatev: *const i32,
    _nfieldv: *const i32,
    nprops: *const i32,
    _lanneal: *const i32,
    step_time: *const f64,
    total_time: *const f64,
    dt: *const f64,
    _cmname: *const u8,
    _coord_mp: *const f64,
    _char_length: *const f64,
    props: *const f64,
    density: *const f64,
    strain_inc: *const f64,
    _rel_spin_inc: *const f64,
    _temp_old: *const f64,
    _stretch_old: *const f64,
    _defgrad_old: *const f64,
    _field_old: *const f64,
    stress_old: *const f64,
    state_old: *const f64,
    ener_intern_old: *const f64,
    ener_inelas_old: *const f64,
    _temp_new: *const f64,
    _stretch_new: *const f64,
    _defgrad_new: *const f64,
    _field_new: *const f64,
    stress_new: *mut f64,
    state_new: *mut f64,
    ener_intern_new: *mut f64,
    ener_inelas_new: *mut f64,
    _cmname_len: usize,
) {
    let block = Block {
        nblock,
        ndir,
        nshr,
        nstatev,
        nprops,
        step_time,
        total_time,
        dt,
        props,
        density,
        strain_inc,
        stress_old,
        state_old,
        ener_intern_old,
        ener_inelas_old,
        stress_new,
        state_new,
        ener_intern_new,
        ener_inelas_new,
    };
    // SAFETY: the host passes arrays of the sizes the interface gives them (see above).
    let outcome = catch_unwind(AssertUnwindSafe(|| unsafe { block.run() }));
    let message = match outcome {
        Ok(Ok(())) => return,
        Ok(Err(e)) => e.0,
        Err(_) => "internal error in the GTN VUMAT".to_string(),
    };
    report_once(&format!(
        "{message}; the points keep their old stress, state and energies"
    ));
    // SAFETY: as above; `keep_old` copies only where both arrays are present.
    let _ = catch_unwind(AssertUnwindSafe(|| unsafe { block.keep_old() }));
}

/// The VUMAT under its upper-case name; the same routine as [`vumat_`].
#[no_mangle]
#[allow(
    non_snake_case,
    clippy::too_many_arguments,
    clippy::not_unsafe_ptr_arg_deref
)]
pub extern "C" fn VUMAT(
    nblock: *const i32,
    ndir: *const i32,
    nshr: *const i32,
    nstatev: *const i32,
    nfieldv: *const i32,
    nprops: *const i32,
    lanneal: *const i32,
    step_time: *const f64,
    total_time: *const f64,
    dt: *const f64,
    cmname: *const u8,
    coord_mp: *const f64,
    char_length: *const f64,
    props: *const f64,
    density: *const f64,
    strain_inc: *const f64,
    rel_spin_inc: *const f64,
    temp_old: *const f64,
    stretch_old: *const f64,
    defgrad_old: *const f64,
    field_old: *const f64,
    stress_old: *const f64,
    state_old: *const f64,
    ener_intern_old: *const f64,
    ener_inelas_old: *const f64,
    temp_new: *const f64,
    stretch_new: *const f64,
    defgrad_new: *const f64,
    field_new: *const f64,
    stress_new: *mut f64,
    state_new: *mut f64,
    ener_intern_new: *mut f64,
    ener_inelas_new: *mut f64,
    cmname_len: usize,
) {
    vumat_(
        nblock,
        ndir,
        nshr,
        nstatev,
        nfieldv,
        nprops,
        lanneal,
        step_time,
        total_time,
        dt,
        cmname,
        coord_mp,
        char_length,
        props,
        density,
        strain_inc,
        rel_spin_inc,
        temp_old,
        stretch_old,
        defgrad_old,
        field_old,
        stress_old,
        state_old,
        ener_intern_old,
        ener_inelas_old,
        temp_new,
        stretch_new,
        defgrad_new,
        field_new,
        stress_new,
        state_new,
        ener_intern_new,
        ener_inelas_new,
        cmname_len,
    );
}

/// The arguments a call reads or writes.
struct Block {
    nblock: *const i32,
    ndir: *const i32,
    nshr: *const i32,
    nstatev: *const i32,
    nprops: *const i32,
    step_time: *const f64,
    total_time: *const f64,
    dt: *const f64,
    props: *const f64,
    density: *const f64,
    strain_inc: *const f64,
    stress_old: *const f64,
    state_old: *const f64,
    ener_intern_old: *const f64,
    ener_inelas_old: *const f64,
    stress_new: *mut f64,
    state_new: *mut f64,
    ener_intern_new: *mut f64,
    ener_inelas_new: *mut f64,
}

/// `*p` of a count argument, refused if null or negative.
///
/// # Safety
/// `p` is null or points to an `i32`.
unsafe fn count(p: *const i32, name: &str) -> Result<usize, InputError> {
    if p.is_null() {
        return Err(InputError(format!("{name} is a null pointer")));
    }
    usize::try_from(*p).map_err(|_| InputError(format!("{name} = {} is negative", *p)))
}

/// The sizes of a block.
struct Sizes {
    nblock: usize,
    ncomp: usize,
    nstatev: usize,
}

impl Block {
    /// # Safety
    /// The count pointers are null or valid.
    unsafe fn sizes(&self) -> Result<Sizes, InputError> {
        let nblock = count(self.nblock, "nblock")?;
        let ncomp = count(self.ndir, "ndir")? + count(self.nshr, "nshr")?;
        let nstatev = count(self.nstatev, "nstatev")?;
        Ok(Sizes {
            nblock,
            ncomp,
            nstatev,
        })
    }

    /// Integrates every point of the block.
    ///
    /// # Safety
    /// The pointers refer to arrays of the interface's sizes, or are null.
    unsafe fn run(&self) -> Result<(), InputError> {
        for (p, name) in [
            (self.step_time, "stepTime"),
            (self.total_time, "totalTime"),
            (self.dt, "dt"),
            (self.props, "props"),
            (self.density, "density"),
            (self.strain_inc, "strainInc"),
            (self.stress_old, "stressOld"),
            (self.state_old, "stateOld"),
            (self.ener_intern_old, "enerInternOld"),
            (self.ener_inelas_old, "enerInelasOld"),
            (self.stress_new, "stressNew"),
            (self.state_new, "stateNew"),
            (self.ener_intern_new, "enerInternNew"),
            (self.ener_inelas_new, "enerInelasNew"),
        ] {
            if p.is_null() {
                return Err(InputError(format!("{name} is a null pointer")));
            }
        }
        let layout = Layout::vumat(*self.ndir, *self.nshr)?;
        let sizes = self.sizes()?;
        crate::point::check_nstatv(sizes.nstatev)?;
        let props = std::slice::from_raw_parts(self.props, count(self.nprops, "nprops")?);
        let params = crate::props::parameters(props)?;
        let packaging = *self.step_time == 0.0 && *self.total_time == 0.0;
        let views = Views {
            layout,
            nblock: sizes.nblock,
            density: std::slice::from_raw_parts(self.density, sizes.nblock),
            strain_inc: std::slice::from_raw_parts(self.strain_inc, sizes.nblock * sizes.ncomp),
            stress_old: std::slice::from_raw_parts(self.stress_old, sizes.nblock * sizes.ncomp),
            state_old: std::slice::from_raw_parts(self.state_old, sizes.nblock * sizes.nstatev),
            ener_intern_old: std::slice::from_raw_parts(self.ener_intern_old, sizes.nblock),
            ener_inelas_old: std::slice::from_raw_parts(self.ener_inelas_old, sizes.nblock),
            stress_new: std::slice::from_raw_parts_mut(self.stress_new, sizes.nblock * sizes.ncomp),
            state_new: std::slice::from_raw_parts_mut(self.state_new, sizes.nblock * sizes.nstatev),
            ener_intern_new: std::slice::from_raw_parts_mut(self.ener_intern_new, sizes.nblock),
            ener_inelas_new: std::slice::from_raw_parts_mut(self.ener_inelas_new, sizes.nblock),
            time: *self.total_time,
            dt: *self.dt,
            packaging,
        };
        with_gtn(params, views).map_err(|e| InputError(format!("props: {e}")))?
    }

    /// Copies the old stress, state and energies into the new ones (a refused block).
    ///
    /// # Safety
    /// As [`Self::run`].
    unsafe fn keep_old(&self) {
        let Ok(s) = self.sizes() else { return };
        let copy = |from: *const f64, to: *mut f64, n: usize| {
            if !from.is_null() && !to.is_null() && from != to.cast_const() {
                std::ptr::copy(from, to, n);
            }
        };
        copy(self.stress_old, self.stress_new, s.nblock * s.ncomp);
        copy(self.state_old, self.state_new, s.nblock * s.nstatev);
        copy(self.ener_intern_old, self.ener_intern_new, s.nblock);
        copy(self.ener_inelas_old, self.ener_inelas_new, s.nblock);
    }
}

/// The block's arrays as slices.
struct Views<'a> {
    layout: Layout,
    nblock: usize,
    density: &'a [f64],
    strain_inc: &'a [f64],
    stress_old: &'a [f64],
    state_old: &'a [f64],
    ener_intern_old: &'a [f64],
    ener_inelas_old: &'a [f64],
    stress_new: &'a mut [f64],
    state_new: &'a mut [f64],
    ener_intern_new: &'a mut [f64],
    ener_inelas_new: &'a mut [f64],
    time: f64,
    dt: f64,
    packaging: bool,
}

impl Views<'_> {
    /// Point `i`'s components of a column-major `(nblock, n)` array.
    fn gather(&self, a: &[f64], i: usize, n: usize) -> [f64; 16] {
        let mut out = [0.0; 16];
        for (k, o) in out.iter_mut().take(n).enumerate() {
            *o = a[i + k * self.nblock];
        }
        out
    }

    /// Copies point `i`'s old values into the new ones.
    fn keep(&mut self, i: usize, nstatev: usize) {
        let (nb, nc) = (self.nblock, self.layout.len());
        for k in 0..nc {
            self.stress_new[i + k * nb] = self.stress_old[i + k * nb];
        }
        for k in 0..nstatev {
            self.state_new[i + k * nb] = self.state_old[i + k * nb];
        }
        self.ener_intern_new[i] = self.ener_intern_old[i];
        self.ener_inelas_new[i] = self.ener_inelas_old[i];
    }
}

impl GtnTask for Views<'_> {
    type Output = Result<(), InputError>;

    fn run<H: HardeningLaw, C: CoalescenceLaw, N: NucleationLaw>(
        mut self,
        gtn: &Gtn<H, C, N>,
    ) -> Self::Output {
        let nb = self.nblock;
        let nstatev = self.state_old.len() / nb.max(1);
        let mut first_error: Option<InputError> = None;
        for i in 0..nb {
            match self.point(gtn, i, nstatev) {
                Ok(()) => {}
                Err(e) => {
                    self.keep(i, nstatev);
                    first_error.get_or_insert(e);
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    }
}

impl Views<'_> {
    /// Integrates point `i` and writes its new values.
    fn point<H: HardeningLaw, C: CoalescenceLaw, N: NucleationLaw>(
        &mut self,
        gtn: &Gtn<H, C, N>,
        i: usize,
        nstatev: usize,
    ) -> Result<(), InputError> {
        let (nb, nc) = (self.nblock, self.layout.len());
        let rho = self.density[i];
        if !(rho.is_finite() && rho > 0.0) {
            return Err(InputError(format!(
                "density = {rho} at point {} of the block is outside the allowed range (0, inf)",
                i + 1
            )));
        }
        let stress_old = self
            .layout
            .stress_to_mandel(&self.gather(self.stress_old, i, nc));
        let de = self
            .layout
            .tensor_strain_to_mandel(&self.gather(self.strain_inc, i, nc));
        if !tensor::is_finite(&de) {
            return Err(InputError("strainInc holds a NaN or an infinity".into()));
        }
        let mut statev: Vec<f64> = (0..nstatev).map(|k| self.state_old[i + k * nb]).collect();
        let (stress, dissipation) = if self.packaging {
            (stress_old + gtn.elasticity().stiffness() * de, 0.0)
        } else {
            let point = Point::read(stress_old, &statev)?;
            let increment = Increment::new(de, self.time, self.dt);
            match integrate(gtn, &point, &increment, None, Integration::Substepped) {
                Ok(step) => {
                    step.point.write(&mut statev);
                    (step.point.stress, step.dissipation)
                }
                Err(e) => {
                    return Err(InputError(format!(
                        "the GTN update of a point failed even at the finest substep ({e})"
                    )))
                }
            }
        };
        let mut s = [0.0; 6];
        self.layout.stress_from_mandel(&stress, &mut s[..nc]);
        for (k, v) in s.iter().take(nc).enumerate() {
            self.stress_new[i + k * nb] = *v;
        }
        for (k, v) in statev.iter().enumerate() {
            self.state_new[i + k * nb] = *v;
        }
        self.ener_intern_new[i] =
            self.ener_intern_old[i] + 0.5 * (stress_old + stress).dot(&de) / rho;
        self.ener_inelas_new[i] = self.ener_inelas_old[i] + dissipation / rho;
        Ok(())
    }
}
