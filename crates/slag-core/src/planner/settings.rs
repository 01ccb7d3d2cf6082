//! Validated settings of the planner and the re-planning controller.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::nlp::{HessianApproximation, SqpSettings};
use crate::planner::{Transcription, WeightForm};

/// Settings of `CreatePlan` (docs/spec/ALGORITHM.md §6) and the direct transcription
/// it solves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerSettings {
    /// Number of samples `k`, the hypothesis included, in `[2,
    /// MAX_SAMPLES]`. Default 15, the paper's.
    pub samples: usize,
    /// Planning horizon `T` in knots, so `T − 1` actions, in `[2,
    /// MAX_HORIZON]`, with `samples × horizon ≤ MAX_SAMPLE_KNOTS`. Default
    /// 20.
    pub horizon: usize,
    /// Action-cost weight `α ≥ 0` in `J`. Default 0.5 (our choice: on the
    /// step-edge domain a full-speed 19-step plan then costs ≈ 0.02, an
    /// order of magnitude below the information term's range `[1/k, 1]`).
    pub action_cost: f64,
    /// Samples other than the hypothesis are drawn among states whose
    /// density is at least this fraction of the mode's (`0 < ε ≤ 1`): the
    /// scale-free form of the paper's threshold. Default 0.01.
    pub min_relative_density: f64,
    /// How Problem 1 is transcribed. Default [`Transcription::Shooting`]
    /// (see its docs and the README's measurements for why).
    pub transcription: Transcription,
    /// How the weights are transcribed (direct transcription only).
    /// Default [`WeightForm::Log`].
    pub weight_form: WeightForm,
    /// When the goal-directed plan's nominal final belief is not confident
    /// (`Θ(b̄_T) < ω`), replace it by an information-gathering plan without
    /// the goal constraint (Algorithm 2, steps 3–5). Default `true`; the
    /// paper's hardware run used `false` (always goal-directed).
    pub information_plans: bool,
    /// When the goal-directed solve does not converge, the information plan
    /// (no goal) is executed instead (docs/spec/ALGORITHM.md §6), and it may lead
    /// away from the goal; once the goal is out of one plan's reach, every
    /// later goal-directed solve fails too. With `Some(d)`, such a fallback
    /// whose hypothesis ends farther than `d` from the goal (`‖g(x¹_T)‖`,
    /// in the goal residual's units) is replaced by the goal-directed
    /// solve's last iterate when that ends nearer. Default `None` (always
    /// the information plan, as is `Some(∞)`). `d > 0`.
    pub fallback_goal_distance: Option<f64>,
    /// Per-state-component lengths `S` of the region about each sample in
    /// the cost's `Γ = 2Q + H S² Hᵀ + …` (one per component of the whole
    /// state, known part first; 0 for known components). Default `None`:
    /// the paper's `S = I`, right for step-edge; range sensors over
    /// metre-scale states need the belief's resolution here.
    pub region_scale: Option<Vec<f64>>,
    /// Settings of the SQP solver used for each direct transcription.
    pub sqp: SqpSettings,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            samples: 15,
            horizon: 20,
            action_cost: 0.5,
            min_relative_density: 0.01,
            transcription: Transcription::Shooting,
            weight_form: WeightForm::Log,
            information_plans: true,
            fallback_goal_distance: None,
            region_scale: None,
            sqp: SqpSettings::default(),
        }
    }
}

/// The most samples `k` a plan may take. The transcription's size grows
/// with `k·T`; a larger count is refused as a typo rather than left to
/// abort on allocation.
pub const MAX_SAMPLES: usize = 10_000;

/// The most knots `T` a plan may have (see [`MAX_SAMPLES`]).
pub const MAX_HORIZON: usize = 100_000;

/// The most sample knots `k·T` a plan may have (the default 15 × 20 is
/// 300; see [`MAX_SAMPLES`]).
pub const MAX_SAMPLE_KNOTS: usize = 10_000_000;

/// Checks a plan's size: `2 ≤ samples ≤ MAX_SAMPLES`, `2 ≤ knots ≤
/// MAX_HORIZON` and `samples · knots ≤ MAX_SAMPLE_KNOTS`, naming `samples`
/// or `horizon`.
pub fn check_plan_size(samples: usize, knots: usize) -> Result<()> {
    if !(2..=MAX_SAMPLES).contains(&samples) {
        return Err(Error::invalid(
            "samples",
            format!(
                "need 2 ≤ k ≤ {MAX_SAMPLES} samples (the hypothesis and at least one other), got {samples}"
            ),
        ));
    }
    if !(2..=MAX_HORIZON).contains(&knots) {
        return Err(Error::invalid(
            "horizon",
            format!("need 2 ≤ T ≤ {MAX_HORIZON} knots, got {knots}"),
        ));
    }
    if samples * knots > MAX_SAMPLE_KNOTS {
        return Err(Error::invalid(
            "horizon",
            format!(
                "{samples} samples × {knots} knots is more than {MAX_SAMPLE_KNOTS} sample knots"
            ),
        ));
    }
    Ok(())
}

