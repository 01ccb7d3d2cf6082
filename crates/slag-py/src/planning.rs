//! DirTran, `CreatePlan` and the re-planning controller on any model
//! (Python-defined or the Rust step-edge domain).

use std::ops::ControlFlow;

use nalgebra::DVector;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::{
    BayesFilter, Belief, GaussianTracking, HistogramFilter, ParticleFilter, ParticleFilterSettings,
    UncertainMotion,
};
use slag_core::model::Dynamics;
use slag_core::nlp::{SqpSettings, SqpStatus};
use slag_core::planner::{
    Controller, ControllerSettings, DirTranRequest, DirTranSolution, Observer, Plan, PlanEnd,
    Planner, PlannerSettings, Transcription, UpdateEvent, WeightForm, check_plan_size,
    solve_dirtran_observed,
};

use crate::beliefs::{HistogramBelief, ParticleBelief};
use crate::convert::{
    array, horizon_arg, read_matrix, read_vector, rows_array, seed_arg, settings_from, to_python,
    vector,
};
use crate::errors::{ConfigError, DimensionError, PyResultOf, SlagError, without_gil};
use crate::interrupt::keep_signal;
use crate::models::{AnyModel, PyWorld};
use crate::nlp::status_name;

/// A solve, owned, for conversion to Python once the GIL is back.
struct SolveData {
    actions: Vec<Vec<f64>>,
    states: Vec<f64>,
    k: usize,
    t: usize,
    n: usize,
    log_weights: Vec<Vec<f64>>,
    confusion: Vec<f64>,
    cost: f64,
    goal_error: f64,
    goal_directed: bool,
    status: &'static str,
    message: String,
    iterations: usize,
}

impl SolveData {
    fn from(s: &DirTranSolution) -> Self {
        let states = &s.evaluation.states;
        let k = states.len();
        let t = states.first().map_or(0, |v| v.len());
        let n = states
            .first()
            .and_then(|v| v.first())
            .map_or(0, |x| x.len());
        let (status, message) = status_name(&s.sqp.status);
        SolveData {
            actions: s.actions.iter().map(|u| u.as_slice().to_vec()).collect(),
            states: states
                .iter()
                .flatten()
                .flat_map(|x| x.iter().copied())
                .collect(),
            k,
            t,
            n,
            log_weights: s.evaluation.log_weights.clone(),
            confusion: s.evaluation.confusion.clone(),
            cost: s.evaluation.cost,
            goal_error: s.goal_error,
            goal_directed: s.goal_directed,
            status,
            message,
            iterations: s.sqp.iterations,
        }
    }

    fn to_dict<'py>(&self, py: Python<'py>, m: usize) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("actions", rows_array(py, &self.actions, m, "actions")?)?;
        d.set_item(
            "states",
            array(py, self.states.clone(), &[self.k, self.t, self.n])?,
        )?;
        d.set_item(
            "log_weights",
            rows_array(py, &self.log_weights, self.t, "log_weights")?,
        )?;
        d.set_item("confusion", vector(py, self.confusion.clone()))?;
        d.set_item("cost", self.cost)?;
        d.set_item("goal_error", self.goal_error)?;
        d.set_item("goal_directed", self.goal_directed)?;
        d.set_item("status", self.status)?;
        d.set_item("message", &self.message)?;
        d.set_item("converged", self.status == "converged")?;
        d.set_item("iterations", self.iterations)?;
        Ok(d)
    }
}

/// A plan, owned.
struct PlanData {
    samples: Vec<Vec<f64>>,
    chosen: SolveData,
    solves: usize,
    nominal_goal_probability: Option<f64>,
    end: Option<PlanEnd>,
    steps_executed: usize,
}

impl PlanData {
    fn from<B>(plan: &Plan<B>) -> Self {
        PlanData {
            samples: plan.samples.iter().map(|s| s.as_slice().to_vec()).collect(),
            chosen: SolveData::from(plan.chosen_solve()),
            solves: plan.solves.len(),
            nominal_goal_probability: plan.nominal_goal_probability,
            end: None,
            steps_executed: 0,
        }
    }

