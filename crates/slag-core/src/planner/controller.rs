//! The re-planning controller (docs/spec/ALGORITHM.md §7, the paper's Algorithm 1).

use nalgebra::DVector;
use rand::RngCore;
use serde::{Deserialize, Serialize};

use crate::belief::{BayesFilter, Belief, Transition};
use crate::error::{Error, Result, check_finite, check_len};
use crate::model::{Dynamics, Goal, Observation};
use crate::nlp::SqpStatus;
use crate::planner::create::{Planner, goal_probability};
use crate::planner::settings::GoalTest;
use crate::planner::world::{Observer, PlanEnd, UpdateEvent, World};
use crate::planner::{ControllerSettings, DivergenceTest};

/// Why the controller stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// `Θ(b, r, x_g) ≥ ω`: the belief is confident the goal is reached.
    GoalReached,
    /// The filter-update limit was reached first.
    UpdateLimit,
    /// The plan limit was reached first.
    PlanLimit,
    /// The observer asked to stop ([`Observer::stop_requested`], or
    /// [`Observer::interrupt_requested`] while a plan was being made).
    Stopped,
}

impl Termination {
    /// The name used in serialised results (`goal_reached`, ...), which
    /// [`std::fmt::Display`] also prints.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::GoalReached => "goal_reached",
            Self::UpdateLimit => "update_limit",
            Self::PlanLimit => "plan_limit",
            Self::Stopped => "stopped",
        }
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What a controller run did.
#[derive(Clone, Debug)]
pub struct RunSummary<B> {
    /// Why it stopped.
    pub termination: Termination,
    /// Filter updates made.
    pub updates: usize,
    /// Plans made.
    pub plans: usize,
    /// How each plan's execution ended.
    pub plan_ends: Vec<PlanEnd>,
    /// `Θ(b, r, x_g)` at the end.
    pub goal_probability: f64,
    /// The final belief.
    pub belief: B,
    /// Plans whose goal-directed solve (their first) did not converge, so
    /// that a fallback was executed: most of them, in a run that ended at
    /// the plan limit, says the goal was out of one plan's reach
    /// ([`PlannerSettings::fallback_goal_distance`](crate::planner::PlannerSettings::fallback_goal_distance))
    /// or a model is not smooth (or not finite) along the way.
    pub goal_solves_failed: usize,
    /// The SQP status of the last plan's goal-directed solve (`None`
    /// without a plan).
    pub last_goal_status: Option<SqpStatus>,
}

/// Algorithm 1 over a [`Planner`]'s models.
pub struct Controller<'a, D: ?Sized, O: ?Sized, G: ?Sized, F> {
    planner: Planner<'a, D, O, G, F>,
    settings: ControllerSettings,
}

