//! Criterion benchmarks of the flyer-plate MPM: the finest level of the paper's mesh study
//! (h = 62.5 µm, 720 particles, 0–5 µs), elastic, Gurson and Gurson + decohesion, all at
//! 150 m/s (the Gurson case's velocity; the bundled decohesion case now runs 500 m/s with
//! nucleation, docs/notes/mpm.md). Throughput is reported in particle-steps per second
//! (`docs/benchmarks.md`).

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Vector3;
use voidlab_kernels::decohesion::{
    BifurcationOnset, Decohering, DecohesionParameters, JumpDirection,
};
use voidlab_kernels::elastic::Elastic;
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::{Gtn, GtnParameters, NoCoalescence, NoHardening, NoNucleation};
use voidlab_kernels::material::Behaviour;
use voidlab_sim::mpm::{run_level, Scene};

fn scene(v: f64) -> Scene {
    Scene {
        viscosity_linear: 0.2,
        ..Scene::flyer_plate(0.005, 0.01, v, 5e-6, 3, vec![6.25e-5], 0.5)
    }
}

fn bench_level<B: Behaviour>(c: &mut Criterion, name: &str, behaviour: &B, v: f64) {
    let s = scene(v);
    let probe = run_level(&s, 7850.0, behaviour, v, 6.25e-5, &mut |_| {
        std::ops::ControlFlow::Continue(())
    })
    .expect("bench run");
    let mut g = c.benchmark_group("mpm");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .throughput(Throughput::Elements((probe.particles * probe.steps) as u64));
    g.bench_function(name, |b| {
        b.iter(|| {
            run_level(&s, 7850.0, behaviour, v, 6.25e-5, &mut |_| {
                std::ops::ControlFlow::Continue(())
            })
            .expect("bench run")
        })
    });
    g.finish();
}

fn mpm(c: &mut Criterion) {
    let el = IsotropicElasticity::new(207e9, 0.3).expect("steel");
    bench_level(c, "finest_level_elastic", &Elastic::new(el), 100.0);
    let gurson = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(GtnParameters::gurson(
        el, 207e6, 0.01,
    ))
    .expect("gurson");
    bench_level(c, "finest_level_gurson", &gurson, 150.0);
    let decohering = Decohering::new(
        gurson,
        DecohesionParameters {
            normal_strength: 650e6,
            shear_strength: 650e6,
            opening_energy: 1e4,
            shear_energy: 1e4,
            effective_length: 6.25e-5 / 3.0,
            jump_direction: JumpDirection::FixedMode,
        },
        BifurcationOnset {
            use_consistent_tangent: false,
            fixed_normal: Some(Vector3::x()),
        },
    )
    .expect("decohesion");
    bench_level(c, "finest_level_gurson_decohesion", &decohering, 150.0);
}

criterion_group!(benches, mpm);
criterion_main!(benches);
