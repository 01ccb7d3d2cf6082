//! Models written in Python (dynamics, observation, goal; a world), and the
//! Rust step-edge domain for comparison.
//!
//! A Python model is any object with:
//! * `known_dim`, `uncertain_dim`, `action_dim`, `observation_dim`,
//!   `goal_dim` (ints, each at least 1 but `known_dim`, which may be 0)
//!   and `noise_covariance` (a `(p, p)` array);
//! * `step(x, u) -> (n,)`, `observe(x) -> (p,)`, `goal(x) -> (d,)`;
//! * optionally `action_bounds = (lower, upper)`, and the derivatives
//!   `dynamics_jacobians(x, u) -> (A (n, n), B (n, m))`,
//!   `observation_jacobian(x) -> (p, n)`,
//!   `observation_jacobian_derivatives(x) -> (n, p, n)` and
//!   `goal_jacobian(x) -> (d, n)`; those left out are finite differences.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use numpy::PyArray1;
use pyo3::prelude::*;
use slag_core::domains::step_edge::StepEdge;
use slag_core::model::{ActionBounds, Dynamics, Goal, Observation, StateLayout};
use slag_core::planner::{Measurement, World};
use slag_core::{Error, Result};

use crate::convert::{read_array, read_matrix, read_vector, warn_if_narrow_float};
use crate::errors::{ConfigError, DimensionError};

/// The Rust step-edge domain (`slag_core::domains::step_edge`): dynamics,
/// observation and goal in one, with analytic derivatives. Pass it wherever
/// a model is expected, to compare with a model written in Python.
#[pyclass(module = "slag._slag", frozen)]
#[derive(Clone, Copy)]
pub struct StepEdgeModel;

#[pymethods]
impl StepEdgeModel {
    #[new]
    fn new() -> Self {
        StepEdgeModel
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, ())> {
        Ok((slf.get_type().into_any(), ()))
    }
}

/// A model whose functions are a Python object's methods (looked up once).
pub struct PyModel {
    layout: StateLayout,
    action_dim: usize,
    observation_dim: usize,
    goal_dim: usize,
    bounds: ActionBounds,
    noise: DMatrix<f64>,
    step: Py<PyAny>,
    observe: Py<PyAny>,
    goal: Py<PyAny>,
    dynamics_jacobians: Option<Py<PyAny>>,
    observation_jacobian: Option<Py<PyAny>>,
    observation_jacobian_derivatives: Option<Py<PyAny>>,
    goal_jacobian: Option<Py<PyAny>>,
}

/// The largest dimension a Python model may declare: far beyond any
/// planning problem, and small enough that the vectors and matrices sized
/// by it (and sums of two of them) cannot overflow.
const MAX_DIM: usize = 1 << 20;

/// A dimension attribute, an int in `[min, MAX_DIM]`.
fn dim_attr(obj: &Bound<'_, PyAny>, name: &str, min: usize) -> PyResult<usize> {
    let need = || format!("model.{name}: need an int in [{min}, {MAX_DIM}]");
    let value = obj
        .getattr(name)
        .and_then(|v| v.extract::<usize>())
        .map_err(|e| ConfigError::new_err(format!("{} ({e})", need())))?;
    if (min..=MAX_DIM).contains(&value) {
        Ok(value)
    } else {
        Err(ConfigError::new_err(format!("{}, got {value}", need())))
    }
}

