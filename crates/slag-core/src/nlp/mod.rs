//! Nonlinear programming: the problem trait and the SQP solver.
//!
//! [`NonlinearProgram`] states a smooth constrained problem with sparse
//! derivatives; [`Sqp`] solves it by sequential quadratic programming with an
//! ℓ1 penalty and a trust region, each QP subproblem solved by Clarabel.

mod problem;
mod sparse;

pub use problem::NonlinearProgram;
pub use sparse::SparseMatrix;
