//! A compiled UMAT as a voidlab [`Behaviour`].
//!
//! Each update calls the UMAT once on copies of the stress, `STATEV` and the energies of the
//! start state, so the state is a value: it is committed only when the driver accepts the
//! step, and a Newton trial, a finite-difference probe or a cut step leaves it untouched.
//!
//! ```text
//! STRAN = ε_n, DSTRAN = Δε (engineering shear), TIME = (t_n, t_n), DTIME = Δt,
//! DROT = DFGRD0 = DFGRD1 = I, TEMP = DTEMP = PREDEF = DPRED = 0, COORDS = 0, CELENT = 1 m,
//! NOEL = NPT = LAYER = KSPT = 1, JSTEP = (1, 1, 0, 0), KINC = accepted increments + 1,
//! PNEWDT = 1e36 on entry
//! D_p += SPD_{n+1} − SPD_n,  D_c += SCD_{n+1} − SCD_n,  W_stored = SSE_{n+1}   (per unit volume)
//! ```
//! `PNEWDT < 1` on return is a [`MaterialError::CutRequested`], a non-finite output a
//! [`MaterialError::NonFinite`]; the point driver cuts the step for either.
//!
//! With `NTENS = 4` (NDI = 3, NSHR = 1: 11, 22, 33, 12, plane strain) the UMAT never sees
//! ε13, ε23; the case validation holds them at zero, and voidlab carries them with the
//! elastic shear modulus of the reference (`σ = 2G ε`, so zero) to keep the tangent regular.
//!
//! The elastic reference (det A^e of `[bifurcation]`, stress scale) is DDSDDE at the initial
//! state for a zero increment, read as isotropic elasticity:
//!
//! ```text
//! λ = mean of D_12, D_13, D_23,   2G = mean of (D_11 − λ, D_22 − λ, D_33 − λ, D_M shear diagonal)
//! E = G(3λ + 2G)/(λ + G),   ν = λ/(2(λ + G)),   deviation = max|D − C(λ, G)| / max|D|
//! ```

use std::sync::Arc;

use super::abi::{self, CMNAME_LEN};
use super::library::LoadedUmat;
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::error::MaterialError;
use voidlab_kernels::material::{
    AsIncrement, Behaviour, DissipationChannel, Increment, Tangents, Update,
};
use voidlab_kernels::tensor::{self, Mandel, Mandel4};

/// `PNEWDT` on entry: Abaqus sets it to a large value before each call.
pub const PNEWDT_ON_ENTRY: f64 = 1e36;

/// The relative deviation of DDSDDE at the initial state from isotropic elasticity above
/// which the elastic reference is refused where it is needed (`[bifurcation]`, maps).
pub const ISOTROPY_TOLERANCE: f64 = 1e-6;

/// The state of a UMAT material point.
#[derive(Debug, Clone, PartialEq)]
pub struct UmatState {
    /// Stress (Mandel).
    pub stress: Mandel,
    /// Total strain (Mandel), the UMAT's `STRAN` at the next call.
    pub strain: Mandel,
    /// `STATEV`.
    pub statev: Vec<f64>,
    /// `SSE`: stored elastic energy per unit volume.
    pub sse: f64,
    /// `SPD`: plastic dissipation per unit volume, accumulated.
    pub spd: f64,
    /// `SCD`: creep dissipation per unit volume, accumulated.
    pub scd: f64,
    /// Accepted increments so far (the next call's `KINC` is one more).
    pub increments: i32,
}

/// A compiled UMAT with its `PROPS`, initial `STATEV`, `CMNAME` and `NTENS`.
#[derive(Debug, Clone)]
pub struct Umat {
    library: LoadedUmat,
    props: Arc<[f64]>,
    initial_statev: Arc<[f64]>,
    cmname: [u8; CMNAME_LEN],
    ntens: usize,
    elasticity: IsotropicElasticity,
    elastic_tangent: Mandel4,
    isotropy_deviation: f64,
}

/// The problem found when the UMAT is first called (zero increment at the initial state).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceError(pub String);

impl Umat {
    /// A UMAT behaviour; calls it once for a zero increment at the initial state to read
    /// its elastic reference.
    pub fn new(
        library: LoadedUmat,
        props: Vec<f64>,
        statev: Vec<f64>,
        material_name: &str,
        ntens: usize,
    ) -> Result<Self, ReferenceError> {
        assert!(ntens == 4 || ntens == 6, "validated by the case");
        let mut u = Self {
            library,
            props: props.into(),
            initial_statev: statev.into(),
            cmname: abi::cmname_buffer(material_name),
            ntens,
            // replaced below by the UMAT's own reference
            elasticity: IsotropicElasticity::new(1.0, 0.0).expect("valid constants"),
            elastic_tangent: Mandel4::zeros(),
            isotropy_deviation: 0.0,
        };
        let (_, d) = u
            .call(
                &u.initial_state(),
                &Increment::new(Mandel::zeros(), 0.0, 0.0),
            )
            .map_err(|e| {
                ReferenceError(format!(
                    "the UMAT failed for a zero increment at the initial state: {e}"
                ))
            })?;
        let (elasticity, deviation) = isotropic_fit(&d, ntens)?;
        u.elasticity = elasticity;
        u.isotropy_deviation = deviation;
        u.elastic_tangent = u.complete_tangent(d);
        Ok(u)
    }