fn method(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Py<PyAny>> {
    let m = obj
        .getattr(name)
        .map_err(|_| ConfigError::new_err(format!("the model has no method `{name}`")))?;
    if !m.is_callable() {
        return Err(ConfigError::new_err(format!(
            "model.{name} is not callable"
        )));
    }
    Ok(m.unbind())
}

fn optional_method(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Option<Py<PyAny>>> {
    if obj.hasattr(name)? && !obj.getattr(name)?.is_none() {
        method(obj, name).map(Some)
    } else {
        Ok(None)
    }
}

/// Which derivatives a model supplies itself (the others are finite
/// differences).
#[derive(Debug, Clone, Copy)]
pub struct Supplied {
    /// `dynamics_jacobians`.
    pub dynamics: bool,
    /// `observation_jacobian`.
    pub observation: bool,
    /// `observation_jacobian_derivatives`.
    pub observation_second: bool,
    /// `goal_jacobian`.
    pub goal: bool,
}

impl AnyModel {
    /// The derivatives the model supplies (all four for the step edge).
    pub fn supplied(&self) -> Supplied {
        match self {
            AnyModel::StepEdge(_) => Supplied {
                dynamics: true,
                observation: true,
                observation_second: true,
                goal: true,
            },
            AnyModel::Python(m) => Supplied {
                dynamics: m.dynamics_jacobians.is_some(),
                observation: m.observation_jacobian.is_some(),
                observation_second: m.observation_jacobian_derivatives.is_some(),
                goal: m.goal_jacobian.is_some(),
            },
        }
    }
}

impl PyModel {
    /// Reads the model's dimensions, bounds and noise, and looks up its methods.
    pub fn from_object(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        // Only the known part may be empty (a problem whose whole state is
        // uncertain); an empty action, observation or goal is no problem.
        let known = dim_attr(obj, "known_dim", 0)?;
        let uncertain = dim_attr(obj, "uncertain_dim", 1)?;
        let action_dim = dim_attr(obj, "action_dim", 1)?;
        let observation_dim = dim_attr(obj, "observation_dim", 1)?;
        let goal_dim = dim_attr(obj, "goal_dim", 1)?;
        let bounds = if obj.hasattr("action_bounds")? && !obj.getattr("action_bounds")?.is_none() {
            let (lo, hi): (Bound<'_, PyAny>, Bound<'_, PyAny>) = obj
                .getattr("action_bounds")?
                .extract()
                .map_err(|_| ConfigError::new_err("model.action_bounds: need (lower, upper)"))?;
            ActionBounds {
                lower: read_vector(&lo, "model.action_bounds[0]", Some(action_dim))?,
                upper: read_vector(&hi, "model.action_bounds[1]", Some(action_dim))?,
            }
        } else {
            ActionBounds::unbounded(action_dim)
        };
        bounds
            .validate(action_dim)
            .map_err(|e| ConfigError::new_err(e.to_string()))?;
        let mut noise_obj = obj.getattr("noise_covariance").map_err(|_| {
            ConfigError::new_err("the model has no `noise_covariance` ((p, p) array)")
        })?;
        if noise_obj.is_callable() {
            noise_obj = noise_obj.call0()?;
        }
        let (q, _, _) = read_matrix(
            &noise_obj,
            "model.noise_covariance",
            Some(observation_dim),
            Some(observation_dim),
        )?;
        let noise = DMatrix::from_row_slice(observation_dim, observation_dim, &q);
        slag_core::model::validate_covariance("model.noise_covariance", &noise, observation_dim)
            .map_err(|e| ConfigError::new_err(e.to_string()))?;
        Ok(Self {
            layout: StateLayout::new(known, uncertain),
            action_dim,
            observation_dim,
            goal_dim,
            bounds,
            noise,
            step: method(obj, "step")?,
            observe: method(obj, "observe")?,
            goal: method(obj, "goal")?,
            dynamics_jacobians: optional_method(obj, "dynamics_jacobians")?,
            observation_jacobian: optional_method(obj, "observation_jacobian")?,
            observation_jacobian_derivatives: optional_method(
                obj,
                "observation_jacobian_derivatives",
            )?,
            goal_jacobian: optional_method(obj, "goal_jacobian")?,
        })
    }
}

/// Calls `f(*args)` (numpy vectors) and reads the result; a Python
/// exception becomes `Error::Model` carrying it, so it is re-raised as itself.
fn call<T>(
    f: &Py<PyAny>,
    args: &[&[f64]],
    what: &'static str,
    read: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<T>,
) -> Result<T> {
    Python::attach(|py| {
        let arrays: Vec<Bound<'_, PyArray1<f64>>> =
            args.iter().map(|a| PyArray1::from_slice(py, a)).collect();
        let tuple = pyo3::types::PyTuple::new(py, arrays).map_err(|e| Error::model(what, e))?;
        f.bind(py)
            .call1(tuple)
            .and_then(|r| read(&r))
            .map_err(|e| Error::model(what, e))
    })
}

fn dvector(r: &Bound<'_, PyAny>, what: &str) -> PyResult<DVector<f64>> {
    warn_if_narrow_float(r, what)?;
    Ok(DVector::from_vec(read_vector(r, what, None)?))
}

fn dmatrix(r: &Bound<'_, PyAny>, what: &str, rows: usize, cols: usize) -> PyResult<DMatrix<f64>> {
    let (v, _, _) = read_matrix(r, what, Some(rows), Some(cols))?;
    Ok(DMatrix::from_row_slice(rows, cols, &v))
}

impl Dynamics for PyModel {
    fn layout(&self) -> StateLayout {
        self.layout
    }
    fn action_dim(&self) -> usize {
        self.action_dim
    }
    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
        call(&self.step, &[x.as_slice(), u.as_slice()], "dynamics", |r| {
            dvector(r, "model.step(x, u)")
        })
    }
    fn jacobians(
        &self,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let Some(f) = &self.dynamics_jacobians else {
            let a = slag_core::model::finite_difference_jacobian("∂f/∂x", x, |xp| {
                self.step(xp, u)
            })?;
            let b = slag_core::model::finite_difference_jacobian("∂f/∂u", u, |up| {
                self.step(x, up)
            })?;
            return Ok((a, b));
        };
        let (n, m) = (self.layout.dim(), self.action_dim);
        call(f, &[x.as_slice(), u.as_slice()], "dynamics", |r| {
            let (a, b): (Bound<'_, PyAny>, Bound<'_, PyAny>) = r.extract().map_err(|_| {
                DimensionError::new_err("model.dynamics_jacobians(x, u): need a pair (A, B)")
            })?;
            Ok((
                dmatrix(&a, "model.dynamics_jacobians A", n, n)?,
                dmatrix(&b, "model.dynamics_jacobians B", n, m)?,
            ))
        })
    }
    fn action_bounds(&self) -> ActionBounds {
        self.bounds.clone()
    }
}

impl Observation for PyModel {
    fn observation_dim(&self) -> usize {
        self.observation_dim
    }
    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        call(&self.observe, &[x.as_slice()], "observation", |r| {
            dvector(r, "model.observe(x)")
        })
    }
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        let Some(f) = &self.observation_jacobian else {
            return slag_core::model::finite_difference_jacobian("H(x)", x, |xp| self.observe(xp));
        };
        let (p, n) = (self.observation_dim, self.layout.dim());
        call(f, &[x.as_slice()], "observation", |r| {
            dmatrix(r, "model.observation_jacobian(x)", p, n)
        })
    }
    fn jacobian_derivatives(&self, x: &DVector<f64>) -> Result<Vec<DMatrix<f64>>> {
        let Some(f) = &self.observation_jacobian_derivatives else {
            // The trait's default: central differences of the Jacobian.
            return slag_core::model::finite_difference_jacobian_derivatives(x, |xp| {
                Observation::jacobian(self, xp)
            });
        };
        let (p, n) = (self.observation_dim, self.layout.dim());
        call(f, &[x.as_slice()], "observation", |r| {
            let a = read_array(r, "model.observation_jacobian_derivatives(x)")?;
            if a.shape != [n, p, n] {
                return Err(DimensionError::new_err(format!(
                    "model.observation_jacobian_derivatives(x): expected shape ({n}, {p}, {n}), got {:?}",
                    a.shape
                )));
            }
            Ok(a.values
                .chunks_exact(p * n)
                .map(|c| DMatrix::from_row_slice(p, n, c))
                .collect())
        })
    }
    fn noise_covariance(&self) -> DMatrix<f64> {
        self.noise.clone()
    }
}

