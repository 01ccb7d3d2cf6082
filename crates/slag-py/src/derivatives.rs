//! `check_derivatives`: a model's own derivatives against finite
//! differences (`slag_core::model::derivative_check`).

use nalgebra::DVector;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use slag_core::model::{
    DEFAULT_TOLERANCE, DerivativeCheck, Dynamics, check_dynamics, check_goal, check_observation,
};

use crate::convert::read_vector;
use crate::errors::{ConfigError, PyResultOf, without_gil};
use crate::models::AnyModel;

/// Compares each derivative the model supplies (`dynamics_jacobians`,
/// `observation_jacobian`, `observation_jacobian_derivatives`,
/// `goal_jacobian`) with finite differences at the state `x` and action
/// `u`: one dict per derivative, in that order, with `name` (the method,
/// and `A` or `B` for the dynamics), `max_error` (the largest `|a − d| / (1
/// + |d|)` over its entries, `a` the model's value and `d` the
/// difference), `entry` (the worst entry's index: `(row, column)`, or `(j,
/// row, column)` for `∂H/∂x_j`), `analytic`, `finite_difference` (its two
/// values) and `passed` (`max_error <= tolerance`). Derivatives the model
/// leaves out are finite differences already and are not listed (a model
/// supplying none gives `[]`); `observation_jacobian_derivatives` is
/// compared with differences of the model's `observation_jacobian` (or of
/// its finite difference, when that is left out).
#[pyfunction]
#[pyo3(signature = (model, x, u, *, tolerance = DEFAULT_TOLERANCE))]
pub fn check_derivatives<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    tolerance: f64,
) -> PyResultOf<Bound<'py, PyList>> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(ConfigError::new_err(format!(
            "tolerance: need a finite number of at least 0, got {tolerance}"
        ))
        .into());
    }
    let model = AnyModel::from_object(model)?;
    let n = model.layout().dim();
    let x = DVector::from_vec(read_vector(x, "x", Some(n))?);
    let u = DVector::from_vec(read_vector(u, "u", Some(model.action_dim()))?);
    let supplied = model.supplied();
    let checks = without_gil(py, || {
        let mut checks: Vec<(&'static str, DerivativeCheck)> = Vec::new();
        if supplied.dynamics {
            let [a, b] = check_dynamics(&model, &x, &u)?;
            checks.push(("dynamics_jacobians A", a));
            checks.push(("dynamics_jacobians B", b));
        }
        if supplied.observation || supplied.observation_second {
            let [h, second] = check_observation(&model, &x, n)?;
            if supplied.observation {
                checks.push(("observation_jacobian", h));
            }
            if supplied.observation_second {
                checks.push(("observation_jacobian_derivatives", second));
            }
        }
        if supplied.goal {
            checks.push(("goal_jacobian", check_goal(&model, &x, n)?));
        }
        Ok(checks)
    })?;
    let list = PyList::empty(py);
    for (name, c) in checks {
        let d = PyDict::new(py);
        d.set_item("name", name)?;
        d.set_item("max_error", c.max_error)?;
        d.set_item("entry", PyTuple::new(py, &c.entry)?)?;
        d.set_item("analytic", c.analytic)?;
        d.set_item("finite_difference", c.finite_difference)?;
        d.set_item("passed", c.passes(tolerance))?;
        list.append(d)?;
    }
    Ok(list)
}