    fn to_dict<'py>(&self, py: Python<'py>, m: usize, n: usize) -> PyResult<Bound<'py, PyDict>> {
        let d = self.chosen.to_dict(py, m)?;
        d.set_item("samples", rows_array(py, &self.samples, n, "samples")?)?;
        let hypothesis = self.samples.first().cloned().unwrap_or_default();
        d.set_item("hypothesis", vector(py, hypothesis))?;
        d.set_item("solves", self.solves)?;
        d.set_item("nominal_goal_probability", self.nominal_goal_probability)?;
        d.set_item("end", self.end.map(|e| to_python(py, &e)).transpose()?)?;
        d.set_item("steps_executed", self.steps_executed)?;
        Ok(d)
    }
}

fn samples_arg(obj: &Bound<'_, PyAny>, n: usize) -> PyResultOf<Vec<DVector<f64>>> {
    let (values, k, _) = read_matrix(obj, "samples", None, Some(n))?;
    if k < 2 {
        return Err(ConfigError::new_err(format!(
            "samples: need the hypothesis and at least one more state, got {k}"
        ))
        .into());
    }
    Ok(values
        .chunks_exact(n)
        .map(DVector::from_column_slice)
        .collect())
}

fn transcription_arg(name: &str) -> PyResultOf<Transcription> {
    match name {
        "shooting" => Ok(Transcription::Shooting),
        "direct" => Ok(Transcription::Direct),
        other => Err(ConfigError::new_err(format!(
            "transcription: need \"shooting\" or \"direct\", got {other:?}"
        ))
        .into()),
    }
}

/// Solves one direct transcription `DirTran(x¹..x^k, [x_g,] T)` (Problem 1
/// of the paper) from the given samples (GIL released).
///
/// Args:
///     model: a Python model or `StepEdgeModel()`.
///     samples: whole states `(k, n)`, row 0 the hypothesis.
///     horizon: `T` knots (`T - 1` actions).
///     action_cost: `α`.
///     goal: impose the goal constraint on the hypothesis.
///     initial_actions: `(T - 1, m)` start (zeros by default).
///     transcription: `"shooting"` or `"direct"`.
///     sqp: a dict of SQP settings.
///     region_scale: `(n,)` region lengths `S` of `Γ`, or `None` (`S = I`).
///
/// Returns:
///     dict: `actions` `(T-1, m)`, `states` `(k, T, n)`, `log_weights`
///     `(k, T)`, `confusion` `(T,)`, `cost`, `goal_error` (`‖g(x)‖∞` of the
///     hypothesis's rolled-out final state when `goal`, else 0: an
///     information plan has no goal to miss), `status`, `converged`,
///     `iterations`.
///
/// Raises:
///     KeyboardInterrupt: Ctrl-C (checked after each SQP iteration).
#[pyfunction]
#[pyo3(signature = (model, samples, *, horizon = 20, action_cost = 0.5, goal = true, initial_actions = None, transcription = "shooting", sqp = None, region_scale = None))]
#[allow(clippy::too_many_arguments)]
pub fn solve_dirtran<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    samples: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = horizon_arg)] horizon: usize,
    action_cost: f64,
    goal: bool,
    initial_actions: Option<&Bound<'py, PyAny>>,
    transcription: &str,
    sqp: Option<&Bound<'py, PyAny>>,
    region_scale: Option<&Bound<'py, PyAny>>,
) -> PyResultOf<Bound<'py, PyDict>> {
    let model = AnyModel::from_object(model)?;
    let n = model.layout().dim();
    let m = model.action_dim();
    let samples = samples_arg(samples, n)?;
    check_plan_size(samples.len(), horizon)?;
    let initial: Vec<DVector<f64>> = match initial_actions {
        Some(a) => {
            let (v, _, _) = read_matrix(a, "initial_actions", Some(horizon - 1), Some(m))?;
            v.chunks_exact(m).map(DVector::from_column_slice).collect()
        }
        None => vec![DVector::zeros(m); horizon - 1],
    };
    let sqp: SqpSettings = settings_from(sqp, "SQP settings")?;
    let region = match region_scale {
        Some(r) if !r.is_none() => Some(read_vector(r, "region_scale", Some(n))?),
        _ => None,
    };
    let transcription = transcription_arg(transcription)?;
    let data = without_gil(py, || {
        let request = DirTranRequest {
            dynamics: &model,
            observation: &model,
            goal: goal.then_some(&model),
            samples: &samples,
            horizon,
            action_cost,
            transcription,
            weight_form: WeightForm::Log,
            sqp: &sqp,
            region_scale: region.as_deref(),
        };
        let mut signal = None;
        let solution = solve_dirtran_observed(&request, &initial, &mut |_| {
            if keep_signal(&mut signal) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })?;
        match signal {
            Some(error) => Err(error.into()),
            None => Ok(SolveData::from(&solution)),
        }
    })?;
    Ok(data.to_dict(py, m)?)
}

