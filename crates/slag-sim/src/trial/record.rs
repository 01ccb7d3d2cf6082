//! The observer that records a trial's trace, and a filter wrapper that
//! times the filter.

use std::cell::Cell;
use std::time::{Duration, Instant};

use nalgebra::DVector;
use slag_core::belief::{BayesFilter, Belief, HistogramBelief, Transition};
use slag_core::planner::{Observer, Plan, PlanEnd, UpdateEvent, goal_probability};

use super::result::{PlanRecord, UpdateRecord};
use super::world::StepTruth;
use crate::contingency::TrueScene;
use crate::error::SimError;
use crate::robot::PlanningModel;
use slag_core::model::Dynamics;

/// The belief's marginal over each of its dimensions (empty where the
/// belief cannot give one).
fn marginals(belief: &HistogramBelief) -> Vec<Vec<f64>> {
    (0..belief.dim())
        .map(|d| belief.marginal(d).unwrap_or_default())
        .collect()
}

/// Fills each record's truth from the world's log: the first record (the
/// scan before any motion) from the scene, record `k ≥ 1` from control
/// step `k`.
pub(crate) fn attach_truth(trace: &mut [UpdateRecord], scene: &TrueScene, steps: &[StepTruth]) {
    if let Some(first) = trace.first_mut() {
        first.time_s = 0.0;
        first.true_target = Some(scene.target);
        first.true_occluder = Some(scene.occluder);
        first.pushing_occluder = false;
    }
    for (record, step) in trace.iter_mut().skip(1).zip(steps) {
        record.time_s = step.time_s;
        record.true_target = Some(step.target);
        record.true_occluder = Some(step.occluder);
        record.pushing_occluder = step.touched_occluder;
    }
}

fn four(v: &DVector<f64>) -> [f64; 4] {
    [
        v.get(0).copied().unwrap_or(f64::NAN),
        v.get(1).copied().unwrap_or(f64::NAN),
        v.get(2).copied().unwrap_or(f64::NAN),
        v.get(3).copied().unwrap_or(f64::NAN),
    ]
}

/// Records every update and plan (errors to the truth are filled in after
/// the run, from the world's log).
pub(crate) struct Recorder {
    radius: f64,
    pub trace: Vec<UpdateRecord>,
    pub plans: Vec<PlanRecord>,
    hypothesis: Option<[f64; 4]>,
}

impl Recorder {
    pub fn new(radius: f64) -> Self {
        Self {
            radius,
            trace: Vec::new(),
            plans: Vec::new(),
            hypothesis: None,
        }
    }

    /// The first scan's update, before the controller runs.
    pub fn record_initial(
        &mut self,
        belief: &HistogramBelief,
        model: &PlanningModel,
        known: &[f64],
        scan: &[f64],
    ) -> Result<(), SimError> {
        let theta = goal_probability(belief, model, model.layout(), known, self.radius)?;
        self.trace.push(UpdateRecord {
            update: 1,
            map_error_m: f64::NAN,
            goal_probability: theta,
            map: four(&belief.mode()),
            hypothesis: None,
            tip: [known[0], known[1]],
            scan: scan.to_vec(),
            time_s: f64::NAN,
            true_target: None,
            true_occluder: None,
            pushing_occluder: false,
            marginals: marginals(belief),
        });
        Ok(())
    }
}

impl Observer<HistogramBelief> for Recorder {
    fn on_plan(&mut self, index: usize, plan: &Plan<HistogramBelief>) {
        let solve = plan.chosen_solve();
        self.hypothesis = Some(four(&plan.hypothesis));
        self.plans.push(PlanRecord {
            index,
            after_update: self.trace.len(),
            samples: plan
                .samples
                .iter()
                .map(|s| s.iter().copied().collect())
                .collect(),
            actions: solve.actions.iter().map(|u| [u[0], u[1]]).collect(),
            nominal_tip_path: solve.evaluation.states[0]
                .iter()
                .map(|x| [x[0], x[1]])
                .collect(),
            cost: solve.evaluation.cost,
            status: solve.sqp.status.clone(),
            iterations: solve.sqp.iterations,
            end: None,
            steps_executed: 0,
        });
    }

    fn on_update(&mut self, event: &UpdateEvent<'_, HistogramBelief>) {
        let known = &event.measurement.known;
        self.trace.push(UpdateRecord {
            update: event.update + 1,
            map_error_m: f64::NAN,
            goal_probability: event.goal_probability,
            map: four(&event.belief.mode()),
            hypothesis: self.hypothesis,
            tip: [known[0], known[1]],
            scan: event.measurement.z.iter().copied().collect(),
            time_s: f64::NAN,
            true_target: None,
            true_occluder: None,
            pushing_occluder: false,
            marginals: marginals(event.belief),
        });
    }

    fn on_plan_end(&mut self, index: usize, end: PlanEnd, steps: usize) {
        if let Some(p) = self.plans.get_mut(index) {
            p.end = Some(end);
            p.steps_executed = steps;
        }
    }
}

/// A [`BayesFilter`] that accumulates the time spent in the inner filter.
pub(crate) struct TimedFilter<F> {
    inner: F,
    elapsed: Cell<Duration>,
}

impl<F> TimedFilter<F> {
    pub fn new(inner: F) -> Self {
        Self {
            inner,
            elapsed: Cell::new(Duration::ZERO),
        }
    }

    pub fn inner(&self) -> &F {
        &self.inner
    }

    pub fn elapsed(&self) -> Duration {
        self.elapsed.get()
    }
}

impl<F: BayesFilter> BayesFilter for TimedFilter<F> {
    type Belief = F::Belief;

    fn update(
        &self,
        belief: &mut Self::Belief,
        transition: &Transition<'_>,
        z: &[f64],
    ) -> slag_core::Result<()> {
        let start = Instant::now();
        let result = self.inner.update(belief, transition, z);
        self.elapsed.set(self.elapsed.get() + start.elapsed());
        result
    }

    fn expected_observation(
        &self,
        known: &[f64],
        uncertain: &[f64],
    ) -> slag_core::Result<DVector<f64>> {
        self.inner.expected_observation(known, uncertain)
    }
}
