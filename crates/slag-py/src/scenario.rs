//! The box scenario: a trial configuration, one trial, the experiment.

use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyType};
use slag_sim::Contingency;
use slag_sim::experiment::{
    ExperimentPlan, Progress, run_experiment as sim_run_experiment, summarise,
};
use slag_sim::geometry::BoxPose;
use slag_sim::trial::{
    TrialConfig, TrialResult as SimTrialResult, TrialSink, TrialSummary, run_trial_observed,
};

use crate::convert::{
    first_seed_arg, from_toml, jobs_arg, rows_array, seed_arg, to_python, to_toml, trials_arg,
    type_name, vector,
};
use crate::errors::{ConfigError, DimensionError, Failure, PyResultOf, SlagError, guarded};
use crate::interrupt::interruptible;

/// The belief's coordinates, in state order: the keys of
/// `TrialResult.marginals` and `TrialResult.marginal_centres`.
const COORDINATES: [&str; 4] = ["s", "dx", "dy", "dtheta"];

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
                    return Err(not_a_patch(p));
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
    ///     ConfigError: as for `Config(patch)`, or the file is not UTF-8 text.
    ///     OSError: the file cannot be read, as `open()` raises it (not a
    ///         `SlagError`): `FileNotFoundError`, `PermissionError`,
    ///         `IsADirectoryError`, ..., with `filename` set.
    #[classmethod]
    fn load(cls: &Bound<'_, PyType>, path: PathBuf) -> PyResultOf<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| read_error(cls.py(), &path, e))?;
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
        let table = toml::Value::try_from(&self.inner)
            .map_err(|e| SlagError::new_err(format!("cannot convert the configuration: {e}")))?;
        from_toml(py, &table)
    }

    /// A copy with `patch` merged in (validated).
    fn patched(&self, patch: &Bound<'_, PyAny>) -> PyResultOf<Self> {
        match to_toml(patch, "")? {
            toml::Value::Table(p) => Ok(Self {
                inner: self.inner.patched(p)?,
            }),
            _ => Err(not_a_patch(patch)),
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

/// The error for a configuration file that cannot be read: the `OSError`
/// subclass Python's `open()` would raise (`OSError(errno, strerror,
/// filename)` picks it), or a `ConfigError` for text that is not UTF-8.
fn read_error(py: Python<'_>, path: &std::path::Path, e: std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::InvalidData {
        return ConfigError::new_err(format!("in {}: not UTF-8 text ({e})", path.display())).into();
    }
    let Some(errno) = e.raw_os_error() else {
        return pyo3::exceptions::PyOSError::new_err(format!(
            "cannot read {}: {e}",
            path.display()
        ))
        .into();
    };
    let strerror = py
        .import("os")
        .and_then(|os| os.call_method1("strerror", (errno,)))
        .and_then(|s| s.extract::<String>())
        .unwrap_or_else(|_| e.to_string());
    pyo3::exceptions::PyOSError::new_err((errno, strerror, path.as_os_str().to_owned())).into()
}

/// The error for a configuration argument that is not a dict patch.
fn not_a_patch(given: &Bound<'_, PyAny>) -> Failure {
    ConfigError::new_err(format!(
        "a configuration patch must be a dict (or a slag.Config), got {}",
        type_name(given)
    ))
    .into()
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
/// the plans, the summary, the true scene and the fitted front line.
/// Picklable (through its JSON form, which is also what `slag trial
/// --json` writes, and the configuration when it is known).
#[pyclass(module = "slag._slag", frozen)]
pub struct TrialResult {
    inner: SimTrialResult,
    /// The configuration the trial ran with, when known (`run_trial`, or
    /// given to `from_json`).
    config: Option<TrialConfig>,
}

impl TrialResult {
    /// A `(N,)` array of `f(record)` per update.
    fn per_update<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&slag_sim::trial::UpdateRecord) -> f64,
    ) -> Bound<'py, PyAny> {
        vector(py, self.inner.trace.iter().map(f).collect()).into_any()
    }

    /// The corners `(N, 2)` and angles `(N,)` of a box's true pose per
    /// update (NaN where a record carries no truth).
    fn poses<'py>(
        &self,
        py: Python<'py>,
        pose: impl Fn(&slag_sim::trial::UpdateRecord) -> Option<BoxPose>,
        what: &str,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let poses: Vec<Option<BoxPose>> = self.inner.trace.iter().map(pose).collect();
        let corners: Vec<[f64; 2]> = poses
            .iter()
            .map(|p| p.map_or([f64::NAN; 2], |p| [p.corner.x, p.corner.y]))
            .collect();
        let angles: Vec<f64> = poses
            .iter()
            .map(|p| p.map_or(f64::NAN, |p| p.angle_rad))
            .collect();
        Ok((
            rows_array(py, &corners, 2, what)?,
            vector(py, angles).into_any(),
        ))
    }
}