impl<'a, D, O, G, F> Controller<'a, D, O, G, F>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
    G: Goal + ?Sized,
    F: BayesFilter,
{
    /// A controller over these models; validates the settings.
    pub fn new(
        dynamics: &'a D,
        observation: &'a O,
        goal: &'a G,
        filter: &'a F,
        settings: ControllerSettings,
    ) -> Result<Self> {
        settings.validate()?;
        let planner = Planner::new(
            dynamics,
            observation,
            goal,
            filter,
            settings.planner.clone(),
        )
        .map_err(crate::planner::settings::planner_field)?;
        Ok(Self { planner, settings })
    }

    /// Also starts each goal-directed solve from `seeds`' sequences (see
    /// [`PlanSeeds`](crate::planner::PlanSeeds)).
    pub fn with_seeds(mut self, seeds: &'a dyn crate::planner::PlanSeeds) -> Self {
        self.planner = self.planner.with_seeds(seeds);
        self
    }

    /// The planner.
    pub fn planner(&self) -> &Planner<'a, D, O, G, F> {
        &self.planner
    }

    /// The settings.
    pub fn settings(&self) -> &ControllerSettings {
        &self.settings
    }

    fn theta(&self, belief: &F::Belief, known: &[f64]) -> Result<f64> {
        goal_probability(
            belief,
            self.planner.goal,
            self.planner.dynamics.layout(),
            known,
            self.settings.goal_radius,
        )
    }

    /// Runs Algorithm 1 from `belief` until `Θ(b, r, x_g) ≥ ω` or a limit:
    /// plan, execute with a filter update per measurement, re-plan when the
    /// belief diverges from the plan's (once the executed part has gained
    /// information, `J < 1 − ρ`) or the plan runs out. By default, as in the
    /// paper, `Θ` is tested between plans, not during one: a goal-directed
    /// plan runs to its end, which puts the robot on the hypothesis's goal
    /// rather than on the edge of the goal ball (measured on step-edge:
    /// stopping mid-plan ends trials ≈ r from the goal); with
    /// [`GoalTest::EveryUpdate`] it is also tested after every update.
    /// Every plan has the planner's `T` knots unless `replan_horizon`
    /// shrinks re-plans to the last full plan's deadline (see
    /// [`ReplanHorizon`](crate::planner::ReplanHorizon)).
    /// `rng` draws the samples; the run is a pure function of its inputs and
    /// `rng`'s state.
    pub fn run<W: World + ?Sized>(
        &self,
        mut belief: F::Belief,
        world: &mut W,
        observer: &mut dyn Observer<F::Belief>,
        rng: &mut dyn RngCore,
    ) -> Result<RunSummary<F::Belief>> {
        let layout = self.planner.dynamics.layout();
        let s = &self.settings;
        let with_kl = matches!(s.divergence, DivergenceTest::KlDivergence { .. });
        let mut known = world.known_state();
        check_len("world known state", layout.known, known.len())?;
        check_finite("world known state", known.as_slice())?;
        let mut theta = self.theta(&belief, known.as_slice())?;
        let mut updates = 0;
        let mut plan_ends = Vec::new();
        let (mut goal_solves_failed, mut last_goal_status) = (0, None);
        let mut warm: Option<Vec<DVector<f64>>> = None;
        // Actions executed since the last full plan began.
        let mut since_full: Option<usize> = None;
        let termination = loop {
            if theta >= s.goal_probability {
                break Termination::GoalReached;
            }
            if updates >= s.max_updates {
                break Termination::UpdateLimit;
            }
            if plan_ends.len() >= s.max_plans {
                break Termination::PlanLimit;
            }
            let index = plan_ends.len();
            let samples = self.planner.draw_samples(&belief, known.as_slice(), rng)?;
            let (steps, full) = s.replan_horizon.next_actions(s.planner.horizon, since_full);
            if full {
                since_full = Some(0);
            }
            if let Some(w) = warm.as_mut() {
                w.resize(steps, DVector::zeros(self.planner.dynamics.action_dim()));
            }
            let Some(plan) = self.planner.create_plan_until(
                &belief,
                samples,
                warm.as_deref(),
                s.goal_radius,
                s.goal_probability,
                with_kl,
                steps + 1,
                &mut || observer.interrupt_requested(),
            )?
            else {
                break Termination::Stopped;
            };
            if let Some(goal_solve) = plan.solves.first() {
                goal_solves_failed += usize::from(!goal_solve.converged());
                last_goal_status = Some(goal_solve.sqp.status.clone());
            }
            observer.on_plan(index, &plan);
            let actions = plan.actions().to_vec();
            let confusion = &plan.chosen_solve().evaluation.confusion;
            let mut end = PlanEnd::Completed;
            let mut executed = 0;
            'plan: for (t, u) in actions.iter().enumerate() {
                let measurements = world.execute(u)?;
                if measurements.is_empty() {
                    return Err(Error::model(
                        "world",
                        "execute returned no measurement for an action",
                    ));
                }
                executed = t + 1;
                for measurement in &measurements {
                    check_len(
                        "measurement known state",
                        layout.known,
                        measurement.known.len(),
                    )?;
                    check_finite("world measurement known part", measurement.known.as_slice())?;
                    check_finite("measurement", measurement.z.as_slice())?;
                    let transition = Transition {
                        known_before: known.as_slice(),
                        action: u.as_slice(),
                        known_after: measurement.known.as_slice(),
                    };
                    self.planner.filter.update(
                        &mut belief,
                        &transition,
                        measurement.z.as_slice(),
                    )?;
                    known = measurement.known.clone();
                    updates += 1;
                    theta = self.theta(&belief, known.as_slice())?;
                    observer.on_update(&UpdateEvent {
                        update: updates,
                        plan: index,
                        step: t,
                        action: u,
                        measurement,
                        belief: &belief,
                        goal_probability: theta,
                    });
                    // A stop, like a divergence, ends the plan after the
                    // action's remaining measurements.
                    if end != PlanEnd::Stopped && observer.stop_requested() {
                        end = PlanEnd::Stopped;
                    }
                    if updates >= s.max_updates {
                        end = PlanEnd::UpdateLimit;
                        break 'plan;
                    }
                    // Like a divergence, the goal ends the plan after the
                    // action's remaining measurements.
                    if end == PlanEnd::Completed
                        && s.goal_test == GoalTest::EveryUpdate
                        && theta >= s.goal_probability
                    {
                        end = PlanEnd::GoalReached;
                    }
                    // Once diverged, the action's remaining measurements are
                    // still filtered: the world has already moved through
                    // them, and the next plan must start from where it is.
                    let informed =
                        confusion.get(t + 1).copied().unwrap_or(1.0) < 1.0 - s.min_information;
                    if end == PlanEnd::Completed
                        && informed
                        && self.diverged(
                            &belief,
                            &plan.hypothesis,
                            plan.nominal_beliefs.as_deref(),
                            t + 1,
                        )?
                    {
                        end = PlanEnd::Diverged;
                    }
                }
                if end != PlanEnd::Completed {
                    break 'plan;
                }
            }
            observer.on_plan_end(index, end, executed);
            since_full = since_full.map(|done| done + executed);
            plan_ends.push(end);
            if end == PlanEnd::Stopped {
                break Termination::Stopped;
            }
            // Warm-start the next goal-directed solve with what is left of
            // this plan, padded with zero motion.
            let mut rest: Vec<DVector<f64>> = actions.iter().skip(executed).cloned().collect();
            rest.resize(
                actions.len(),
                DVector::zeros(self.planner.dynamics.action_dim()),
            );
            warm = Some(rest);
        };
        Ok(RunSummary {
            termination,
            updates,
            plans: plan_ends.len(),
            plan_ends,
            goal_probability: theta,
            belief,
            goal_solves_failed,
            last_goal_status,
        })
    }

    fn diverged(
        &self,
        belief: &F::Belief,
        hypothesis: &DVector<f64>,
        nominal: Option<&[F::Belief]>,
        knot: usize,
    ) -> Result<bool> {
        match self.settings.divergence {
            DivergenceTest::HypothesisRatio { threshold } => {
                Ok(belief.hypothesis_ratio(hypothesis.as_slice())? < threshold)
            }
            DivergenceTest::KlDivergence { threshold } => {
                let nominal = nominal.ok_or_else(|| {
                    Error::invalid("divergence", "KL test needs the plan's nominal beliefs")
                })?;
                match nominal.get(knot) {
                    Some(b) => Ok(belief.kl_divergence(b)? > threshold),
                    None => Ok(false),
                }
            }
        }
    }
}