/// The filter of a belief: which kind, over the Gaussian tracking model
/// built from the planning model.
type Tracking = GaussianTracking<AnyModel, AnyModel>;

/// The filter's model from the planning one; `outliers = (weight, density)`
/// makes its likelihood robust (`GaussianTracking::with_outliers`).
fn tracking(
    model: &AnyModel,
    static_world: bool,
    outliers: Option<(f64, f64)>,
) -> PyResultOf<Tracking> {
    let motion = if static_world {
        UncertainMotion::Static
    } else {
        UncertainMotion::Dynamics
    };
    let t = GaussianTracking::new(model.clone(), model.clone(), motion)?;
    Ok(match outliers {
        Some((weight, density)) => t.with_outliers(weight, density)?,
        None => t,
    })
}

fn known_arg(obj: &Bound<'_, PyAny>, model: &AnyModel) -> PyResultOf<Vec<f64>> {
    let known = read_vector(obj, "known", Some(model.layout().known))?;
    slag_core::error::check_finite("known", &known)?;
    Ok(known)
}

fn check_belief_dim(model: &AnyModel, d: usize) -> PyResultOf<()> {
    let want = model.layout().uncertain;
    if d != want {
        return Err(DimensionError::new_err(format!(
            "belief: the model's uncertain part has {want} dimensions, the belief {d}"
        ))
        .into());
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn plan_with<F: BayesFilter + Sync>(
    py: Python<'_>,
    model: &AnyModel,
    filter: &F,
    belief: &F::Belief,
    known: &[f64],
    settings: PlannerSettings,
    seed: u64,
    radius: f64,
    omega: f64,
) -> PyResultOf<PlanData>
where
    F::Belief: Send + Sync,
{
    without_gil(py, || {
        let planner = Planner::new(model, model, model, filter, settings)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let samples = planner.draw_samples(belief, known, &mut rng)?;
        let mut signal = None;
        let horizon = planner.settings().horizon;
        let plan = planner.create_plan_until(
            belief,
            samples,
            None,
            radius,
            omega,
            true,
            horizon,
            &mut || keep_signal(&mut signal),
        )?;
        match (plan, signal) {
            (_, Some(error)) => Err(error.into()),
            (Some(plan), None) => Ok(PlanData::from(&plan)),
            (None, None) => {
                Err(SlagError::new_err("internal: a plan stopped without a signal").into())
            }
        }
    })
}

/// `CreatePlan` (Algorithm 2): draws the hypothesis (the belief's mode)
/// and `k - 1` samples with a `ChaCha8(seed)` stream, solves the
/// goal-directed DirTran and, if its nominal final belief is not confident
/// and `information_plans` is on, an information-gathering one (GIL released).
///
/// Args:
///     model: a Python model or `StepEdgeModel()`.
///     belief: a `HistogramBelief` or `ParticleBelief` over the uncertain part.
///     known: the robot's known state, `(known_dim,)`.
///     settings: a dict of planner settings, any subset of
///         `default_settings("planner")`'s keys (`samples`, `horizon`, ...;
///         docs/settings.md says what each means).
///     seed: the sampling stream's seed (a non-negative integer).
///     goal_radius, goal_probability: `r` (finite, `> 0`) and `ω`
///         (`0 < ω ≤ 1`) of `Θ`.
///     static_world: the uncertain part never moves (skip process updates).
///     outliers: `(weight, density)`: the filter's likelihood becomes
///         `(1 - weight) N(z; h(x), Q) + weight * density`, so that one wild
///         reading cannot move the belief far (`None`: the Gaussian alone).
///     filter: a dict of particle-filter settings (particle beliefs), or
///         `{"skip_below": r}` (histogram beliefs: a measurement update
///         skips the cells below `r` of the most probable one's
///         probability; default 0, every cell).
///
/// Returns:
///     dict: the chosen solve (as `solve_dirtran`) plus `samples`,
///     `hypothesis`, `solves`, `nominal_goal_probability`.
///
/// Raises:
///     ConfigError: a bad setting, `goal_radius`, `goal_probability` or
///     `seed`. DimensionError: `known` or the belief does not fit the model.
///     SolverError: no plan could be made. Any exception a model raises,
///     as itself. KeyboardInterrupt: Ctrl-C (planning checks for it after
///     each SQP iteration: a long horizon can take minutes).
#[pyfunction]
#[pyo3(signature = (model, belief, known, *, settings = None, seed = 0, goal_radius = 0.01, goal_probability = 0.5, static_world = true, filter = None, outliers = None))]
#[allow(clippy::too_many_arguments)]
pub fn create_plan<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    belief: &Bound<'py, PyAny>,
    known: &Bound<'py, PyAny>,
    settings: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = seed_arg)] seed: u64,
    goal_radius: f64,
    goal_probability: f64,
    static_world: bool,
    filter: Option<&Bound<'py, PyAny>>,
    outliers: Option<(f64, f64)>,
) -> PyResultOf<Bound<'py, PyDict>> {
    let model = AnyModel::from_object(model)?;
    let known = known_arg(known, &model)?;
    let settings: PlannerSettings = settings_from(settings, "planner settings")?;
    let (m, n) = (model.action_dim(), model.layout().dim());
    let plan = if let Ok(h) = belief.cast::<HistogramBelief>() {
        let b = &h.get().inner;
        check_belief_dim(&model, b.dim())?;
        let f = skip_below(
            HistogramFilter::new(tracking(&model, static_world, outliers)?, b.grid().clone())?,
            filter,
        )?;
        plan_with(
            py,
            &model,
            &f,
            b,
            &known,
            settings,
            seed,
            goal_radius,
            goal_probability,
        )?
    } else if let Ok(p) = belief.cast::<ParticleBelief>() {
        let b = &p.get().inner;
        check_belief_dim(&model, b.dim())?;
        let fs: ParticleFilterSettings = settings_from(filter, "particle filter settings")?;
        let f = ParticleFilter::new(tracking(&model, static_world, outliers)?, fs)?;
        plan_with(
            py,
            &model,
            &f,
            b,
            &known,
            settings,
            seed,
            goal_radius,
            goal_probability,
        )?
    } else {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "belief: need a slag.HistogramBelief or slag.ParticleBelief",
        )
        .into());
    };
    Ok(plan.to_dict(py, m, n)?)
}