/// What `TrialResult.__reduce__` returns: `from_json` and its arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (String, Option<Config>));

/// Replaces `dict[key]` (a JSON `[x, y]` list) by a `(2,)` numpy array.
fn point_item(py: Python<'_>, dict: &Bound<'_, PyDict>, key: &str, xy: [f64; 2]) -> PyResult<()> {
    dict.set_item(key, vector(py, xy.to_vec()))
}

#[pymethods]
impl TrialResult {
    /// A result from the JSON that `TrialResult.to_json` or
    /// `slag trial --json FILE` wrote.
    ///
    /// Raises:
    ///     ConfigError: the text is not a trial result.
    ///
    /// Args:
    ///     text: the JSON.
    ///     config: the `Config` the trial ran with (`None`: unknown), used
    ///         by `marginal_centres`.
    #[classmethod]
    #[pyo3(signature = (text, config = None))]
    fn from_json(
        _cls: &Bound<'_, PyType>,
        text: &str,
        config: Option<PyRef<'_, Config>>,
    ) -> PyResult<Self> {
        serde_json::from_str(text)
            .map(|inner| Self {
                inner,
                config: config.map(|c| c.inner.clone()),
            })
            .map_err(|e| ConfigError::new_err(format!("not a trial result: {e}")))
    }

    /// The `Config` the trial ran with (`None` when unknown: a result read
    /// by `from_json` without one).
    #[getter]
    fn config(&self) -> Option<Config> {
        self.config.clone().map(|inner| Config { inner })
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

    /// Simulated time of each update's scan (s), `(N,)`: 0 for the first
    /// scan, then one control step (`scenario.control.dt_s`) per update.
    #[getter]
    fn time_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.per_update(py, |u| u.time_s)
    }

