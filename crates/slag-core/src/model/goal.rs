//! The goal: a residual `g(x)` that is zero where the task is achieved.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::model::finite_difference_jacobian;

/// The task goal as a residual `g(x) ∈ R^d` over the whole state, zero at
/// the goal (the paper's `x = x_g`, expressed relative to the robot so it
/// works when the goal is a place in the uncertain world).
///
/// Planning constrains `g(x¹_T) = 0` for the hypothesis; termination asks
/// that the belief put at least `ω` of its mass where `‖g(x)‖ ≤ r`
/// (the paper's `Θ(b, r, x_g)`), with the known part of `x` at the robot's
/// current configuration.
///
/// # Example
///
/// ```
/// use nalgebra::{DVector, dvector};
/// use slag_core::model::Goal;
///
/// /// Sensor (x[0]) over the edge (x[1]).
/// struct OverEdge;
/// impl Goal for OverEdge {
///     fn dim(&self) -> usize { 1 }
///     fn residual(&self, x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
///         Ok(dvector![x[0] - x[1]])
///     }
/// }
/// assert_eq!(OverEdge.residual(&dvector![0.1, 0.1]).unwrap()[0], 0.0);
/// ```
pub trait Goal {
    /// The residual dimension `d`.
    fn dim(&self) -> usize;

    /// `g(x)`: zero at the goal.
    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>>;

    /// `‖g(x)‖²`, which `Θ` evaluates once per histogram cell or particle.
    /// Default: from [`Goal::residual`], an error if it is not finite;
    /// implement it without the residual's allocation where `Θ`'s cost
    /// matters (a fine grid), giving the same value.
    fn residual_norm_squared(&self, x: &DVector<f64>) -> Result<f64> {
        let g = self.residual(x)?;
        if g.iter().all(|v| v.is_finite()) {
            Ok(g.norm_squared())
        } else {
            Err(Error::non_finite("goal residual g(x)"))
        }
    }

    /// `∂g/∂x` (`d × n`). Default: central finite differences.
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        finite_difference_jacobian("goal Jacobian", x, |xp| self.residual(xp))
    }
}

/// A reference to a goal is the same goal (see the `Dynamics` impl for
/// references); every method forwards, overrides included.
impl<T: Goal + ?Sized> Goal for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        (**self).residual(x)
    }
    fn residual_norm_squared(&self, x: &DVector<f64>) -> Result<f64> {
        (**self).residual_norm_squared(x)
    }
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        (**self).jacobian(x)
    }
}
