//! Criterion benchmarks: bifurcation. (placeholder)
fn main() {}
