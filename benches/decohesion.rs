//! Criterion benchmarks: decohesion. (placeholder)
fn main() {}
