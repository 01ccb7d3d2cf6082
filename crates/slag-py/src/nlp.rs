//! The SQP solver on a user's nonlinear program given as Python callables.

use numpy::PyArray1;
use pyo3::prelude::*;
use std::ops::ControlFlow;

use slag_core::nlp::{
    IterationStats, NonlinearProgram, SparseMatrix, Sqp, SqpSettings, SqpSolution, SqpStatus,
};
use slag_core::{Error, Result};

use crate::convert::{read_array, read_vector, settings_from, vector};
use crate::errors::{ConfigError, DimensionError, PyResultOf, without_gil};

/// Calls `f(y)` with `y` as a fresh numpy array; a Python exception becomes
/// `Error::Model` carrying it.
fn call_y<T>(
    f: &Py<PyAny>,
    y: &[f64],
    what: &'static str,
    read: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<T>,
) -> Result<T> {
    Python::attach(|py| {
        let arg = PyArray1::from_slice(py, y);
        f.bind(py)
            .call1((arg,))
            .and_then(|r| read(&r))
            .map_err(|e| Error::model(what, e))
    })
}

/// The objective's return value as a float: a Python real number, or an
/// array of one element (as `scipy.optimize.minimize` accepts); anything
/// else is a `TypeError` saying what the objective returned.
fn objective_value(r: &Bound<'_, PyAny>) -> PyResult<f64> {
    crate::convert::warn_if_narrow_float(r, "objective f(x)")?;
    if let Ok(v) = r.extract::<f64>() {
        return Ok(v);
    }
    let size_one = r
        .getattr("size")
        .and_then(|s| s.extract::<usize>())
        .is_ok_and(|n| n == 1);
    if size_one
        && let Ok(v) = r
            .call_method0("item")
            .and_then(|item| item.extract::<f64>())
    {
        return Ok(v);
    }
    let shape = r
        .getattr("shape")
        .map(|s| format!(" of shape {s}"))
        .unwrap_or_default();
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "objective f(x) must return a real number, got {}{shape}",
        crate::convert::type_name(r)
    )))
}

/// A Jacobian or Hessian from Python: a dense `(rows, cols)` array, a
/// `(row_indices, col_indices, values)` triplet, or anything with `.tocoo()`
/// (a scipy sparse matrix).
pub(crate) fn read_sparse(
    obj: &Bound<'_, PyAny>,
    what: &str,
    rows: usize,
    cols: usize,
) -> PyResult<SparseMatrix> {
    let obj = if obj.hasattr("tocoo")? {
        let coo = obj.call_method0("tocoo")?;
        let t = (
            coo.getattr("row")?,
            coo.getattr("col")?,
            coo.getattr("data")?,
        );
        t.into_pyobject(obj.py())?.into_any()
    } else {
        obj.clone()
    };
    if let Ok((r, c, v)) = obj.extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>, Bound<'_, PyAny>)>()
        && !obj.hasattr("shape")?
    {
        let r = read_vector(&r, what, None)?;
        let c = read_vector(&c, what, Some(r.len()))?;
        let v = read_vector(&v, what, Some(r.len()))?;
        let mut m = SparseMatrix::with_capacity(rows, cols, r.len());
        for ((ri, ci), vi) in r.iter().zip(&c).zip(&v) {
            if *ri < 0.0 || *ci < 0.0 || ri.fract() != 0.0 || ci.fract() != 0.0 {
                return Err(DimensionError::new_err(format!(
                    "{what}: indices must be non-negative integers, got ({ri}, {ci})"
                )));
            }
            m.push(*ri as usize, *ci as usize, *vi)
                .map_err(|e| DimensionError::new_err(format!("{what}: {e}")))?;
        }
        return Ok(m);
    }
    let a = read_array(&obj, what)?;
    let fits = (a.shape.len() == 2 && a.shape[0] == rows && a.shape[1] == cols)
        || (a.shape.len() == 1 && rows == 1 && a.shape[0] == cols);
    if !fits {
        return Err(DimensionError::new_err(format!(
            "{what}: expected shape ({rows}, {cols}), got {:?}",
            a.shape
        )));
    }
    let mut m = SparseMatrix::with_capacity(rows, cols, rows * cols);
    for (k, v) in a.values.iter().enumerate() {
        if *v != 0.0 {
            m.push(k / cols, k % cols, *v)
                .map_err(|e| DimensionError::new_err(format!("{what}: {e}")))?;
        }
    }
    Ok(m)
}

