//! Criterion benchmarks of the apprenticeship and instruction learners (being written).
fn main() {}
