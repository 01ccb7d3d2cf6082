//! The planning observation model `z = h(x) + v`, `v ~ N(0, Q)`.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result, check_finite, check_len};
use crate::model::{finite_difference_jacobian, finite_difference_jacobian_derivatives};

/// An observation model `z = h(x) + v` with Gaussian noise `v ~ N(0, Q)`,
/// over the whole state (known part first).
///
/// Only [`Observation::observe`] and [`Observation::noise_covariance`] are
/// required; the Jacobian `H(x) = ∂h/∂x` defaults to central finite
/// differences.
///
/// # Example
///
/// ```
/// use nalgebra::{DMatrix, DVector, dvector};
/// use slag_core::model::Observation;
///
/// /// Range to a wall at the uncertain position x[1] from a sensor at x[0].
/// struct Range;
/// impl Observation for Range {
///     fn observation_dim(&self) -> usize { 1 }
///     fn observe(&self, x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
///         Ok(dvector![x[1] - x[0]])
///     }
///     fn noise_covariance(&self) -> DMatrix<f64> { DMatrix::from_element(1, 1, 1e-4) }
/// }
///
/// let h = Range.jacobian(&dvector![0.0, 1.0]).unwrap();
/// assert!((h[(0, 0)] + 1.0).abs() < 1e-9 && (h[(0, 1)] - 1.0).abs() < 1e-9);
/// ```
pub trait Observation {
    /// The observation dimension `p`.
    fn observation_dim(&self) -> usize;

    /// The noise-free observation `h(x)`.
    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>>;

    /// `H(x) = ∂h/∂x` (`p × n`). Default: central finite differences.
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        finite_difference_jacobian("observation Jacobian H(x)", x, |xp| self.observe(xp))
    }

    /// The derivatives `∂H/∂x_j` for `j = 0..n` (each `p × n`), used for the
    /// exact gradient of the cost's `Γ` term. Default: central differences of
    /// [`Observation::jacobian`] with a step of `ε^¼ · max(1, |x_j|)`, which
    /// suits a Jacobian that is itself a finite difference.
    fn jacobian_derivatives(&self, x: &DVector<f64>) -> Result<Vec<DMatrix<f64>>> {
        finite_difference_jacobian_derivatives(x, |xp| self.jacobian(xp))
    }

    /// The noise covariance `Q` (`p × p`, symmetric positive definite).
    fn noise_covariance(&self) -> DMatrix<f64>;
}

/// Checks that `q` is a finite, symmetric, positive-definite `p × p` matrix.
pub fn validate_covariance(what: &str, q: &DMatrix<f64>, p: usize) -> Result<()> {
    if q.shape() != (p, p) {
        return Err(Error::dimension(
            format!("{what} (p × p entries)"),
            p * p,
            q.len(),
        ));
    }
    check_finite(what, q.as_slice())?;
    let scale = q.amax().max(f64::MIN_POSITIVE);
    if (q - q.transpose()).amax() > 1e-12 * scale {
        return Err(Error::NotPositiveDefinite {
            what: format!("{what} (not symmetric)"),
        });
    }
    if q.clone().cholesky().is_none() {
        return Err(Error::NotPositiveDefinite { what: what.into() });
    }
    Ok(())
}

/// Evaluates `h(x)` with length and finiteness checks.
pub(crate) fn checked_observe<O: Observation + ?Sized>(
    obs: &O,
    x: &DVector<f64>,
) -> Result<DVector<f64>> {
    let z = obs.observe(x)?;
    check_len("observation output h(x)", obs.observation_dim(), z.len())?;
    crate::error::check_finite_at("observation output h(x)", z.as_slice(), || {
        format!("x = {}", crate::error::show_vector(x.as_slice()))
    })?;
    Ok(z)
}

/// Evaluates `H(x)` with shape and finiteness checks.
pub(crate) fn checked_observation_jacobian<O: Observation + ?Sized>(
    obs: &O,
    x: &DVector<f64>,
) -> Result<DMatrix<f64>> {
    let h = obs.jacobian(x)?;
    let p = obs.observation_dim();
    if h.shape() != (p, x.len()) {
        return Err(Error::dimension(
            "observation Jacobian H(x) (p × n entries)",
            p * x.len(),
            h.len(),
        ));
    }
    crate::error::check_finite_where("observation Jacobian H(x)", h.as_slice(), || {
        format!("x = {}", crate::error::show_vector(x.as_slice()))
    })?;
    Ok(h)
}

/// A reference to an observation model is the same model (see the
/// `Dynamics` impl for references); every method forwards, overrides
/// included.
impl<T: Observation + ?Sized> Observation for &T {
    fn observation_dim(&self) -> usize {
        (**self).observation_dim()
    }
    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        (**self).observe(x)
    }
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        (**self).jacobian(x)
    }
    fn jacobian_derivatives(&self, x: &DVector<f64>) -> Result<Vec<DMatrix<f64>>> {
        (**self).jacobian_derivatives(x)
    }
    fn noise_covariance(&self) -> DMatrix<f64> {
        (**self).noise_covariance()
    }
}
