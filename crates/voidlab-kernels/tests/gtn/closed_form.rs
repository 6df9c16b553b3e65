//! Goal: the GTN return map reproduces the exact and semi-analytic single-point solutions of
//! theory B: the hydrostatic limit stress (B.1), the whole hydrostatic strain path (B.2;
//! exponential update exact for any step count, backward Euler first order), the pure-shear
//! plateau with f unchanged (B.3), the uniaxial-stress reference (B.4, against RK4 of its
//! ODE and the quoted numbers), f0 = 0 ≡ J2 radial return and frame invariance (B.7).
//! References: theory B.1–B.4, B.7; Gurson (1977) hollow sphere; Aravas (1987).

use voidlab_kernels::gtn::closed_form::*;
use voidlab_kernels::gtn::*;
use voidlab_kernels::material::{Behaviour, TangentRequest, TangentStore, Tangents};
use voidlab_kernels::tensor::{self, Mandel};

const BAR: f64 = 1e5;

use crate::common::steel_gtn as steel;

type Plain = Gtn<NoHardening, NoCoalescence, NoNucleation>;

/// Runs the hydrostatic strain path ε = (e_v/3) I from 0 to `ev` in `n` equal steps.
fn hydrostatic_run(b: &Plain, ev: f64, n: usize) -> Vec<GtnState> {
    let de = tensor::identity() * (ev / 3.0 / n as f64);
    let mut s = b.initial_state();
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        s = b.update(&s, &de, Tangents::NONE).unwrap().state;
        out.push(s);
    }
    out
}

#[test]
fn hydrostatic_limit_works() {
    for (q, lim_bar, ev_yield) in [
        ([1.0, 1.0, 1.0], 6355.13, 0.003684),
        ([1.5, 1.0, 2.25], 5795.59, 0.003360),
    ] {
        let p = steel(q);
        let lim = hydrostatic_limit_stress(p.yield_stress, q[0], q[1], q[2], p.porosity);
        assert!((lim / BAR - lim_bar).abs() < 0.005, "{lim}");
        let k = p.elasticity.bulk();
        assert!((lim / k - ev_yield).abs() < 5e-7);
        let b = Plain::new(p).unwrap();
        // just below the elastic limit: elastic; just above: on the limit of the new porosity
        let below = b
            .update(
                &b.initial_state(),
                &(tensor::identity() * (0.999 * lim / k / 3.0)),
                Tangents::NONE,
            )
            .unwrap()
            .state;
        assert_eq!(below.porosity, p.porosity);
        let above = b
            .update(
                &b.initial_state(),
                &(tensor::identity() * (1.01 * lim / k / 3.0)),
                Tangents::NONE,
            )
            .unwrap()
            .state;
        assert!(above.porosity > p.porosity);
        let sm = tensor::mean(&above.stress);
        let lim_new = hydrostatic_limit_stress(p.yield_stress, q[0], q[1], q[2], above.porosity);
        assert!((sm - lim_new).abs() <= 1e-12 * lim_new, "{sm} vs {lim_new}");
        assert!(tensor::von_mises(&above.stress) <= 1e-9 * lim);
        // compression is symmetric
        let comp = b
            .update(
                &b.initial_state(),
                &(tensor::identity() * (-1.01 * lim / k / 3.0)),
                Tangents::NONE,
            )
            .unwrap()
            .state;
        let lim_c = hydrostatic_limit_stress(p.yield_stress, q[0], q[1], q[2], comp.porosity);
        assert!(comp.porosity < p.porosity);
        assert!((tensor::mean(&comp.stress) + lim_c).abs() <= 1e-12 * lim_c);
    }
}

