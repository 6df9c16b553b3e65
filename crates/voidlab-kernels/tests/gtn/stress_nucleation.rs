//! Goal: stress-controlled Chu–Needleman nucleation (Chu & Needleman 1980) in the implicit GTN
//! return map, next to the strain-controlled law:
//! - the consistent tangent equals central differences of the return map (≤ 1e-6), nucleating
//!   and not, with and without hardening, both growth updates;
//! - the continuum tangent (theory A.7 with the B(σ̇_y + σ̇_m) term, unsymmetric) equals the
//!   consistent tangent of a vanishing step;
//! - hydrostatic tension reproduces the closed form: elastic until first yield, with
//!   f = f_0 + F_σ(σ_0 + σ_m) − F_σ(σ_0) exactly, and first yield where
//!   Φ(σ_m, f(σ_m)) = 0;
//! - a uniaxial-strain run (compaction, then tension: the flyer-plate path) converges in the
//!   step size, its peak is where det A(e1) = 0 (theory B.5), and a stress cycle below the
//!   history maximum Σ* nucleates nothing.

use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::*;
use voidlab_kernels::material::{Behaviour, TangentRequest, TangentStore, Tangents};
use voidlab_kernels::tensor::{self, Mandel, Mandel4};

/// The seed's steel (Gurson q = 1, 1, 1, f0 = 0.01, σ0 = 207 MPa) with stress-controlled
/// nucleation σ_N = 1.5 GPa, s_N = 0.15 GPa, f_N = 0.04.
fn steel(f0: f64, hardening: f64) -> GtnParameters {
    let mut p = GtnParameters::gurson(IsotropicElasticity::new(2.07e11, 0.3).unwrap(), 2.07e8, f0);
    p.hardening_modulus = hardening;
    p.stress_nucleation = Some(StressNucleation {
        volume_fraction: 0.04,
        mean_stress: 1.5e9,
        deviation: 0.15e9,
    });
    p
}

fn eps(c: [f64; 6]) -> Mandel {
    tensor::from_components(c)
}

fn uniaxial(e: f64) -> Mandel {
    eps([e, 0.0, 0.0, 0.0, 0.0, 0.0])
}

/// Max-norm relative error of the consistent tangent against central differences.
fn fd_error<B: Behaviour>(b: &B, state: &B::State, de: &Mandel) -> f64 {
    let mut t = TangentStore::default();
    b.update(state, de, t.slots(TangentRequest::CONSISTENT))
        .unwrap();
    let d = t.consistent.unwrap();
    let fd = tensor::central_differences(
        |e| {
            b.update(state, e, Tangents::NONE)
                .map(|u| b.stress(&u.state))
        },
        de,
        1e-8,
    )
    .unwrap();
    (fd - d).amax() / d.amax()
}

/// Drives `b` along uniaxial strain through `knots` (strain values) in `steps` per segment.
fn drive<B: Behaviour>(b: &B, knots: &[f64], steps: usize) -> Vec<(f64, B::State)> {
    let mut s = b.initial_state();
    let mut e = 0.0;
    let mut out = vec![(0.0, s.clone())];
    for w in knots.windows(2) {
        let de = (w[1] - w[0]) / steps as f64;
        for _ in 0..steps {
            s = b.update(&s, &uniaxial(de), Tangents::NONE).unwrap().state;
            e += de;
            out.push((e, s.clone()));
        }
    }
    out
}

#[test]
fn stress_nucleation_tangent_works() {
    // a compacted, von Mises point (f = 0) pulled in uniaxial strain into the nucleation range
    for (hardening, update) in [
        (0.0, PorosityUpdate::Exponential),
        (0.0, PorosityUpdate::BackwardEuler),
        (2e9, PorosityUpdate::Exponential),
        (-5e8, PorosityUpdate::BackwardEuler),
    ] {
        let mut p = steel(0.01, hardening);
        p.porosity_update = update;
        struct V(f64);
        impl voidlab_kernels::material::BehaviourVisitor for V {
            type Output = Vec<(f64, f64)>;
            fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Vec<(f64, f64)> {
                let path = drive(&b, &[0.0, -0.03, self.0], 3000);
                let (_, s) = path.last().unwrap().clone();
                // steps from there: uniaxial, and a general 3-D step
                [uniaxial(2e-5), eps([2e-5, 5e-6, -3e-6, 1e-6, 0.0, 2e-6])]
                    .iter()
                    .map(|de| {
                        let f = voidlab_kernels::material::variable_index(&b, "porosity")
                            .map_or(f64::NAN, |i| b.variable(&s, i));
                        (f, fd_error(&b, &s, de))
                    })
                    .collect()
            }
        }
        // three points of the tensile branch: before, in and past the nucleation range
        for end in [-0.0085, -0.0065, -0.0055] {
            for (f, err) in dispatch(p, V(end)).unwrap() {
                eprintln!("H {hardening:e} {update:?} e {end}: f {f:.2e}, FD error {err:.2e}");
                assert!(err <= 1e-6, "H {hardening:e} {update:?} e {end}: {err:e}");
            }
        }
    }
}

