//! The re-planning controller on the step-edge domain: success over seeded
//! trials with each belief type, determinism, and typed errors from bad
//! worlds, models and settings.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use nalgebra::{DMatrix, DVector, dvector};
use slag_core::belief::{HistogramBelief, HistogramFilter, ParticleBelief};
use slag_core::domains::step_edge::{
    self, BeliefKind, StepEdge, StepEdgeTracking, run_trial, trial_settings,
};
use slag_core::model::{ActionBounds, Dynamics, Observation, StateLayout};
use slag_core::nlp::SqpStatus;
use slag_core::planner::{
    Controller, ControllerSettings, DivergenceTest, MAX_HORIZON, MAX_SAMPLES, Measurement,
    NoObserver, Observer, Plan, PlanEnd, Planner, ReplanHorizon, UpdateEvent, World,
};
use slag_core::{Error, Result};

fn success_rate(
    kind: BeliefKind,
    seeds: std::ops::Range<u64>,
    settings: &ControllerSettings,
) -> (usize, usize) {
    let mut successes = 0;
    let mut total = 0;
    for seed in seeds {
        let outcome = run_trial(kind, seed, settings).unwrap();
        successes += usize::from(outcome.success);
        total += 1;
    }
    (successes, total)
}

#[test]
fn histogram_controller_succeeds_in_95_of_100_trials() {
    let (ok, n) = success_rate(BeliefKind::Histogram, 0..100, &trial_settings());
    assert!(ok >= 95, "histogram: {ok}/{n}");
}

#[test]
fn particle_controller_succeeds_in_95_of_100_trials() {
    let (ok, n) = success_rate(
        BeliefKind::Particle { count: 500 },
        0..100,
        &trial_settings(),
    );
    assert!(ok >= 95, "particle: {ok}/{n}");
}

#[test]
fn hypothesis_ratio_divergence_without_information_plans_also_succeeds() {
    // The paper's hardware variant: ratio test at 0.8, always goal-directed.
    let mut settings = trial_settings();
    settings.divergence = DivergenceTest::HypothesisRatio { threshold: 0.8 };
    settings.planner.information_plans = false;
    let (ok, n) = success_rate(BeliefKind::Histogram, 0..20, &settings);
    assert!(ok >= 19, "ratio test: {ok}/{n}");
}

#[test]
fn a_trial_is_a_pure_function_of_its_seed() {
    for kind in [BeliefKind::Histogram, BeliefKind::Particle { count: 300 }] {
        let a = run_trial(kind, 7, &trial_settings()).unwrap();
        let b = run_trial(kind, 7, &trial_settings()).unwrap();
        assert_eq!(a, b);
        let c = run_trial(kind, 8, &trial_settings()).unwrap();
        assert_ne!(a.edge, c.edge);
    }
}

/// Records what the controller reports.
#[derive(Default)]
struct Recorder {
    plans: usize,
    updates: Vec<usize>,
    ends: Vec<PlanEnd>,
    goal_directed: Vec<bool>,
}
impl Observer<HistogramBelief> for Recorder {
    fn on_plan(&mut self, _index: usize, plan: &Plan<HistogramBelief>) {
        self.plans += 1;
        self.goal_directed.push(plan.goal_directed());
    }
    fn on_update(&mut self, event: &UpdateEvent<'_, HistogramBelief>) {
        self.updates.push(event.update);
    }
    fn on_plan_end(&mut self, _index: usize, end: PlanEnd, _steps: usize) {
        self.ends.push(end);
    }
}
impl Observer<ParticleBelief> for Recorder {}

#[test]
fn observer_sees_every_plan_and_update() {
    let mut rec = Recorder::default();
    let outcome =
        step_edge::run_trial_observed(BeliefKind::Histogram, 3, &trial_settings(), &mut rec)
            .unwrap();
    assert_eq!(rec.plans, outcome.plans);
    assert_eq!(rec.ends.len(), outcome.plans);
    assert_eq!(rec.updates, (1..=outcome.updates).collect::<Vec<_>>());
}

/// Each plan's length and how many of its actions ran.
#[derive(Default)]
struct Lengths {
    planned: Vec<usize>,
    executed: Vec<usize>,
}
impl Observer<HistogramBelief> for Lengths {
    fn on_plan(&mut self, _index: usize, plan: &Plan<HistogramBelief>) {
        self.planned.push(plan.actions().len());
    }
    fn on_plan_end(&mut self, _index: usize, _end: PlanEnd, steps: usize) {
        self.executed.push(steps);
    }
}