/// The histogram filter's settings from Python (`filter=` with a
/// histogram belief).
#[derive(Debug, Default, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
struct HistogramSettings {
    /// `HistogramFilter::skip_negligible`'s fraction (0: none).
    skip_below: f64,
}

fn histogram_settings(filter: Option<&Bound<'_, PyAny>>) -> PyResultOf<HistogramSettings> {
    Ok(settings_from(filter, "histogram filter settings")?)
}

/// `filter` with `filter={"skip_below": r}` applied; a bad `r` is the
/// core's error, named by its Python key.
fn skip_below<M: slag_core::belief::TrackingModel>(
    filter: HistogramFilter<M>,
    settings: Option<&Bound<'_, PyAny>>,
) -> PyResultOf<HistogramFilter<M>> {
    let r = histogram_settings(settings)?.skip_below;
    Ok(filter.skip_negligible(r).map_err(|e| match e {
        slag_core::Error::InvalidArgument { reason, .. } => slag_core::Error::InvalidArgument {
            field: "filter[\"skip_below\"]".into(),
            reason,
        },
        other => other,
    })?)
}

/// Records plans and updates of a controller run, and calls the user's
/// `on_update` after each update (a truthy return asks the run to stop;
/// an exception stops it and is raised once the run has ended).
#[derive(Default)]
struct Recorder {
    on_update: Option<Py<PyAny>>,
    stop: bool,
    error: Option<PyErr>,
    plans: Vec<PlanData>,
    known: Vec<Vec<f64>>,
    z: Vec<Vec<f64>>,
    action: Vec<Vec<f64>>,
    theta: Vec<f64>,
    mode: Vec<Vec<f64>>,
    plan: Vec<f64>,
    step: Vec<f64>,
}

