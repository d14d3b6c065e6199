//! helplab: the command line.
fn main() {}
