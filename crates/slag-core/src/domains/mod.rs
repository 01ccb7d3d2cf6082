//! Example domains, small enough to read in one sitting, used in the docs,
//! the tests and the benchmarks.

pub mod step_edge;