impl Goal for PyModel {
    fn dim(&self) -> usize {
        self.goal_dim
    }
    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        call(&self.goal, &[x.as_slice()], "goal", |r| {
            dvector(r, "model.goal(x)")
        })
    }
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        let Some(f) = &self.goal_jacobian else {
            return slag_core::model::finite_difference_jacobian("goal Jacobian", x, |xp| {
                self.residual(xp)
            });
        };
        let (d, n) = (self.goal_dim, self.layout.dim());
        call(f, &[x.as_slice()], "goal", |r| {
            dmatrix(r, "model.goal_jacobian(x)", d, n)
        })
    }
}

/// A model as given to a planning function: the Rust step-edge domain or
/// a Python object. Cloning shares the Python object.
#[derive(Clone)]
pub enum AnyModel {
    /// `slag.StepEdgeModel()`.
    StepEdge(StepEdge),
    /// A model written in Python.
    Python(Arc<PyModel>),
}

impl AnyModel {
    /// Reads a model argument.
    pub fn from_object(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        if obj.cast::<StepEdgeModel>().is_ok() {
            Ok(AnyModel::StepEdge(StepEdge))
        } else {
            Ok(AnyModel::Python(Arc::new(PyModel::from_object(obj)?)))
        }
    }
}

macro_rules! delegate {
    ($self:ident, $m:ident => $e:expr) => {
        match $self {
            AnyModel::StepEdge($m) => $e,
            AnyModel::Python($m) => {
                let $m: &PyModel = $m;
                $e
            }
        }
    };
}