impl Observer<ParticleBelief> for Lengths {}

/// With the fixed policy every plan has `T − 1` actions; with the
/// shrinking one a re-plan gets what is left of the last full plan's
/// `T − 1` (never fewer than `min_actions`, else a full plan): checked
/// plan by plan against the executed counts, on trials that do re-plan.
#[test]
fn shrinking_horizon_keeps_the_last_full_plans_deadline() {
    let full = trial_settings().planner.horizon - 1;
    let min_actions = 3;
    let mut shrunk = 0;
    for seed in 0..12 {
        let mut fixed = Lengths::default();
        step_edge::run_trial_observed(BeliefKind::Histogram, seed, &trial_settings(), &mut fixed)
            .unwrap();
        assert!(
            fixed.planned.iter().all(|n| *n == full),
            "{:?}",
            fixed.planned
        );

        let mut settings = trial_settings();
        settings.replan_horizon = ReplanHorizon::Shrinking { min_actions };
        let mut rec = Lengths::default();
        step_edge::run_trial_observed(BeliefKind::Histogram, seed, &settings, &mut rec).unwrap();
        assert_eq!(rec.planned[0], full);
        let mut since_full = 0;
        for i in 1..rec.planned.len() {
            since_full += rec.executed[i - 1];
            let left = full.saturating_sub(since_full);
            let expected = if left >= min_actions && left < full {
                shrunk += 1;
                left
            } else {
                since_full = 0;
                full
            };
            assert_eq!(
                rec.planned[i],
                expected,
                "seed {seed}: {rec:?}",
                rec = (&rec.planned, &rec.executed)
            );
        }
    }
    assert!(shrunk > 0, "no trial re-planned before its deadline");
}

/// A world that misbehaves in a chosen way.
struct BadWorld {
    q: f64,
    mode: u8,
}
impl World for BadWorld {
    fn known_state(&self) -> DVector<f64> {
        if self.mode == 2 {
            dvector![self.q, 0.0]
        } else {
            dvector![self.q]
        }
    }
    fn execute(&mut self, u: &DVector<f64>) -> Result<Vec<Measurement>> {
        self.q += u[0];
        match self.mode {
            0 => Ok(vec![Measurement {
                known: dvector![self.q],
                z: dvector![f64::NAN],
            }]),
            1 => Ok(Vec::new()),
            _ => Ok(vec![Measurement {
                known: dvector![self.q],
                z: dvector![0.6],
            }]),
        }
    }
}

#[test]
fn bad_worlds_are_typed_errors() {
    let filter = step_edge::histogram_filter().unwrap();
    let controller =
        Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, trial_settings()).unwrap();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    for (mode, check) in [
        (
            0u8,
            (|e: &Error| matches!(e, Error::NonFinite { .. })) as fn(&Error) -> bool,
        ),
        (1, |e: &Error| {
            matches!(e, Error::Model { model: "world", .. })
        }),
        (2, |e: &Error| matches!(e, Error::DimensionMismatch { .. })),
    ] {
        let mut world = BadWorld {
            q: step_edge::START,
            mode,
        };
        let err = controller
            .run(
                step_edge::histogram_prior().unwrap(),
                &mut world,
                &mut NoObserver,
                &mut rng,
            )
            .unwrap_err();
        assert!(check(&err), "mode {mode}: {err}");
    }
}

/// Step-edge dynamics that return NaN once the sensor passes q = −0.2.
struct NanDynamics;
impl Dynamics for NanDynamics {
    fn layout(&self) -> StateLayout {
        StateLayout::new(1, 1)
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
        let q = x[0] + u[0];
        Ok(dvector![if q > -0.2 { f64::NAN } else { q }, x[1]])
    }
    fn action_bounds(&self) -> ActionBounds {
        ActionBounds::symmetric(1, 0.05)
    }
}