#[test]
fn hydrostatic_path_exponential_exact_works() {
    for (q, f_ref, sm_ref_bar) in [
        ([1.0, 1.0, 1.0], 0.26581216, 1828.452257),
        ([1.5, 1.0, 2.25], 0.26605079, 1267.672040),
    ] {
        let p = steel(q);
        let exact = hydrostatic_path(&p, 0.3).unwrap();
        assert!((exact.porosity - f_ref).abs() < 1e-8, "{}", exact.porosity);
        assert!((exact.mean_stress / BAR - sm_ref_bar).abs() < 1e-6 * sm_ref_bar);
        let b = Plain::new(p).unwrap();
        for n in [10, 100, 1000] {
            let run = hydrostatic_run(&b, 0.3, n);
            // every step end lies on the exact path, not only the last
            for (i, s) in run.iter().enumerate() {
                let ev = 0.3 * (i + 1) as f64 / n as f64;
                let r = hydrostatic_path(&p, ev).unwrap();
                let sm = tensor::mean(&s.stress);
                assert!(
                    (s.porosity - r.porosity).abs() <= 1e-12 * r.porosity,
                    "n={n} i={i}"
                );
                assert!(
                    (sm - r.mean_stress).abs() <= 1e-11 * r.mean_stress.abs(),
                    "n={n} i={i}: {sm} vs {}",
                    r.mean_stress
                );
            }
        }
    }
    // ε_M: Gurson closed form, and the O(1/n) end-of-step work rule (theory B.2 numbers)
    let p = steel([1.0, 1.0, 1.0]);
    let exact = hydrostatic_path(&p, 0.3).unwrap();
    let closed = gurson_hydrostatic_matrix_strain(0.01, exact.porosity);
    assert!((closed - 0.488084).abs() < 1e-6, "{closed}");
    assert!((exact.matrix_plastic_strain - closed).abs() < 1e-12);
    let b = Plain::new(p).unwrap();
    let mut errors = Vec::new();
    for (n, em_ref) in [(10, 0.46414), (100, 0.48526), (1000, 0.48779)] {
        let em = hydrostatic_run(&b, 0.3, n)
            .last()
            .unwrap()
            .matrix_plastic_strain;
        assert!((em - em_ref).abs() < 1e-5, "n={n}: {em}");
        errors.push((closed - em).abs());
    }
    let order = (errors[1] / errors[2]).log10();
    eprintln!("hydrostatic eM order (exp update) = {order:.4}");
    assert!((order - 1.0).abs() < 0.05);
}

#[test]
fn hydrostatic_path_backward_euler_first_order_works() {
    let mut p = steel([1.5, 1.0, 2.25]);
    p.porosity_update = PorosityUpdate::BackwardEuler;
    let exact = hydrostatic_path(&steel([1.5, 1.0, 2.25]), 0.3).unwrap();
    let b = Plain::new(p).unwrap();
    let mut errors = Vec::new();
    for n in [10, 100, 1000] {
        let s = *hydrostatic_run(&b, 0.3, n).last().unwrap();
        errors.push((s.porosity - exact.porosity).abs() / exact.porosity);
    }
    eprintln!("backward Euler relative f errors (10/100/1000 steps): {errors:?}");
    assert!(errors[0] > 1e-3 && errors[0] < 3e-2, "≈ 1 % at 10 steps");
    let order_a = (errors[0] / errors[1]).log10();
    let order_b = (errors[1] / errors[2]).log10();
    eprintln!("backward Euler measured order: {order_a:.4}, {order_b:.4}");
    assert!((order_b - 1.0).abs() < 0.05 && (order_a - 1.0).abs() < 0.15);
}

#[test]
fn pure_shear_plateau_works() {
    for q in [[1.0, 1.0, 1.0], [1.5, 1.0, 2.25]] {
        let p = steel(q);
        let b = Plain::new(p).unwrap();
        let tau = pure_shear_plateau(p.yield_stress, q[0], q[2], p.porosity);
        let de = tensor::from_components([0.0, 0.0, 0.0, 0.0, 0.0, 2e-4]);
        let mut s = b.initial_state();
        let mut dissipated = 0.0;
        for i in 0..50 {
            let u = b.update(&s, &de, Tangents::NONE).unwrap();
            dissipated += u.plastic_dissipation;
            s = u.state;
            if i > 10 {
                assert!((tensor::component(&s.stress, 0, 1) - tau).abs() <= 1e-12 * tau);
            }
            assert_eq!(s.porosity, p.porosity, "f unchanged");
            // σ_m = 0 up to the rounding of tr(σ)/3 itself
            assert!(tensor::mean(&s.stress).abs() <= 1e-15 * tau);
        }
        // all plastic flow happens on the plateau, so the dissipation σ:Δε_p summed over the
        // steps is τ γ_p with γ_p = γ − τ/G the applied engineering shear beyond the elastic part
        let gamma = 2.0 * 50.0 * 2e-4;
        let expected = tau * (gamma - tau / p.elasticity.shear());
        assert!(
            (dissipated - expected).abs() <= 1e-11 * expected,
            "{dissipated} vs {expected}"
        );
    }
    let t = pure_shear_plateau(2070.0, 1.5, 2.25, 0.01);
    assert!((t - 1177.19).abs() < 0.005);
}