    /// The target's true front-left corner per update (world frame, m),
    /// `(N, 2)`; NaN where a record carries no truth.
    #[getter]
    fn true_target_corner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.poses(py, |u| u.true_target, "true_target_corner")?.0)
    }

    /// The target's true angle per update (rad, from the world `x` axis),
    /// `(N,)`; NaN where a record carries no truth.
    #[getter]
    fn true_target_angle<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.poses(py, |u| u.true_target, "true_target_angle")?.1)
    }

    /// The occluder's true front-right corner per update (world frame, m),
    /// `(N, 2)`; NaN where a record carries no truth.
    #[getter]
    fn true_occluder_corner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self
            .poses(py, |u| u.true_occluder, "true_occluder_corner")?
            .0)
    }

    /// The occluder's true angle per update (rad, from the world `x` axis),
    /// `(N,)`; NaN where a record carries no truth.
    #[getter]
    fn true_occluder_angle<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self
            .poses(py, |u| u.true_occluder, "true_occluder_angle")?
            .1)
    }

    /// Whether the paddle pushed on the occluder during the control step
    /// before each update's scan (never for the first scan), `(N,)` bool.
    #[getter]
    fn pushing_occluder<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let v: Vec<bool> = self
            .inner
            .trace
            .iter()
            .map(|u| u.pushing_occluder)
            .collect();
        PyArray1::from_vec(py, v).into_any()
    }

    /// The belief's marginal over each uncertain coordinate after each
    /// update: a dict `"s"`, `"dx"`, `"dy"`, `"dtheta"` -> `(N, bins)` array
    /// of bin probabilities, bins in the order of `marginal_centres()`
    /// (`(N, 0)` for a result recorded without marginals).
    ///
    /// Raises:
    ///     DimensionError: a coordinate's marginals differ in length between updates.
    #[getter]
    fn marginals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (d, name) in COORDINATES.iter().enumerate() {
            let rows: Vec<&[f64]> = self
                .inner
                .trace
                .iter()
                .map(|u| u.marginals.get(d).map_or(&[][..], Vec::as_slice))
                .collect();
            dict.set_item(
                *name,
                rows_array(py, &rows, 0, &format!("marginals[{name:?}]"))?,
            )?;
        }
        Ok(dict)
    }

    /// The bin centres of the marginals: a dict `"s"`, `"dx"`, `"dy"`,
    /// `"dtheta"` -> `(bins,)` array (m, m, m, rad), from the histogram
    /// grid (`scenario.filter.grid`) of `config`.
    ///
    /// Args:
    ///     config: a `Config` or dict patch; `None`: the configuration the
    ///         trial ran with (`TrialResult.config`).
    ///
    /// Raises:
    ///     ConfigError: `config` is `None` and the result does not know its
    ///         configuration, or a bad `config`.
    ///     DimensionError: the grid's bin counts differ from the recorded marginals'.
    #[pyo3(signature = (config = None))]
    fn marginal_centres<'py>(
        &self,
        py: Python<'py>,
        config: Option<&Bound<'py, PyAny>>,
    ) -> PyResultOf<Bound<'py, PyDict>> {
        let config = match config.filter(|c| !c.is_none()) {
            Some(c) => config_arg(Some(c))?,
            None => self.config.clone().ok_or_else(|| {
                Failure::Py(ConfigError::new_err(
                    "this result does not know the configuration it ran with \
                     (read from JSON without one): pass config=",
                ))
            })?,
        };
        let grid = config.scenario.filter.grid.to_grid()?;
        let dict = PyDict::new(py);
        for (d, name) in COORDINATES.iter().enumerate() {
            let centres = grid.axis_centres(d)?;
            let recorded = self.inner.trace.first().and_then(|u| u.marginals.get(d));
            if let Some(p) = recorded
                && p.len() != centres.len()
            {
                return Err(DimensionError::new_err(format!(
                    "marginal_centres[{name:?}]: the grid has {} bins, the recorded marginals {}",
                    centres.len(),
                    p.len()
                ))
                .into());
            }
            dict.set_item(*name, vector(py, centres))?;
        }
        Ok(dict)
    }

    /// The scene drawn for the trial, as a dict: `contingency`, `target`
    /// and `occluder` (each `anchor`, `corner` `(2,)` array in the world
    /// frame (m), `angle_rad`), `target_size` and `occluder_size`
    /// (`width_m`, `depth_m`), `physics`. The boxes' initial poses.
    #[getter]
    fn scene<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let scene = &self.inner.scene;
        let d = to_python(py, scene)?;
        let dict = d.cast::<PyDict>()?;
        for (key, pose) in [("target", &scene.target), ("occluder", &scene.occluder)] {
            if let Some(item) = dict.get_item(key)? {
                point_item(
                    py,
                    item.cast::<PyDict>()?,
                    "corner",
                    [pose.corner.x, pose.corner.y],
                )?;
            }
        }
        Ok(d)
    }

    /// The target's front-face line fitted on the first scan, as a dict:
    /// `origin` `(2,)` array (world frame, m) and `angle_rad`. The belief's
    /// `s` places the target's front-left corner at
    /// `origin + s * (cos(angle_rad), sin(angle_rad))`, until a
    /// re-localisation (see `relocalisations`).
    #[getter]
    fn line<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        line_dict(py, &self.inner.line)
    }

    /// The re-localisations (`planner.relocalise`), in order, as dicts:
    /// `after_update` (records after that 1-based update are on the new
    /// line) and `line` (as `line`). Empty unless the option is on.
    #[getter]
    fn relocalisations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for r in &self.inner.relocalisations {
            let d = PyDict::new(py);
            d.set_item("after_update", r.after_update)?;
            d.set_item("line", line_dict(py, &r.line)?)?;
            out.append(d)?;
        }
        Ok(out)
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

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        let text = slf.get().to_json()?;
        Ok((
            slf.get_type().getattr("from_json")?,
            (text, slf.get().config()),
        ))
    }
}

