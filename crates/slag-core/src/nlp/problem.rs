//! The nonlinear program that the SQP solver minimises.

use crate::error::Result;
use crate::nlp::SparseMatrix;

/// A smooth nonlinear program
///
/// ```text
/// minimise    f(y)
/// subject to  c(y) = 0          (num_equalities rows)
///             g(y) ≤ 0          (num_inequalities rows)
///             lower ≤ y ≤ upper (variable bounds; ±∞ allowed)
/// ```
///
/// Derivatives are the implementer's: the gradient of `f` and the sparse
/// Jacobians of `c` and `g`. The Hessian is optional: return `Some` from
/// [`NonlinearProgram::objective_hessian`] to give the solver a convex
/// quadratic model of the objective (exact for quadratic terms,
/// Gauss–Newton otherwise); return `None` and the solver builds a
/// quasi-Newton (damped BFGS) model of the Lagrangian instead, which suits
/// small dense problems.
///
/// Every method returns a [`Result`]: a model that cannot evaluate at `y`
/// says so rather than returning NaN.
///
/// # Example
///
/// HS6 of Hock and Schittkowski: minimise `(1 − y₀)²` subject to
/// `10 (y₁ − y₀²) = 0`; the optimum is `y = (1, 1)` with `f = 0`.
///
/// ```
/// use slag_core::nlp::{NonlinearProgram, SparseMatrix, Sqp, SqpSettings, SqpStatus};
///
/// struct Hs6;
/// impl NonlinearProgram for Hs6 {
///     fn num_variables(&self) -> usize { 2 }
///     fn num_equalities(&self) -> usize { 1 }
///     fn objective(&self, y: &[f64]) -> slag_core::Result<f64> { Ok((1.0 - y[0]).powi(2)) }
///     fn gradient(&self, y: &[f64], g: &mut [f64]) -> slag_core::Result<()> {
///         g[0] = -2.0 * (1.0 - y[0]);
///         g[1] = 0.0;
///         Ok(())
///     }
///     fn equalities(&self, y: &[f64], c: &mut [f64]) -> slag_core::Result<()> {
///         c[0] = 10.0 * (y[1] - y[0] * y[0]);
///         Ok(())
///     }
///     fn equality_jacobian(&self, y: &[f64]) -> slag_core::Result<SparseMatrix> {
///         let mut j = SparseMatrix::new(1, 2);
///         j.push(0, 0, -20.0 * y[0])?;
///         j.push(0, 1, 10.0)?;
///         Ok(j)
///     }
/// }
///
/// let solution = Sqp::new(SqpSettings::default()).unwrap().solve(&Hs6, &[-1.2, 1.0]).unwrap();
/// assert_eq!(solution.status, SqpStatus::Converged);
/// assert!((solution.y[0] - 1.0).abs() < 1e-6 && (solution.y[1] - 1.0).abs() < 1e-6);
/// ```
pub trait NonlinearProgram {
    /// Number of decision variables.
    fn num_variables(&self) -> usize;

    /// Number of equality constraints `c(y) = 0`.
    fn num_equalities(&self) -> usize {
        0
    }

    /// Number of inequality constraints `g(y) ≤ 0`.
    fn num_inequalities(&self) -> usize {
        0
    }

    /// Lower and upper bounds on the variables (length `num_variables` each;
    /// `f64::NEG_INFINITY` / `f64::INFINITY` for none). Default: unbounded.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.num_variables();
        (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n])
    }

    /// The objective `f(y)`.
    fn objective(&self, y: &[f64]) -> Result<f64>;

    /// Writes `∇f(y)` into `grad` (length `num_variables`).
    fn gradient(&self, y: &[f64], grad: &mut [f64]) -> Result<()>;

    /// Writes `c(y)` into `out` (length `num_equalities`).
    fn equalities(&self, _y: &[f64], _out: &mut [f64]) -> Result<()> {
        Ok(())
    }

    /// Writes `g(y)` into `out` (length `num_inequalities`).
    fn inequalities(&self, _y: &[f64], _out: &mut [f64]) -> Result<()> {
        Ok(())
    }

    /// The Jacobian `∂c/∂y` (`num_equalities × num_variables`).
    fn equality_jacobian(&self, _y: &[f64]) -> Result<SparseMatrix> {
        Ok(SparseMatrix::new(
            self.num_equalities(),
            self.num_variables(),
        ))
    }

    /// The Jacobian `∂g/∂y` (`num_inequalities × num_variables`).
    fn inequality_jacobian(&self, _y: &[f64]) -> Result<SparseMatrix> {
        Ok(SparseMatrix::new(
            self.num_inequalities(),
            self.num_variables(),
        ))
    }

    /// A symmetric positive semi-definite model of `∇²f(y)`, or `None` to let
    /// the solver use a quasi-Newton model of the Lagrangian. Entries may be
    /// given for both triangles or only the upper one; the solver uses the
    /// upper triangle (`row ≤ col`) and ignores the rest. Default: `None`.
    fn objective_hessian(&self, _y: &[f64]) -> Result<Option<SparseMatrix>> {
        Ok(None)
    }
}