impl<B: Belief + crate::beliefs::ToPython> Observer<B> for Recorder {
    fn on_plan(&mut self, _index: usize, plan: &Plan<B>) {
        self.plans.push(PlanData::from(plan));
    }
    fn on_update(&mut self, e: &UpdateEvent<'_, B>) {
        self.known.push(e.measurement.known.as_slice().to_vec());
        self.z.push(e.measurement.z.as_slice().to_vec());
        self.action.push(e.action.as_slice().to_vec());
        self.theta.push(e.goal_probability);
        self.mode.push(e.belief.mode().as_slice().to_vec());
        self.plan.push(e.plan as f64);
        self.step.push(e.step as f64);
        if let (Some(callback), None) = (&self.on_update, &self.error) {
            let asked = Python::attach(|py| -> PyResult<bool> {
                let update = PyDict::new(py);
                update.set_item("update", self.theta.len() - 1)?;
                // (The rows just recorded: the mode is not searched twice.)
                let last = |rows: &[Vec<f64>]| rows.last().cloned().unwrap_or_default();
                update.set_item("known", vector(py, last(&self.known)))?;
                update.set_item("z", vector(py, last(&self.z)))?;
                update.set_item("action", vector(py, last(&self.action)))?;
                update.set_item("theta", e.goal_probability)?;
                update.set_item("mode", vector(py, last(&self.mode)))?;
                update.set_item("plan", e.plan)?;
                update.set_item("step", e.step)?;
                update.set_item("belief", e.belief.to_python(py)?)?;
                callback.bind(py).call1((update,))?.is_truthy()
            });
            match asked {
                Ok(stop) => self.stop |= stop,
                Err(error) => {
                    self.error = Some(error);
                    self.stop = true;
                }
            }
        }
    }
    fn stop_requested(&mut self) -> bool {
        self.stop
    }
    /// Ctrl-C while planning: the plan is abandoned and `run_controller`
    /// raises `KeyboardInterrupt` (a Python model's or world's callbacks
    /// see the signal themselves; a Rust model's planning has none).
    fn interrupt_requested(&mut self) -> bool {
        let stop = keep_signal(&mut self.error);
        self.stop |= stop;
        stop
    }
    fn on_plan_end(&mut self, index: usize, end: PlanEnd, steps: usize) {
        if let Some(p) = self.plans.get_mut(index) {
            p.end = Some(end);
            p.steps_executed = steps;
        }
    }
}

/// What a run returned, owned.
struct RunData<B> {
    termination: slag_core::planner::Termination,
    updates: usize,
    goal_probability: f64,
    goal_solves_failed: usize,
    last_goal_status: Option<SqpStatus>,
    belief: B,
    recorder: Recorder,
}

#[allow(clippy::too_many_arguments)]
fn run_with<F: BayesFilter + Sync>(
    py: Python<'_>,
    model: &AnyModel,
    filter: &F,
    belief: F::Belief,
    world: &mut PyWorld,
    settings: ControllerSettings,
    seed: u64,
    on_update: Option<Py<PyAny>>,
) -> PyResultOf<RunData<F::Belief>>
where
    F::Belief: Send + crate::beliefs::ToPython,
{
    without_gil(py, || {
        let controller = Controller::new(model, model, model, filter, settings)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut recorder = Recorder {
            on_update,
            ..Recorder::default()
        };
        let s = controller.run(belief, world, &mut recorder, &mut rng)?;
        if let Some(error) = recorder.error.take() {
            return Err(error.into());
        }
        Ok(RunData {
            termination: s.termination,
            updates: s.updates,
            goal_probability: s.goal_probability,
            goal_solves_failed: s.goal_solves_failed,
            last_goal_status: s.last_goal_status,
            belief: s.belief,
            recorder,
        })
    })
}