impl Dynamics for AnyModel {
    fn layout(&self) -> StateLayout {
        delegate!(self, m => Dynamics::layout(m))
    }
    fn action_dim(&self) -> usize {
        delegate!(self, m => m.action_dim())
    }
    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
        delegate!(self, m => m.step(x, u))
    }
    fn jacobians(
        &self,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        delegate!(self, m => m.jacobians(x, u))
    }
    fn action_bounds(&self) -> ActionBounds {
        delegate!(self, m => m.action_bounds())
    }
}

impl Observation for AnyModel {
    fn observation_dim(&self) -> usize {
        delegate!(self, m => m.observation_dim())
    }
    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        delegate!(self, m => m.observe(x))
    }
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        delegate!(self, m => Observation::jacobian(m, x))
    }
    fn jacobian_derivatives(&self, x: &DVector<f64>) -> Result<Vec<DMatrix<f64>>> {
        delegate!(self, m => m.jacobian_derivatives(x))
    }
    fn noise_covariance(&self) -> DMatrix<f64> {
        delegate!(self, m => m.noise_covariance())
    }
}

impl Goal for AnyModel {
    fn dim(&self) -> usize {
        delegate!(self, m => Goal::dim(m))
    }
    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        delegate!(self, m => m.residual(x))
    }
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        delegate!(self, m => Goal::jacobian(m, x))
    }
}

/// A world written in Python: `known_state() -> (known,)` and
/// `execute(u) -> (known, z)` or a list of such pairs (one per measurement).
pub struct PyWorld {
    obj: Py<PyAny>,
    known: DVector<f64>,
}

impl PyWorld {
    /// Wraps `obj`, reading its known state now.
    pub fn new(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        let known = obj.call_method0("known_state")?;
        Ok(Self {
            known: dvector(&known, "world.known_state()")?,
            obj: obj.clone().unbind(),
        })
    }
}

fn read_measurement(pair: &Bound<'_, PyAny>) -> PyResult<Measurement> {
    let (k, z): (Bound<'_, PyAny>, Bound<'_, PyAny>) = pair.extract().map_err(|_| {
        DimensionError::new_err("world.execute(u): need (known, z) or a list of such pairs")
    })?;
    Ok(Measurement {
        known: dvector(&k, "world.execute(u) known")?,
        z: dvector(&z, "world.execute(u) z")?,
    })
}

impl World for PyWorld {
    fn known_state(&self) -> DVector<f64> {
        self.known.clone()
    }
    fn execute(&mut self, u: &DVector<f64>) -> Result<Vec<Measurement>> {
        let measurements = Python::attach(|py| {
            let r = self
                .obj
                .bind(py)
                .call_method1("execute", (PyArray1::from_slice(py, u.as_slice()),))?;
            if r.is_instance_of::<pyo3::types::PyList>() {
                r.try_iter()?.map(|p| read_measurement(&p?)).collect()
            } else {
                read_measurement(&r).map(|m| vec![m])
            }
        })
        .map_err(|e: PyErr| Error::model("world", e))?;
        if let Some(last) = measurements.last() {
            self.known = last.known.clone();
        }
        Ok(measurements)
    }
}

/// Adds the model classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<StepEdgeModel>()
}
