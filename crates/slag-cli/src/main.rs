//! The `slag` command-line tool.

fn main() {}
