//! Criterion benchmarks: mpm. (placeholder)
fn main() {}