/// Runs the re-planning controller (Algorithm 1) until `Θ ≥ ω` or a limit:
/// plan, execute in `world`, filter each measurement, re-plan when the
/// belief diverges (GIL released between callbacks).
///
/// Args:
///     model: a Python model or `StepEdgeModel()` (planning and, through its
///         Gaussian likelihood, tracking).
///     belief: the prior, a `HistogramBelief` or `ParticleBelief`.
///     world: an object with `known_state()` and `execute(u)` returning
///         `(known, z)` or a list of such pairs.
///     settings: a dict of controller settings, any subset of
///         `default_settings("controller")`'s keys (`goal_radius`,
///         `goal_probability`, `max_updates`, `planner`, ...; docs/settings.md
///         says what each means, and that a goal beyond one plan's reach
///         needs `planner.fallback_goal_distance`).
///     seed: the planner's sampling stream (a non-negative integer).
///     static_world: the uncertain part never moves.
///     outliers: `(weight, density)`, as for `create_plan`.
///     filter: a dict of particle-filter settings (particle beliefs), or
///         `{"skip_below": r}` (histogram beliefs: a measurement update
///         skips the cells below `r` of the most probable one's
///         probability; default 0, every cell).
///     on_update: called after each filter update with a dict (`update`,
///         its index in this run; `known`, `z`, `action`, `theta`, `mode`,
///         `plan`, `step`, and `belief`, a copy of the belief after the
///         update). A truthy return stops the run once the current
///         action's remaining measurements are filtered (termination
///         `"stopped"`); call `run_controller` again with the returned
///         belief to continue. An exception it raises stops the run and is
///         raised from `run_controller`.
///
/// Returns:
///     dict: `termination`, `updates`, `goal_probability`,
///     `goal_solves_failed` (plans whose goal-directed solve failed),
///     `last_goal_status` (the last one's SQP status, or `None`), `belief` (the
///     final one), `plans` (dicts as `create_plan`'s, with `end` and
///     `steps_executed`) and per-update arrays `known`, `z`, `action`,
///     `theta`, `mode`, `plan`, `step`.
///
/// Raises:
///     ConfigError: a bad setting or `seed`. DimensionError: the belief
///     does not fit the model. SolverError: no plan could be made. Any
///     exception a model, `world` or `on_update` raises, as itself.
///     KeyboardInterrupt: Ctrl-C, also while a plan is being made (it is
///     abandoned: planning a long horizon can take minutes).
#[pyfunction]
#[pyo3(signature = (model, belief, world, *, settings = None, seed = 0, static_world = true, filter = None, on_update = None, outliers = None))]
#[allow(clippy::too_many_arguments)]
pub fn run_controller<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    belief: &Bound<'py, PyAny>,
    world: &Bound<'py, PyAny>,
    settings: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = seed_arg)] seed: u64,
    static_world: bool,
    filter: Option<&Bound<'py, PyAny>>,
    on_update: Option<&Bound<'py, PyAny>>,
    outliers: Option<(f64, f64)>,
) -> PyResultOf<Bound<'py, PyDict>> {
    if let Some(f) = on_update.filter(|f| !f.is_callable()) {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "on_update: need a callable, got {}",
            f.get_type().name()?
        ))
        .into());
    }
    let on_update = || on_update.map(|f| f.clone().unbind());
    let model = AnyModel::from_object(model)?;
    let settings: ControllerSettings = settings_from(settings, "controller settings")?;
    let mut world = PyWorld::new(world)?;
    let (m, n, known_dim) = (
        model.action_dim(),
        model.layout().dim(),
        model.layout().known,
    );
    let p = slag_core::model::Observation::observation_dim(&model);
    let out = PyDict::new(py);
    let (recorder, d) = if let Ok(h) = belief.cast::<HistogramBelief>() {
        let b = h.get().inner.clone();
        check_belief_dim(&model, b.dim())?;
        let f = skip_below(
            HistogramFilter::new(tracking(&model, static_world, outliers)?, b.grid().clone())?,
            filter,
        )?;
        let r = run_with(py, &model, &f, b, &mut world, settings, seed, on_update())?;
        out.set_item("belief", HistogramBelief { inner: r.belief })?;
        out.set_item("termination", to_python(py, &r.termination)?)?;
        out.set_item("updates", r.updates)?;
        out.set_item("goal_probability", r.goal_probability)?;
        out.set_item("goal_solves_failed", r.goal_solves_failed)?;
        out.set_item(
            "last_goal_status",
            r.last_goal_status.as_ref().map(|st| status_name(st).0),
        )?;
        let d = h.get().inner.dim();
        (r.recorder, d)
    } else if let Ok(pb) = belief.cast::<ParticleBelief>() {
        let b = pb.get().inner.clone();
        check_belief_dim(&model, b.dim())?;
        let fs: ParticleFilterSettings = settings_from(filter, "particle filter settings")?;
        let f = ParticleFilter::new(tracking(&model, static_world, outliers)?, fs)?;
        let r = run_with(py, &model, &f, b, &mut world, settings, seed, on_update())?;
        out.set_item("belief", ParticleBelief { inner: r.belief })?;
        out.set_item("termination", to_python(py, &r.termination)?)?;
        out.set_item("updates", r.updates)?;
        out.set_item("goal_probability", r.goal_probability)?;
        out.set_item("goal_solves_failed", r.goal_solves_failed)?;
        out.set_item(
            "last_goal_status",
            r.last_goal_status.as_ref().map(|st| status_name(st).0),
        )?;
        let d = pb.get().inner.dim();
        (r.recorder, d)
    } else {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "belief: need a slag.HistogramBelief or slag.ParticleBelief",
        )
        .into());
    };
    let plans: Vec<Bound<'py, PyDict>> = recorder
        .plans
        .iter()
        .map(|p| p.to_dict(py, m, n))
        .collect::<PyResult<_>>()?;
    out.set_item("plans", plans)?;
    out.set_item(
        "known",
        rows_array(py, &recorder.known, known_dim, "known")?,
    )?;
    out.set_item("z", rows_array(py, &recorder.z, p, "z")?)?;
    out.set_item("action", rows_array(py, &recorder.action, m, "action")?)?;
    out.set_item("theta", vector(py, recorder.theta))?;
    out.set_item("mode", rows_array(py, &recorder.mode, d, "mode")?)?;
    out.set_item("plan", vector(py, recorder.plan))?;
    out.set_item("step", vector(py, recorder.step))?;
    Ok(out)
}

