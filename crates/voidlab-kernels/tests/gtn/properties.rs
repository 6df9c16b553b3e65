//! Goal: property tests of the GTN kernel over wide random ranges of states, increments and
//! effect combinations: every update succeeds (or, where its implicit equations
//! have no root, reports `NoSolution` and succeeds once cut, as the drivers do), returns
//! finite values, keeps f ∈ [0, 1), ends on or inside the yield surface (Φ ≤ 1e-8),
//! dissipates σ:Δε_p ≥ 0, and —
//! wherever the response is smooth — has a consistent tangent equal to central finite
//! differences of the return map (relative error ≤ 1e-6).
//! The tangent comparison skips the cases where it has nothing to compare (no root, a failed
//! point, a neighbour that fails, a non-smooth response); the test counts why each case was
//! skipped and fails unless at least `MIN_COMPARED_SHARE` of the generated cases compared the
//! tangent, so that a change that makes the comparison skip everything cannot pass unseen.
//! References: theory A.2–A.6 (return map and tangent), B.7 (FD tangent check).

use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use proptest::test_runner::{TestCaseError, TestRunner};
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::error::MaterialError;
use voidlab_kernels::gtn::*;
use voidlab_kernels::material::{
    Behaviour, BehaviourVisitor, TangentRequest, TangentStore, Tangents,
};
use voidlab_kernels::tensor::{self, Mandel, Mandel4};

/// Parameter sets covering every instantiation and both growth updates.
fn parameter_set(which: usize, f0: f64, backward_euler: bool) -> GtnParameters {
    let mut p = GtnParameters::gurson(IsotropicElasticity::new(2.07e11, 0.3).unwrap(), 2.07e8, f0);
    if which % 2 == 1 {
        p.q1 = 1.5;
        p.q3 = 2.25;
    }
    if which & 2 != 0 {
        p.hardening_modulus = if which & 8 != 0 { -5e8 } else { 2e9 };
    }
    if which & 4 != 0 {
        p.coalescence = Some(Coalescence {
            critical_porosity: 0.04,
            failure_porosity: 0.2,
        });
    }
    if which & 8 != 0 {
        p.nucleation = Some(Nucleation {
            volume_fraction: 0.04,
            mean_strain: 0.05,
            deviation: 0.02,
        });
    }
    if backward_euler {
        p.porosity_update = PorosityUpdate::BackwardEuler;
    }
    p
}

/// A random strain increment: a unit direction times a log-uniform magnitude.
fn increment() -> impl Strategy<Value = Mandel> {
    (prop::array::uniform6(-1.0f64..1.0), -6.0f64..-1.0).prop_map(|(d, e)| {
        let v = Mandel::from_column_slice(&d);
        let n = v.norm().max(1e-12);
        v * (10f64.powf(e) / n)
    })
}

/// The state after `de` cut into 2, 4, … 1024 equal pieces (the drivers' remedy for a step
/// whose implicit equations have no root: the MPM cuts down to 2⁻¹⁰ of an increment, the point
/// driver halves up to 12 times), each piece with σ:Δε_p ≥ 0. A softening matrix near its
/// floor needs the deep cuts: one 0.1-strain compression at σ_y ≈ 0.12 σ_0 softens away only in
/// 256 pieces, and every coarser cut has a piece without a root.
fn cut_until_solved<B: Behaviour>(
    b: &B,
    s: &B::State,
    de: &Mandel,
    scale: f64,
) -> Option<B::State> {
    (1..=10).find_map(|depth| {
        let pieces = 1 << depth;
        let piece = de / f64::from(pieces);
        let mut current = s.clone();
        for _ in 0..pieces {
            let u = b.update(&current, &piece, Tangents::NONE).ok()?;
            if u.plastic_dissipation < -1e-9 * scale * piece.norm() {
                return None;
            }
            current = u.state;
        }
        Some(current)
    })
}

struct Check {
    preload: Vec<Mandel>,
    step: Mandel,
    params: GtnParameters,
}

