//! The box scenario: a trial configuration, one trial, the experiment.

use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Mutex;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};
use slag_sim::Contingency;
use slag_sim::experiment::{
    ExperimentPlan, Progress, run_experiment as sim_run_experiment, summarise,
};
use slag_sim::trial::{
    TrialConfig, TrialResult as SimTrialResult, TrialSummary, run_trial as sim_run_trial,
};

use crate::convert::{rows_array, to_python, to_toml, vector};
use crate::errors::{ConfigError, Failure, PyResultOf, SlagError, guarded, without_gil};

/// A whole box-trial configuration (the scenario and the planner),
/// validated on construction.
///
/// `Config()` is the defaults; `Config({"planner": {"action_repeat": 3}})`
/// patches them (nested tables merge key by key, an unknown key is a
/// `ConfigError` naming it); see also `Config.from_toml` and `Config.load`.
#[pyclass(module = "slag._slag", frozen)]
#[derive(Clone)]
pub struct Config {
    pub(crate) inner: TrialConfig,
}

fn parse_toml(text: &str) -> PyResultOf<Config> {
    Ok(Config {
        inner: TrialConfig::from_toml_str(text)?,
    })
}

#[pymethods]
impl Config {
    /// Args:
    ///     patch: a dict of settings over the defaults (`None`: the defaults).
    ///
    /// Raises:
    ///     ConfigError: an unknown key, a wrong type or an out-of-range value.
    #[new]
    #[pyo3(signature = (patch = None))]
    fn new(patch: Option<&Bound<'_, PyAny>>) -> PyResultOf<Self> {
        match patch {
            None => Ok(Self {
                inner: TrialConfig::default(),
            }),
            Some(p) => {
                let table = to_toml(p, "")?;
                if !table.is_table() {
                    return Err(ConfigError::new_err("a configuration patch must be a dict").into());
                }
                let text = toml::to_string(&table).map_err(|e| {
                    ConfigError::new_err(format!("cannot write the patch as TOML: {e}"))
                })?;
                parse_toml(&text)
            }
        }
    }

    /// A configuration from TOML text (a patch over the defaults).
    ///
    /// Raises:
    ///     ConfigError: as for `Config(patch)`.
    #[classmethod]
    fn from_toml(_cls: &Bound<'_, PyType>, text: &str) -> PyResultOf<Self> {
        parse_toml(text)
    }

    /// A configuration from a TOML file (a patch over the defaults).
    ///
    /// Raises:
    ///     ConfigError: as for `Config(patch)`; OSError: the file cannot be read.
    #[classmethod]
    fn load(_cls: &Bound<'_, PyType>, path: PathBuf) -> PyResultOf<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            Failure::Py(pyo3::exceptions::PyOSError::new_err(format!(
                "cannot read {}: {e}",
                path.display()
            )))
        })?;
        parse_toml(&text).map_err(|e| match e {
            Failure::Sim(s) => {
                Failure::Py(ConfigError::new_err(format!("in {}: {s}", path.display())))
            }
            other => other,
        })
    }

    /// The whole configuration as TOML text (every field).
    fn to_toml(&self) -> PyResultOf<String> {
        Ok(self.inner.to_toml_string()?)
    }

    /// The whole configuration as a nested dict (every field that is set:
    /// as in TOML, an unset optional field is left out).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let table = toml::Table::try_from(&self.inner)
            .map_err(|e| SlagError::new_err(format!("cannot convert the configuration: {e}")))?;
        to_python(py, &table)
    }

    /// A copy with `patch` merged in (validated).
    fn patched(&self, patch: &Bound<'_, PyAny>) -> PyResultOf<Self> {
        match to_toml(patch, "")? {
            toml::Value::Table(p) => Ok(Self {
                inner: self.inner.patched(p)?,
            }),
            _ => Err(ConfigError::new_err("a configuration patch must be a dict").into()),
        }
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        "slag.Config(<use .to_toml() or .to_dict() to see it>)".into()
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResultOf<(Bound<'py, PyAny>, (String,))> {
        let text = slf.get().inner.to_toml_string()?;
        Ok((slf.get_type().getattr("from_toml")?, (text,)))
    }
}

