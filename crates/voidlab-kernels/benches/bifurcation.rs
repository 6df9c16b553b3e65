//! Criterion benchmarks of the localization analysis (theory C.6; docs/benchmarks.md "Localization search"): the global
//! `search`, the exact in-plane `search_plane`, and the 1° latitude–longitude `grid_search`
//! baseline (32,400 determinants), on a rotated generic J2 state at its critical hardening
//! and on a non-symmetric Rudnicki–Rice tangent.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Rotation3;
use std::hint::black_box;
use std::time::Duration;
use voidlab_kernels::bifurcation::closed_form::{
    j2_critical_hardening, j2_tangent, rudnicki_rice_tangent,
};
use voidlab_kernels::bifurcation::{det_ratio, grid_search, search, search_plane};
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::tensor::{from_components, rotate};

fn benches(c: &mut Criterion) {
    let el = IsotropicElasticity::new(2.07e11, 0.3).unwrap();
    let r = Rotation3::from_euler_angles(0.41, -0.27, 0.93);
    let stress = rotate(
        &from_components([1.0, 0.3, -0.2, 0.0, 0.0, 0.0]),
        r.matrix(),
    );
    let j2 = j2_tangent(&el, &stress, j2_critical_hardening(&el, &stress).unwrap()).unwrap();
    let rr_stress = rotate(
        &from_components([1.0, 0.0, -1.0, 0.0, 0.0, 0.0]),
        r.matrix(),
    );
    let rr = rudnicki_rice_tangent(&el, &rr_stress, 0.6, 0.2, -0.01 * el.shear()).unwrap();

    let mut group = c.benchmark_group("bifurcation");
    group
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(20);
    for (name, d) in [("j2", j2), ("rudnicki_rice", rr)] {
        group.bench_function(format!("search/{name}"), |b| {
            b.iter(|| search(black_box(&d), &el))
        });
        group.bench_function(format!("search_plane/{name}"), |b| {
            b.iter(|| search_plane(black_box(&d), &el))
        });
        group.bench_function(format!("grid_search_1deg/{name}"), |b| {
            b.iter(|| grid_search(black_box(&d), &el, 1.0))
        });
    }
    let n = nalgebra::Vector3::new(0.3, -0.5, 0.8).normalize();
    group.bench_function("det_ratio", |b| {
        b.iter(|| det_ratio(black_box(&j2), &el, black_box(&n)))
    });
    group.finish();
}

criterion_group!(bifurcation, benches);
criterion_main!(bifurcation);