    /// DDSDDE at the initial state for a zero increment (Mandel, with the out-of-plane
    /// shears of `NTENS = 4` filled in).
    pub fn elastic_tangent(&self) -> &Mandel4 {
        &self.elastic_tangent
    }

    /// `max|D − C(λ, G)| / max|D|` of DDSDDE at the initial state against its isotropic fit.
    pub fn isotropy_deviation(&self) -> f64 {
        self.isotropy_deviation
    }

    /// `NTENS`.
    pub fn ntens(&self) -> usize {
        self.ntens
    }

    /// Where the UMAT came from.
    pub fn origin(&self) -> &str {
        &self.library.origin
    }

    /// The out-of-plane shears of `NTENS = 4`, carried elastically: `D_M = 2G` on their
    /// diagonal.
    fn complete_tangent(&self, mut d: Mandel4) -> Mandel4 {
        if self.ntens == 4 {
            let two_g = 2.0 * self.elasticity.shear();
            d[(3, 3)] = two_g;
            d[(4, 4)] = two_g;
        }
        d
    }

    /// One call of the UMAT from `state` over `inc`: the new state and the Mandel tangent
    /// of the UMAT's own components.
    fn call(
        &self,
        state: &UmatState,
        inc: &Increment,
    ) -> Result<(UmatState, Mandel4), MaterialError> {
        if !tensor::is_finite(&inc.strain) || !inc.time.is_finite() || !inc.dt.is_finite() {
            return Err(MaterialError::NonFinite(
                "the UMAT's strain increment or time",
            ));
        }
        let n = self.ntens;
        let mut stress = abi::stress_to_umat(&state.stress, n);
        let mut statev = state.statev.clone();
        let mut ddsdde = [0.0f64; 36];
        let (mut sse, mut spd, mut scd) = (state.sse, state.spd, state.scd);
        let (mut rpl, mut drpldt) = (0.0f64, 0.0f64);
        let (mut ddsddt, mut drplde) = ([0.0f64; 6], [0.0f64; 6]);
        let stran = abi::strain_to_umat(&state.strain, n);
        let dstran = abi::strain_to_umat(&inc.strain, n);
        let time = [inc.time, inc.time];
        let (temp, dtemp, predef, dpred) = (0.0f64, 0.0f64, [0.0f64; 1], [0.0f64; 1]);
        let (ndi, nshr, ntens) = (3i32, n as i32 - 3, n as i32);
        let nstatv = statev.len() as i32;
        let nprops = self.props.len() as i32;
        let coords = [0.0f64; 3];
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0f64];
        let mut pnewdt = PNEWDT_ON_ENTRY;
        let celent = 1.0f64;
        let (noel, npt, layer, kspt) = (1i32, 1i32, 1i32, 1i32);
        let jstep = [1i32, 1, 0, 0];
        let kinc = state.increments + 1;
        // SAFETY: every pointer refers to a live local of the size the Abaqus interface
        // gives it for these NTENS, NSTATV and NPROPS (stress, ddsddt, drplde: NTENS;
        // ddsdde: NTENS²; statev: NSTATV; props: NPROPS; drot, dfgrd: 3×3; time: 2;
        // jstep: 4; cmname: 80 bytes, its length passed last).
        unsafe {
            (self.library.function)(
                stress.as_mut_ptr(),
                statev.as_mut_ptr(),
                ddsdde.as_mut_ptr(),
                &mut sse,
                &mut spd,
                &mut scd,
                &mut rpl,
                ddsddt.as_mut_ptr(),
                drplde.as_mut_ptr(),
                &mut drpldt,
                stran.as_ptr(),
                dstran.as_ptr(),
                time.as_ptr(),
                &inc.dt,
                &temp,
                &dtemp,
                predef.as_ptr(),
                dpred.as_ptr(),
                self.cmname.as_ptr(),
                &ndi,
                &nshr,
                &ntens,
                &nstatv,
                self.props.as_ptr(),
                &nprops,
                coords.as_ptr(),
                identity.as_ptr(),
                &mut pnewdt,
                &celent,
                identity.as_ptr(),
                identity.as_ptr(),
                &noel,
                &npt,
                &layer,
                &kspt,
                jstep.as_ptr(),
                &kinc,
                CMNAME_LEN,
            );
        }
        if pnewdt < 1.0 {
            return Err(MaterialError::CutRequested {
                by: "the UMAT",
                factor: pnewdt,
            });
        }
        if !stress[..n].iter().all(|v| v.is_finite()) {
            return Err(MaterialError::NonFinite("the UMAT's STRESS"));
        }
        if !ddsdde[..n * n].iter().all(|v| v.is_finite()) {
            return Err(MaterialError::NonFinite("the UMAT's DDSDDE"));
        }
        if !statev.iter().all(|v| v.is_finite()) {
            return Err(MaterialError::NonFinite("the UMAT's STATEV"));
        }
        if !(sse.is_finite() && spd.is_finite() && scd.is_finite()) {
            return Err(MaterialError::NonFinite("the UMAT's SSE, SPD or SCD"));
        }
        let mut sigma = abi::stress_from_umat(&stress, n);
        if n == 4 {
            let two_g = 2.0 * self.elasticity.shear();
            for k in [3, 4] {
                sigma[k] = state.stress[k] + two_g * inc.strain[k];
            }
        }
        let next = UmatState {
            stress: sigma,
            strain: state.strain + inc.strain,
            statev,
            sse,
            spd,
            scd,
            increments: kinc,
        };
        Ok((next, abi::tangent_from_umat(&ddsdde, n)))
    }
}