/// `config` as given to a function: a `Config`, a dict patch, or `None`.
fn config_arg(config: Option<&Bound<'_, PyAny>>) -> PyResultOf<TrialConfig> {
    match config {
        None => Ok(TrialConfig::default()),
        Some(c) if c.is_none() => Ok(TrialConfig::default()),
        Some(c) => match c.cast::<Config>() {
            Ok(cfg) => Ok(cfg.get().inner.clone()),
            Err(_) => Ok(Config::new(Some(c))?.inner),
        },
    }
}

fn contingency_arg(name: &str) -> PyResultOf<Contingency> {
    Contingency::from_str(name).map_err(|_| {
        Failure::Py(ConfigError::new_err(format!(
            "contingency: need \"easy\" or \"hard\", got {name:?}"
        )))
    })
}

/// Everything one box trial reports: per-update traces as numpy arrays,
/// the plans, and the summary. Picklable (through its JSON form, which is
/// also what `slag trial --json` writes).
#[pyclass(module = "slag._slag", frozen)]
pub struct TrialResult {
    inner: SimTrialResult,
}

#[pymethods]
impl TrialResult {
    /// A result from the JSON that `TrialResult.to_json` or
    /// `slag trial --json FILE` wrote.
    ///
    /// Raises:
    ///     ConfigError: the text is not a trial result.
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        serde_json::from_str(text)
            .map(|inner| Self { inner })
            .map_err(|e| ConfigError::new_err(format!("not a trial result: {e}")))
    }

    /// The whole result as JSON (the CLI's `--json` format).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner)
            .map_err(|e| SlagError::new_err(format!("cannot write JSON: {e}")))
    }

    /// Filter updates (1-based; the first scan before any motion is 1), shape `(N,)`.
    #[getter]
    fn update<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let v: Vec<f64> = self.inner.trace.iter().map(|u| u.update as f64).collect();
        vector(py, v).into_any()
    }

    /// Distance from the MAP estimate's target corner to the true one per update (m), `(N,)`.
    #[getter]
    fn map_error_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.trace.iter().map(|u| u.map_error_m).collect()).into_any()
    }

    /// `Θ(b, r, x_g)` per update, `(N,)`.
    #[getter]
    fn goal_probability<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(
            py,
            self.inner
                .trace
                .iter()
                .map(|u| u.goal_probability)
                .collect(),
        )
        .into_any()
    }

    /// The MAP estimate `(s, dx, dy, dθ)` per update, `(N, 4)`.
    #[getter]
    fn map_estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows: Vec<[f64; 4]> = self.inner.trace.iter().map(|u| u.map).collect();
        rows_array(py, &rows, 4, "map_estimate")
    }

    /// The hypothesis of the plan being executed per update (NaN before the first plan), `(N, 4)`.
    #[getter]
    fn hypothesis<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows: Vec<[f64; 4]> = self
            .inner
            .trace
            .iter()
            .map(|u| u.hypothesis.unwrap_or([f64::NAN; 4]))
            .collect();
        rows_array(py, &rows, 4, "hypothesis")
    }

    /// The paddle tip per update (world frame, m), `(N, 2)`.
    #[getter]
    fn tip<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows: Vec<[f64; 2]> = self.inner.trace.iter().map(|u| u.tip).collect();
        rows_array(py, &rows, 2, "tip")
    }

    /// The laser scan's ranges per update (m), `(N, rays)`.
    #[getter]
    fn scans<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows: Vec<&[f64]> = self.inner.trace.iter().map(|u| u.scan.as_slice()).collect();
        rows_array(py, &rows, 0, "scans")
    }

    /// One dict per plan: `index`, `after_update`, `samples` `(k, 6)`,
    /// `actions` `(T-1, 2)`, `nominal_tip_path` `(T, 2)`, `cost`, `status`,
    /// `iterations`, `end`, `steps_executed`.
    #[getter]
    fn plans<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.inner
            .plans
            .iter()
            .map(|p| {
                let d = to_python(py, p)?;
                let dict = d.cast::<PyDict>()?;
                dict.set_item("samples", rows_array(py, &p.samples, 6, "samples")?)?;
                dict.set_item("actions", rows_array(py, &p.actions, 2, "actions")?)?;
                dict.set_item(
                    "nominal_tip_path",
                    rows_array(py, &p.nominal_tip_path, 2, "nominal_tip_path")?,
                )?;
                Ok(d)
            })
            .collect()
    }

    /// The summary as a dict (`final_error_m`, `success`, `filter_updates`,
    /// `replans`, `pushes`, `termination`, `goal_probability`, `wall`, ...).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.summary)
    }

    fn __len__(&self) -> usize {
        self.inner.trace.len()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let s = &self.inner.summary;
        format!(
            "slag.TrialResult({} seed {}: final error {:.4} m, success {}, {} updates, {} re-plans)",
            s.contingency, s.seed, s.final_error_m, s.success, s.filter_updates, s.replans
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = slf.get().to_json()?;
        Ok((slf.get_type().getattr("from_json")?, (text,)))
    }
}

