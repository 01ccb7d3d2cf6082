//! The Python exception classes and the one bridge from Rust errors to them.
//!
//! ```text
//! SlagError
//! ├── ConfigError        a setting or argument out of range, a config that does not parse
//! ├── DimensionError     an array or model output of the wrong length or shape
//! ├── NonFiniteError     NaN or infinity from a model or in an input
//! ├── ModelError         a user model failed (not by a Python exception)
//! ├── BeliefError        a belief with no mass left
//! ├── SolverError        the QP solver broke down, a plan could not be made
//! └── SimulationError    the box world: no admissible scene, physics, file I/O
//! ```
//!
//! `ConfigError`, `DimensionError` and `NonFiniteError` are also Python
//! `ValueError`s. The classes live in `slag._errors` (Python), imported here.
//!
//! A Python exception raised inside a user callback travels through Rust as
//! `slag_core::Error::Model` with the `PyErr` as its source and is re-raised
//! as itself. The orphan rule forbids `impl From<slag_core::Error> for
//! PyErr` here, so errors cross through the local [`Failure`] type.

use pyo3::prelude::*;
use pyo3::{PyErr, import_exception};
use slag_core::Error as CoreError;
use slag_sim::SimError;

// The classes are defined in Python (`python/slag/_errors.py`) because the
// three bad-input ones have two bases, `SlagError` and `ValueError`, which
// `create_exception!` (one base) cannot express.
import_exception!(slag._errors, SlagError);
import_exception!(slag._errors, ConfigError);
import_exception!(slag._errors, DimensionError);
import_exception!(slag._errors, NonFiniteError);
import_exception!(slag._errors, ModelError);
import_exception!(slag._errors, BeliefError);
import_exception!(slag._errors, SolverError);
import_exception!(slag._errors, SimulationError);

/// Any error on its way to Python: a Rust error of either library, a
/// Python exception already raised, or a panic caught at the boundary.
#[derive(Debug)]
pub enum Failure {
    /// slag-core's error.
    Core(CoreError),
    /// slag-sim's error.
    Sim(SimError),
    /// A Python exception (a callback's, or a conversion's).
    Py(PyErr),
}

/// The result type of the binding's functions.
pub type PyResultOf<T> = Result<T, Failure>;

impl From<CoreError> for Failure {
    fn from(e: CoreError) -> Self {
        Failure::Core(e)
    }
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        Failure::Sim(e)
    }
}

impl From<PyErr> for Failure {
    fn from(e: PyErr) -> Self {
        Failure::Py(e)
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> Self {
        match f {
            Failure::Core(e) => core_to_py(e),
            Failure::Sim(e) => sim_to_py(e),
            Failure::Py(e) => e,
        }
    }
}

fn core_to_py(error: CoreError) -> PyErr {
    let message = error.to_string();
    match error {
        CoreError::Model { source, model } => match source.downcast::<PyErr>() {
            Ok(py) => *py,
            Err(other) => ModelError::new_err(format!("{model} model failed: {other}")),
        },
        CoreError::DimensionMismatch { .. } => DimensionError::new_err(message),
        CoreError::InvalidArgument { .. } => ConfigError::new_err(message),
        CoreError::NonFinite { .. } => NonFiniteError::new_err(message),
        CoreError::NotPositiveDefinite { .. } => ConfigError::new_err(message),
        CoreError::DegenerateBelief { .. } => BeliefError::new_err(message),
        CoreError::QpSolver { .. } | CoreError::PlanningFailed { .. } => {
            SolverError::new_err(message)
        }
        _ => SlagError::new_err(message),
    }
}

fn sim_to_py(error: SimError) -> PyErr {
    let message = error.to_string();
    // (An experiment's failed trial is raised as what its trial met.)
    match error.innermost() {
        SimError::InvalidConfig { .. } | SimError::Parse { .. } => ConfigError::new_err(message),
        SimError::Planning { .. } => SolverError::new_err(message),
        _ => SimulationError::new_err(message),
    }
}

/// Runs `work` with the GIL released and any panic caught: no panic
/// reaches Python (a caught one is a [`SlagError`] naming it as a bug).
pub fn without_gil<T, F>(py: Python<'_>, work: F) -> PyResultOf<T>
where
    F: Send + FnOnce() -> PyResultOf<T>,
    T: Send,
{
    py.detach(|| guarded(work))
}

/// Runs `work` with any panic caught and turned into a [`SlagError`].
pub fn guarded<T>(work: impl FnOnce() -> PyResultOf<T>) -> PyResultOf<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(Failure::Py(SlagError::new_err(format!(
                "internal error (a bug in slag, please report it): {what}"
            ))))
        }
    }
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // Imported here first so that a missing `slag._errors` is an
    // ImportError now, not a panic when an error is first raised.
    py.import("slag._errors")?;
    m.add("SlagError", py.get_type::<SlagError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("DimensionError", py.get_type::<DimensionError>())?;
    m.add("NonFiniteError", py.get_type::<NonFiniteError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("BeliefError", py.get_type::<BeliefError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}
