//! Criterion benchmarks: gtn. (placeholder)
fn main() {}