#[test]
fn nan_from_a_user_model_is_a_typed_error_not_a_plan() {
    let filter = step_edge::histogram_filter().unwrap();
    let planner = Planner::new(
        &NanDynamics,
        &StepEdge,
        &StepEdge,
        &filter,
        trial_settings().planner,
    )
    .unwrap();
    let prior = step_edge::histogram_prior().unwrap();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    let samples = planner
        .draw_samples(&prior, &[step_edge::START], &mut rng)
        .unwrap();
    // A start that already crosses the NaN boundary on the first step.
    let start = vec![dvector![0.05]; 19];
    let err = planner
        .create_plan(&prior, samples, Some(&start), 0.01, 0.5, false)
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    // The message gives the output and where it was evaluated.
    let text = err.to_string();
    assert!(text.contains("dynamics output f(x, u) = [NaN, "), "{err}");
    assert!(
        text.contains(" at x = [-0.") && text.ends_with("u = [0.05]"),
        "{err}"
    );
}

type StepEdgePlanner<'a> =
    Planner<'a, StepEdge, StepEdge, StepEdge, HistogramFilter<StepEdgeTracking>>;

/// Calls `check` with a step-edge planner of `horizon` knots, the prior and
/// the plan made from it at the start (samples of seed 1).
fn with_first_plan(
    horizon: usize,
    check: impl FnOnce(&StepEdgePlanner<'_>, &HistogramBelief, Plan<HistogramBelief>),
) {
    let filter = step_edge::histogram_filter().unwrap();
    let mut settings = trial_settings().planner;
    settings.horizon = horizon;
    let planner = Planner::new(&StepEdge, &StepEdge, &StepEdge, &filter, settings).unwrap();
    let prior = step_edge::histogram_prior().unwrap();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    let samples = planner
        .draw_samples(&prior, &[step_edge::START], &mut rng)
        .unwrap();
    let plan = planner
        .create_plan(&prior, samples, None, 0.01, 0.5, false)
        .unwrap();
    check(&planner, &prior, plan);
}

#[test]
fn unreachable_goal_falls_back_to_an_information_plan_and_says_so() {
    // Two steps of at most 0.05: the edges are ≥ 0.1 away.
    with_first_plan(3, |_, _, plan| {
        assert_ne!(
            plan.solves[0].sqp.status,
            SqpStatus::Converged,
            "an unreachable goal cannot converge"
        );
        assert!(plan.solves[0].goal_error > 0.05);
        assert_eq!(plan.solves.len(), 2);
        assert!(!plan.goal_directed());
    });
}

/// The fallback of an unreachable goal (as in the test above) with
/// `fallback_goal_distance`: the information plan when it ends within the
/// distance of the goal or no farther than the goal-directed iterate, that
/// iterate otherwise.
#[test]
fn a_far_fallback_gives_way_to_the_nearer_goal_directed_iterate() {
    let filter = step_edge::histogram_filter().unwrap();
    let prior = step_edge::histogram_prior().unwrap();
    let end_distance = |solve: &slag_core::planner::DirTranSolution| {
        let end = solve.evaluation.states[0].last().unwrap();
        slag_core::model::Goal::residual_norm_squared(&StepEdge, end)
            .unwrap()
            .sqrt()
    };
    let mut fired = false;
    for seed in 0..6 {
        let plan_with = |limit: Option<f64>| {
            let mut settings = trial_settings().planner;
            settings.horizon = 3;
            settings.fallback_goal_distance = limit;
            let planner = Planner::new(&StepEdge, &StepEdge, &StepEdge, &filter, settings).unwrap();
            let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
            let samples = planner
                .draw_samples(&prior, &[step_edge::START], &mut rng)
                .unwrap();
            planner
                .create_plan(&prior, samples, None, 0.01, 0.5, false)
                .unwrap()
        };
        let free = plan_with(None);
        let (goal, info) = (&free.solves[0], &free.solves[1]);
        assert!(!goal.converged() && !free.goal_directed(), "seed {seed}");
        let (from_goal, from_info) = (end_distance(goal), end_distance(info));
        // Far beyond either end: the information plan, as without a limit.
        assert!(!plan_with(Some(10.0)).goal_directed(), "seed {seed}");
        // Half-way to the information plan's end: the nearer plan.
        let limited = plan_with(Some(0.5 * from_info));
        assert_eq!(
            limited.goal_directed(),
            from_goal < from_info,
            "seed {seed}"
        );
        if limited.goal_directed() {
            fired = true;
            assert_eq!(limited.actions(), goal.actions.as_slice(), "seed {seed}");
        }
    }
    assert!(fired, "no seed had a goal-directed iterate nearer the goal");
}

#[test]
fn bad_settings_name_the_field() {
    let filter = step_edge::histogram_filter().unwrap();
    type Mutation = Box<dyn Fn(&mut ControllerSettings)>;
    let cases: Vec<(Mutation, &str)> = vec![
        (Box::new(|s| s.planner.samples = 1), "planner.samples"),
        (Box::new(|s| s.planner.horizon = 1), "planner.horizon"),
        (
            Box::new(|s| s.planner.samples = usize::MAX),
            "planner.samples",
        ),
        (Box::new(|s| s.planner.horizon = 1 << 40), "planner.horizon"),
        (
            Box::new(|s| {
                s.planner.samples = MAX_SAMPLES;
                s.planner.horizon = MAX_HORIZON;
            }),
            "planner.horizon",
        ),
        (
            Box::new(|s| s.planner.min_relative_density = 0.0),
            "planner.min_relative_density",
        ),
        (
            Box::new(|s| s.planner.fallback_goal_distance = Some(0.0)),
            "planner.fallback_goal_distance",
        ),
        (
            Box::new(|s| s.planner.fallback_goal_distance = Some(f64::NAN)),
            "planner.fallback_goal_distance",
        ),
        // The solver's fields by their whole path.
        (
            Box::new(|s| s.planner.sqp.acceptance_ratio = 0.0),
            "planner.sqp.acceptance_ratio",
        ),
        (
            Box::new(|s| s.planner.sqp.max_iterations = 0),
            "planner.sqp.max_iterations",
        ),
        (
            Box::new(|s| s.planner.region_scale = Some(vec![1.0, f64::NAN])),
            "planner.region_scale[1]",
        ),
        // (A setting every shooting solve would fail on, refused up front.)
        (
            Box::new(|s| {
                s.planner.transcription = slag_core::planner::Transcription::Shooting;
                s.planner.sqp.hessian = slag_core::nlp::HessianApproximation::Problem;
            }),
            "planner.sqp.hessian",
        ),
        (Box::new(|s| s.goal_radius = -1.0), "goal_radius"),
        (Box::new(|s| s.goal_probability = 1.5), "goal_probability"),
        (Box::new(|s| s.min_information = 1.0), "min_information"),
        (
            Box::new(|s| {
                s.divergence = DivergenceTest::KlDivergence {
                    threshold: f64::NAN,
                }
            }),
            "divergence.threshold",
        ),
        (Box::new(|s| s.max_updates = 0), "max_updates"),
        (
            Box::new(|s| s.replan_horizon = ReplanHorizon::Shrinking { min_actions: 0 }),
            "replan_horizon.min_actions",
        ),
    ];
    for (mutate, field) in cases {
        let mut settings = trial_settings();
        mutate(&mut settings);
        let err = Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, settings)
            .err()
            .unwrap();
        assert!(
            matches!(&err, Error::InvalidArgument { field: f, .. } if f == field),
            "expected an error naming {field}, got {err}"
        );
    }
    // Settings round-trip through serde with documented defaults filled in.
    let json = r#"{"goal_radius": 0.02, "planner": {"samples": 9}}"#;
    let parsed: ControllerSettings = serde_json::from_str(json).unwrap();
    assert_eq!(parsed.planner.samples, 9);
    assert_eq!(
        parsed.planner.horizon,
        ControllerSettings::default().planner.horizon
    );
    let unknown =
        serde_json::from_str::<ControllerSettings>(r#"{"goal_radus": 0.02}"#).unwrap_err();
    assert!(unknown.to_string().contains("goal_radus"), "{unknown}");
}

#[test]
fn q_that_is_not_positive_definite_is_rejected_up_front() {
    struct BadQ;
    impl Observation for BadQ {
        fn observation_dim(&self) -> usize {
            1
        }
        fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
            StepEdge.observe(x)
        }
        fn noise_covariance(&self) -> DMatrix<f64> {
            DMatrix::from_element(1, 1, 0.0)
        }
    }
    let err = slag_core::belief::GaussianTracking::new(
        StepEdge,
        BadQ,
        slag_core::belief::UncertainMotion::Static,
    )
    .err()
    .unwrap();
    assert!(matches!(err, Error::NotPositiveDefinite { .. }), "{err}");
}

