//! Criterion benchmarks of the GTN kernel (goals: ≤ 30 ns elastic, ≤ 300 ns plastic
//! with the consistent tangent; effects absent vs present).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::gtn::*;
use voidlab_kernels::material::{Behaviour, Tangents};
use voidlab_kernels::tensor::{self, Mandel, Mandel4};

fn steel() -> GtnParameters {
    GtnParameters::tvergaard(
        IsotropicElasticity::new(2.07e11, 0.3).unwrap(),
        2.07e8,
        0.01,
    )
}

/// The same material with coalescence and nucleation tables present; along the benchmarked
/// path f stays below f_c and ε_M far below ε_N, so both models compute the same answer and
/// only the cost of carrying the effects differs.
fn steel_with_effects() -> GtnParameters {
    let mut p = steel();
    p.coalescence = Some(Coalescence {
        critical_porosity: 0.15,
        failure_porosity: 0.25,
    });
    p.nucleation = Some(Nucleation {
        volume_fraction: 0.04,
        mean_strain: 0.3,
        deviation: 0.1,
    });
    p
}

/// A plastic state on the uniaxial-strain path (the flyer-plate state) and the next increment.
fn plastic_state<B: Behaviour<State = GtnState>>(b: &B) -> (GtnState, Mandel) {
    let de = tensor::from_components([2e-4, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut s = b.initial_state();
    for _ in 0..10 {
        s = b.update(&s, &de, Tangents::NONE).unwrap().state;
    }
    (s, de)
}

fn bench_gtn(c: &mut Criterion) {
    let mut g = c.benchmark_group("gtn");
    g.measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(30);

    let plain = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(steel()).unwrap();
    let small = tensor::from_components([1e-5, -2e-6, 0.0, 1e-6, 0.0, 0.0]);
    let virgin = plain.initial_state();
    // the interface floor: the linear elastic behaviour behind the same `Behaviour` trait
    let elastic = voidlab_kernels::elastic::Elastic::new(*plain.elasticity());
    let zero = Mandel::zeros();
    // Caller-owned tangent storage, as a driver holds it. Each routine keeps its result in
    // its own frame (a driver's state slot) and black-boxes a reference: returning it would
    // also time criterion's copy of the value.
    let (mut d, mut d_ep) = (Mandel4::zeros(), Mandel4::zeros());
    g.bench_function("reference: Elastic behaviour update, no tangent", |bch| {
        bch.iter(|| {
            let u = elastic
                .update(black_box(&zero), black_box(&small), Tangents::NONE)
                .unwrap();
            black_box(&u);
        })
    });
    g.bench_function("elastic update, no tangent", |bch| {
        bch.iter(|| {
            let u = plain
                .update(black_box(&virgin), black_box(&small), Tangents::NONE)
                .unwrap();
            black_box(&u);
        })
    });
    g.bench_function("elastic update, consistent tangent", |bch| {
        bch.iter(|| {
            let u = plain
                .update(
                    black_box(&virgin),
                    black_box(&small),
                    Tangents::consistent(black_box(&mut d)),
                )
                .unwrap();
            black_box(&u);
        })
    });

    let (s, de) = plastic_state(&plain);
    g.bench_function("plastic update, no tangent", |bch| {
        bch.iter(|| {
            let u = plain
                .update(black_box(&s), black_box(&de), Tangents::NONE)
                .unwrap();
            black_box(&u);
        })
    });
    g.bench_function("plastic update, consistent tangent", |bch| {
        bch.iter(|| {
            let u = plain
                .update(
                    black_box(&s),
                    black_box(&de),
                    Tangents::consistent(black_box(&mut d)),
                )
                .unwrap();
            black_box(&u);
        })
    });
    g.bench_function("plastic update, both tangents", |bch| {
        bch.iter(|| {
            let u = plain
                .update(
                    black_box(&s),
                    black_box(&de),
                    Tangents::both(black_box(&mut d), black_box(&mut d_ep)),
                )
                .unwrap();
            black_box(&u);
        })
    });

    let effects =
        Gtn::<NoHardening, TvergaardNeedleman, ChuNeedleman>::new(steel_with_effects()).unwrap();
    let (se, dee) = plastic_state(&effects);
    g.bench_function(
        "plastic update, consistent tangent, coalescence+nucleation present",
        |bch| {
            bch.iter(|| {
                let u = effects
                    .update(
                        black_box(&se),
                        black_box(&dee),
                        Tangents::consistent(black_box(&mut d)),
                    )
                    .unwrap();
                black_box(&u);
            })
        },
    );

    // a shock-level trial: 100 GPa mean stress in one uniaxial-strain step
    let shock = tensor::from_components([
        1.0e11 / plain.elasticity().p_wave(),
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ]);
    g.bench_function("shock step (100 GPa trial), no tangent", |bch| {
        bch.iter(|| {
            let u = plain
                .update(black_box(&virgin), black_box(&shock), Tangents::NONE)
                .unwrap();
            black_box(&u);
        })
    });
    g.finish();
}

criterion_group!(benches, bench_gtn);
criterion_main!(benches);