#[test]
fn von_mises_limit_works() {
    // f0 = 0 (no nucleation) must be J2 radial return exactly, with or without hardening
    for h in [0.0, 3e9, -1e9] {
        let mut p = steel([1.5, 1.0, 2.25]);
        p.porosity = 0.0;
        p.hardening_modulus = h;
        let g = p.elasticity.shear();
        let incs = [
            tensor::from_components([3e-3, -1e-3, 0.5e-3, 1e-3, 0.0, -2e-3]),
            tensor::from_components([1e-3, 2e-3, -3e-3, 0.0, 1e-3, 0.0]),
            tensor::from_components([-4e-3, 0.0, 0.0, 0.0, 0.0, 1e-3]),
        ];
        struct V(Vec<Mandel>);
        impl voidlab_kernels::material::BehaviourVisitor for V {
            type Output = Vec<(Mandel, f64, f64)>;
            fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Self::Output {
                let mut s = b.initial_state();
                self.0
                    .iter()
                    .map(|de| {
                        s = b.update(&s, de, Tangents::NONE).unwrap().state;
                        (b.stress(&s), b.variable(&s, 1), b.variable(&s, 0))
                    })
                    .collect::<Vec<_>>()
            }
        }
        let got = dispatch(p, V(incs.to_vec())).unwrap();
        // independent J2 radial return
        let mut sig = Mandel::zeros();
        let mut em = 0.0;
        let c = p.elasticity.stiffness();
        for (de, (s_gtn, em_gtn, f_gtn)) in incs.iter().zip(&got) {
            let tr = sig + c * de;
            let s = tensor::deviator(&tr);
            let q = tensor::von_mises(&tr);
            let sy = p.yield_stress + h * em;
            if q > sy {
                let deq = (q - sy) / (3.0 * g + h);
                em += deq;
                sig = tensor::mean(&tr) * tensor::identity() + s * ((q - 3.0 * g * deq) / q);
            } else {
                sig = tr;
            }
            assert!((s_gtn - sig).amax() <= 1e-12 * sig.amax(), "H = {h}");
            assert!((em_gtn - em).abs() <= 1e-12 * em.max(1e-300));
            assert_eq!(*f_gtn, 0.0);
        }
    }
}

#[test]
fn frame_invariance_works() {
    let mut p = steel([1.5, 1.0, 2.25]);
    p.hardening_modulus = 1e9;
    p.nucleation = Some(Nucleation {
        volume_fraction: 0.04,
        mean_strain: 0.01,
        deviation: 0.01,
    });
    let b = Gtn::<LinearHardening, NoCoalescence, ChuNeedleman>::new(p).unwrap();
    let r = *nalgebra::Rotation3::from_euler_angles(0.4, -1.1, 2.3).matrix();
    let qr = tensor::rotation4(&r);
    let pre = tensor::from_components([4e-3, 1e-3, -1e-3, 5e-4, 0.0, 1e-3]);
    let de = tensor::from_components([2e-3, 5e-4, 1e-3, -3e-4, 2e-4, 0.0]);
    let s = b
        .update(&b.initial_state(), &pre, Tangents::NONE)
        .unwrap()
        .state;
    let mut s_rot = s;
    s_rot.stress = qr * s.stress;
    let mut t_u = TangentStore::default();
    let u = b.update(&s, &de, t_u.slots(TangentRequest::BOTH)).unwrap();
    let mut t_ur = TangentStore::default();
    let ur = b
        .update(&s_rot, &(qr * de), t_ur.slots(TangentRequest::BOTH))
        .unwrap();
    let scale = u.state.stress.amax();
    assert!((ur.state.stress - qr * u.state.stress).amax() <= 1e-12 * scale);
    assert!((ur.state.porosity - u.state.porosity).abs() <= 1e-14);
    let d = t_u.consistent.unwrap();
    let dr = t_ur.consistent.unwrap();
    assert!((dr - qr * d * qr.transpose()).amax() <= 1e-11 * d.amax());
    let d = t_u.continuum.unwrap();
    let dr = t_ur.continuum.unwrap();
    assert!((dr - qr * d * qr.transpose()).amax() <= 1e-11 * d.amax());
}

