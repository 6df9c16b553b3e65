//! Goal: the GTN kernel stays numerically stable on the hard cases of docs/notes/gtn.md — giant single
//! steps, shock-level trial stresses (100 GPa on a 207 MPa matrix), void closure under
//! compression, porosity driven through coalescence to failure and beyond, cyclic loading,
//! and the degenerate values f = 1e-12, f = 0, q = 0, σ_m = 0. Each ends without NaN/inf,
//! with f ∈ [0, 1) and Φ ≤ 1e-8 after a return; where an answer is known (theory B.1/B.2,
//! the documented post-failure law) it is reached.
//! References: theory A.4 (safeguards), A.5 (special cases), B.1, B.2; `gtn::behaviour` docs.

use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::error::MaterialError;
use voidlab_kernels::gtn::closed_form::{hydrostatic_limit_stress, hydrostatic_path};
use voidlab_kernels::gtn::*;
use voidlab_kernels::material::{
    Behaviour, BehaviourVisitor, TangentRequest, TangentStore, Tangents,
};
use voidlab_kernels::tensor::{self, Mandel, Mandel4};

use crate::common::steel_tvergaard as steel;

fn all_effects() -> GtnParameters {
    let mut p = steel();
    p.hardening_modulus = 1e9;
    p.coalescence = Some(Coalescence {
        critical_porosity: 0.05,
        failure_porosity: 0.2,
    });
    p.nucleation = Some(Nucleation {
        volume_fraction: 0.04,
        mean_strain: 0.1,
        deviation: 0.05,
    });
    p
}

/// The invariants every returned state must satisfy.
fn check_state(p: &GtnParameters, s: &GtnState, what: &str) {
    assert!(
        s.stress.iter().all(|v| v.is_finite()),
        "{what}: stress {s:?}"
    );
    assert!(s.matrix_plastic_strain.is_finite(), "{what}");
    assert!(
        (0.0..1.0).contains(&s.porosity),
        "{what}: f = {}",
        s.porosity
    );
    if !s.failed {
        let phi = yield_function(p, s);
        assert!(phi <= 1e-8, "{what}: Φ = {phi:e}");
    }
}

/// Applies a list of increments to a fresh point of every instantiation `dispatch` picks.
struct Run(Vec<Mandel>);
impl BehaviourVisitor for Run {
    type Output = Vec<GtnState>;
    fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Vec<GtnState> {
        let mut s = b.initial_state();
        let mut out = Vec::new();
        for de in &self.0 {
            let mut t_u = TangentStore::default();
            let u = b.update(&s, de, t_u.slots(TangentRequest::BOTH)).unwrap();
            assert!(u.plastic_dissipation.is_finite());
            for d in [t_u.consistent, t_u.continuum].into_iter().flatten() {
                assert!(d.iter().all(|v| v.is_finite()));
            }
            s = u.state;
            // the generic visitor only sees B::State; round-trip through Debug-free accessors
            out.push(GtnState {
                stress: b.stress(&s),
                matrix_plastic_strain: b.variable(&s, 1),
                porosity: b.variable(&s, 0),
                failed: b.failed(&s),
                nucleation_stress: 0.0,
            });
        }
        out
    }
}

fn run(p: GtnParameters, incs: Vec<Mandel>) -> Vec<GtnState> {
    dispatch(p, Run(incs)).unwrap()
}