/// A world that carries out each action in three sub-steps, with a
/// measurement after each (like a robot scanning several times per planned
/// step), and publishes where its sensor really is.
struct SubStepWorld {
    inner: step_edge::StepEdgeWorld<rand_chacha::ChaCha8Rng>,
    at: std::rc::Rc<std::cell::Cell<f64>>,
}
impl World for SubStepWorld {
    fn known_state(&self) -> DVector<f64> {
        self.inner.known_state()
    }
    fn execute(&mut self, u: &DVector<f64>) -> Result<Vec<Measurement>> {
        let mut out = Vec::new();
        for _ in 0..3 {
            out.extend(self.inner.execute(&(u / 3.0))?);
        }
        self.at.set(self.inner.sensor());
        Ok(out)
    }
}

/// Checks each plan starts where the world's sensor is.
struct StartChecker {
    at: std::rc::Rc<std::cell::Cell<f64>>,
    ends: Vec<PlanEnd>,
    updates: usize,
}
impl Observer<HistogramBelief> for StartChecker {
    fn on_plan(&mut self, index: usize, plan: &Plan<HistogramBelief>) {
        let q = plan.samples[0][0];
        assert!(
            (q - self.at.get()).abs() < 1e-12,
            "plan {index} starts at q = {q}, the sensor is at {}",
            self.at.get()
        );
    }
    fn on_update(&mut self, _event: &UpdateEvent<'_, HistogramBelief>) {
        self.updates += 1;
    }
    fn on_plan_end(&mut self, _index: usize, end: PlanEnd, _steps: usize) {
        self.ends.push(end);
    }
}

