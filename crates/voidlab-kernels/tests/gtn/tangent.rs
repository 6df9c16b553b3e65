//! Goal: the GTN consistent tangent (theory A.6) equals central finite differences of the
//! return map to a relative error ≤ 1e-6, in every regime (elastic, low and high triaxiality,
//! hardening, softening, nucleation, f > f_c, near q = 0, compression, backward Euler); and
//! the continuum tangent (theory A.7) equals the consistent tangent of a tiny step.
//! Reference: theory A.6 "[V-num: FD error 1e-8 ...]", A.7 check, B.7 "Tangent".

use voidlab_kernels::gtn::*;
use voidlab_kernels::material::{Behaviour, TangentRequest, TangentStore, Tangents};
use voidlab_kernels::tensor::{self, Mandel, Mandel4};

use crate::common::steel_tvergaard as steel;

fn eps(c: [f64; 6]) -> Mandel {
    tensor::from_components(c)
}

/// Max-norm relative error of the consistent tangent against central differences.
fn fd_error<B: Behaviour>(b: &B, state: &B::State, de: &Mandel) -> (f64, Mandel4) {
    let mut t_u = TangentStore::default();
    b.update(state, de, t_u.slots(TangentRequest::CONSISTENT))
        .unwrap();
    let d = t_u.consistent.unwrap();
    let h = 1e-7;
    let fd = tensor::central_differences(
        |e| {
            b.update(state, e, Tangents::NONE)
                .map(|u| b.stress(&u.state))
        },
        de,
        h,
    )
    .unwrap();
    ((fd - d).amax() / d.amax(), d)
}

fn check<B: Behaviour>(name: &str, b: &B, pre: &Mandel, de: &Mandel, plastic: bool) {
    let s0 = b.initial_state();
    let state = b.update(&s0, pre, Tangents::NONE).unwrap().state;
    let (err, d) = fd_error(b, &state, de);
    let c = b.elasticity().stiffness();
    let is_elastic = (d - c).amax() < 1e-12 * c.amax();
    assert_eq!(!is_elastic, plastic, "{name}: regime");
    eprintln!("tangent FD {name}: {err:.2e}");
    assert!(err <= 1e-6, "{name}: FD relative error {err:e}");
}

#[test]
fn consistent_tangent_matches_finite_differences_works() {
    let plain = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(steel()).unwrap();
    // elastic step from a virgin state
    check(
        "elastic",
        &plain,
        &Mandel::zeros(),
        &eps([1e-4, -2e-5, 0.0, 1e-5, 0.0, 0.0]),
        false,
    );
    // low triaxiality: shear with a little tension
    check(
        "low triaxiality",
        &plain,
        &eps([1e-3, 0.0, 0.0, 0.0, 0.0, 2e-3]),
        &eps([2e-4, 0.0, -1e-4, 0.0, 1e-4, 5e-4]),
        true,
    );
    // high triaxiality: nearly hydrostatic tension
    check(
        "high triaxiality",
        &plain,
        &eps([3e-3, 3e-3, 2.8e-3, 0.0, 0.0, 0.0]),
        &eps([1e-3, 1e-3, 1.1e-3, 1e-5, 0.0, 0.0]),
        true,
    );
    // near q = 0: hydrostatic preload, step with a tiny deviator
    check(
        "near q = 0",
        &plain,
        &eps([3e-3, 3e-3, 3e-3, 0.0, 0.0, 0.0]),
        &eps([1e-3, 1e-3, 1e-3 + 1e-6, 0.0, 0.0, 0.0]),
        true,
    );
    // compression with shear
    check(
        "compression",
        &plain,
        &eps([-3e-3, -3e-3, -3e-3, 0.0, 0.0, 1e-3]),
        &eps([-1e-3, -5e-4, -1e-3, 0.0, 2e-4, 3e-4]),
        true,
    );
    // backward Euler growth update
    let mut p = steel();
    p.porosity_update = PorosityUpdate::BackwardEuler;
    let be = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(p).unwrap();
    check(
        "backward Euler",
        &be,
        &eps([3e-3, 2e-3, 1e-3, 0.0, 0.0, 1e-3]),
        &eps([1e-3, 5e-4, 5e-4, 1e-4, 0.0, 0.0]),
        true,
    );
}

