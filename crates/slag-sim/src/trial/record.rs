//! The observer that records a trial's trace (and streams it, and checks
//! the target stays on its line), and a filter wrapper that times the filter.

use std::cell::{Cell, RefCell};
use std::time::{Duration, Instant};

use nalgebra::DVector;
use slag_core::belief::{BayesFilter, Belief, HistogramBelief, Transition};
use slag_core::planner::{Observer, Plan, PlanEnd, UpdateEvent, goal_probability};

use super::result::{PlanRecord, Relocalisation, UpdateRecord};
use super::sink::TrialSink;
use super::target_motion::TargetMotion;
use super::world::StepTruth;
use crate::contingency::TrueScene;
use crate::error::SimError;
use crate::robot::{BeliefGeometry, PlanningModel};
use slag_core::model::Dynamics;

/// Completes a record from the truth it was scanned in: the first record
/// (the scan before any motion) from the scene, later ones from the
/// control step before their scan.
fn complete(record: &mut UpdateRecord, geometry: &BeliefGeometry, truth: Truth<'_>) {
    let map_corner = geometry.target_corner(&record.map);
    match truth {
        Truth::Scene(scene) => {
            record.map_error_m = (map_corner - scene.target.corner).norm();
            record.time_s = 0.0;
            record.true_target = Some(scene.target);
            record.true_occluder = Some(scene.occluder);
            record.pushing_occluder = false;
        }
        Truth::Step(step) => {
            record.map_error_m = (map_corner - step.target_corner).norm();
            record.time_s = step.time_s;
            record.true_target = Some(step.target);
            record.true_occluder = Some(step.occluder);
            record.pushing_occluder = step.touched_occluder;
        }
    }
}

/// What a record is completed from.
#[derive(Clone, Copy)]
enum Truth<'a> {
    Scene(&'a TrueScene),
    Step(&'a StepTruth),
}

fn four(v: &DVector<f64>) -> [f64; 4] {
    [
        v.get(0).copied().unwrap_or(f64::NAN),
        v.get(1).copied().unwrap_or(f64::NAN),
        v.get(2).copied().unwrap_or(f64::NAN),
        v.get(3).copied().unwrap_or(f64::NAN),
    ]
}

/// Records every update and plan, each completed from the world's truth as
/// it happens and streamed to a [`TrialSink`]; as the controller's
/// observer it also feeds each scan to the [`TargetMotion`] check, if on,
/// and stops the run when it reports.
pub(crate) struct Recorder<'a> {
    radius: f64,
    geometry: BeliefGeometry,
    scene: TrueScene,
    /// The world's truth per control step, as far as it has run.
    truth: &'a RefCell<Vec<StepTruth>>,
    sink: &'a mut dyn TrialSink,
    /// Time spent in the sink.
    sink_time: Duration,
    pub trace: Vec<UpdateRecord>,
    pub plans: Vec<PlanRecord>,
    pub relocalisations: Vec<Relocalisation>,
    hypothesis: Option<[f64; 4]>,
    /// Where to share the latest belief's marginal over `s`, if anywhere.
    latest_s: Option<std::rc::Rc<RefCell<Vec<f64>>>>,
    /// The check that the target is still on the line, if on.
    motion: Option<TargetMotion>,
    stop: bool,
    /// Whether the sink asked the trial to stop ([`TrialSink::interrupted`]).
    interrupted: bool,
}

impl<'a> Recorder<'a> {
    pub fn new(
        radius: f64,
        geometry: BeliefGeometry,
        scene: TrueScene,
        truth: &'a RefCell<Vec<StepTruth>>,
        sink: &'a mut dyn TrialSink,
    ) -> Self {
        Self {
            radius,
            geometry,
            scene,
            truth,
            sink,
            sink_time: Duration::ZERO,
            trace: Vec::new(),
            plans: Vec::new(),
            relocalisations: Vec::new(),
            hypothesis: None,
            latest_s: None,
            motion: None,
            stop: false,
            interrupted: false,
        }
    }

    /// Whether the sink has asked the trial to stop.
    pub fn interrupted(&self) -> bool {
        self.interrupted
    }

    /// Asks the sink whether to stop, until it has said so once.
    fn poll_interrupt(&mut self) -> bool {
        if !self.interrupted && self.sink.interrupted() {
            self.interrupted = true;
        }
        self.interrupted
    }

    /// Where the target's face has gone, once the check has stopped the
    /// run (see [`TargetMotion::moved_to`]).
    pub fn moved_to(&self) -> Option<crate::robot::FrontLine> {
        self.motion.as_ref().and_then(TargetMotion::moved_to)
    }