/// A plan abandoned in the middle of an action's measurements still
/// filters the rest of them (the world has moved through them), so the next
/// plan starts where the robot is and no measurement is lost.
#[test]
fn a_diverged_plan_keeps_the_rest_of_its_actions_measurements() {
    use rand::SeedableRng;
    let settings = ControllerSettings {
        divergence: DivergenceTest::HypothesisRatio { threshold: 0.8 },
        ..trial_settings()
    };
    let filter = step_edge::histogram_filter().unwrap();
    let controller = Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, settings).unwrap();
    let mut diverged = 0;
    for seed in 0..6 {
        let at = std::rc::Rc::new(std::cell::Cell::new(step_edge::START));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let edge = StepEdge::sample_edge(&mut rng);
        let inner = step_edge::StepEdgeWorld::new(step_edge::START, edge, rng.clone()).unwrap();
        let mut world = SubStepWorld {
            inner,
            at: at.clone(),
        };
        let mut checker = StartChecker {
            at,
            ends: Vec::new(),
            updates: 0,
        };
        let summary = controller
            .run(
                step_edge::histogram_prior().unwrap(),
                &mut world,
                &mut checker,
                &mut rng,
            )
            .unwrap();
        diverged += checker
            .ends
            .iter()
            .filter(|e| **e == PlanEnd::Diverged)
            .count();
        if summary.termination != slag_core::planner::Termination::UpdateLimit {
            assert_eq!(
                checker.updates % 3,
                0,
                "seed {seed}: a measurement was dropped"
            );
        }
    }
    assert!(diverged > 0, "no plan diverged: the test checks nothing");
}

/// Stops the run once it has seen `after` updates.
struct StopAfter {
    after: usize,
    updates: usize,
    ends: Vec<PlanEnd>,
}

impl Observer<HistogramBelief> for StopAfter {
    fn on_update(&mut self, _event: &UpdateEvent<'_, HistogramBelief>) {
        self.updates += 1;
    }
    fn on_plan_end(&mut self, _index: usize, end: PlanEnd, _steps: usize) {
        self.ends.push(end);
    }
    fn stop_requested(&mut self) -> bool {
        self.updates >= self.after
    }
}

