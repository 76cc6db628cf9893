//! The `taut` command line.
fn main() {}
