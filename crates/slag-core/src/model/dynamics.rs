//! Deterministic process dynamics `x' = f(x, u)` and action bounds.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_len};
use crate::model::{StateLayout, finite_difference_jacobian};

/// Box bounds on an action, `lower ≤ u ≤ upper` componentwise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionBounds {
    /// Lower bound per action component (may be `-∞`).
    pub lower: Vec<f64>,
    /// Upper bound per action component (may be `+∞`).
    pub upper: Vec<f64>,
}

impl ActionBounds {
    /// No bounds on an `m`-dimensional action.
    pub fn unbounded(m: usize) -> Self {
        Self {
            lower: vec![f64::NEG_INFINITY; m],
            upper: vec![f64::INFINITY; m],
        }
    }

    /// `|u_j| ≤ limit` for every component of an `m`-dimensional action.
    pub fn symmetric(m: usize, limit: f64) -> Self {
        Self {
            lower: vec![-limit; m],
            upper: vec![limit; m],
        }
    }

    /// Checks lengths against `m` and that `lower ≤ upper` with no NaN.
    pub fn validate(&self, m: usize) -> Result<()> {
        check_len("action lower bounds", m, self.lower.len())?;
        check_len("action upper bounds", m, self.upper.len())?;
        for (j, (lo, hi)) in self.lower.iter().zip(&self.upper).enumerate() {
            if lo.is_nan() || hi.is_nan() {
                return Err(Error::invalid(
                    format!("action bounds[{j}]"),
                    format!("need numbers (±∞ for no bound), got NaN in [{lo}, {hi}]"),
                ));
            }
            if lo > hi {
                return Err(Error::invalid(
                    format!("action bounds[{j}]"),
                    format!("need lower ≤ upper, got [{lo}, {hi}]"),
                ));
            }
        }
        Ok(())
    }

    /// `u` clipped into the bounds. Bounds that [`ActionBounds::validate`]
    /// would refuse for their values do not panic: `lower > upper` gives
    /// `upper`, a NaN bound is ignored. Errors (a
    /// [`Error::DimensionMismatch`]) if `lower` and `upper` differ in
    /// length, or `u` has not one component per bound.
    pub fn clip(&self, u: &DVector<f64>) -> Result<DVector<f64>> {
        check_len(
            "action upper bounds (one per lower bound)",
            self.lower.len(),
            self.upper.len(),
        )?;
        check_len(
            "action (one component per action bound)",
            self.lower.len(),
            u.len(),
        )?;
        Ok(DVector::from_iterator(
            u.len(),
            u.iter()
                .zip(self.lower.iter().zip(&self.upper))
                .map(|(v, (lo, hi))| v.max(*lo).min(*hi)),
        ))
    }
}

/// Deterministic process dynamics `x_{t+1} = f(x_t, u_t)` over a whole
/// state laid out as [`StateLayout`] says (known part first).
///
/// Only [`Dynamics::step`] is required; the Jacobians default to central
/// finite differences, so override [`Dynamics::jacobians`] when an analytic
/// form is cheap.
///
/// # Example
///
/// A sensor that moves by its action over a static world coordinate:
///
/// ```
/// use nalgebra::{DVector, dvector};
/// use slag_core::model::{ActionBounds, Dynamics, StateLayout};
///
/// struct Slide;
/// impl Dynamics for Slide {
///     fn layout(&self) -> StateLayout { StateLayout::new(1, 1) }
///     fn action_dim(&self) -> usize { 1 }
///     fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
///         Ok(dvector![x[0] + u[0], x[1]])
///     }
///     fn action_bounds(&self) -> ActionBounds { ActionBounds::symmetric(1, 0.05) }
/// }
///
/// let (a, b) = Slide.jacobians(&dvector![0.0, 0.1], &dvector![0.02]).unwrap();
/// assert!((a[(0, 0)] - 1.0).abs() < 1e-9 && (b[(0, 0)] - 1.0).abs() < 1e-9);
/// ```
pub trait Dynamics {
    /// How the state splits into known and uncertain parts.
    fn layout(&self) -> StateLayout;

    /// The action dimension `m`.
    fn action_dim(&self) -> usize;

    /// `f(x, u)`.
    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>>;

    /// `(∂f/∂x, ∂f/∂u)` at `(x, u)`. Default: central finite differences.
    fn jacobians(
        &self,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let a =
            finite_difference_jacobian("dynamics Jacobian ∂f/∂x", x, |xp| self.step(xp, u))?;
        let b =
            finite_difference_jacobian("dynamics Jacobian ∂f/∂u", u, |up| self.step(x, up))?;
        Ok((a, b))
    }

    /// Bounds on the action. Default: unbounded.
    fn action_bounds(&self) -> ActionBounds {
        ActionBounds::unbounded(self.action_dim())
    }
}

/// Evaluates `f(x, u)` with dimension and finiteness checks, so a bad user
/// model is reported where it happens.
pub(crate) fn checked_step<D: Dynamics + ?Sized>(
    dynamics: &D,
    x: &DVector<f64>,
    u: &DVector<f64>,
) -> Result<DVector<f64>> {
    let n = dynamics.layout().dim();
    let next = dynamics.step(x, u)?;
    check_len("dynamics output f(x, u)", n, next.len())?;
    crate::error::check_finite_at("dynamics output f(x, u)", next.as_slice(), || {
        use crate::error::show_vector;
        format!(
            "x = {}, u = {}",
            show_vector(x.as_slice()),
            show_vector(u.as_slice())
        )
    })?;
    Ok(next)
}

/// Evaluates the dynamics Jacobians with shape and finiteness checks.
pub(crate) fn checked_jacobians<D: Dynamics + ?Sized>(
    dynamics: &D,
    x: &DVector<f64>,
    u: &DVector<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = dynamics.layout().dim();
    let m = dynamics.action_dim();
    let (a, b) = dynamics.jacobians(x, u)?;
    if a.shape() != (n, n) {
        return Err(Error::dimension(
            "dynamics Jacobian ∂f/∂x (n × n entries)",
            n * n,
            a.len(),
        ));
    }
    if b.shape() != (n, m) {
        return Err(Error::dimension(
            "dynamics Jacobian ∂f/∂u (n × m entries)",
            n * m,
            b.len(),
        ));
    }
    let at = || {
        use crate::error::show_vector;
        format!(
            "x = {}, u = {}",
            show_vector(x.as_slice()),
            show_vector(u.as_slice())
        )
    };
    crate::error::check_finite_where("dynamics Jacobian ∂f/∂x", a.as_slice(), at)?;
    crate::error::check_finite_where("dynamics Jacobian ∂f/∂u", b.as_slice(), at)?;
    Ok((a, b))
}

/// A reference to dynamics is the same dynamics (so that a model built
/// once can be lent to several users, e.g. `GaussianTracking::new(&m, &m,
/// ..)` and `Controller::new(&m, ..)`); every method forwards, overrides
/// included.
impl<T: Dynamics + ?Sized> Dynamics for &T {
    fn layout(&self) -> StateLayout {
        (**self).layout()
    }
    fn action_dim(&self) -> usize {
        (**self).action_dim()
    }
    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
        (**self).step(x, u)
    }
    fn jacobians(
        &self,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        (**self).jacobians(x, u)
    }
    fn action_bounds(&self) -> ActionBounds {
        (**self).action_bounds()
    }
}
