//! `CreatePlan` (docs/spec/ALGORITHM.md §6, the paper's Algorithm 2).

use std::ops::ControlFlow;

use nalgebra::DVector;
use rand::RngCore;

use crate::belief::{BayesFilter, Belief, Transition};
use crate::error::{Error, Result, check_len};
use crate::model::{Dynamics, Goal, Observation, StateLayout};
use crate::nlp::IterationStats;
use crate::planner::PlannerSettings;
use crate::planner::settings::{check_goal_set, check_plan_size};
use crate::planner::solve::{DirTranRequest, DirTranSolution, solve_dirtran_observed};

/// Starting action sequences for the goal-directed solve, from the user's
/// knowledge of the domain (a sweep, a push). The SQP is a local method:
/// [`Planner::create_plan`] solves from each seed as well as from the
/// default start and keeps the converged plan with the lowest `J`.
pub trait PlanSeeds {
    /// Action sequences (each `horizon − 1` long) to start from, for these
    /// whole-state samples (`[0]` the hypothesis).
    fn seeds(&self, samples: &[DVector<f64>], horizon: usize) -> Vec<Vec<DVector<f64>>>;
}

/// The models a planner works with: planning dynamics, planning
/// observation, goal, and the Bayes filter that tracks the belief.
pub struct Planner<'a, D: ?Sized, O: ?Sized, G: ?Sized, F> {
    /// Planning dynamics `f`.
    pub dynamics: &'a D,
    /// Planning observation `h`, `Q`.
    pub observation: &'a O,
    /// The goal residual `g`.
    pub goal: &'a G,
    /// The Bayes filter `G(b, u, z)`.
    pub filter: &'a F,
    seeds: Option<&'a dyn PlanSeeds>,
    settings: PlannerSettings,
}

/// A plan: the samples it was made for, its actions and what it expects.
#[derive(Clone, Debug)]
pub struct Plan<B> {
    /// The hypothesis (uncertain part), the belief's mode when planned.
    pub hypothesis: DVector<f64>,
    /// The whole-state samples, `[0]` the hypothesis.
    pub samples: Vec<DVector<f64>>,
    /// Every direct transcription solved for this plan, in order (the
    /// goal-directed one first; an information-gathering one may follow).
    pub solves: Vec<DirTranSolution>,
    /// Index into `solves` of the solve whose actions are executed.
    pub chosen: usize,
    /// The nominal beliefs `b̄_1 .. b̄_T` of the chosen plan (the filter
    /// run on the observations the hypothesis would produce), when they were
    /// needed (KL divergence test or information plans).
    pub nominal_beliefs: Option<Vec<B>>,
    /// `Θ(b̄_T, r, x_g)` of the goal-directed plan, when computed.
    pub nominal_goal_probability: Option<f64>,
}

impl<B> Plan<B> {
    /// The executed solve.
    ///
    /// # Panics
    /// If `chosen` is not an index into `solves` (never for a plan
    /// [`Planner::create_plan`] made).
    pub fn chosen_solve(&self) -> &DirTranSolution {
        &self.solves[self.chosen]
    }

    /// The executed actions.
    pub fn actions(&self) -> &[DVector<f64>] {
        &self.chosen_solve().actions
    }

    /// Whether the executed plan carries the goal constraint.
    pub fn goal_directed(&self) -> bool {
        self.chosen_solve().goal_directed
    }

    /// `J` of the executed plan.
    pub fn cost(&self) -> f64 {
        self.chosen_solve().evaluation.cost
    }
}