/// An observer's stop ends the run after the update it was asked on (and
/// the rest of that action's); a second run continues from the summary's
/// belief.
#[test]
fn an_observer_can_stop_the_run_and_a_second_run_continues() {
    use rand::SeedableRng;
    use slag_core::planner::Termination;
    let filter = step_edge::histogram_filter().unwrap();
    let controller =
        Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, trial_settings()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let edge = StepEdge::sample_edge(&mut rng);
    let mut world = step_edge::StepEdgeWorld::new(step_edge::START, edge, rng.clone()).unwrap();
    let mut stop = StopAfter {
        after: 3,
        updates: 0,
        ends: Vec::new(),
    };
    let first = controller
        .run(
            step_edge::histogram_prior().unwrap(),
            &mut world,
            &mut stop,
            &mut rng,
        )
        .unwrap();
    assert_eq!(first.termination, Termination::Stopped);
    assert_eq!(first.updates, 3);
    assert_eq!(stop.ends.last(), Some(&PlanEnd::Stopped));
    assert_eq!(first.plan_ends.last(), Some(&PlanEnd::Stopped));
    let second = controller
        .run(first.belief, &mut world, &mut NoObserver, &mut rng)
        .unwrap();
    assert_ne!(second.termination, Termination::Stopped);
    assert!(second.updates > 0);

    // Asked in the middle of an action's three measurements, the stop
    // still filters the rest of them: none the world moved through is lost.
    let at = std::rc::Rc::new(std::cell::Cell::new(step_edge::START));
    let inner = step_edge::StepEdgeWorld::new(step_edge::START, edge, rng.clone()).unwrap();
    let mut world = SubStepWorld { inner, at };
    let mut stop = StopAfter {
        after: 4,
        updates: 0,
        ends: Vec::new(),
    };
    let run = controller
        .run(
            step_edge::histogram_prior().unwrap(),
            &mut world,
            &mut stop,
            &mut rng,
        )
        .unwrap();
    assert_eq!(run.termination, Termination::Stopped);
    assert_eq!(run.updates, 6);
    assert_eq!(stop.updates, 6);
}

/// Per plan: the (step, Θ) of every update, and how the plan ended.
#[derive(Default)]
struct GoalLog {
    updates: Vec<Vec<(usize, f64)>>,
    ends: Vec<(PlanEnd, usize)>,
}
impl Observer<HistogramBelief> for GoalLog {
    fn on_plan(&mut self, _index: usize, _plan: &Plan<HistogramBelief>) {
        self.updates.push(Vec::new());
    }
    fn on_update(&mut self, event: &UpdateEvent<'_, HistogramBelief>) {
        if let Some(plan) = self.updates.last_mut() {
            plan.push((event.step, event.goal_probability));
        }
    }
    fn on_plan_end(&mut self, _index: usize, end: PlanEnd, steps: usize) {
        self.ends.push((end, steps));
    }
}

/// With `GoalTest::EveryUpdate` no plan runs past the action in which `Θ`
/// reached `ω`, and such a plan ends `GoalReached`; with the paper's
/// `BetweenPlans` some plan does run on (so the test tells the two apart),
/// on the same step-edge trials (three measurements per action).
#[test]
fn every_update_goal_test_ends_the_plan_after_the_goal_is_reached() {
    use rand::SeedableRng;
    use slag_core::planner::GoalTest;
    let run = |goal_test: GoalTest, seed: u64| -> GoalLog {
        let settings = ControllerSettings {
            goal_test,
            ..trial_settings()
        };
        let omega = settings.goal_probability;
        let filter = step_edge::histogram_filter().unwrap();
        let controller =
            Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, settings).unwrap();
        let at = std::rc::Rc::new(std::cell::Cell::new(step_edge::START));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let edge = StepEdge::sample_edge(&mut rng);
        let inner = step_edge::StepEdgeWorld::new(step_edge::START, edge, rng.clone()).unwrap();
        let mut world = SubStepWorld { inner, at };
        let mut log = GoalLog::default();
        let summary = controller
            .run(
                step_edge::histogram_prior().unwrap(),
                &mut world,
                &mut log,
                &mut rng,
            )
            .unwrap();
        if summary.termination == slag_core::planner::Termination::GoalReached {
            assert!(summary.goal_probability >= omega);
        }
        log
    };
    let omega = trial_settings().goal_probability;
    // Whether some plan ran an action after the one in which Θ ≥ ω.
    let ran_on = |log: &GoalLog| {
        log.updates.iter().any(|plan| {
            plan.iter()
                .find(|(_, theta)| *theta >= omega)
                .is_some_and(|(step, _)| plan.iter().any(|(s, _)| s > step))
        })
    };
    let (mut paper_ran_on, mut reached) = (0, 0);
    for seed in 0..10 {
        let log = run(GoalTest::EveryUpdate, seed);
        assert!(!ran_on(&log), "seed {seed}: a plan ran past the goal");
        for (plan, (end, _)) in log.updates.iter().zip(&log.ends) {
            if plan.iter().any(|(_, theta)| *theta >= omega) && *end != PlanEnd::UpdateLimit {
                assert_eq!(*end, PlanEnd::GoalReached, "seed {seed}");
                reached += 1;
            }
        }
        paper_ran_on += usize::from(ran_on(&run(GoalTest::BetweenPlans, seed)));
    }
    assert!(reached > 0, "no plan reached the goal");
    assert!(paper_ran_on > 0, "between plans, no plan ran past the goal");
}

