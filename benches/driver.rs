//! Criterion benchmarks: driver. (placeholder)
fn main() {}
