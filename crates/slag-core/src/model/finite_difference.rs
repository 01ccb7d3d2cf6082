//! Central finite differences, the default Jacobian of every model.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result, check_finite};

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
        // A function whose output length changes with its input has no
        // Jacobian: name it rather than let the subtraction panic.
        // (The message is formatted only on failure: this runs for every
        // column of every Jacobian a model leaves to differences.)
        let expected = rows.unwrap_or(fp.len());
        if let Some(got) = [fp.len(), fm.len()].into_iter().find(|&n| n != expected) {
            return Err(Error::dimension(
                format!("{what}: output length"),
                expected,
                got,
            ));
        }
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

/// The derivatives `∂J/∂x_j` (`j = 0..n`) of a matrix function `jacobian`
/// (e.g. an observation Jacobian `H(x)`) by central differences, with a step
/// of `ε^¼ · max(1, |x_j|)`, which suits a `J` that is itself a finite
/// difference. Errors if `jacobian` changes shape between evaluations.
pub fn finite_difference_jacobian_derivatives(
    x: &DVector<f64>,
    mut jacobian: impl FnMut(&DVector<f64>) -> Result<DMatrix<f64>>,
) -> Result<Vec<DMatrix<f64>>> {
    let step_scale = f64::EPSILON.powf(0.25);
    let mut xp = x.clone();
    let mut out = Vec::with_capacity(x.len());
    for j in 0..x.len() {
        let h = step_scale * x[j].abs().max(1.0);
        xp[j] = x[j] + h;
        let jp = jacobian(&xp)?;
        xp[j] = x[j] - h;
        let jm = jacobian(&xp)?;
        xp[j] = x[j];
        if jp.shape() != jm.shape() {
            return Err(Error::dimension(
                "observation Jacobian H(x) (entries)",
                jp.len(),
                jm.len(),
            ));
        }
        out.push((jp - jm) / (2.0 * h));
    }
    Ok(out)
}