#[test]
fn giant_single_steps_work() {
    let uniaxial = tensor::from_components([0.10, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let hydro = tensor::identity() * (0.20 / 3.0);
    for p in [steel(), all_effects()] {
        for de in [uniaxial, hydro, -uniaxial, -hydro] {
            let s = run(p, vec![de]);
            check_state(&p, &s[0], "giant step");
        }
    }
    // one hydrostatic step of 20 % lands exactly on the B.2 path (exponential update)
    let p = steel();
    let s = run(p, vec![hydro])[0];
    let exact = hydrostatic_path(&p, 0.20).unwrap();
    assert!((s.porosity - exact.porosity).abs() <= 1e-12 * exact.porosity);
    assert!((tensor::mean(&s.stress) - exact.mean_stress).abs() <= 1e-11 * exact.mean_stress);
}

#[test]
fn shock_trial_stress_works() {
    // a trial mean stress of ±100 GPa on a 207 MPa matrix (x ≈ 725: cosh overflows in f64)
    let k = steel().elasticity.bulk();
    let de = tensor::identity() * (1.0e11 / k / 3.0);
    let x = 1.5 * 1.0e11 / 2.07e8;
    assert!(f64::cosh(x).is_infinite());
    for p in [steel(), all_effects()] {
        for sign in [1.0, -1.0] {
            let s = run(p, vec![de * sign])[0];
            check_state(&p, &s, "shock");
        }
        // with shear on top (uniaxial strain, as in the flyer plate)
        let ue = tensor::from_components([1.0e11 / p.elasticity.p_wave(), 0.0, 0.0, 0.0, 0.0, 0.0]);
        for sign in [1.0, -1.0] {
            let s = run(p, vec![ue * sign])[0];
            check_state(&p, &s, "shock uniaxial strain");
        }
    }
    // compressive shock on the plain model: the exact solution has f below 1e-300, so the voids
    // close within the step (f = 0, Δε_v = ln(1 − f0)) and the remaining strain is elastic
    let p = steel();
    let s = run(p, vec![-de])[0];
    assert_eq!(s.porosity, 0.0);
    let expect = -1.0e11 - k * (1.0 - p.porosity).ln();
    assert!((tensor::mean(&s.stress) - expect).abs() <= 1e-12 * expect.abs());
    assert!(tensor::von_mises(&s.stress) <= 1e-12 * expect.abs());
}

#[test]
fn compaction_never_goes_negative_works() {
    // hydrostatic compression in steps until the voids are practically closed
    let p = steel();
    let de = tensor::identity() * (-0.01 / 3.0);
    let states = run(p, vec![de; 100]);
    let mut last = p.porosity;
    for (i, s) in states.iter().enumerate() {
        check_state(&p, s, "compaction");
        assert!(s.porosity <= last && s.porosity >= 0.0, "monotone closure");
        last = s.porosity;
        // on the exact compressive branch of B.2 until the voids count as closed (f < 1e-100)
        let exact = hydrostatic_path(&p, -0.01 * (i + 1) as f64).unwrap();
        if exact.porosity > 1e-90 && s.porosity > 0.0 {
            assert!(
                (s.porosity - exact.porosity).abs() <= 1e-9 * exact.porosity,
                "step {i}"
            );
        } else if exact.porosity < 1e-100 {
            assert_eq!(s.porosity, 0.0, "closed voids at step {i}");
        }
    }
    assert_eq!(last, 0.0, "voids closed");
    // with all effects and huge compressive steps (nucleation only grows f; it stays ≥ 0)
    let p = all_effects();
    for s in run(p, vec![tensor::identity() * -0.1; 20]) {
        check_state(&p, &s, "compaction, all effects");
    }
}

#[test]
fn coalescence_to_failure_and_beyond_works() {
    let mut p = steel();
    p.coalescence = Some(Coalescence {
        critical_porosity: 0.05,
        failure_porosity: 0.15,
    });
    let de = tensor::identity() * (0.004 / 3.0);
    struct V(Vec<Mandel>);
    impl BehaviourVisitor for V {
        type Output = (Vec<(GtnState, f64)>, f64);
        fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Self::Output {
            let mut s = b.initial_state();
            let mut out = Vec::new();
            for de in &self.0 {
                let mut t_u = TangentStore::default();
                let u = b.update(&s, de, t_u.slots(TangentRequest::BOTH)).unwrap();
                s = u.state;
                out.push((
                    GtnState {
                        stress: b.stress(&s),
                        matrix_plastic_strain: b.variable(&s, 1),
                        porosity: b.variable(&s, 0),
                        failed: b.failed(&s),
                        nucleation_stress: 0.0,
                    },
                    u.plastic_dissipation,
                ));
            }
            (out, b.elasticity().bulk())
        }
    }
    // tension to failure, further tension, then compression: open gap closes, then K θ
    let mut incs = vec![de; 60];
    incs.extend(vec![-de; 30]);
    let (states, k) = dispatch(p, V(incs)).unwrap();
    let first_failed = states.iter().position(|(s, _)| s.failed).expect("fails");
    eprintln!("coalescence: failed at step {first_failed}");
    let f_fail = Gtn::<NoHardening, TvergaardNeedleman, NoNucleation>::new(p)
        .unwrap()
        .failure_porosity();
    let fu = ultimate_porosity(1.5, 2.25);
    assert!((effective_porosity(&p, f_fail) - FAILURE_FRACTION * fu).abs() < 1e-14);
    for (i, (s, d)) in states.iter().enumerate() {
        check_state(&p, s, "coalescence");
        // σ:Δε_p of closed rubble is 0 up to the rounding of Δε_p (~1e-17 × 1e8 Pa)
        assert!(*d >= -1e-6, "dissipation {d}");
        if i < first_failed {
            assert!(!s.failed);
            assert!(s.porosity < f_fail);
        } else {
            assert!(s.failed, "failure is permanent");
        }
    }
    // stress zero in tension after failure, and while the gap closes under compression
    let opening_at = |i: usize| ((1.0 - f_fail) / (1.0 - states[i].0.porosity)).ln();
    assert!(first_failed < 50, "failure at step {first_failed}");
    for (s, _) in &states[first_failed..60] {
        assert_eq!(s.stress, Mandel::zeros());
    }
    let gap = opening_at(59);
    assert!((gap - (59 - first_failed) as f64 * 0.004).abs() < 1e-12);
    for (j, (s, _)) in states[60..].iter().enumerate() {
        let theta = gap - (j + 1) as f64 * 0.004;
        if theta >= 0.0 {
            assert_eq!(s.stress, Mandel::zeros());
            assert!((opening_at(60 + j) - theta).abs() < 1e-12);
        } else {
            // closed rubble: hydrostatic elastic compression K θ, no shear
            let expect = k * theta * tensor::identity();
            assert!((s.stress - expect).amax() <= 1e-9 * expect.amax());
            assert_eq!(s.porosity, f_fail);
        }
    }
    assert!(tensor::mean(&states.last().unwrap().0.stress) < 0.0);
    // a shear increment on failed rubble carries no shear stress
    let b = Gtn::<NoHardening, TvergaardNeedleman, NoNucleation>::new(p).unwrap();
    let failed = GtnState {
        failed: true,
        porosity: f_fail,
        ..b.initial_state()
    };
    let mut t_u = TangentStore::default();
    let u = b
        .update(
            &failed,
            &tensor::from_components([0.0, 0.0, 0.0, 0.0, 0.0, 0.01]),
            t_u.slots(TangentRequest::BOTH),
        )
        .unwrap();
    assert_eq!(u.state.stress, Mandel::zeros());
    assert_eq!(t_u.consistent.unwrap(), nalgebra::Matrix6::zeros());
}

#[test]
fn cyclic_tension_compression_works() {
    for p in [steel(), all_effects()] {
        let mut incs = Vec::new();
        let d = tensor::from_components([2e-4, 0.0, 0.0, 0.0, 0.0, 0.0]);
        for _ in 0..4 {
            incs.extend(vec![d; 50]);
            incs.extend(vec![-d; 100]);
            incs.extend(vec![d; 50]);
        }
        let states = run(p, incs);
        for s in &states {
            check_state(&p, s, "cyclic");
        }
        // compression closes what tension opened: the porosity oscillates, never negative
        let fmax = states.iter().map(|s| s.porosity).fold(0.0, f64::max);
        let fmin = states.iter().map(|s| s.porosity).fold(1.0, f64::min);
        eprintln!("cyclic: f in [{fmin}, {fmax}]");
        assert!(fmax > p.porosity && fmin > 0.0);
        if p.nucleation.is_none() {
            assert!(fmin < p.porosity, "compression closes voids");
        }
    }
}

#[test]
fn degenerate_values_work() {
    let shear = tensor::from_components([0.0, 0.0, 0.0, 0.0, 0.0, 5e-3]);
    let hydro = tensor::identity() * 2e-3;
    let mixed = tensor::from_components([5e-3, 1e-3, 0.0, 0.0, 1e-3, 0.0]);
    for f0 in [1e-12, 0.0] {
        let mut p = steel();
        p.porosity = f0;
        for de in [shear, hydro, mixed, -hydro] {
            for s in run(p, vec![de; 5]) {
                check_state(&p, &s, "small porosity");
                if f0 == 0.0 {
                    assert_eq!(s.porosity, 0.0, "f = 0 stays 0 without nucleation");
                }
            }
        }
        // hydrostatic tension on f = 1e-12: the limit stress is finite and reached
        if f0 > 0.0 {
            let big = tensor::identity() * 0.02;
            let s = run(p, vec![big])[0];
            let lim = hydrostatic_limit_stress(p.yield_stress, 1.5, 1.0, 2.25, s.porosity);
            assert!((tensor::mean(&s.stress) - lim).abs() <= 1e-10 * lim);
        }
    }
    // q exactly 0: the trial deviator of an isotropic increment from a hydrostatic state
    let p = steel();
    let s = run(p, vec![tensor::identity() * 0.0025; 4]);
    for st in &s {
        check_state(&p, st, "q = 0");
        assert!(tensor::von_mises(&st.stress) <= 1e-6);
    }
    // σ_m exactly 0: pure shear keeps σ_m = 0 and f unchanged (theory A.5)
    for st in run(p, vec![shear; 5]) {
        check_state(&p, &st, "σ_m = 0");
        assert_eq!(st.porosity, p.porosity);
    }
    // nucleation from f0 = 0 (the general 4×4 branch, not the von Mises shortcut)
    let mut p = all_effects();
    p.porosity = 0.0;
    let states = run(
        p,
        vec![tensor::from_components([0.02, 0.0, 0.0, 0.0, 0.0, 0.0]); 20],
    );
    for s in &states {
        check_state(&p, s, "nucleation from 0");
    }
    assert!(states.last().unwrap().porosity > 0.0);
}

#[test]
fn hard_cases_handle_errors() {
    let b = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(steel()).unwrap();
    let s = b.initial_state();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let de = tensor::from_components([bad, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut t = TangentStore::default();
        assert!(b.update(&s, &de, t.slots(TangentRequest::BOTH)).is_err());
    }
    let mut bad_state = s;
    bad_state.stress[2] = f64::NAN;
    assert!(b
        .update(&bad_state, &Mandel::zeros(), Tangents::NONE)
        .is_err());
    let mut bad_state = s;
    bad_state.porosity = -0.1;
    assert!(b
        .update(&bad_state, &Mandel::zeros(), Tangents::NONE)
        .is_err());
}

/// The MPM reproducer of `docs/notes/mpm.md` §0: Gurson q = (1, 1, 1) with Chu–Needleman
/// nucleation, at a strongly compacted porosity (f ≈ 4.7e-6 after crush) under a tensile
/// uniaxial-strain step. The 3×3 return map used to stall at a round-off residual.
fn mpm_nucleation_model() -> Gtn<NoHardening, NoCoalescence, ChuNeedleman> {
    let mut p = GtnParameters::gurson(
        IsotropicElasticity::new(2.07e11, 0.3).unwrap(),
        2.07e8,
        0.01,
    );
    p.nucleation = Some(Nucleation {
        volume_fraction: 0.04,
        mean_strain: 0.3,
        deviation: 0.1,
    });
    Gtn::new(p).unwrap()
}

fn mpm_nucleation_state() -> GtnState {
    GtnState {
        stress: tensor::from_components([
            178944277.84470457,
            -28054705.192589752,
            -28054705.192589752,
            0.0,
            0.0,
            0.0,
        ]),
        matrix_plastic_strain: 0.10561419606012401,
        porosity: 4.704274480466307e-6,
        failed: false,
        nucleation_stress: 0.0,
    }
}

/// Central differences of the return map's stress in each strain component, at (s, de), step h.
fn central_differences<B: Behaviour<State = GtnState>>(
    b: &B,
    s: &GtnState,
    de: &Mandel,
    h: f64,
) -> Mandel4 {
    tensor::central_differences(
        |e| b.update(s, e, Tangents::NONE).map(|u| u.state.stress),
        de,
        h,
    )
    .unwrap()
}

/// Checks one update of `b` from `s` by `de`: success, invariants, dissipation ≥ 0, and the
/// consistent tangent against central differences where FD at h and 2h agree (smooth).
/// Returns the FD relative error (NaN when the response is not smooth there).
fn check_update_and_tangent<H, C, N>(b: &Gtn<H, C, N>, s: &GtnState, de: &Mandel, what: &str) -> f64
where
    Gtn<H, C, N>: Behaviour<State = GtnState>,
{
    let mut t_u = TangentStore::default();
    let u = b
        .update(s, de, t_u.slots(TangentRequest::CONSISTENT))
        .unwrap_or_else(|e| panic!("{what}: {e:?}"));
    check_state(b.parameters(), &u.state, what);
    assert!(
        u.plastic_dissipation >= 0.0,
        "{what}: D = {:e}",
        u.plastic_dissipation
    );
    let d = t_u.consistent.unwrap();
    let fd = |h: f64| central_differences(b, s, de, h);
    let h = 1e-7 * de.norm().max(1e-4);
    let (fd1, fd2) = (fd(h), fd(2.0 * h));
    let scale = d.amax();
    if (fd1 - fd2).amax() > 1e-7 * scale {
        return f64::NAN;
    }
    let err = (fd1 - d).amax() / scale;
    assert!(err <= 1e-6, "{what}: FD relative error {err:e}");
    err
}

#[test]
fn mpm_nucleation_reproducer_works() {
    let b = mpm_nucleation_model();
    let s = mpm_nucleation_state();
    let de = tensor::from_components([2.781234862820788e-7, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let err = check_update_and_tangent(&b, &s, &de, "mpm reproducer");
    assert!(
        err <= 1e-6,
        "mpm reproducer: tangent not checked (FD not smooth)"
    );
}

/// Scales `s.stress` radially onto the yield surface of porosity `s.porosity` (bisection on Φ),
/// so that a scanned state is a consistent start of a step.
fn onto_surface(p: &GtnParameters, mut s: GtnState) -> GtnState {
    let base = s.stress;
    let (mut lo, mut hi) = (0.0, 1.0);
    s.stress = base * hi;
    while yield_function(p, &s) < 0.0 {
        hi *= 2.0;
        s.stress = base * hi;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        s.stress = base * mid;
        if yield_function(p, &s) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    s.stress = base * lo;
    s
}

/// The class of the MPM failure: states around the reproducer (compacted porosity 1e-8 … 1e-4
/// with nucleation active, several matrix strains and stress ratios, both growth updates,
/// q1 = 1 and 1.5), stepped by increments of 1e-8 … 1e-3 in tension and compression
/// (uniaxial, hydrostatic, and with shear). Every update must succeed with the invariants of
/// `check_state`, non-negative dissipation, and a consistent tangent equal to central
/// differences wherever the response is smooth. The kernel of d8db63f failed 12409 of
/// 187000 such updates (`NotConverged`, residual at round-off).
#[test]
fn nucleation_near_closed_voids_scan_works() {
    let mut checked = 0;
    for (q1, update) in [
        (1.0, PorosityUpdate::Exponential),
        (1.0, PorosityUpdate::BackwardEuler),
        (1.5, PorosityUpdate::Exponential),
    ] {
        let mut p = *mpm_nucleation_model().parameters();
        p.q1 = q1;
        p.q3 = q1 * q1;
        p.porosity_update = update;
        let b: Gtn<NoHardening, NoCoalescence, ChuNeedleman> = Gtn::new(p).unwrap();
        for i in 0..=8 {
            let f = 10f64.powf(-8.0 + 0.5 * i as f64);
            for em in [0.0, 0.10561419606012401, 0.3] {
                for ratio in [-0.156, 0.5] {
                    let start = GtnState {
                        stress: tensor::from_components([1.0, ratio, ratio, 0.0, 0.0, 0.0]),
                        matrix_plastic_strain: em,
                        porosity: f,
                        failed: false,
                        nucleation_stress: 0.0,
                    };
                    let s = onto_surface(&p, start);
                    for j in 0..=10 {
                        let m = 10f64.powf(-8.0 + 0.5 * j as f64);
                        for dir in [
                            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                            [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                            [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
                            [-1.0, -1.0, -1.0, 0.0, 0.0, 0.0],
                            [1.0, -0.5, -0.5, 0.0, 0.0, 0.3],
                        ] {
                            let de = tensor::from_components(dir) * m;
                            let what = format!(
                                "q1 {q1}, {update:?}, f {f:e}, ε_M {em}, ratio {ratio}, Δε {m:e} {dir:?}"
                            );
                            if check_update_and_tangent(&b, &s, &de, &what).is_finite() {
                                checked += 1;
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("nucleation scan: {checked} of 8910 tangents checked against central differences");
    // most updates are smooth enough for the finite-difference check
    assert!(checked > 1000, "only {checked} tangents checked");
}

/// The laws of `crates/voidlab-kernels/tests/gtn/properties.rs`'s parameter sets, where the long property runs found
/// the cases below: Gurson steel at initial porosity `f0`, with its coalescence
/// (f_c = 0.04, f_F = 0.2) and nucleation (f_N = 0.04, ε_N = 0.05, s_N = 0.02) on request.
fn property_set(f0: f64, coalescence: bool, nucleation: bool) -> GtnParameters {
    let mut p = GtnParameters::gurson(IsotropicElasticity::new(2.07e11, 0.3).unwrap(), 2.07e8, f0);
    if coalescence {
        p.coalescence = Some(Coalescence {
            critical_porosity: 0.04,
            failure_porosity: 0.2,
        });
    }
    if nucleation {
        p.nucleation = Some(Nucleation {
            volume_fraction: 0.04,
            mean_strain: 0.05,
            deviation: 0.02,
        });
    }
    p
}

/// The case found by a 30,000-case run of `gtn_properties`: a softening matrix (H = −0.5 GPa)
/// with Chu–Needleman nucleation, f0 = 2.8 %, and one large compressive-shear increment
/// (|Δε| ≈ 0.09, q_tr = 19.6 GPa) from a virgin state. The increment is compressive, so
/// nucleation is off and the 3×3 system is the softening one. Its implicit step has no root:
/// R3 asks (1 − f)(ε_M − ε_M,n) σ_y(ε_M) = W, whose left side is a concave parabola in ε_M
/// (σ_y falls linearly), and the compaction plus shear work W exceeds its top.
///
/// This function is that case's material; the tests below use it.
fn softening_nucleation_params() -> GtnParameters {
    softening_nucleation(10f64.powf(-1.5489252301467114))
}

/// The property run's softening matrix (H = −0.5 GPa) with Chu–Needleman nucleation, at
/// initial porosity `f0`: the material of every softening case found by the random runs.
fn softening_nucleation(f0: f64) -> GtnParameters {
    let mut p = property_set(f0, false, true);
    p.hardening_modulus = -5e8;
    p
}

/// The softening-nucleation material with backward-Euler growth (as the random runs drew
/// it), and its state after one `preload` increment from the virgin state; the property run's
/// vectors are Mandel components.
fn softening_backward_euler_preloaded(
    f0: f64,
    preload: [f64; 6],
) -> (Gtn<LinearHardening, NoCoalescence, ChuNeedleman>, GtnState) {
    let mut p = softening_nucleation(f0);
    p.porosity_update = PorosityUpdate::BackwardEuler;
    let b = Gtn::<LinearHardening, NoCoalescence, ChuNeedleman>::new(p).unwrap();
    let s = b
        .update(
            &b.initial_state(),
            &Mandel::from_column_slice(&preload),
            Tangents::NONE,
        )
        .unwrap()
        .state;
    (b, s)
}

/// The case's material and its two increments.
fn softening_nucleation_case() -> (
    Gtn<LinearHardening, NoCoalescence, ChuNeedleman>,
    Mandel,
    Mandel,
) {
    let b = Gtn::<LinearHardening, NoCoalescence, ChuNeedleman>::new(softening_nucleation_params())
        .unwrap();
    let small = tensor::from_components([
        0.0,
        0.0,
        1.56799742636606e-6,
        0.0,
        0.0,
        -4.333773211465842e-7,
    ]);
    let large = tensor::from_components([
        -0.043314230506743094,
        -0.04035455659813471,
        0.05139199095868523,
        -0.022595884689474762,
        0.04075137789372086,
        0.0,
    ]);
    (b, small, large)
}

/// Goal: the kernel reports that no root exists (a typed `NoSolution`, which the drivers answer
/// by cutting the increment) instead of stalling at |R| ≈ 3 with `NotConverged`.
/// Independent check of the claim: R3's fixed point ε_M = G(ε_M) is scanned by brute force with
/// the *reduced* (non-hardening) kernel at the frozen flow stress σ_y(ε_M), which is the inner
/// map of the full system; G(ε_M) − ε_M stays positive on 400 points of [0, ε_M,max), so the
/// full system indeed has no root below the softening bound σ_y = 10⁻³ σ_0.
#[test]
fn softening_compaction_large_step_has_no_solution() {
    let (b, small, large) = softening_nucleation_case();
    let s = b
        .update(&b.initial_state(), &small, Tangents::NONE)
        .unwrap()
        .state;
    let u = b.update(&s, &large, Tangents::NONE);
    assert!(
        matches!(
            u,
            Err(voidlab_kernels::error::MaterialError::NoSolution { solver, .. }) if solver.contains("3x3")
        ),
        "{u:?}"
    );

    let p = softening_nucleation_params();
    let sy0 = p.yield_stress;
    let em_max = (1e-3 - 1.0) * sy0 / p.hardening_modulus;
    let mut lowest = f64::INFINITY;
    for i in 0..400 {
        let em = em_max * i as f64 / 400.0;
        let mut frozen = p;
        frozen.hardening_modulus = 0.0;
        frozen.nucleation = None;
        frozen.yield_stress = sy0 + p.hardening_modulus * em;
        let reduced = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(frozen).unwrap();
        let start = reduced
            .update(&reduced.initial_state(), &small, Tangents::NONE)
            .unwrap()
            .state;
        let r = reduced
            .update(&start, &large, Tangents::NONE)
            .unwrap()
            .state;
        assert!(!r.failed);
        lowest = lowest.min(r.matrix_plastic_strain - em);
    }
    assert!(
        lowest > 0.0,
        "G(ε_M) − ε_M reaches {lowest:e}: a root exists"
    );
}

/// What the drivers do with that stall: halving the increment (the point driver's step cut,
/// the MPM's substeps) integrates it, with a non-negative dissipation in every piece.
#[test]
fn softening_nucleation_large_step_converges_when_cut() {
    let (b, small, large) = softening_nucleation_case();
    let s0 = b
        .update(&b.initial_state(), &small, Tangents::NONE)
        .unwrap()
        .state;
    let pieces = (0..8).map(|k| 1usize << k).find(|&n| {
        let mut s = s0;
        (0..n).all(
            |_| match b.update(&s, &(large / n as f64), Tangents::NONE) {
                Ok(u) if u.plastic_dissipation >= 0.0 => {
                    s = u.state;
                    true
                }
                _ => false,
            },
        )
    });
    assert!(matches!(pieces, Some(n) if n > 1), "{pieces:?}");
}

/// Goal: the growth branch is found when the voids are closed (f_n = 0) and a tensile step at
/// high triaxiality (σ_m,tr = 4.2 GPa ≈ 20 σ_0) nucleates a tail fraction ΔF ~ 1e-25.
/// The linearised growth Δε_v ≈ (3/2) q2 Δε_q ŝ/(2p) is ~10¹¹ f, so no root exists with f ≈ ΔF
/// and Δε_v ≥ 0 (normality). The admissible root has grown the voids until σ_m relaxed:
/// c(σ_m) ≈ 1 gives sinh x ≈ 20, σ_m ≈ 2.5 σ_0 and f ≈ Δε_v ≈ 2 % (estimate in
/// docs/notes/gtn.md). Found by a 200,000-case `gtn_properties` run (its regression file
/// holds it too); it used to end in `NotConverged` at a stationary point clamped by normality.
#[test]
fn closed_voids_nucleating_in_tension_take_the_growth_branch() {
    let mut p = property_set(10f64.powf(-2.3939712611641286), true, true);
    p.porosity_update = PorosityUpdate::BackwardEuler;
    let b = Gtn::<NoHardening, TvergaardNeedleman, ChuNeedleman>::new(p).unwrap();
    let c = tensor::from_components;
    let preload = [
        c([
            0.0,
            0.005279842854847194,
            -0.0056310371638692526,
            0.0,
            0.0,
            0.0,
        ]),
        c([
            -0.05220340118975342,
            0.053455339568301716,
            -0.04715092158373325,
            0.0,
            0.012443450983546952,
            0.033552898947385036,
        ]),
    ];
    let step = c([
        0.013360622941949445,
        0.03648406393133476,
        0.0154557259550747,
        0.02969687002614205,
        0.0,
        0.0,
    ]);
    let mut s = b.initial_state();
    for de in &preload {
        s = b.update(&s, de, Tangents::NONE).unwrap().state;
    }
    assert_eq!(s.porosity, 0.0, "the preload closes the voids");
    let u = b.update(&s, &step, Tangents::NONE).unwrap();
    let f = u.state.porosity;
    let sm = tensor::trace(&u.state.stress) / 3.0;
    assert!(!u.state.failed);
    assert!((0.01..0.04).contains(&f), "f = {f}");
    assert!(sm > 0.0 && sm < 5.0 * 2.07e8, "σ_m = {sm:e}");
    assert!(u.plastic_dissipation > 0.0);
}

/// Goal: the consistent tangent matches central differences (≤ 1e-6) next to failure too.
/// Found by a 200,000-case `gtn_properties` run: coalescence with f = 0.197 and f_F = 0.2, so
/// f* = 0.98 f_u and σ ≈ 1 % of σ_0; the tangent is 400× softer than the elastic stiffness.
/// It failed at 5.7e-6 before version 0.1.0. The tangent was right: the differences came
/// from the updates without a tangent, which took their last Newton step unconfirmed on the
/// assumption that the error left is |R|². Here the convergence constant is ~1e3, and Δε_q was
/// 2.5e-11 off (docs/notes/gtn.md, "Rare cases found by long property runs").
#[test]
fn near_failure_tangent_matches_differences() {
    let p = property_set(10f64.powf(-0.8626141987104614), true, false);
    let b = Gtn::<NoHardening, TvergaardNeedleman, NoNucleation>::new(p).unwrap();
    let c = tensor::from_components;
    let preload = c([
        0.028374773173536465,
        0.027586736453721054,
        0.01611417417988625,
        0.014653664841564079,
        0.0,
        -0.00797428424341535,
    ]);
    let step = c([
        -0.005452195411541292,
        0.006091404065190156,
        -0.0011034988862009133,
        -0.007955012839450212,
        0.003073888784961959,
        0.0,
    ]);
    let s = b
        .update(&b.initial_state(), &preload, Tangents::NONE)
        .unwrap()
        .state;
    let mut d = Mandel4::zeros();
    b.update(&s, &step, Tangents::consistent(&mut d)).unwrap();
    let h = 1e-7;
    let fd = central_differences(&b, &s, &step, h);
    let err = (fd - d).amax() / d.amax();
    assert!(err <= 1e-6, "relative error {err:e}");
}

/// Goal: the growth of nearly closed voids in tension does not depend on their magnitude
/// (docs/notes/gtn.md, "Tiny porosity in tension"; a defect before version 0.1.0, when
/// R1's absolute floor accepted Δε_v = 0 for f ≲ 1e-16 sinh x and f_0 = 1e-30 never grew).
///
/// Reference, a closed form: for f ≪ 1 the implicit step is homogeneous in f, Δε_v = c f_{n+1}
/// with c = (3/2) q1 q2 sinh(x) Δε_q at the von Mises state, so f_{n+1}/f_n = 1/(1 − c). On
/// uniaxial strain steps of 2e-3 the von Mises path gives x = 2.5, 5.0, 7.5 and c = 0.0042,
/// 0.148, 1.8. f_0 = 1e-30 takes the dilute closed form, 1e-12 the Newton solve, and 1e-20
/// crosses between them. At c ≥ 1 backward Euler has no root near f_n: all three must reach
/// the same root on the relaxed branch (f ≈ 9e-4).
#[test]
fn tiny_porosity_growth_is_scale_invariant() {
    let (young, nu, sy) = (2.07e11, 0.3, 2.07e8);
    let (bulk, shear) = (young / (3.0 * (1.0 - 2.0 * nu)), young / (2.0 * (1.0 + nu)));
    let step = 2e-3;
    // von Mises uniaxial strain: σ_m = K ε, q_tr = q_n + 2G Δε, q = σ_y once plastic
    let mut q_n = 0.0;
    let closed_form: Vec<f64> = (1..=3)
        .map(|k| {
            let x = 1.5 * bulk * step * k as f64 / sy;
            let q_tr = q_n + 2.0 * shear * step;
            let deq = ((q_tr - sy) / (3.0 * shear)).max(0.0);
            q_n = q_tr.min(sy);
            1.5 * x.sinh() * deq
        })
        .collect();
    assert!(closed_form[2] > 1.0, "{closed_form:?}");
    let run = |f0: f64| -> Vec<f64> {
        let p = GtnParameters::gurson(IsotropicElasticity::new(young, nu).unwrap(), sy, f0);
        let b = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(p).unwrap();
        let de = tensor::from_components([step, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut s = b.initial_state();
        (0..3)
            .map(|_| {
                s = b.update(&s, &de, Tangents::NONE).unwrap().state;
                s.porosity
            })
            .collect()
    };
    let mut relaxed = Vec::new();
    for f0 in [1e-30, 1e-20, 1e-12] {
        let f = run(f0);
        for (k, c) in closed_form.iter().take(2).enumerate() {
            let previous = if k == 0 { f0 } else { f[k - 1] };
            let ratio = f[k] / previous;
            let expected = 1.0 / (1.0 - c);
            assert!(
                (ratio / expected - 1.0).abs() < 1e-6,
                "f_0 = {f0:e}, step {k}: f_{{n+1}}/f_n = {ratio} against 1/(1 − c) = {expected}"
            );
        }
        relaxed.push(f[2]);
    }
    assert!(relaxed[0] > 1e-4 && relaxed[0] < 1e-2, "{relaxed:?}");
    for f in &relaxed[1..] {
        assert!((f / relaxed[0] - 1.0).abs() < 1e-6, "{relaxed:?}");
    }
}

/// Goal: where the voids close within one step under extreme compression, the return map's two
/// branches meet to within the rounding of the compaction, amplified by cosh x. The branches
/// are the nearly closed porous root and the closed voids (f = 0, von Mises). Found by a
/// 20,000-case random run of `crates/voidlab-kernels/tests/gtn/properties.rs` (seed 22), whose tangent check
/// straddled the switch: its central differences erred by J/(2h) for a jump J.
///
/// Reference, an estimate from normality (theory A.5): the step compacts all voids,
/// Δε_v ≈ −f_n = −1.55e-10, at x ≈ −40 with Δε_q ≈ 0.04, so the porous root keeps
/// f* ≈ |Δε_v|/((3/2) q1 q2 |sinh x| Δε_q) ≈ 1.4e-26. That f* is where Δε_v is resolved only to
/// its last bits, and the solve may as well stall onto f = 0. It still changes S by
/// 2 q1 f* cosh x ≈ 5e-9, hence q by ≈ 2.5e-9 σ_y ≈ 0.5 Pa. The switch may cost that much, and
/// no more (measured 0.28 Pa, against 5.5 GPa of mean stress).
#[test]
fn void_closure_jump_is_rounding_amplified() {
    let mut p = property_set(10f64.powf(-9.8092551017912), true, true);
    p.q1 = 1.5;
    p.q3 = 2.25;
    let b = Gtn::<NoHardening, TvergaardNeedleman, ChuNeedleman>::new(p).unwrap();
    // the property run's vectors are Mandel components
    let c = |v: [f64; 6]| Mandel::from_column_slice(&v);
    let preload = [
        c([
            6.0350907916320714e-6,
            -8.49171083124308e-7,
            -5.0586567413527e-6,
            3.4123031703730516e-7,
            -2.2065155064735495e-6,
            1.1091577701503579e-5,
        ]),
        c([
            -1.539686711666562e-5,
            -1.1149273413060785e-5,
            -5.6345564947998414e-5,
            5.0655794310083245e-5,
            -1.5183003324499132e-5,
            -6.25589260317305e-5,
        ]),
        c([
            4.3226345028849657e-7,
            -4.197039064954045e-7,
            -6.884164680825133e-8,
            4.657973552084724e-7,
            8.721799556460318e-7,
            0.0,
        ]),
    ];
    let step = c([
        0.015438328789598015,
        -0.009951493505995355,
        -0.03739003500220437,
        0.007873645698339322,
        -0.038293717060515105,
        0.00920486935809078,
    ]);
    let mut s = b.initial_state();
    for de in &preload {
        s = b.update(&s, de, Tangents::NONE).unwrap().state;
    }
    let mut d = Mandel4::zeros();
    b.update(&s, &step, Tangents::consistent(&mut d)).unwrap();
    // σ − D e along e11 across the switch: steps of 2.9e-9 in strain change it by ≤ 3e-3 Pa
    // where the response is smooth, so any larger change is the jump
    let (mut closed, mut porous, mut jump) = (0, 0, 0.0_f64);
    let mut previous: Option<Mandel> = None;
    for k in -200..=200 {
        let mut e = Mandel::zeros();
        e[0] = 5.8e-7 * f64::from(k) / 200.0;
        let u = b.update(&s, &(step + e), Tangents::NONE).unwrap();
        check_state(b.parameters(), &u.state, "void closure scan");
        if u.state.porosity == 0.0 {
            closed += 1;
        } else {
            assert!(u.state.porosity < 1e-20, "f {:e}", u.state.porosity);
            porous += 1;
        }
        let off_linear = u.state.stress - d * e;
        if let Some(before) = previous {
            jump = jump.max((off_linear - before).amax());
        }
        previous = Some(off_linear);
    }
    assert!(closed > 0 && porous > 0, "{closed} closed, {porous} porous");
    assert!(jump <= 1e-8 * 2.07e8, "jump {jump:e} Pa");
    // differences whose footprint J/(2h) of the jump is below 1e-6 agree with the tangent
    let h = 4.0 * 5.8e-7;
    let fd = central_differences(&b, &s, &step, h);
    let err = (fd - d).amax() / d.amax();
    assert!(err <= 1e-6, "relative error {err:e}");
}

/// Goal: a large compressive step of a softening matrix whose implicit equations have no root
/// is reported as `NoSolution`, never as a failed point or a non-converged solve, because cut
/// into pieces it integrates. Found by a 20,000-case random run of `crates/voidlab-kernels/tests/gtn/properties.rs`
/// (seed 44): H = −0.5 GPa, nucleation, backward Euler, f = 6.8 % after a tensile preload,
/// then one shear-compression increment with tr Δε = −0.068.
/// - At the full increment `picard` stopped on a false root at the softening bound, because
///   its G(ε_M) was clamped to that bound, and Newton then failed (`NotConverged`).
/// - 5 % larger, the closed-void branch found no root of Δ(σ_y,n + HΔ) = W_v and failed the
///   point, although 64 pieces close the voids at ε_M = 0.38, far from the bound (0.414).
///
/// Reference: self-convergence of the cut path, and the softening bound
/// ε_M,max = (10⁻³ − 1) σ_0/H, which a 5× larger increment reaches when cut.
#[test]
fn softening_compaction_large_step_is_cut_not_failed() {
    let (b, s) = softening_backward_euler_preloaded(
        10f64.powf(-4.468606988753885),
        [
            0.04544227773214318,
            0.015022934436913656,
            0.013084684349889407,
            0.02524486674575399,
            0.05043035968251123,
            -0.0495647750683335,
        ],
    );
    let step = Mandel::from_column_slice(&[
        0.01803404770511783,
        -0.02435103502517109,
        -0.061915720637343546,
        -0.024615072934515102,
        0.06056425805654119,
        -0.02491051595135644,
    ]);
    for scale in [1.0, 1.05, 1.2] {
        match b.update(&s, &(step * scale), Tangents::NONE) {
            Err(MaterialError::NoSolution { .. }) => {}
            other => panic!("scale {scale}: expected NoSolution, got {other:?}"),
        }
    }
    let cut = |scale: f64, pieces: u32| -> GtnState {
        let mut current = s;
        for _ in 0..pieces {
            current = b
                .update(
                    &current,
                    &(step * (scale / f64::from(pieces))),
                    Tangents::NONE,
                )
                .unwrap_or_else(|e| panic!("scale {scale}, {pieces} pieces: {e}"))
                .state;
        }
        check_state(b.parameters(), &current, "cut path");
        current
    };
    // the cut path converges at first order (backward Euler) to a sound, closed state
    let (coarse, fine) = (cut(1.2, 256), cut(1.2, 1024));
    assert!(!fine.failed && fine.porosity == 0.0, "{fine:?}");
    let change = (coarse.matrix_plastic_strain - fine.matrix_plastic_strain).abs();
    assert!(
        change <= 2e-3 * fine.matrix_plastic_strain,
        "ε_M change {change:e}"
    );
    assert!(fine.matrix_plastic_strain < 0.38, "{fine:?}");
    // five times larger, the cut path softens the matrix to the floor: the point fails there
    let em_max = (1e-3 - 1.0) * 2.07e8 / -5e8;
    let failed = cut(5.0, 1024);
    assert!(failed.failed, "{failed:?}");
    assert!(
        (failed.matrix_plastic_strain - em_max).abs() <= 2e-3 * em_max,
        "ε_M {} against the bound {em_max}",
        failed.matrix_plastic_strain
    );
}

/// Goal: a softening step whose R3 has two roots returns the smaller one, the root the step
/// reaches continuously from ε_M,n, and its consistent tangent is that root's. Found by a
/// 100,000-case random run of `crates/voidlab-kernels/tests/gtn/properties.rs` (seed 303): H = −0.5 GPa, nucleation,
/// backward Euler, then one shear-compression increment of |Δε| ≈ 0.1. Newton converged to
/// ε_M = 0.325, on the falling side of (ε_M − ε_M,n) σ_y(ε_M), while its perturbed neighbours
/// took the root at 0.224, so the tangent was 87 % off their differences.
///
/// References: the top of that parabola, Δε_M = σ_y,n/(2|H|), which bounds the smaller root,
/// and central differences of the return map (relative error ≤ 1e-6).
#[test]
fn softening_step_takes_the_smaller_root() {
    let (b, s) = softening_backward_euler_preloaded(
        10f64.powf(-5.557389031671406),
        [
            0.019802879799519044,
            0.005826276648178541,
            -0.016842105612498503,
            -0.013648315755363403,
            0.018950235908966103,
            -0.008543023960251415,
        ],
    );
    let step = Mandel::from_column_slice(&[
        -0.03791904271893103,
        -0.031199272626760362,
        0.035821907562672894,
        -0.05745541507443067,
        0.039923895677199124,
        -0.00499785815048131,
    ]);
    let mut d = Mandel4::zeros();
    let u = b.update(&s, &step, Tangents::consistent(&mut d)).unwrap();
    check_state(b.parameters(), &u.state, "softening step");
    let sy_n = 2.07e8 - 5e8 * s.matrix_plastic_strain;
    let top = s.matrix_plastic_strain + sy_n / (2.0 * 5e8);
    let em = u.state.matrix_plastic_strain;
    assert!(
        em > s.matrix_plastic_strain && em < top,
        "ε_M {em} beyond the top {top}"
    );
    let h = 1e-7 * step.norm() / 1e-2;
    let fd = central_differences(&b, &s, &step, h);
    let err = (fd - d).amax() / d.amax();
    assert!(err <= 1e-6, "relative error {err:e}");
}