/// What the tangent comparison of one case did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tangent {
    /// The tangent was compared with central differences (and matched).
    Compared,
    /// The last step has no implicit root, so no tangent.
    NoRoot,
    /// The last step ends failed (f* ≥ f_u): no stress to difference.
    Failed,
    /// A neighbour of the differences fails or errs.
    NeighbourFailed,
    /// The differences show a kink or a jump within 4h (elastic/plastic switch, coalescence,
    /// void closure).
    NotSmooth,
}

impl Tangent {
    const ALL: [Tangent; 5] = [
        Tangent::Compared,
        Tangent::NoRoot,
        Tangent::Failed,
        Tangent::NeighbourFailed,
        Tangent::NotSmooth,
    ];
}

impl BehaviourVisitor for Check {
    type Output = Result<Tangent, String>;
    fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Result<Tangent, String> {
        let p = self.params;
        let scale = p.yield_stress;
        let mut s = b.initial_state();
        let as_gtn = |b: &B, s: &B::State| GtnState {
            stress: b.stress(s),
            matrix_plastic_strain: b.variable(s, 1),
            porosity: b.variable(s, 0),
            failed: b.failed(s),
            nucleation_stress: 0.0,
        };
        for de in self.preload.iter().chain(std::iter::once(&self.step)) {
            // NaN-filled slots: a requested tangent that the update forgets to write fails below
            let unwritten = Some(Mandel4::from_element(f64::NAN));
            let mut t = TangentStore {
                consistent: unwritten,
                continuum: unwritten,
            };
            let u = match b.update(&s, de, t.slots(TangentRequest::BOTH)) {
                Ok(u) => u,
                // A step whose implicit equations have no root must integrate once cut, as the
                // drivers do (2, 4, … 1024 pieces); its pieces are then checked like any step.
                Err(MaterialError::NoSolution { .. }) => {
                    s = cut_until_solved(&b, &s, de, scale)
                        .ok_or_else(|| format!("no solution even in 1024 pieces of {de:?}"))?;
                    continue;
                }
                Err(e) => return Err(format!("update failed: {e}")),
            };
            let g = as_gtn(&b, &u.state);
            if !g.stress.iter().all(|v| v.is_finite()) || !g.matrix_plastic_strain.is_finite() {
                return Err("non-finite state".into());
            }
            if !(0.0..1.0).contains(&g.porosity) {
                return Err(format!("porosity {}", g.porosity));
            }
            if !g.failed {
                let phi = yield_function(&p, &g);
                if phi > 1e-8 {
                    return Err(format!("Φ = {phi:e}"));
                }
            }
            if u.plastic_dissipation < -1e-9 * scale * de.norm() {
                return Err(format!("dissipation {}", u.plastic_dissipation));
            }
            for d in [t.consistent, t.continuum].into_iter().flatten() {
                if !d.iter().all(|v| v.is_finite()) {
                    return Err("non-finite tangent".into());
                }
            }
            s = u.state;
        }
        // tangent of the last step against central differences, where the response is smooth
        let mut s = b.initial_state();
        for de in &self.preload {
            s = match b.update(&s, de, Tangents::NONE) {
                Ok(u) => u.state,
                Err(_) => cut_until_solved(&b, &s, de, scale).unwrap(),
            };
        }
        let mut d = Mandel4::zeros();
        let Ok(u) = b.update(&s, &self.step, Tangents::consistent(&mut d)) else {
            // a step without a root (checked above) has no tangent to compare
            return Ok(Tangent::NoRoot);
        };
        if b.failed(&u.state) {
            return Ok(Tangent::Failed);
        }
        // a neighbour that fails or errs has no stress to difference
        let fd = |h: f64| -> Option<Mandel4> {
            tensor::central_differences(
                |e| match b.update(&s, e, Tangents::NONE) {
                    Ok(u) if !b.failed(&u.state) => Ok(b.stress(&u.state)),
                    _ => Err(()),
                },
                &self.step,
                h,
            )
            .ok()
        };
        let h = 1e-7 * self.step.norm().max(1e-4) / 1e-2;
        let (Some(f1), Some(f2), Some(f4)) = (fd(h), fd(2.0 * h), fd(4.0 * h)) else {
            return Ok(Tangent::NeighbourFailed);
        };
        // Non-smooth responses (elastic/plastic switch, coalescence kink, void closure) are
        // skipped. Central differences of a smooth response err by O(h²), so the differences
        // of successive sizes shrink by 4 with h. A kink leaves them O(1). A jump J (void
        // closure under extreme compression switches f ~ 1e-26 to f = 0, a 1e-9 change of σ:
        // `void_closure_jump_is_rounding_amplified`) gives f(h) the error J/(2h), and the
        // differences grow as h shrinks: detected by their ratio, above rounding noise.
        let (d12, d24) = ((f1 - f2).amax(), (f2 - f4).amax());
        if d12 > 1e-6 * d.amax() || (d12 > 1e-8 * d.amax() && d24 < 2.0 * d12) {
            return Ok(Tangent::NotSmooth);
        }
        let err = (f1 - d).amax() / d.amax();
        if err > 1e-6 {
            return Err(format!("tangent FD error {err:e}"));
        }
        Ok(Tangent::Compared)
    }
}