#[test]
fn stress_nucleation_continuum_tangent_works() {
    // D_ep (A.7 with the B term) against the consistent tangent of a vanishing step
    let p = steel(0.01, 0.0);
    let b = Gtn::<NoHardening, NoCoalescence, ChuNeedleman>::new(p).unwrap();
    let path = drive(&b, &[0.0, -0.03, -0.0055], 3000);
    let (_, s) = path.last().unwrap();
    let de = uniaxial(1e-6);
    let mut d_ep = Mandel4::zeros();
    let u = b.update(s, &de, Tangents::continuum(&mut d_ep)).unwrap();
    assert!(u.state.porosity > 1e-6, "nucleating: {}", u.state.porosity);
    // unsymmetric: the K tr(ε̇) part of the nucleation rate acts on the row of Q:C only
    assert!((d_ep - d_ep.transpose()).amax() > 1e-6 * d_ep.amax());
    let tangent_for = |size: f64| {
        let mut d = Mandel4::zeros();
        b.update(&u.state, &uniaxial(size), Tangents::consistent(&mut d))
            .unwrap();
        d
    };
    let (d1, d2) = (tangent_for(1e-10), tangent_for(1e-11));
    let e1 = (d1 - d_ep).amax() / d_ep.amax();
    let extrapolated = (10.0 * d2 - d1) / 9.0;
    let e0 = (extrapolated - d_ep).amax() / d_ep.amax();
    eprintln!("continuum tangent: step 1e-10 {e1:.2e}, extrapolated {e0:.2e}");
    assert!(e1 <= 1e-5, "{e1:e}");
    assert!(e0 <= 1e-7, "{e0:e}");
}