/// A nonlinear program whose functions are Python callables.
struct PyProgram {
    n: usize,
    m_eq: usize,
    m_in: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    objective: Py<PyAny>,
    gradient: Option<Py<PyAny>>,
    equalities: Option<(Py<PyAny>, Py<PyAny>)>,
    inequalities: Option<(Py<PyAny>, Py<PyAny>)>,
    hessian: Option<Py<PyAny>>,
}

fn write_into(out: &mut [f64], values: Vec<f64>, what: &str) -> Result<()> {
    slag_core::error::check_len(what, out.len(), values.len())?;
    out.copy_from_slice(&values);
    Ok(())
}

impl NonlinearProgram for PyProgram {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_equalities(&self) -> usize {
        self.m_eq
    }
    fn num_inequalities(&self) -> usize {
        self.m_in
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.lower.clone(), self.upper.clone())
    }
    fn objective(&self, y: &[f64]) -> Result<f64> {
        call_y(&self.objective, y, "objective", objective_value)
    }
    fn gradient(&self, y: &[f64], grad: &mut [f64]) -> Result<()> {
        match &self.gradient {
            Some(g) => {
                let n = self.n;
                let values = call_y(g, y, "gradient", |r| read_vector(r, "gradient", Some(n)))?;
                write_into(grad, values, "gradient")
            }
            None => {
                let y0 = nalgebra::DVector::from_column_slice(y);
                let jac = slag_core::model::finite_difference_jacobian(
                    "objective gradient (finite differences)",
                    &y0,
                    |yp| {
                        Ok(nalgebra::DVector::from_element(
                            1,
                            self.objective(yp.as_slice())?,
                        ))
                    },
                )?;
                write_into(grad, jac.iter().copied().collect(), "gradient")
            }
        }
    }
    fn equalities(&self, y: &[f64], out: &mut [f64]) -> Result<()> {
        if let Some((c, _)) = &self.equalities {
            let m = self.m_eq;
            let v = call_y(c, y, "equalities", |r| {
                read_vector(r, "equalities", Some(m))
            })?;
            write_into(out, v, "equalities")?;
        }
        Ok(())
    }
    fn inequalities(&self, y: &[f64], out: &mut [f64]) -> Result<()> {
        if let Some((g, _)) = &self.inequalities {
            let m = self.m_in;
            let v = call_y(g, y, "inequalities", |r| {
                read_vector(r, "inequalities", Some(m))
            })?;
            write_into(out, v, "inequalities")?;
        }
        Ok(())
    }
    fn equality_jacobian(&self, y: &[f64]) -> Result<SparseMatrix> {
        match &self.equalities {
            Some((_, j)) => call_y(j, y, "equality Jacobian", |r| {
                read_sparse(r, "equality_jacobian", self.m_eq, self.n)
            }),
            None => Ok(SparseMatrix::new(0, self.n)),
        }
    }
    fn inequality_jacobian(&self, y: &[f64]) -> Result<SparseMatrix> {
        match &self.inequalities {
            Some((_, j)) => call_y(j, y, "inequality Jacobian", |r| {
                read_sparse(r, "inequality_jacobian", self.m_in, self.n)
            }),
            None => Ok(SparseMatrix::new(0, self.n)),
        }
    }
    fn objective_hessian(&self, y: &[f64]) -> Result<Option<SparseMatrix>> {
        match &self.hessian {
            Some(h) => call_y(h, y, "objective Hessian", |r| {
                read_sparse(r, "hessian", self.n, self.n)
            })
            .map(Some),
            None => Ok(None),
        }
    }
}

