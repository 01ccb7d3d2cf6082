//! Python bindings of slag (built by maturin as `slag._slag`; the package
//! is `python/slag`).
//!
//! A thin shell over slag-core and slag-sim:
//! * [`scenario`]: the box trial's configuration, one trial, the experiment;
//! * [`nlp`]: the SQP solver on a program given as Python callables;
//! * [`derivatives`]: a model's derivatives against finite differences;
//! * [`models`], [`beliefs`], [`planning`]: Python-defined models, numpy-backed
//!   beliefs, DirTran, `CreatePlan` and the re-planning controller;
//! * [`errors`]: the exception hierarchy and the bridge from Rust errors;
//! * [`interrupt`]: Ctrl-C during a trial or an experiment.
//!
//! Every function releases the GIL while Rust works (a Python model
//! re-acquires it per callback) and catches panics, so none reaches Python.

pub mod beliefs;
pub mod convert;
pub mod derivatives;
pub mod errors;
pub mod interrupt;
pub mod models;
pub mod nlp;
pub mod planning;
pub mod scenario;

use pyo3::prelude::*;

/// The compiled core of the `slag` package.
#[pymodule]
fn _slag(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<scenario::Config>()?;
    m.add_class::<scenario::TrialResult>()?;
    m.add_function(wrap_pyfunction!(scenario::run_trial, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::run_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::default_config_toml, m)?)?;
    m.add_class::<nlp::SqpResult>()?;
    m.add_function(wrap_pyfunction!(nlp::minimize, m)?)?;
    models::register(m)?;
    m.add_function(wrap_pyfunction!(derivatives::check_derivatives, m)?)?;
    beliefs::register(m)?;
    planning::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
