//! Goal: the det A search on the tangents of voidlab's own GTN kernel (`gtn::Gtn`, implicit
//! return map) finds the uniaxial-strain onset of theory B.5 / C.5, and converges to the
//! semi-analytic onset of `bifurcation_gtn.rs` as the strain step is refined.
//!
//! Reference: theory.md B.5 (q = (1.5, 1, 2.25): e = 0.003624, cone at 25.5°) and the
//! semi-analytic rate-form value e = 0.0036235 (C.5 mapping and C.2 simplex maximum, see
//! `crates/voidlab-kernels/tests/bifurcation/gtn.rs`); continuum tangent A.7 by default, consistent tangent A.6 as
//! the option.

use nalgebra::Vector3;
use voidlab_kernels::bifurcation::search;
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::{Gtn, GtnParameters};
use voidlab_kernels::material::{Behaviour, TangentRequest, TangentStore};
use voidlab_kernels::tensor::Mandel;

/// Semi-analytic onset strain (rate-form integration, crates/voidlab-kernels/tests/bifurcation/gtn.rs).
const SEMI_ANALYTIC_ONSET: f64 = 0.003_623_491;

/// Onset strain (linear interpolation of the ratio inside the step), its cone angle, and the
/// porosity, for steps of `step` in e11 from 0.
fn onset(step: f64, consistent: bool) -> (f64, f64, f64) {
    let el = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
    let mut params = GtnParameters::gurson(el, 2.07e8, 0.01);
    (params.q1, params.q2, params.q3) = (1.5, 1.0, 2.25);
    let model: Gtn = Gtn::new(params).unwrap();
    let mut state = model.initial_state();
    let increment = Mandel::new(step, 0.0, 0.0, 0.0, 0.0, 0.0);
    let request = if consistent {
        TangentRequest::CONSISTENT
    } else {
        TangentRequest::CONTINUUM
    };
    let mut previous = (0.0, 1.0);
    let mut tangents = TangentStore::default();
    for k in 1..=(0.006 / step) as usize {
        let update = model
            .update(&state, &increment, tangents.slots(request))
            .unwrap();
        let tangent = if consistent {
            tangents.consistent
        } else {
            tangents.continuum
        };
        let loc = search(&tangent.unwrap(), &el);
        let e = k as f64 * step;
        if loc.det_ratio <= 0.0 {
            let (e0, g0) = previous;
            let e_onset = e0 + (e - e0) * g0 / (g0 - loc.det_ratio);
            return (
                e_onset,
                loc.normal_angle_deg(&Vector3::x()),
                update.state.porosity,
            );
        }
        previous = (e, loc.det_ratio);
        state = update.state;
    }
    panic!("no onset before e = 0.006");
}

#[test]
fn gtn_kernel_onset_converges_to_semi_analytic() {
    let mut errors = Vec::new();
    let mut onsets = Vec::new();
    for step in [4e-6, 2e-6, 1e-6] {
        let (e, theta, f) = onset(step, false);
        onsets.push(e);
        let error = (e - SEMI_ANALYTIC_ONSET).abs();
        println!("continuum, step {step:e}: onset e = {e:.9}, θ = {theta:.3}°, f = {f:.7}, |e − semi-analytic| = {error:.2e}");
        assert!((theta - 25.5).abs() < 0.05, "θ {theta}");
        errors.push(error);
    }
    // The implicit kernel converges to the semi-analytic onset at first order in the step ...
    for k in 0..2 {
        let order = (errors[k] / errors[k + 1]).log2();
        println!("observed order {order:.3}");
        assert!((0.9..1.1).contains(&order), "order {order}");
    }
    assert!(errors[2] < 1e-6, "onset error {:e}", errors[2]);
    // ... so Richardson extrapolation of the two finest runs lands on it.
    let extrapolated = 2.0 * onsets[2] - onsets[1];
    println!("Richardson onset e = {extrapolated:.9}");
    assert!(
        (extrapolated - SEMI_ANALYTIC_ONSET).abs() < 2e-8,
        "extrapolated {extrapolated}"
    );
    let (e, theta, _) = onset(1e-6, true);
    println!("consistent, step 1e-6: onset e = {e:.9}, θ = {theta:.3}°");
    assert!((e - SEMI_ANALYTIC_ONSET).abs() < 2e-6);
    assert!((theta - 25.5).abs() < 0.1);
}
