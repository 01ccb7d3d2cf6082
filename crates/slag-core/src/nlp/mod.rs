//! Nonlinear programming: the problem trait and the SQP solver.
//!
//! [`NonlinearProgram`] states a smooth constrained problem with sparse
//! derivatives; [`Sqp`] solves it by sequential quadratic programming with an
//! ℓ1 penalty and a trust region, each QP subproblem solved by Clarabel.

mod bfgs;
mod eval;
mod hessian;
mod iteration;
mod problem;
mod qp;
mod run;
mod settings;
mod solution;
mod sparse;
mod sqp;
mod step_box;

pub use problem::NonlinearProgram;
pub use settings::{HessianApproximation, SqpSettings};
pub use solution::{IterationStats, SqpSolution, SqpStatus};
pub use sparse::SparseMatrix;
pub use sqp::Sqp;
