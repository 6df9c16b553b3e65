//! Criterion benchmarks of the decohesion kernels (theory D.4): one `crack_update` while the
//! crack decoheres (options F and A, with and without the consistent tangent) and one on the
//! elastic branch (jump frozen, unloading).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Duration;
use voidlab_kernels::decohesion::{crack_update, CohesiveLaw, Crack, CrackRegime, JumpDirection};
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::tensor::{self, Mandel};

fn setup(direction: JumpDirection) -> (IsotropicElasticity, Crack, Mandel) {
    let el = IsotropicElasticity::new(207e9, 0.3).unwrap();
    let law = CohesiveLaw {
        normal_strength: 5e8,
        shear_strength: 4e8,
        softening_slope: 1e4,
        mixity: 1.2,
    };
    let mut crack = Crack::new(&Vector3::x(), &Vector3::x(), direction, law).unwrap();
    crack.separation = 2e-5;
    crack.jump = Vector3::new(2e-5, 0.0, 0.0);
    // A stress on the surface g = 0.8 (τ_n = 0.8 τ_n0).
    let stress = tensor::from_components([4e8, 1.7e8, 1.7e8, 0.0, 0.0, 0.0]);
    (el, crack, stress)
}

fn benches(c: &mut Criterion) {
    let load = tensor::from_components([1e-5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut group = c.benchmark_group("decohesion");
    group
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(30);
    for (name, direction) in [
        ("fixed_mode", JumpDirection::FixedMode),
        ("associated", JumpDirection::Associated),
    ] {
        let (el, crack, stress) = setup(direction);
        let u = crack_update(&el, &crack, &stress, &load, 0.002, false).unwrap();
        assert_eq!(u.regime, CrackRegime::Decohering);
        group.bench_function(format!("crack_update_decohering_{name}"), |b| {
            b.iter(|| {
                crack_update(
                    black_box(&el),
                    black_box(&crack),
                    black_box(&stress),
                    black_box(&load),
                    0.002,
                    false,
                )
            })
        });
        group.bench_function(format!("crack_update_decohering_{name}_tangent"), |b| {
            b.iter(|| {
                crack_update(
                    black_box(&el),
                    black_box(&crack),
                    black_box(&stress),
                    black_box(&load),
                    0.002,
                    true,
                )
            })
        });
    }
    let (el, crack, stress) = setup(JumpDirection::FixedMode);
    let unload = -load;
    let u = crack_update(&el, &crack, &stress, &unload, 0.002, false).unwrap();
    assert_eq!(u.regime, CrackRegime::Elastic);
    group.bench_function("crack_update_elastic_branch", |b| {
        b.iter(|| {
            crack_update(
                black_box(&el),
                black_box(&crack),
                black_box(&stress),
                black_box(&unload),
                0.002,
                false,
            )
        })
    });
    group.finish();
}

criterion_group!(decohesion, benches);
criterion_main!(decohesion);