#[test]
fn nominal_beliefs_of_a_solve_that_does_not_fit_are_a_typed_error() {
    with_first_plan(4, |planner, prior, plan| {
        let solve = plan.chosen_solve();
        let nominal = planner.nominal_beliefs(prior, solve).unwrap();
        assert_eq!(nominal.len(), solve.actions.len() + 1);
        // A trajectory one knot short of its actions (a solve edited, or from
        // another problem): named, where it used to index past the end.
        let mut short = solve.clone();
        short.evaluation.states[0].pop();
        let err = planner.nominal_beliefs(prior, &short).unwrap_err();
        assert!(matches!(err, Error::DimensionMismatch { .. }), "{err:?}");
        assert!(err.to_string().contains("knots"), "{err}");
        let mut none = solve.clone();
        none.evaluation.states.clear();
        let err = planner.nominal_beliefs(prior, &none).unwrap_err();
        assert!(err.to_string().contains("solve"), "{err}");
    });
}

/// `create_plan` checks `r` and `ω` as the controller's settings do: a
/// typed error naming the field, before any solve.
#[test]
fn create_plan_rejects_a_bad_goal_radius_or_probability() {
    let filter = step_edge::histogram_filter().unwrap();
    let planner = Planner::new(
        &StepEdge,
        &StepEdge,
        &StepEdge,
        &filter,
        trial_settings().planner,
    )
    .unwrap();
    let prior = step_edge::histogram_prior().unwrap();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    let samples = planner
        .draw_samples(&prior, &[step_edge::START], &mut rng)
        .unwrap();
    let bad = [
        (0.01, f64::NAN, "goal_probability"),
        (0.01, -1.0, "goal_probability"),
        (0.01, 0.0, "goal_probability"),
        (0.01, 2.0, "goal_probability"),
        (-0.01, 0.5, "goal_radius"),
        (0.0, 0.5, "goal_radius"),
        (f64::NAN, 0.5, "goal_radius"),
        (f64::INFINITY, 0.5, "goal_radius"),
    ];
    for (radius, omega, name) in bad {
        let err = planner
            .create_plan(&prior, samples.clone(), None, radius, omega, false)
            .unwrap_err();
        match &err {
            Error::InvalidArgument { field, .. } => assert_eq!(field, name, "{err}"),
            other => panic!("r = {radius}, ω = {omega}: {other}"),
        }
    }
}

/// Each plan's goal-directed solve status, as an observer sees them.
#[derive(Default)]
struct GoalStatuses(Vec<SqpStatus>);
impl Observer<HistogramBelief> for GoalStatuses {
    fn on_plan(&mut self, _index: usize, plan: &Plan<HistogramBelief>) {
        self.0.push(plan.solves[0].sqp.status.clone());
    }
}

/// The summary counts the plans whose goal-directed solve failed and
/// gives the last one's status, as the plans themselves show: with a
/// horizon too short to reach the goal from the start, the first plans'
/// goal-directed solves fail.
#[test]
fn the_summary_says_how_many_goal_directed_solves_failed() {
    let filter = step_edge::histogram_filter().unwrap();
    for (horizon, some_fail) in [(3, true), (20, false)] {
        let mut settings = trial_settings();
        settings.planner.horizon = horizon;
        settings.max_plans = 4;
        let controller =
            Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, settings).unwrap();
        let rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(7);
        let mut world = step_edge::StepEdgeWorld::new(step_edge::START, 0.1, rng).unwrap();
        let mut seen = GoalStatuses::default();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(8);
        let summary = controller
            .run(
                step_edge::histogram_prior().unwrap(),
                &mut world,
                &mut seen,
                &mut rng,
            )
            .unwrap();
        let failed = seen
            .0
            .iter()
            .filter(|s| **s != SqpStatus::Converged)
            .count();
        assert_eq!(summary.goal_solves_failed, failed, "horizon {horizon}");
        assert_eq!(summary.last_goal_status.as_ref(), seen.0.last());
        assert_eq!(seen.0.len(), summary.plans);
        if some_fail {
            // Two steps of at most 0.05 from -0.3: an edge 0.4 away.
            assert_ne!(seen.0[0], SqpStatus::Converged);
            assert!(failed >= 1);
        }
    }
}