#[test]
fn consistent_tangent_with_effects_works() {
    let de = eps([1e-3, 4e-4, 3e-4, 0.0, 1e-4, 2e-4]);
    let pre = eps([4e-3, 2e-3, 2e-3, 0.0, 0.0, 1e-3]);
    for h in [2e9, -2e9] {
        let mut p = steel();
        p.hardening_modulus = h;
        let b = Gtn::<LinearHardening, NoCoalescence, NoNucleation>::new(p).unwrap();
        check(&format!("H = {h}"), &b, &pre, &de, true);
        p.porosity_update = PorosityUpdate::BackwardEuler;
        let b = Gtn::<LinearHardening, NoCoalescence, NoNucleation>::new(p).unwrap();
        check(&format!("H = {h}, backward Euler"), &b, &pre, &de, true);
    }
    // nucleation around its mean strain (ε_N = 0.02 so that the step nucleates strongly)
    let mut p = steel();
    p.hardening_modulus = 5e8;
    p.nucleation = Some(Nucleation {
        volume_fraction: 0.04,
        mean_strain: 0.02,
        deviation: 0.01,
    });
    let b = Gtn::<LinearHardening, NoCoalescence, ChuNeedleman>::new(p).unwrap();
    let pre_n = eps([2e-2, -5e-3, -5e-3, 0.0, 0.0, 5e-3]);
    check("nucleation", &b, &pre_n, &de, true);
    p.porosity_update = PorosityUpdate::BackwardEuler;
    let b = Gtn::<LinearHardening, NoCoalescence, ChuNeedleman>::new(p).unwrap();
    check("nucleation, backward Euler", &b, &pre_n, &de, true);
    p.hardening_modulus = 0.0;
    p.porosity_update = PorosityUpdate::Exponential;
    let b = Gtn::<NoHardening, NoCoalescence, ChuNeedleman>::new(p).unwrap();
    check("nucleation, H = 0", &b, &pre_n, &de, true);
    // f > f_c: f0 above the critical porosity
    let mut p = steel();
    p.porosity = 0.03;
    p.coalescence = Some(Coalescence {
        critical_porosity: 0.02,
        failure_porosity: 0.2,
    });
    let b = Gtn::<NoHardening, TvergaardNeedleman, NoNucleation>::new(p).unwrap();
    check("f > f_c", &b, &pre, &de, true);
    p.hardening_modulus = 1e9;
    let b = Gtn::<LinearHardening, TvergaardNeedleman, NoNucleation>::new(p).unwrap();
    check("f > f_c, H > 0", &b, &pre, &de, true);
}

#[test]
fn continuum_tangent_matches_tiny_step_works() {
    let mut cases: Vec<(String, GtnParameters)> = vec![("plain".into(), steel())];
    let mut p = steel();
    p.hardening_modulus = -1e9;
    p.porosity = 0.03;
    p.coalescence = Some(Coalescence {
        critical_porosity: 0.02,
        failure_porosity: 0.2,
    });
    p.nucleation = Some(Nucleation {
        volume_fraction: 0.04,
        mean_strain: 0.01,
        deviation: 0.01,
    });
    cases.push(("all effects".into(), p));
    for (name, p) in cases {
        struct V;
        impl voidlab_kernels::material::BehaviourVisitor for V {
            type Output = (f64, f64, f64);
            fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> (f64, f64, f64) {
                let pre = eps([4e-3, 2e-3, 1.5e-3, 0.0, 0.0, 1e-3]);
                let s = b
                    .update(&b.initial_state(), &pre, Tangents::NONE)
                    .unwrap()
                    .state;
                let mut d_ep = Mandel4::zeros();
                let u = b
                    .update(&s, &(pre * 1e-3), Tangents::continuum(&mut d_ep))
                    .unwrap();
                // steps of 1e-10 and 1e-11 strain from the end state: the algorithmic tangent
                // tends to D_ep at first order; Richardson removes that term
                let tangent_for = |size: f64| {
                    let tiny = pre * (size / pre.amax());
                    let mut d = Mandel4::zeros();
                    b.update(&u.state, &tiny, Tangents::consistent(&mut d))
                        .unwrap();
                    d
                };
                let (d1, d2) = (tangent_for(1e-10), tangent_for(1e-11));
                let e1 = (d1 - d_ep).amax() / d_ep.amax();
                let e2 = (d2 - d_ep).amax() / d_ep.amax();
                let extrapolated = (10.0 * d2 - d1) / 9.0;
                let e0 = (extrapolated - d_ep).amax() / d_ep.amax();
                (e1, e2, e0)
            }
        }
        let (e1, e2, e0) = dispatch(p, V).unwrap();
        // theory A.7 quotes 2e-7 at 1e-10 for its path; here ≤ 1e-6, first order, and the
        // extrapolated limit equals D_ep to 1e-9
        assert!(e1 <= 1e-6, "{name}: step 1e-10: {e1:e}");
        assert!((e2 / e1 - 0.1).abs() < 0.01, "{name}: order {e1:e} {e2:e}");
        assert!(e0 <= 1e-9, "{name}: extrapolated {e0:e}");
    }
}

#[test]
fn tangent_handles_errors() {
    let b = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(steel()).unwrap();
    let s = b.initial_state();
    let bad = eps([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut t = TangentStore::default();
    assert!(b.update(&s, &bad, t.slots(TangentRequest::BOTH)).is_err());
    let mut s2 = s;
    s2.porosity = 1.5;
    assert!(b
        .update(&s2, &Mandel::zeros(), t.slots(TangentRequest::BOTH))
        .is_err());
    // only the lent slots are written: the continuum tangent alone, on a plastic step
    let de = eps([1e-2, 0.0, 0.0, 0.0, 0.0, 0.0]);
    b.update(&s, &de, t.slots(TangentRequest::CONTINUUM))
        .unwrap();
    assert!(t.consistent.is_none());
    let d_ep = t.continuum.unwrap();
    assert!((d_ep - b.elasticity().stiffness()).amax() > 1e-3 * d_ep.amax());
}
