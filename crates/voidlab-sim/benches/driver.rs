//! Criterion benchmarks of the point driver: an absent effect costs nothing.
//!
//! - `baseline`: a hand-written loop that calls only the GTN kernel and the mixed-control solve;
//! - `run_path/no_bifurcation`: the driver with the zero-sized `NoProbe` (ledger, records);
//! - `run_path/bifurcation`: the same run with the localization analysis at every step.
//!
//! The whole `voidlab run` pipeline is benchmarked in the application crate
//! (`crates/voidlab/benches/pipeline.rs`).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::{Coalescence, GtnParameters, PorosityUpdate};
use voidlab_kernels::material::{Behaviour, BehaviourVisitor, TangentRequest};
use voidlab_kernels::tensor::Mandel;
use voidlab_sim::driver::{
    run_path, solve_step, Control, LoadingPath, LocalizationProbe, LocalizationSample, NoProbe,
    SolverSettings, StepStart,
};

const STEPS: usize = 1000;

fn parameters() -> GtnParameters {
    let mut p = GtnParameters::gurson(IsotropicElasticity::new(200e9, 0.3).unwrap(), 200e6, 1e-3);
    p.q1 = 2.0;
    p.q3 = 4.0;
    p.coalescence = Some(Coalescence {
        critical_porosity: 0.01,
        failure_porosity: 0.10,
    });
    p.porosity_update = PorosityUpdate::BackwardEuler;
    p
}

fn path(steps: usize) -> LoadingPath {
    let free = || Control::Stress(vec![0.0, 0.0]);
    LoadingPath {
        times: vec![0.0, 1.0],
        steps: vec![steps],
        controls: [
            Control::Strain(vec![0.0, 0.5]),
            Control::Ratio { of: 0, factor: 0.4 },
            Control::Ratio { of: 0, factor: 0.4 },
            free(),
            free(),
            free(),
        ],
    }
}

struct Bench<'a>(&'a mut Criterion);

impl BehaviourVisitor for Bench<'_> {
    type Output = ();
    fn visit<B: Behaviour + Clone + 'static>(self, b: B) {
        let c = self.0;
        let p = path(STEPS);
        let settings = SolverSettings::default();
        let mut g = c.benchmark_group("point_driver_mfront_t1_1000_steps");
        g.measurement_time(Duration::from_secs(3))
            .warm_up_time(Duration::from_secs(1))
            .sample_size(20);
        g.bench_function("baseline_kernel_and_mixed_solve", |bench| {
            bench.iter(|| {
                let mut state = b.initial_state();
                let mut strain = Mandel::zeros();
                let mut rate = Mandel::zeros();
                for t in p.step_times() {
                    let guess = strain + rate * (1.0 / STEPS as f64);
                    let start = StepStart {
                        state: &state,
                        strain: &strain,
                        time: t - 1.0 / STEPS as f64,
                    };
                    let s = solve_step(
                        &b,
                        &start,
                        &guess,
                        &p.targets(t),
                        1.0 / STEPS as f64,
                        &settings,
                        TangentRequest::NONE,
                    )
                    .unwrap();
                    rate = (s.strain - strain) * STEPS as f64;
                    strain = s.strain;
                    state = s.update.state;
                }
                black_box(b.stress(&state))
            })
        });
        g.bench_function("run_path_no_bifurcation", |bench| {
            bench.iter(|| {
                black_box(
                    run_path(&b, &p, &settings, &NoProbe, ())
                        .into_result()
                        .unwrap()
                        .records,
                )
            })
        });
        let virgin = LocalizationSample::of(b.elasticity().stiffness(), b.elasticity());
        g.bench_function("run_path_with_bifurcation", |bench| {
            bench.iter(|| {
                black_box(
                    run_path(&b, &p, &settings, &LocalizationProbe::<false>, virgin)
                        .into_result()
                        .unwrap()
                        .records,
                )
            })
        });
        g.finish();
    }
}

fn bench_driver(c: &mut Criterion) {
    voidlab_kernels::gtn::dispatch(parameters(), Bench(c)).unwrap();
}

criterion_group!(benches, bench_driver);
criterion_main!(benches);