/// Counts the interrupt questions, and interrupts at the `at`-th.
#[derive(Default)]
struct InterruptAt {
    at: Option<usize>,
    asked: usize,
    updates: usize,
    /// Per plan made: (questions asked, updates made) once it was made,
    /// and the SQP iterations of its solves.
    plans: Vec<(usize, usize, usize)>,
}
impl Observer<HistogramBelief> for InterruptAt {
    fn on_plan(&mut self, _index: usize, plan: &Plan<HistogramBelief>) {
        let iterations = plan.solves.iter().map(|s| s.sqp.history.len()).sum();
        self.plans.push((self.asked, self.updates, iterations));
    }
    fn on_update(&mut self, _event: &UpdateEvent<'_, HistogramBelief>) {
        self.updates += 1;
    }
    fn interrupt_requested(&mut self) -> bool {
        self.asked += 1;
        self.at == Some(self.asked)
    }
}

/// The interrupt is asked once per SQP iteration of every plan's solves
/// (asking changes nothing), and a `true` abandons the plan being made: the
/// run ends `Stopped` with the plans and updates made before it.
#[test]
fn an_observer_can_interrupt_planning() {
    use rand::SeedableRng;
    use slag_core::planner::Termination;
    let filter = step_edge::histogram_filter().unwrap();
    let controller =
        Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, trial_settings()).unwrap();
    let run = |observer: &mut dyn Observer<HistogramBelief>| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let edge = StepEdge::sample_edge(&mut rng);
        let mut world = step_edge::StepEdgeWorld::new(step_edge::START, edge, rng.clone()).unwrap();
        controller
            .run(
                step_edge::histogram_prior().unwrap(),
                &mut world,
                observer,
                &mut rng,
            )
            .unwrap()
    };
    let plain = run(&mut NoObserver);
    let mut counting = InterruptAt::default();
    let counted = run(&mut counting);
    assert_eq!(counted.termination, plain.termination);
    assert_eq!(counted.updates, plain.updates);
    assert_eq!(counted.plan_ends, plain.plan_ends);
    assert_eq!(
        counted.belief.log_probabilities(),
        plain.belief.log_probabilities()
    );
    assert!(counting.plans.len() >= 2, "{} plans", counting.plans.len());
    // Once per iteration of the kept solves (step-edge plans have no
    // seeds, so no other solve runs).
    let iterations: usize = counting.plans.iter().map(|p| p.2).sum();
    assert_eq!(counting.asked, iterations);
    // Interrupted at the first question while the second plan is made
    // (the first plan was made after `asked_before` questions).
    let asked_before = counting.plans[0].0;
    let updates_before = counting.plans[1].1;
    let mut interrupt = InterruptAt {
        at: Some(asked_before + 1),
        ..InterruptAt::default()
    };
    let stopped = run(&mut interrupt);
    assert_eq!(stopped.termination, Termination::Stopped);
    assert_eq!(stopped.plans, 1);
    assert_eq!(stopped.plan_ends, plain.plan_ends[..1]);
    assert_eq!(stopped.updates, updates_before);
    assert_eq!(interrupt.asked, asked_before + 1);
    assert_eq!(interrupt.plans.len(), 1);
}

/// `create_plan_until` with a stop that never fires is `create_plan`; one
/// that fires at its `n`-th question abandons the plan there (`None`),
/// having asked once per SQP iteration up to it.
#[test]
fn create_plan_until_abandons_the_plan_when_asked() {
    with_first_plan(20, |planner, prior, plan| {
        let samples = plan.samples.clone();
        let mut asked = 0;
        let same = planner
            .create_plan_until(
                prior,
                samples.clone(),
                None,
                0.01,
                0.5,
                false,
                20,
                &mut || {
                    asked += 1;
                    false
                },
            )
            .unwrap()
            .unwrap();
        assert_eq!(same.actions(), plan.actions());
        let iterations: usize = plan.solves.iter().map(|s| s.sqp.history.len()).sum();
        assert_eq!(asked, iterations);
        assert!(iterations >= 2, "{iterations} iterations");
        let mut asked = 0;
        let stopped = planner
            .create_plan_until(prior, samples, None, 0.01, 0.5, false, 20, &mut || {
                asked += 1;
                asked == 2
            })
            .unwrap();
        assert!(stopped.is_none());
        assert_eq!(asked, 2);
    });
}