/// Runs one box trial (the GIL is released while it runs).
///
/// Args:
///     config: a `Config`, a dict patch over the defaults, or `None`.
///     seed: the trial's seed; the result is a pure function of config and seed.
///     contingency: `"easy"` or `"hard"`.
///
/// Returns:
///     TrialResult: traces, plans and summary.
///
/// Raises:
///     ConfigError: a bad configuration or contingency. SimulationError,
///     SolverError: the trial failed.
#[pyfunction]
#[pyo3(signature = (config = None, seed = 0, *, contingency = "easy"))]
pub fn run_trial(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    seed: u64,
    contingency: &str,
) -> PyResultOf<TrialResult> {
    let config = config_arg(config)?;
    let contingency = contingency_arg(contingency)?;
    let inner = without_gil(py, || Ok(sim_run_trial(&config, contingency, seed)?))?;
    Ok(TrialResult { inner })
}

/// Reports finished trials to a Python callable; its first exception is
/// kept and raised after the run.
struct PyProgress {
    callback: Option<Py<PyAny>>,
    error: Mutex<Option<PyErr>>,
}

impl Progress for PyProgress {
    fn trial_done(&self, summary: &TrialSummary, cached: bool) {
        let Some(cb) = &self.callback else { return };
        Python::attach(|py| {
            let outcome = to_python(py, summary).and_then(|s| cb.bind(py).call1((s, cached)));
            if let Err(e) = outcome
                && let Ok(mut slot) = self.error.lock()
            {
                slot.get_or_insert(e);
            }
        });
    }
}

/// Runs the paper's experiment: seeds `0..trials` for each contingency on
/// `jobs` threads, each trial written to `out` as it finishes (a re-run
/// skips finished trials), then the summary files (GIL released).
///
/// Args:
///     config: a `Config`, a dict patch, or `None`.
///     out: the output directory.
///     trials: trials per contingency.
///     contingencies: names, in order.
///     jobs: worker threads.
///     progress: `progress(summary: dict, cached: bool)` after each trial.
///
/// Returns:
///     dict: `{"trials": [summary dicts], "summary": the experiment summary}`.
#[pyfunction]
#[pyo3(signature = (config = None, *, out, trials = 12, contingencies = vec!["easy".to_string(), "hard".to_string()], jobs = 1, progress = None))]
pub fn run_experiment<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    out: PathBuf,
    trials: u64,
    contingencies: Vec<String>,
    jobs: usize,
    progress: Option<Py<PyAny>>,
) -> PyResultOf<Bound<'py, PyAny>> {
    let config = config_arg(config)?;
    let contingencies = contingencies
        .iter()
        .map(|c| contingency_arg(c))
        .collect::<PyResultOf<Vec<_>>>()?;
    let plan = ExperimentPlan {
        config: config.clone(),
        contingencies,
        trials,
        jobs,
        out: out.clone(),
    };
    let reporter = PyProgress {
        callback: progress,
        error: Mutex::new(None),
    };
    let (all, summary) = without_gil(py, || {
        let all = sim_run_experiment(&plan, &reporter)?;
        let summary = summarise(&config, &all, &out)?;
        Ok((all, summary))
    })?;
    if let Some(e) = reporter.error.into_inner().ok().flatten() {
        return Err(e.into());
    }
    guarded(|| {
        let d = PyDict::new(py);
        d.set_item("trials", to_python(py, &all)?)?;
        d.set_item("summary", to_python(py, &summary)?)?;
        Ok(d.into_any())
    })
}

/// The default configuration as TOML text (what `slag config` prints).
#[pyfunction]
pub fn default_config_toml() -> PyResultOf<String> {
    Ok(TrialConfig::default().to_toml_string()?)
}