/// Uniaxial stress by mixed control: lateral strains iterated with the consistent tangent so
/// that σ22 = σ33 = 0 (all shear components zero by symmetry).
fn uniaxial_stress_run<B: Behaviour>(b: &B, strain: f64, steps: usize) -> B::State {
    let mut s = b.initial_state();
    let d11 = strain / steps as f64;
    let mut lateral = -0.3 * d11;
    for _ in 0..steps {
        let mut ok = false;
        for _ in 0..30 {
            let de = tensor::from_components([d11, lateral, lateral, 0.0, 0.0, 0.0]);
            let mut t_u = TangentStore::default();
            let u = b
                .update(&s, &de, t_u.slots(TangentRequest::CONSISTENT))
                .unwrap();
            let sig = b.stress(&u.state);
            let d = t_u.consistent.unwrap();
            let r = sig[1];
            if r.abs() <= 1e-9 * b.stress_scale() {
                s = u.state;
                ok = true;
                break;
            }
            // d σ22 / d(e22 = e33)
            lateral -= r / (d[(1, 1)] + d[(1, 2)]);
        }
        assert!(ok, "lateral Newton");
    }
    s
}

#[test]
fn uniaxial_stress_reference_works() {
    let p = steel([1.5, 1.0, 2.25]);
    let (s_rk, f_rk) = uniaxial_stress_path(&p, 0.30, 4000).unwrap();
    let (_, f_rk2) = uniaxial_stress_path(&p, 0.30, 2000).unwrap();
    eprintln!("B.4 RK4: s = {:.7} bar, f = {:.8}", s_rk / BAR, f_rk);
    assert!((f_rk - f_rk2).abs() < 1e-12, "RK4 converged");
    assert!((s_rk / BAR - 2020.7456).abs() < 1e-4);
    assert!((f_rk - 0.0141092).abs() < 1e-7);
    let b = Plain::new(p).unwrap();
    let coarse = uniaxial_stress_run(&b, 0.30, 1000);
    let s = uniaxial_stress_run(&b, 0.30, 3000);
    let s11 = s.stress[0];
    eprintln!(
        "B.4 kernel (3000 steps): s = {:.7} bar, f = {:.8}",
        s11 / BAR,
        s.porosity
    );
    // theory B.4: "driver with 3000 steps agrees to 5e-7" (the stress)
    assert!((s11 - s_rk).abs() <= 5e-7 * s_rk, "{s11} vs {s_rk}");
    assert!(s.stress[1].abs() < 1e-9 * p.yield_stress);
    // the porosity converges at first order in the step count (measured order asserted)
    let e_coarse = (coarse.porosity - f_rk).abs() / f_rk;
    let e_fine = (s.porosity - f_rk).abs() / f_rk;
    let order = (e_coarse / e_fine).ln() / 3f64.ln();
    eprintln!("B.4 porosity errors 1000/3000 steps: {e_coarse:.3e} {e_fine:.3e}, order {order:.4}");
    assert!(e_fine < 3e-5);
    assert!((order - 1.0).abs() < 0.05);
}

#[test]
fn closed_form_handles_errors() {
    let mut p = steel([1.0, 1.0, 1.0]);
    p.nucleation = Some(Nucleation {
        volume_fraction: 0.04,
        mean_strain: 0.3,
        deviation: 0.1,
    });
    assert!(hydrostatic_path(&p, 0.1).is_err());
    assert!(uniaxial_stress_path(&p, 0.1, 10).is_err());
    let mut p = steel([1.0, 1.0, 1.0]);
    p.q1 = -1.0;
    assert_eq!(
        hydrostatic_path_at_porosity(&p, 0.1).unwrap_err().name,
        "q1"
    );
}