impl PlannerSettings {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        check_plan_size(self.samples, self.horizon)?;
        if !(self.action_cost.is_finite() && self.action_cost >= 0.0) {
            return Err(Error::invalid(
                "action_cost",
                format!("need a finite α ≥ 0, got {}", self.action_cost),
            ));
        }
        if !(self.min_relative_density > 0.0 && self.min_relative_density <= 1.0) {
            return Err(Error::invalid(
                "min_relative_density",
                format!("need 0 < ε ≤ 1, got {}", self.min_relative_density),
            ));
        }
        if let Some(d) = self.fallback_goal_distance
            && (d.is_nan() || d <= 0.0)
        {
            return Err(Error::invalid(
                "fallback_goal_distance",
                format!("need a distance > 0 (∞: always the information plan), got {d}"),
            ));
        }
        if let Some(scale) = &self.region_scale {
            crate::planner::cost::check_region_scale(scale)?;
        }
        if self.transcription == Transcription::Shooting
            && self.sqp.hessian == HessianApproximation::Problem
        {
            return Err(Error::invalid(
                "sqp.hessian",
                "the shooting transcription gives no objective Hessian: use \"Auto\" or \"Bfgs\" \
                 (or transcription = \"direct\")",
            ));
        }
        // The solver's fields are named by their path from here.
        self.sqp.validate().map_err(|e| match e {
            Error::InvalidArgument { field, reason } => Error::InvalidArgument {
                field: format!("sqp.{field}"),
                reason,
            },
            other => other,
        })
    }
}

/// When the executed belief has diverged from the plan's (Algorithm 1, step 9).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "test", rename_all = "snake_case", deny_unknown_fields)]
pub enum DivergenceTest {
    /// `D_KL[b_{t+1} ‖ b̄_{t+1}] > threshold` (nats): the paper's algorithm.
    KlDivergence {
        /// `θ`, in nats.
        threshold: f64,
    },
    /// The probability of the plan's hypothesis over that of the most
    /// probable other state falls below `threshold`: the paper's hardware
    /// run (threshold 0.8).
    HypothesisRatio {
        /// The ratio below which the plan is abandoned.
        threshold: f64,
    },
}

impl Default for DivergenceTest {
    fn default() -> Self {
        DivergenceTest::KlDivergence { threshold: 1.0 }
    }
}

/// How long a re-plan's horizon is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(
    tag = "policy",
    rename_all = "snake_case",
    deny_unknown_fields,
    from = "ReplanHorizonFields"
)]
pub enum ReplanHorizon {
    /// Every plan has the planner's horizon `T` (the paper's Algorithm 1).
    #[default]
    Fixed,
    /// A plan made before the previous one ran out keeps its deadline: it
    /// gets the `T − 1` actions of the last full plan minus those executed
    /// since, but never fewer than `min_actions`; once fewer remain, the
    /// next plan is a full one with a new deadline. A re-plan near the goal
    /// then does not spread a short move over `T − 1` steps.
    Shrinking {
        /// The fewest actions of a shrunk plan (≥ 1).
        min_actions: usize,
    },
}

/// [`ReplanHorizon`] as read: serde lets a unit variant of an internally
/// tagged enum ignore any other key (`min_actions` with `policy =
/// "fixed"`, a misspelt key), so `Fixed` is read as an empty struct.
#[derive(Deserialize)]
#[serde(tag = "policy", rename_all = "snake_case", deny_unknown_fields)]
enum ReplanHorizonFields {
    Fixed {},
    Shrinking { min_actions: usize },
}

impl From<ReplanHorizonFields> for ReplanHorizon {
    fn from(fields: ReplanHorizonFields) -> Self {
        match fields {
            ReplanHorizonFields::Fixed {} => ReplanHorizon::Fixed,
            ReplanHorizonFields::Shrinking { min_actions } => {
                ReplanHorizon::Shrinking { min_actions }
            }
        }
    }
}

impl ReplanHorizon {
    /// The number of actions of the next plan, for a planner horizon of
    /// `horizon` knots, when `executed` actions have run since the last
    /// full plan began (`None`: no plan yet). Also says whether the plan
    /// is a full one (a new deadline).
    pub fn next_actions(&self, horizon: usize, executed: Option<usize>) -> (usize, bool) {
        let full = horizon.saturating_sub(1);
        match (self, executed) {
            (ReplanHorizon::Shrinking { min_actions }, Some(done)) => {
                let left = full.saturating_sub(done);
                if left >= *min_actions && left < full {
                    (left, false)
                } else {
                    (full, true)
                }
            }
            _ => (full, true),
        }
    }
}