    /// Tells the sink the target's face was refitted on `line` (after the
    /// last record), and keeps it for the result.
    pub fn relocalised(&mut self, line: crate::robot::FrontLine) {
        self.relocalisations.push(Relocalisation {
            after_update: self.trace.len(),
            line,
        });
        let started = Instant::now();
        self.sink.on_relocalise(&line);
        self.sink_time += started.elapsed();
    }

    /// Starts recording a new controller run on the belief frame
    /// `geometry`, checked by `motion` (if any). Records and plans are
    /// numbered by what has been recorded, so a later run's continue the
    /// trial's.
    pub fn begin_run(&mut self, geometry: BeliefGeometry, motion: Option<TargetMotion>) {
        self.geometry = geometry;
        self.motion = motion;
        self.stop = false;
        self.hypothesis = None;
    }

    /// Shares each update's marginal over `s` in `cell` (the motion guard
    /// reads it).
    pub fn share_s_marginal(&mut self, cell: std::rc::Rc<RefCell<Vec<f64>>>) {
        self.latest_s = Some(cell);
    }

    /// Time spent in the sink so far.
    pub fn sink_time(&self) -> Duration {
        self.sink_time
    }

    /// Tells the sink the trial started.
    pub fn start(&mut self) {
        let started = Instant::now();
        self.sink.on_start(&self.scene, self.geometry.line());
        self.sink_time += started.elapsed();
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
        self.push(UpdateRecord {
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
            marginals: belief.marginals(),
        });
        Ok(())
    }

    /// Completes record `trace.len()` (0-based) from its truth, streams it
    /// and keeps it: record 0 from the scene, record `k ≥ 1` from control
    /// step `k` (the world has always logged it by then: it logs a step
    /// before returning the step's scan). A record without a logged step
    /// keeps `NaN` and no truth.
    /// The controller filters every scan of an action, even after the plan
    /// has diverged within it, so record `k` is always the scan taken after
    /// step `k` (at the update limit the run ends mid-action: the action's
    /// remaining steps have no record).
    fn push(&mut self, mut record: UpdateRecord) {
        let k = self.trace.len();
        match k.checked_sub(1) {
            None => complete(&mut record, &self.geometry, Truth::Scene(&self.scene)),
            Some(step) => {
                if let Some(truth) = self
                    .truth
                    .try_borrow()
                    .ok()
                    .and_then(|t| t.get(step).cloned())
                {
                    complete(&mut record, &self.geometry, Truth::Step(&truth));
                }
            }
        }
        if let (Some(cell), Some(s)) = (&self.latest_s, record.marginals.first())
            && let Ok(mut latest) = cell.try_borrow_mut()
        {
            latest.clone_from(s);
        }
        let started = Instant::now();
        self.sink.on_update(&record);
        self.sink_time += started.elapsed();
        self.trace.push(record);
    }
}

impl Observer<HistogramBelief> for Recorder<'_> {
    fn on_plan(&mut self, _index: usize, plan: &Plan<HistogramBelief>) {
        let solve = plan.chosen_solve();
        self.hypothesis = Some(four(&plan.hypothesis));
        self.plans.push(PlanRecord {
            index: self.plans.len(),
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
        let map = four(&event.belief.mode());
        if let Some(motion) = self.motion.as_mut() {
            let scan = event.measurement.z.as_slice();
            self.stop |= motion.observe([known[0], known[1]], map[0], scan);
        }
        self.push(UpdateRecord {
            update: self.trace.len() + 1,
            map_error_m: f64::NAN,
            goal_probability: event.goal_probability,
            map,
            hypothesis: self.hypothesis,
            tip: [known[0], known[1]],
            scan: event.measurement.z.iter().copied().collect(),
            time_s: f64::NAN,
            true_target: None,
            true_occluder: None,
            pushing_occluder: false,
            marginals: event.belief.marginals(),
        });
    }

    fn on_plan_end(&mut self, _index: usize, end: PlanEnd, steps: usize) {
        // The plan ending is the last made (`_index` counts this run's).
        if let Some(p) = self.plans.last_mut() {
            p.end = Some(end);
            p.steps_executed = steps;
            let started = Instant::now();
            self.sink.on_plan(p);
            self.sink_time += started.elapsed();
        }
    }

    fn stop_requested(&mut self) -> bool {
        self.poll_interrupt() || self.stop
    }

    fn interrupt_requested(&mut self) -> bool {
        self.poll_interrupt()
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

    fn layout(&self) -> Option<slag_core::model::StateLayout> {
        self.inner.layout()
    }
}