/// What the SQP solver returned.
#[pyclass(module = "slag._slag", frozen, get_all)]
pub struct SqpResult {
    /// The final point, `(n,)`.
    x: Py<PyAny>,
    /// `f(x)`.
    objective: f64,
    /// Largest constraint violation at `x`.
    constraint_violation: f64,
    /// Why the solver stopped: `"converged"`, `"infeasible"`,
    /// `"iteration_limit"`, `"stalled"`, `"qp_failure"` or `"interrupted"`
    /// (`minimize`'s `callback` asked to stop).
    status: String,
    /// The QP solver's message for `"qp_failure"`, else `""`.
    message: String,
    /// Whether `status == "converged"`.
    converged: bool,
    /// SQP iterations.
    iterations: usize,
    /// QP solves.
    qp_solves: usize,
    /// Trial points where a callback returned NaN or infinity (each a
    /// rejected step): many in a `"stalled"` solve say the problem is not
    /// finite near the solver's path.
    unevaluated_trials: usize,
    /// Multipliers of the equalities, `(m_eq,)`.
    equality_multipliers: Py<PyAny>,
    /// Multipliers of the inequalities, `(m_in,)`.
    inequality_multipliers: Py<PyAny>,
}

#[pymethods]
impl SqpResult {
    fn __repr__(&self) -> String {
        format!(
            "slag.SqpResult(status={:?}, objective={}, constraint_violation={:e}, iterations={})",
            self.status, self.objective, self.constraint_violation, self.iterations
        )
    }
}

/// The status of a solve as (name, message).
pub(crate) fn status_name(status: &SqpStatus) -> (&'static str, String) {
    match status {
        SqpStatus::Converged => ("converged", String::new()),
        SqpStatus::Infeasible => ("infeasible", String::new()),
        SqpStatus::IterationLimit => ("iteration_limit", String::new()),
        SqpStatus::Stalled => ("stalled", String::new()),
        SqpStatus::QpFailure { reason } => ("qp_failure", reason.clone()),
        SqpStatus::Interrupted => ("interrupted", String::new()),
    }
}

fn result(py: Python<'_>, s: SqpSolution) -> SqpResult {
    let (status, message) = status_name(&s.status);
    let unevaluated_trials = s.unevaluated_trials();
    SqpResult {
        x: vector(py, s.y).into_any().unbind(),
        objective: s.objective,
        constraint_violation: s.constraint_violation,
        converged: status == "converged",
        status: status.into(),
        message,
        iterations: s.iterations,
        qp_solves: s.qp_solves,
        unevaluated_trials,
        equality_multipliers: vector(py, s.equality_multipliers).into_any().unbind(),
        inequality_multipliers: vector(py, s.inequality_multipliers).into_any().unbind(),
    }
}

/// Counts a constraint function's rows by evaluating it at `x0`.
fn rows_at(py: Python<'_>, f: &Py<PyAny>, x0: &[f64], what: &str) -> PyResult<usize> {
    let r = f.bind(py).call1((PyArray1::from_slice(py, x0),))?;
    Ok(read_vector(&r, what, None)?.len())
}