/// The isotropic elasticity closest to `d` (see the module) and the relative deviation.
fn isotropic_fit(d: &Mandel4, ntens: usize) -> Result<(IsotropicElasticity, f64), ReferenceError> {
    let lame = (d[(0, 1)] + d[(0, 2)] + d[(1, 2)] + d[(1, 0)] + d[(2, 0)] + d[(2, 1)]) / 6.0;
    let shear_slots: &[usize] = if ntens == 6 { &[3, 4, 5] } else { &[5] };
    let mut two_g: Vec<f64> = (0..3).map(|i| d[(i, i)] - lame).collect();
    two_g.extend(shear_slots.iter().map(|&k| d[(k, k)]));
    let g = two_g.iter().sum::<f64>() / (2.0 * two_g.len() as f64);
    let young = g * (3.0 * lame + 2.0 * g) / (lame + g);
    let poisson = lame / (2.0 * (lame + g));
    let elasticity = IsotropicElasticity::new(young, poisson).map_err(|e| {
        ReferenceError(format!(
            "DDSDDE at the initial state (zero increment) is not a stable isotropic elasticity: λ = {lame:e} Pa, G = {g:e} Pa give {}",
            e
        ))
    })?;
    let c = elasticity.stiffness();
    let slots: Vec<usize> = if ntens == 6 {
        (0..6).collect()
    } else {
        vec![0, 1, 2, 5]
    };
    let (mut dev, mut size) = (0.0f64, 0.0f64);
    for &i in &slots {
        for &j in &slots {
            dev = dev.max((d[(i, j)] - c[(i, j)]).abs());
            size = size.max(d[(i, j)].abs());
        }
    }
    Ok((elasticity, dev / size))
}

impl Behaviour for Umat {
    type State = UmatState;

    fn elasticity(&self) -> &IsotropicElasticity {
        &self.elasticity
    }

    /// `10⁻³ E` of the elastic reference (the Newton tolerance is relative to it).
    fn stress_scale(&self) -> f64 {
        1e-3 * self.elasticity.young()
    }

    fn initial_state(&self) -> UmatState {
        UmatState {
            stress: Mandel::zeros(),
            strain: Mandel::zeros(),
            statev: self.initial_statev.to_vec(),
            sse: 0.0,
            spd: 0.0,
            scd: 0.0,
            increments: 0,
        }
    }

    /// DDSDDE goes to every tangent slot asked for: a UMAT has one tangent.
    fn update(
        &self,
        state: &UmatState,
        increment: &impl AsIncrement,
        mut tangents: Tangents<'_>,
    ) -> Result<Update<UmatState>, MaterialError> {
        let inc = increment.as_increment();
        let (next, d) = self.call(state, &inc)?;
        if tangents.consistent.is_some() || tangents.continuum.is_some() {
            tangents.fill(&self.complete_tangent(d));
        }
        Ok(Update {
            plastic_dissipation: next.spd - state.spd,
            decohesion_dissipation: 0.0,
            creep_dissipation: next.scd - state.scd,
            state: next,
        })
    }

    fn stress(&self, state: &UmatState) -> Mandel {
        state.stress
    }

    fn variables(&self) -> Vec<String> {
        (1..=self.initial_statev.len())
            .map(|i| format!("statev{i}"))
            .collect()
    }

    fn variable_count(&self) -> usize {
        self.initial_statev.len()
    }

    fn variable(&self, state: &UmatState, index: usize) -> f64 {
        state.statev.get(index).copied().unwrap_or(f64::NAN)
    }

    fn dissipation_channels(&self) -> &'static [DissipationChannel] {
        &[DissipationChannel::Plastic, DissipationChannel::Creep]
    }

    /// `SSE`.
    fn stored_energy(&self, state: &UmatState) -> f64 {
        state.sse
    }

    fn effects(&self) -> Vec<&'static str> {
        vec!["umat"]
    }
}