#[test]
fn stress_nucleation_hydrostatic_closed_form_works() {
    // Hydrostatic tension ε = e I/3 ... in steps of the mean strain: elastic until first yield,
    // with the nucleated porosity a function of σ_m alone; first yield where Φ = 0.
    let p = steel(1e-4, 0.0);
    let b = Gtn::<NoHardening, NoCoalescence, ChuNeedleman>::new(p).unwrap();
    let law = ChuNeedleman::Stress(p.stress_nucleation.unwrap());
    let k = p.elasticity.bulk();
    let f_of = |sm: f64| {
        p.porosity + law.stress_primitive(p.yield_stress + sm)
            - law.stress_primitive(p.yield_stress)
    };
    // Φ(σ_m, f) = 2 f cosh(3σ_m/(2σ_0)) − 1 − f² (q = 0, Gurson)
    let phi = |sm: f64| {
        let f = f_of(sm);
        2.0 * f * (1.5 * sm / p.yield_stress).cosh() - 1.0 - f * f
    };
    let (mut lo, mut hi) = (0.0, 5e9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if phi(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let sm_yield = 0.5 * (lo + hi);
    let mut s = b.initial_state();
    let dev = 2e-6;
    let mut peak: f64 = 0.0;
    let mut last_elastic = None;
    for _ in 0..5000 {
        let u = b
            .update(
                &s,
                &eps([dev / 3.0, dev / 3.0, dev / 3.0, 0.0, 0.0, 0.0]),
                Tangents::NONE,
            )
            .unwrap();
        let sm = tensor::mean(&u.state.stress);
        if u.plastic_dissipation == 0.0 {
            // elastic with nucleation: σ_m = K ε_v, f = f(σ_m) to rounding (a fraction
            // below 1e-15 is deferred to a later step)
            let f_exact = f_of(sm);
            assert!(
                (u.state.porosity - f_exact).abs() <= 1e-12 * f_exact + 1e-15,
                "{} vs {f_exact}",
                u.state.porosity
            );
            last_elastic = Some(sm);
        }
        peak = peak.max(sm);
        s = u.state;
    }
    let elastic_end = last_elastic.unwrap();
    eprintln!(
        "hydrostatic: closed-form yield {sm_yield:e}, last elastic {elastic_end:e}, peak {peak:e}"
    );
    // the elastic range ends within one step (K Δε_v) of the closed-form yield, and the
    // softening path never exceeds it
    assert!(sm_yield - elastic_end <= 1.01 * k * dev && elastic_end <= sm_yield);
    assert!(
        (peak - sm_yield).abs() <= 1.01 * k * dev,
        "{peak:e} {sm_yield:e}"
    );
    // and nucleation lowered the limit: without it the f0 = 1e-4 limit is far higher
    let limit_f0 = (2.0 * p.yield_stress / 3.0) * ((1.0 + 1e-8) / (2e-4f64)).acosh();
    assert!(sm_yield < 0.8 * limit_f0, "{sm_yield:e} {limit_f0:e}");
}

#[test]
fn stress_nucleation_uniaxial_strain_works() {
    // the flyer-plate path: compaction to 3 % closes the voids (f = 0), then tension
    let p = steel(0.01, 0.0);
    let b = Gtn::<NoHardening, NoCoalescence, ChuNeedleman>::new(p).unwrap();
    let peak = |steps: usize| -> (f64, f64, f64) {
        let path = drive(&b, &[0.0, -0.03, 0.0], steps);
        let mid = &path[steps].1;
        assert_eq!(mid.porosity, 0.0, "compacted: f = 0 exactly");
        let (e, s) = path
            .iter()
            .max_by(|a, c| a.1.stress[0].total_cmp(&c.1.stress[0]))
            .unwrap();
        (*e, s.stress[0], s.porosity)
    };
    let (e_f, s_f, f_f) = peak(20_000);
    let (_, s_c, _) = peak(500);
    eprintln!("uniaxial strain: peak σ11 {s_f:e} at e {e_f} (f {f_f:.2e}); 500 steps {s_c:e}");
    // step-size convergence of the peak (the spall strength of the material point)
    assert!((s_c - s_f).abs() <= 2e-3 * s_f, "{s_c:e} {s_f:e}");
    // nucleation-controlled: well below the peak of the compacted material without
    // nucleation (which never softens: f = 0 stays 0), near Σ = σ_N − 3 s_N
    assert!(s_f > 0.8e9 && s_f < 1.4e9, "{s_f:e}");
    // det A(e1) = D_1111 changes sign at the peak (theory B.5)
    let path = drive(&b, &[0.0, -0.03, 0.0], 20_000);
    let d1111 = |s: &GtnState| {
        let mut d = Mandel4::zeros();
        b.update(s, &uniaxial(1e-9), Tangents::continuum(&mut d))
            .unwrap();
        d[(0, 0)]
    };
    let ipk = path
        .iter()
        .position(|(e, _)| *e == e_f)
        .expect("peak on the path");
    assert!(d1111(&path[ipk - 20].1) > 0.0 && d1111(&path[ipk + 20].1) < 0.0);
    // a stress cycle below the history maximum nucleates nothing: unload from the peak
    // region and reload to it
    let (_, s_at) = &path[ipk - 200];
    let (sigma_star, f_star) = (s_at.nucleation_stress, s_at.porosity);
    let mut s = *s_at;
    for de in [-2e-4, 2e-4] {
        for _ in 0..100 {
            s = b
                .update(&s, &uniaxial(de / 100.0), Tangents::NONE)
                .unwrap()
                .state;
        }
    }
    // back at the same strain: Σ* and f as before, to rounding (the elastic cycle closes)
    assert!((s.nucleation_stress - sigma_star).abs() <= 1e-12 * sigma_star);
    assert!(
        (s.porosity - f_star).abs() <= 1e-9 * f_star,
        "{} {f_star}",
        s.porosity
    );
}

#[test]
fn stress_nucleation_handles_errors() {
    // both laws at once are refused, naming the stress law's key
    let mut p = steel(0.01, 0.0);
    p.nucleation = Some(Nucleation {
        volume_fraction: 0.04,
        mean_strain: 0.3,
        deviation: 0.1,
    });
    assert_eq!(p.validate().unwrap_err().name, "mean_stress");
    let mut p = steel(0.01, 0.0);
    p.stress_nucleation.as_mut().unwrap().deviation = 0.0;
    assert_eq!(p.validate().unwrap_err().name, "deviation");
    let mut p = steel(0.01, 0.0);
    p.stress_nucleation.as_mut().unwrap().mean_stress = f64::NAN;
    assert_eq!(p.validate().unwrap_err().name, "mean_stress");
    // the instantiation without nucleation refuses stress-controlled parameters
    assert!(Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(steel(0.01, 0.0)).is_err());
    // in compression nothing nucleates, however high σ_y + σ_m was before
    let b = Gtn::<NoHardening, NoCoalescence, ChuNeedleman>::new(steel(0.0, 0.0)).unwrap();
    let s = b
        .update(&b.initial_state(), &uniaxial(-1e-2), Tangents::NONE)
        .unwrap()
        .state;
    assert_eq!(s.porosity, 0.0);
}