/// Minimises `objective(x)` subject to `equalities(x) = 0`,
/// `inequalities(x) <= 0` and `lower <= x <= upper` by slag's SQP solver
/// (ℓ1 penalty, trust region, Clarabel QPs). The GIL is released between
/// callbacks.
///
/// Args:
///     objective: `f(x) -> float`.
///     x0: the start, `(n,)`.
///     gradient: `∇f(x) -> (n,)`; `None`: central finite differences.
///     equalities: `(c, jac)`: `c(x) -> (m,)` and `jac(x)` the `(m, n)`
///         Jacobian (dense, `(rows, cols, values)` triplets, or scipy sparse).
///     inequalities: `(g, jac)` likewise, for `g(x) <= 0`.
///     bounds: `(lower, upper)`, each `(n,)` (±inf for none).
///     hessian: `∇²f(x)` (positive semi-definite), else quasi-Newton.
///     settings: a dict of SQP settings, any subset of `default_settings("sqp")`'s
///         keys (`max_iterations`, ...; docs/settings.md says what each means).
///     callback: called after each iteration with a dict of its statistics
///         (`iteration`, 1-based; `merit`, `objective`, `violation`,
///         `penalty`, `trust_radius` at the point it started from;
///         `step_norm`, `ratio`, `accepted`, `second_order_correction`);
///         a truthy return stops the solve with status `"interrupted"` at
///         the last accepted point, an exception stops it and is raised.
///
/// Returns:
///     SqpResult: the point, its objective, and why the solver stopped.
///
/// Raises:
///     ConfigError: bad settings or bounds. DimensionError: a callback's
///     output has the wrong shape. NonFiniteError: NaN at the start or at
///     an accepted point. Any exception a callback raises, as itself.
#[pyfunction]
#[pyo3(signature = (objective, x0, *, gradient = None, equalities = None, inequalities = None, bounds = None, hessian = None, settings = None, callback = None))]
#[allow(clippy::too_many_arguments)]
pub fn minimize(
    py: Python<'_>,
    objective: Py<PyAny>,
    x0: &Bound<'_, PyAny>,
    gradient: Option<Py<PyAny>>,
    equalities: Option<(Py<PyAny>, Py<PyAny>)>,
    inequalities: Option<(Py<PyAny>, Py<PyAny>)>,
    bounds: Option<(Bound<'_, PyAny>, Bound<'_, PyAny>)>,
    hessian: Option<Py<PyAny>>,
    settings: Option<&Bound<'_, PyAny>>,
    callback: Option<Py<PyAny>>,
) -> PyResultOf<SqpResult> {
    if let Some(f) = callback.as_ref().filter(|f| !f.bind(py).is_callable()) {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "callback: need a callable, got {}",
            f.bind(py).get_type().name()?
        ))
        .into());
    }
    let settings: SqpSettings = settings_from(settings, "SQP settings")?;
    let sqp = Sqp::new(settings)?;
    let x0 = read_vector(x0, "x0", None)?;
    let n = x0.len();
    if n == 0 {
        return Err(ConfigError::new_err("x0: need at least one variable").into());
    }
    // Checked here, under the user's name for it (the solver calls it
    // `y0`), and before any callback sees it.
    slag_core::error::check_finite("x0", &x0)?;
    let (lower, upper) = match bounds {
        Some((lo, hi)) => (
            read_vector(&lo, "bounds[0] (lower)", Some(n))?,
            read_vector(&hi, "bounds[1] (upper)", Some(n))?,
        ),
        None => (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]),
    };
    let m_eq = match &equalities {
        Some((c, _)) => rows_at(py, c, &x0, "equalities")?,
        None => 0,
    };
    let m_in = match &inequalities {
        Some((g, _)) => rows_at(py, g, &x0, "inequalities")?,
        None => 0,
    };
    let program = PyProgram {
        n,
        m_eq,
        m_in,
        lower,
        upper,
        objective,
        gradient,
        equalities,
        inequalities,
        hessian,
    };
    let solution = without_gil(py, || {
        let Some(callback) = callback else {
            return Ok(sqp.solve(&program, &x0)?);
        };
        let (mut iteration, mut raised) = (0, None);
        let solution = sqp.solve_observed(&program, &x0, &mut |stats| {
            iteration += 1;
            match Python::attach(|py| show_iteration(py, &callback, iteration, stats)) {
                Ok(false) => ControlFlow::Continue(()),
                Ok(true) => ControlFlow::Break(()),
                Err(error) => {
                    raised = Some(error);
                    ControlFlow::Break(())
                }
            }
        })?;
        match raised {
            Some(error) => Err(error.into()),
            None => Ok(solution),
        }
    })?;
    Ok(result(py, solution))
}

/// Calls `minimize`'s `callback` with iteration `iteration`'s statistics;
/// whether it asked to stop.
fn show_iteration(
    py: Python<'_>,
    callback: &Py<PyAny>,
    iteration: usize,
    stats: &IterationStats,
) -> PyResult<bool> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item("iteration", iteration)?;
    d.set_item("merit", stats.merit)?;
    d.set_item("objective", stats.objective)?;
    d.set_item("violation", stats.violation)?;
    d.set_item("penalty", stats.penalty)?;
    d.set_item("trust_radius", stats.trust_radius)?;
    d.set_item("step_norm", stats.step_norm)?;
    d.set_item("ratio", stats.ratio)?;
    d.set_item("accepted", stats.accepted)?;
    d.set_item("second_order_correction", stats.second_order_correction)?;
    callback.bind(py).call1((d,))?.is_truthy()
}
