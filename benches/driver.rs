//! Criterion benchmarks of the point driver (issue 7 §3: an absent effect costs nothing).
//!
//! - `baseline`: a hand-written loop that calls only the GTN kernel and the mixed-control solve;
//! - `run_path/no_bifurcation`: the driver with the zero-sized `NoProbe` (ledger, records);
//! - `run_path/bifurcation`: the same run with the localization analysis at every step;
//! - `mfront_triaxiality1_10000_steps`: the whole `voidlab run` pipeline of the MFront case at
//!   10,000 steps, history.csv and summary.json included (plots off).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use voidlab::driver::{
    run_path, solve_step, Control, LoadingPath, LocalizationProbe, LocalizationSample, NoProbe,
    SolverSettings,
};
use voidlab::elasticity::IsotropicElasticity;
use voidlab::gtn::{Coalescence, GtnParameters, PorosityUpdate};
use voidlab::material::{Behaviour, BehaviourVisitor, TangentRequest};
use voidlab::tensor::Mandel;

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
                    let s = solve_step(
                        &b,
                        &state,
                        &strain,
                        &guess,
                        &p.targets(t),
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
    voidlab::gtn::dispatch(parameters(), Bench(c)).unwrap();
}

fn bench_pipeline(c: &mut Criterion) {
    // The bundled case at 10,000 steps, plots off (plotting is an opt-in effect).
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/cases/point/mfront_gtn_triaxiality1.toml"
    ))
    .unwrap()
    .replace("steps = [500]", "steps = [10000]")
    .replacen("[[check]]", "[output]\nplots = false\n\n[[check]]", 1);
    let dir = std::env::temp_dir().join(format!("voidlab-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("mfront_t1_10000.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.join("out");
    let mut g = c.benchmark_group("pipeline");
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(10);
    g.bench_function("mfront_triaxiality1_10000_steps_with_output", |bench| {
        bench.iter(|| {
            black_box(
                voidlab::app::run_case(&case, Some(&out), &Default::default())
                    .unwrap()
                    .pass(),
            )
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench_driver, bench_pipeline);
criterion_main!(benches);