/// `Θ(b, r, g)`: the belief's probability that `‖g(known, x)‖ ≤ r`, in
/// `[0, 1]` (a mass summed over cells or samples whose probabilities sum
/// to 1 up to rounding can exceed 1 by a few ulps; it is clamped).
pub fn goal_probability<B: Belief, G: Goal + ?Sized>(
    belief: &B,
    goal: &G,
    layout: StateLayout,
    known: &[f64],
    radius: f64,
) -> Result<f64> {
    check_len("known state", layout.known, known.len())?;
    check_len("belief dimension", layout.uncertain, belief.dim())?;
    let mut x = DVector::zeros(layout.dim());
    x.as_mut_slice()[..layout.known].copy_from_slice(known);
    let mut failure = None;
    let r2 = radius * radius;
    let mass = belief.mass_where(&mut |w| {
        if failure.is_some() {
            return false;
        }
        if w.len() != layout.uncertain {
            failure = Some(Error::dimension(
                "state visited by the belief's mass_where",
                layout.uncertain,
                w.len(),
            ));
            return false;
        }
        x.as_mut_slice()[layout.known..].copy_from_slice(w);
        match goal.residual_norm_squared(&x) {
            Ok(n2) if n2.is_finite() => n2 <= r2,
            Ok(_) => {
                failure = Some(Error::non_finite(format!(
                    "goal residual g(x) at x = {}",
                    crate::error::show_vector(x.as_slice())
                )));
                false
            }
            Err(e) => {
                failure = Some(e);
                false
            }
        }
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(mass.clamp(0.0, 1.0)),
    }
}

impl<'a, D, O, G, F> Planner<'a, D, O, G, F>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
    G: Goal + ?Sized,
    F: BayesFilter,
{
    /// A planner over these models; validates the settings, and checks
    /// the filter's state layout ([`BayesFilter::layout`], if it reports
    /// one) against the dynamics'.
    pub fn new(
        dynamics: &'a D,
        observation: &'a O,
        goal: &'a G,
        filter: &'a F,
        settings: PlannerSettings,
    ) -> Result<Self> {
        settings.validate()?;
        if let Some(scale) = &settings.region_scale {
            // (Found here rather than at the first plan.)
            let n = dynamics.layout().dim();
            if scale.len() != n {
                return Err(Error::invalid(
                    "region_scale",
                    format!(
                        "need one length per state component ({n}), got {}",
                        scale.len()
                    ),
                ));
            }
        }
        if let Some(tracking) = filter.layout() {
            let layout = dynamics.layout();
            check_len("filter's known dimension", layout.known, tracking.known)?;
            check_len(
                "filter's uncertain dimension",
                layout.uncertain,
                tracking.uncertain,
            )?;
        }
        Ok(Self {
            dynamics,
            observation,
            goal,
            filter,
            seeds: None,
            settings,
        })
    }

    /// Also starts each goal-directed solve from `seeds`' sequences.
    pub fn with_seeds(mut self, seeds: &'a dyn PlanSeeds) -> Self {
        self.seeds = Some(seeds);
        self
    }

    /// The settings.
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    /// The hypothesis (the belief's mode) and `k − 1` samples above the
    /// density threshold, joined with the known state into whole states.
    pub fn draw_samples(
        &self,
        belief: &F::Belief,
        known: &[f64],
        rng: &mut dyn RngCore,
    ) -> Result<Vec<DVector<f64>>> {
        let layout = self.dynamics.layout();
        let mode = belief.mode();
        let others = belief.sample(
            self.settings.samples - 1,
            self.settings.min_relative_density,
            rng,
        )?;
        std::iter::once(mode)
            .chain(others)
            .map(|w| layout.join(known, w.as_slice()))
            .collect()
    }

    fn request<'s>(
        &'s self,
        samples: &'s [DVector<f64>],
        goal: Option<&'s G>,
        horizon: usize,
    ) -> DirTranRequest<'s, D, O, G> {
        DirTranRequest {
            dynamics: self.dynamics,
            observation: self.observation,
            goal,
            samples,
            horizon,
            action_cost: self.settings.action_cost,
            transcription: self.settings.transcription,
            weight_form: self.settings.weight_form,
            sqp: &self.settings.sqp,
            region_scale: self.settings.region_scale.as_deref(),
        }
    }

    /// How far `solve`'s hypothesis ends from the goal, `‖g(x¹_T)‖`.
    fn end_distance(&self, solve: &DirTranSolution) -> Result<f64> {
        match solve.evaluation.states.first().and_then(|s| s.last()) {
            Some(end) => Ok(self.goal.residual_norm_squared(end)?.sqrt()),
            None => Err(Error::model("planner", "a solve without states")),
        }
    }

    /// The nominal beliefs of `solve`: `b̄_1 = b`,
    /// `b̄_{t+1} = G(b̄_t, u_t, h(x¹_{t+1}))` with the tracking model's
    /// expected observation at the hypothesis's trajectory.
    pub fn nominal_beliefs(
        &self,
        belief: &F::Belief,
        solve: &DirTranSolution,
    ) -> Result<Vec<F::Belief>> {
        let layout = self.dynamics.layout();
        // (`solve` may come from elsewhere: check it fits before indexing.)
        let hyp = solve
            .evaluation
            .states
            .first()
            .ok_or_else(|| Error::invalid("solve", "its evaluation holds no trajectory"))?;
        check_len(
            "knots of the solve's hypothesis trajectory (actions + 1)",
            solve.actions.len() + 1,
            hyp.len(),
        )?;
        for x in hyp {
            check_len(
                "state of the solve's hypothesis trajectory",
                layout.dim(),
                x.len(),
            )?;
        }
        let mut beliefs = Vec::with_capacity(hyp.len());
        beliefs.push(belief.clone());
        for (t, u) in solve.actions.iter().enumerate() {
            let (before, after) = (&hyp[t], &hyp[t + 1]);
            let z = self.filter.expected_observation(
                layout.known_part(after.as_slice()),
                layout.uncertain_part(after.as_slice()),
            )?;
            let mut next = beliefs.last().unwrap_or(belief).clone();
            let transition = Transition {
                known_before: layout.known_part(before.as_slice()),
                action: u.as_slice(),
                known_after: layout.known_part(after.as_slice()),
            };
            self.filter.update(&mut next, &transition, z.as_slice())?;
            beliefs.push(next);
        }
        Ok(beliefs)
    }

    /// `CreatePlan(b, x¹..x^k, x_g, T)`: the goal-directed direct
    /// transcription; if it does not converge, or (with
    /// `information_plans`) its nominal final belief has
    /// `Θ(b̄_T, r, x_g) < ω`, the information-gathering one without the goal,
    /// started from the goal-directed solution (never from zero motion: see
    /// the flat-start trap in docs/spec/ALGORITHM.md §5). `initial_actions` start the
    /// goal-directed solve (e.g. the rest of the previous plan); zero motion
    /// when `None`. `with_nominal` forces the nominal beliefs to be computed.
    /// `radius` (a finite `r > 0`) and `omega` (`0 < ω ≤ 1`) are checked as
    /// [`ControllerSettings`](crate::planner::ControllerSettings)'s
    /// `goal_radius` and `goal_probability`: an [`Error::InvalidArgument`]
    /// naming those fields.
    pub fn create_plan(
        &self,
        belief: &F::Belief,
        samples: Vec<DVector<f64>>,
        initial_actions: Option<&[DVector<f64>]>,
        radius: f64,
        omega: f64,
        with_nominal: bool,
    ) -> Result<Plan<F::Belief>> {
        self.create_plan_with_horizon(
            belief,
            samples,
            initial_actions,
            radius,
            omega,
            with_nominal,
            self.settings.horizon,
        )
    }

    /// [`Planner::create_plan`] over `horizon` knots instead of the
    /// settings' `T` (`horizon ≥ 2`; `initial_actions`, if given, must be
    /// `horizon − 1` long).
    #[allow(clippy::too_many_arguments)]
    pub fn create_plan_with_horizon(
        &self,
        belief: &F::Belief,
        samples: Vec<DVector<f64>>,
        initial_actions: Option<&[DVector<f64>]>,
        radius: f64,
        omega: f64,
        with_nominal: bool,
        horizon: usize,
    ) -> Result<Plan<F::Belief>> {
        self.create_plan_until(
            belief,
            samples,
            initial_actions,
            radius,
            omega,
            with_nominal,
            horizon,
            &mut || false,
        )?
        .ok_or_else(|| Error::invalid("create plan", "internal: interrupted without a stop"))
    }

    /// [`Planner::create_plan_with_horizon`], asking `stop` after every
    /// SQP iteration of its solves: `Ok(None)` once it says `true` (the
    /// plan being made is abandoned after that iteration). For Ctrl-C and
    /// deadlines: a plan with a long horizon or many samples can take
    /// minutes. The [`Controller`](crate::planner::Controller) asks its
    /// observer's [`Observer::interrupt_requested`](crate::planner::Observer::interrupt_requested) here.
    #[allow(clippy::too_many_arguments)]
    pub fn create_plan_until(
        &self,
        belief: &F::Belief,
        samples: Vec<DVector<f64>>,
        initial_actions: Option<&[DVector<f64>]>,
        radius: f64,
        omega: f64,
        with_nominal: bool,
        horizon: usize,
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<Option<Plan<F::Belief>>> {
        // Once `stop` says so, the plan is abandoned after the solve under
        // way (even if its last iteration converged).
        let mut stopped = false;
        let mut solve = |request: &DirTranRequest<'_, D, O, G>, start: &[DVector<f64>]| {
            let solution = solve_dirtran_observed(request, start, &mut |_: &IterationStats| {
                stopped = stopped || stop();
                if stopped {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })?;
            Ok::<_, Error>((!stopped).then_some(solution))
        };
        check_goal_set(radius, omega)?;
        check_plan_size(samples.len(), horizon)?;
        let layout = self.dynamics.layout();
        let steps = horizon - 1;
        let zeros = vec![DVector::zeros(self.dynamics.action_dim()); steps];
        let start = initial_actions.unwrap_or(&zeros);
        let request = self.request(&samples, Some(self.goal), horizon);
        let Some(mut goal_solve) = solve(&request, start)? else {
            return Ok(None);
        };
        if let Some(seeds) = self.seeds {
            for seed in seeds.seeds(&samples, horizon) {
                let Some(candidate) = solve(&request, &seed)? else {
                    return Ok(None);
                };
                let better = match (candidate.converged(), goal_solve.converged()) {
                    (true, false) => true,
                    (true, true) => candidate.evaluation.cost < goal_solve.evaluation.cost,
                    _ => false,
                };
                if better {
                    goal_solve = candidate;
                }
            }
        }
        let mut plan = Plan {
            hypothesis: DVector::from_column_slice(layout.uncertain_part(samples[0].as_slice())),
            samples: samples.clone(),
            solves: vec![goal_solve],
            chosen: 0,
            nominal_beliefs: None,
            nominal_goal_probability: None,
        };
        let need_nominal = with_nominal || self.settings.information_plans;
        let mut want_information = !plan.solves[0].converged();
        if need_nominal && !want_information {
            let nominal = self.nominal_beliefs(belief, &plan.solves[0])?;
            let end = plan.solves[0].evaluation.states[0]
                .last()
                .unwrap_or(&samples[0]);
            let last = nominal.last().unwrap_or(belief);
            let theta = goal_probability(
                last,
                self.goal,
                layout,
                layout.known_part(end.as_slice()),
                radius,
            )?;
            plan.nominal_goal_probability = Some(theta);
            want_information = self.settings.information_plans && theta < omega;
            plan.nominal_beliefs = Some(nominal);
        }
        if want_information {
            let warm = plan.solves[0].actions.clone();
            let Some(info) = solve(&self.request(&samples, None, horizon), &warm)? else {
                return Ok(None);
            };
            // Keep the goal-directed plan when the information plan failed
            // and the goal-directed one did not.
            let mut use_info = info.converged() || !plan.solves[0].converged();
            if use_info
                && !plan.solves[0].converged()
                && let Some(limit) = self.settings.fallback_goal_distance
            {
                let goal = &plan.solves[0];
                let (from_goal, from_info) = (self.end_distance(goal)?, self.end_distance(&info)?);
                if from_info > limit && from_goal < from_info {
                    use_info = false;
                }
            }
            plan.solves.push(info);
            if use_info {
                plan.chosen = 1;
                plan.nominal_beliefs = if need_nominal {
                    Some(self.nominal_beliefs(belief, &plan.solves[1])?)
                } else {
                    None
                };
            }
        }
        if need_nominal && plan.nominal_beliefs.is_none() {
            plan.nominal_beliefs = Some(self.nominal_beliefs(belief, plan.chosen_solve())?);
        }
        Ok(Some(plan))
    }
}