/// Runs one box trial (the GIL is released while it runs; Ctrl-C stops it
/// after the filter update under way and raises `KeyboardInterrupt`).
///
/// Args:
///     config: a `Config`, a dict patch over the defaults, or `None`.
///     seed: the trial's seed, a non-negative integer; the result is a
///         pure function of config and seed.
///     contingency: `"easy"` or `"hard"`.
///
/// Returns:
///     TrialResult: traces, plans and summary.
///
/// Raises:
///     ConfigError: a bad configuration, seed or contingency.
///     SimulationError, SolverError: the trial failed.
#[pyfunction]
#[pyo3(signature = (config = None, seed = 0, *, contingency = "easy"))]
pub fn run_trial(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = seed_arg)] seed: u64,
    contingency: &str,
) -> PyResultOf<TrialResult> {
    let config = config_arg(config)?;
    let contingency = contingency_arg(contingency)?;
    let stop = AtomicBool::new(false);
    let inner = interruptible(py, &stop, || {
        Ok(run_trial_observed(
            &config,
            contingency,
            seed,
            &mut StopFlag(&stop),
        )?)
    })?;
    Ok(TrialResult {
        inner,
        config: Some(config),
    })
}

/// A trial's sink that stops it once `interruptible` has seen a signal.
struct StopFlag<'a>(&'a AtomicBool);

impl TrialSink for StopFlag<'_> {
    fn interrupted(&mut self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// Reports finished trials to a Python callable; its first exception is
/// kept and raised after the run. `stop` (set on a signal) stops the run.
struct PyProgress {
    callback: Option<Py<PyAny>>,
    error: Mutex<Option<PyErr>>,
    stop: AtomicBool,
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

    /// A note (a finished trial's record that cannot be used, say) is a
    /// Python `RuntimeWarning`.
    fn note(&self, message: &str) {
        Python::attach(|py| {
            let text = std::ffi::CString::new(message.replace('\0', " ")).unwrap_or_default();
            let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
            if let Err(e) = PyErr::warn(py, category.as_any(), &text, 1)
                && let Ok(mut slot) = self.error.lock()
            {
                slot.get_or_insert(e);
            }
        });
    }

    fn interrupted(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }
}

/// Runs the paper's experiment: seeds `first_seed..first_seed + trials`
/// (`0..trials` by default) for each contingency on
/// `jobs` threads, each trial written to `out` as it finishes (a re-run
/// skips finished trials; an `out` holding another configuration's trials
/// is a `ConfigError`), then the summary files (GIL released). Ctrl-C stops
/// the running trials after their filter update under way, starts no new
/// one and raises `KeyboardInterrupt`; the finished trials stay in `out`
/// for a re-run to skip.
///
/// Args:
///     config: a `Config`, a dict patch, or `None`.
///     out: the output directory.
///     trials: trials per contingency (at least 1).
///     first_seed: the first seed (0, the paper's experiment; non-negative).
///     contingencies: names, in order.
///     jobs: worker threads (at least 1).
///     progress: `progress(summary: dict, cached: bool)` after each trial.
///
/// Returns:
///     dict: `{"trials": [summary dicts], "summary": the experiment summary}`;
///     the summary is `summary.json`'s: `contingencies` (per name, the
///     trials, `success_rate` and its `success_interval_95`, medians) and
///     `paper_claims` (each of the paper's claims, `holds` True / False /
///     None, with its numbers).
#[pyfunction]
#[allow(clippy::too_many_arguments)] // (Python keyword arguments)
#[pyo3(signature = (config = None, *, out, trials = 12, first_seed = 0, contingencies = vec!["easy".to_string(), "hard".to_string()], jobs = 1, progress = None))]
pub fn run_experiment<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    out: PathBuf,
    #[pyo3(from_py_with = trials_arg)] trials: u64,
    #[pyo3(from_py_with = first_seed_arg)] first_seed: u64,
    contingencies: Vec<String>,
    #[pyo3(from_py_with = jobs_arg)] jobs: usize,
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
        first_seed,
        jobs,
        out: out.clone(),
    };
    let reporter = PyProgress {
        callback: progress,
        error: Mutex::new(None),
        stop: AtomicBool::new(false),
    };
    let (all, summary) = interruptible(py, &reporter.stop, || {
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

/// A front line as a dict: `origin` `(2,)` array and `angle_rad`.
fn line_dict<'py>(
    py: Python<'py>,
    line: &slag_sim::robot::FrontLine,
) -> PyResult<Bound<'py, PyAny>> {
    let d = to_python(py, line)?;
    point_item(
        py,
        d.cast::<PyDict>()?,
        "origin",
        [line.origin.x, line.origin.y],
    )?;
    Ok(d)
}