/// When the controller tests `Θ(b, r, x_g) ≥ ω`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalTest {
    /// Before each plan (the paper's Algorithm 1): a goal-directed plan
    /// runs to its end, even through updates whose belief already has the
    /// goal (its last actions can then carry the robot off it).
    #[default]
    BetweenPlans,
    /// Also after every filter update: the plan ends
    /// ([`PlanEnd::GoalReached`](crate::planner::PlanEnd::GoalReached)) after
    /// the action in which `Θ ≥ ω` (its remaining measurements are still
    /// filtered), and the run ends if `Θ ≥ ω` still holds then. The robot
    /// stops within about `r` of the belief's goal rather than on the
    /// hypothesis's.
    EveryUpdate,
}

/// Settings of the re-planning controller (Algorithm 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSettings {
    /// Settings of plan creation.
    pub planner: PlannerSettings,
    /// Goal radius `r` in the goal residual's units. Default 0.01.
    pub goal_radius: f64,
    /// Stop once `Θ(b, r, x_g) ≥ ω`. Default 0.5, the paper's.
    pub goal_probability: f64,
    /// When `Θ ≥ ω` is tested. Default [`GoalTest::BetweenPlans`] (paper).
    pub goal_test: GoalTest,
    /// The divergence test. Default: KL divergence above 1 nat.
    pub divergence: DivergenceTest,
    /// `ρ`: a diverged plan is abandoned only once its executed part has
    /// brought the information term of `J` below `1 − ρ` (`0 ≤ ρ < 1`).
    /// Default 0.05.
    pub min_information: f64,
    /// Stop after this many filter updates (≥ 1). Default 500.
    pub max_updates: usize,
    /// Stop after this many plans (≥ 1). Default 50.
    pub max_plans: usize,
    /// The horizon of re-plans. Default [`ReplanHorizon::Fixed`] (paper).
    pub replan_horizon: ReplanHorizon,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            planner: PlannerSettings::default(),
            goal_radius: 0.01,
            goal_probability: 0.5,
            goal_test: GoalTest::BetweenPlans,
            divergence: DivergenceTest::default(),
            min_information: 0.05,
            max_updates: 500,
            max_plans: 50,
            replan_horizon: ReplanHorizon::Fixed,
        }
    }
}

/// Checks the goal set `Θ(b, r, x_g) ≥ ω`'s parameters: a finite `r > 0`
/// (`goal_radius`) and `0 < ω ≤ 1` (`goal_probability`).
pub(crate) fn check_goal_set(radius: f64, omega: f64) -> Result<()> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(Error::invalid(
            "goal_radius",
            format!("need r > 0, got {radius}"),
        ));
    }
    if !(omega > 0.0 && omega <= 1.0) {
        return Err(Error::invalid(
            "goal_probability",
            format!("need 0 < ω ≤ 1, got {omega}"),
        ));
    }
    Ok(())
}

/// A planner setting's error as seen from the controller's settings: its
/// field named by its path from there (`planner.horizon`).
pub(crate) fn planner_field(e: Error) -> Error {
    match e {
        Error::InvalidArgument { field, reason } => Error::InvalidArgument {
            field: format!("planner.{field}"),
            reason,
        },
        other => other,
    }
}

impl ControllerSettings {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        self.planner.validate().map_err(planner_field)?;
        check_goal_set(self.goal_radius, self.goal_probability)?;
        match self.divergence {
            DivergenceTest::KlDivergence { threshold }
                if !(threshold.is_finite() && threshold > 0.0) =>
            {
                return Err(Error::invalid(
                    "divergence.threshold",
                    format!("need a KL threshold θ > 0, got {threshold}"),
                ));
            }
            DivergenceTest::HypothesisRatio { threshold }
                if !(threshold.is_finite() && threshold > 0.0) =>
            {
                return Err(Error::invalid(
                    "divergence.threshold",
                    format!("need a ratio threshold > 0, got {threshold}"),
                ));
            }
            _ => {}
        }
        if !(self.min_information >= 0.0 && self.min_information < 1.0) {
            return Err(Error::invalid(
                "min_information",
                format!("need 0 ≤ ρ < 1, got {}", self.min_information),
            ));
        }
        if self.max_updates == 0 {
            return Err(Error::invalid("max_updates", "need at least 1"));
        }
        if self.max_plans == 0 {
            return Err(Error::invalid("max_plans", "need at least 1"));
        }
        if let ReplanHorizon::Shrinking { min_actions: 0 } = self.replan_horizon {
            return Err(Error::invalid(
                "replan_horizon.min_actions",
                "need at least 1",
            ));
        }
        Ok(())
    }
}