/// 3000 cases from a fixed seed, so that a CI run is reproducible; `PROPTEST_RNG_SEED` (any u64)
/// and `PROPTEST_CASES` explore further. Long random runs found the two rare cases documented in
/// docs/notes/gtn.md ("Rare cases found by long property runs"): one is fixed and replayed from
/// the regression file, the other is the ignored `near_failure_tangent_matches_differences`.
fn config() -> ProptestConfig {
    let mut config = ProptestConfig::with_cases(3000);
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = prop::test_runner::RngSeed::Fixed(0x5eed_2026);
    }
    // the regression file beside this one, as the `proptest!` macro would use
    config.source_file = Some(file!());
    config
}

/// The least share of the generated cases that must compare the tangent. With the fixed seed
/// 2,988 of 3,018 do (99 %: 5 without a root, 3 failed, 22 not smooth), so 90 % leaves room for
/// other seeds and still fails if the comparison starts skipping a whole regime.
const MIN_COMPARED_SHARE: f64 = 0.9;

#[test]
fn random_updates_work() {
    let counts: [AtomicUsize; 5] = Default::default();
    let tally = || {
        Tangent::ALL
            .iter()
            .zip(&counts)
            .map(|(t, c)| format!("{t:?} {}", c.load(Ordering::Relaxed)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let strategy = (
        0usize..16,
        -12.0f64..-0.7,
        prop::bool::weighted(0.1),
        prop::bool::ANY,
        prop::collection::vec(increment(), 0..4),
        increment(),
    );
    let mut runner = TestRunner::new(config());
    let result = runner.run(
        &strategy,
        |(which, f0_exp, f0_zero, backward_euler, preload, step)| {
            let f0 = if f0_zero { 0.0 } else { 10f64.powf(f0_exp) };
            let params = parameter_set(which, f0, backward_euler);
            // f0 above f_c is allowed (coalescence from the start), but must stay below f_u
            prop_assume!(params.validate().is_ok());
            match dispatch(
                params,
                Check {
                    preload,
                    step,
                    params,
                },
            )
            .unwrap()
            {
                Ok(t) => {
                    counts[t as usize].fetch_add(1, Ordering::Relaxed);
                    Ok(())
                }
                Err(e) => Err(TestCaseError::fail(e)),
            }
        },
    );
    let total: usize = counts.iter().map(|c| c.load(Ordering::Relaxed)).sum();
    let compared = counts[Tangent::Compared as usize].load(Ordering::Relaxed);
    eprintln!("tangent comparisons of {total} cases: {}", tally());
    if let Err(e) = result {
        panic!("{e}\ntangent comparisons: {}", tally());
    }
    assert!(
        total > 0 && compared as f64 >= MIN_COMPARED_SHARE * total as f64,
        "only {compared} of {total} cases compared the tangent (at least {MIN_COMPARED_SHARE} needed): {}",
        tally()
    );
}

#[test]
fn properties_handle_errors() {
    // the strategy's parameter sets are all valid except for f0 ≥ f_u, which validation rejects
    let p = parameter_set(1, 0.7, false);
    assert_eq!(p.validate().unwrap_err().name, "porosity");
}