/// Every key of a group of settings with its default value, as a dict:
/// `"controller"` (`run_controller(settings=...)`, with its `planner`
/// group inside), `"planner"` (`create_plan(settings=...)`), `"sqp"`
/// (`minimize(settings=...)`, `solve_dirtran(sqp=...)`),
/// `"particle_filter"` and `"histogram_filter"` (`filter=...` with a
/// particle or histogram belief). A settings dict may give any subset of
/// these keys; docs/settings.md says what each one means.
///
/// Raises `ConfigError` for another `kind`.
#[pyfunction]
pub fn default_settings<'py>(py: Python<'py>, kind: &str) -> PyResultOf<Bound<'py, PyAny>> {
    Ok(match kind {
        "controller" => to_python(py, &ControllerSettings::default())?,
        "planner" => to_python(py, &PlannerSettings::default())?,
        "sqp" => to_python(py, &SqpSettings::default())?,
        "particle_filter" => to_python(py, &ParticleFilterSettings::default())?,
        "histogram_filter" => to_python(py, &HistogramSettings::default())?,
        other => {
            return Err(ConfigError::new_err(format!(
                "kind: need \"controller\", \"planner\", \"sqp\", \"particle_filter\" or \"histogram_filter\", got {other:?}"
            ))
            .into());
        }
    })
}

/// Adds the planning functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve_dirtran, m)?)?;
    m.add_function(wrap_pyfunction!(create_plan, m)?)?;
    m.add_function(wrap_pyfunction!(run_controller, m)?)?;
    m.add_function(wrap_pyfunction!(default_settings, m)?)
}
