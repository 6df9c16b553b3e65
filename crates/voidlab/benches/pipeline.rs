//! Criterion benchmark of the whole `voidlab run` pipeline: the bundled MFront case at 10,000
//! steps, history.csv and summary.json included (plots off, an opt-in effect).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

fn bench_pipeline(c: &mut Criterion) {
    // The bundled case at 10,000 steps, plots off (plotting is an opt-in effect).
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cases/point/mfront_gtn_triaxiality1.toml"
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

criterion_group!(benches, bench_pipeline);
criterion_main!(benches);
