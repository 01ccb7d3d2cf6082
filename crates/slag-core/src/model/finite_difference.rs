//! Central finite differences, the default Jacobian of every model.

use nalgebra::{DMatrix, DVector};

use crate::error::{Result, check_finite};

/// The Jacobian of `f` at `x` by central differences, with a step of
/// `∛ε · max(1, |xⱼ|)` per component (optimal for central differences in
/// double precision). `what` names the function in errors.
pub fn finite_difference_jacobian(
    what: &str,
    x: &DVector<f64>,
    mut f: impl FnMut(&DVector<f64>) -> Result<DVector<f64>>,
) -> Result<DMatrix<f64>> {
    let step_scale = f64::EPSILON.cbrt();
    let mut xp = x.clone();
    let mut columns = Vec::with_capacity(x.len());
    let mut rows = None;
    for j in 0..x.len() {
        let h = step_scale * x[j].abs().max(1.0);
        xp[j] = x[j] + h;
        let fp = f(&xp)?;
        xp[j] = x[j] - h;
        let fm = f(&xp)?;
        xp[j] = x[j];
        let column = (fp - fm) / (2.0 * h);
        rows = Some(column.len());
        columns.push(column);
    }
    let rows = match rows {
        Some(r) => r,
        None => f(x)?.len(),
    };
    let jac = DMatrix::from_fn(rows, x.len(), |r, c| columns[c][r]);
    check_finite(what, jac.as_slice())?;
    Ok(jac)
}
