//! The planner's part of a box trial's configuration.

use serde::{Deserialize, Serialize};
use slag_core::nlp::SqpSettings;
use slag_core::planner::{
    ControllerSettings, DivergenceTest, GoalTest, PlannerSettings, ReplanHorizon,
};

use crate::error::SimError;
use crate::robot::PlanningModelConfig;

use super::target_motion::RelocaliseConfig;

/// How the robot plans in a box trial (`[planner]` in TOML).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoxPlannerConfig {
    /// The re-planning controller. Defaults: k = 15 (paper), ω = 0.99
    /// (measured; the paper's 0.5), plans always goal-directed (paper's hardware run), the
    /// hypothesis-ratio divergence test at 0.8 (paper's hardware run),
    /// r = 0.01 m, T = 20 knots, α = 0.5, the region scale of `Γ` at four
    /// bin widths, SQP to an optimality of 1e-4 in at most 30 iterations with
    /// Clarabel's QP tolerance of 1e-8 (choices, measured: see the source).
    pub controller: ControllerSettings,
    /// The smooth planning models.
    pub model: PlanningModelConfig,
    /// Control steps (each with a scan and a filter update) per planning
    /// step: the planner's step is `action_repeat × control.dt_s` (executed
    /// in fewer control steps when slow, see `execute_at_speed_limit`).
    /// Default 5 (choice: a 20-knot plan then spans 9.5 s, enough to reach
    /// the corner 0.35 m away at 0.05 m/s).
    pub action_repeat: usize,
    /// Execute each planning step's motion at up to the speed limit: a
    /// step whose planned velocity is a fraction `f` of
    /// `control.max_speed_mps` (in `‖·‖∞`) moves the same displacement in
    /// `max(1, ⌈f · action_repeat⌉)` control steps (each with a scan and
    /// a filter update) instead of `action_repeat`. The plan's path is
    /// unchanged; a slow plan (the last approach, which the action cost
    /// spreads over the whole horizon) takes fewer updates. Default
    /// `true` (choice, measured 2026-12-23 against `false`, every step held
    /// for its whole duration, before `fallback_goal_distance`: hard seeds 0–575 405 / 576 against 404 /
    /// 576, 69 trials won and 68 lost, failures of 10 cm or more 40
    /// against 39, the median hard trial 151–159 updates against 236–253.5
    /// per block of 144 seeds; easy seeds 0–71 72 / 72 either way, median
    /// 83.5 updates against 96).
    pub execute_at_speed_limit: bool,
    /// Start each goal-directed SQP from the straight, sweep and push
    /// templates as well. Default `true`.
    pub seeds: bool,
    /// Guard the paddle's motion: a control step that would take the
    /// paddle past the target's fitted front line where the belief gives
    /// the target's face more than this probability under it is stopped
    /// at the line (see `trial::guard`). `0 ≤ p < 1`; 0 never guards.
    /// Default `0.05` (choice, measured: most failures used to shove the
    /// target, which the tracking model holds on its line; with the
    /// paper's grid and per-ray corner spread, hard seeds 0–35, the guard
    /// took failures of 10 cm or more from 10 to 6 but successes from 20
    /// to 17, the overconfident belief then blocking needed pushes; all
    /// the defaults give hard 52/72 on seeds 0–71, 5 failures of 10 cm or
    /// more).
    pub target_guard_probability: f64,
    /// The deepest the paddle's tip goes behind the target's fitted front
    /// line (m): a control step that would take it deeper goes no deeper
    /// (see `trial::guard`). `inf` never limits it (the paper's robot).
    /// Default `0.04` (choice, measured: hard seeds 0–431 286 / 432 against
    /// 276 / 432 with the filter grid's deepest `dy`, 0.108 m, the default
    /// until 2026-12-21: 18 trials won and 8 lost, a gain in each block of
    /// 144 seeds; 0.108 m itself gave 185 / 288 against 173 / 288 with
    /// `inf` on seeds 0–287; easy seeds 0–143 unchanged).
    pub max_tip_depth_m: f64,
    /// Re-localise when the target is seen to have moved off its fitted
    /// line (see `trial::target_motion`). Default: on, at most twice.
    pub relocalise: RelocaliseConfig,
}

/// The most control steps a planning step may hold its action for (a
/// planning step of 1 000 s at the default `control.dt_s`): more is refused
/// as a typo.
pub const MAX_ACTION_REPEAT: usize = 10_000;

impl Default for BoxPlannerConfig {
    fn default() -> Self {
        Self {
            controller: ControllerSettings {
                planner: PlannerSettings {
                    samples: 15,
                    horizon: 20,
                    action_cost: 0.5,
                    information_plans: false,
                    // Below one plan's reach (19 steps × 0.5 s × 0.05 m/s =
                    // 0.475 m). Measured 2026-12-23 on hard seeds 0–575
                    // against `None`: 402 / 576 against 405 (10 won, 13
                    // lost), and no trial runs away (hard seed 499 49.6 →
                    // 1.0 cm, seed 3 with `--no-push` 168.6 → 3.1 cm).
                    fallback_goal_distance: Some(0.3),
                    // Four bin widths per uncertain component, none for the
                    // known tip. Measured on seeds 0–11 of each contingency
                    // (successes easy + hard): S = I 9 + 1, one bin width
                    // 3 + 0, four 8 + 5, eight 10 + 2.
                    region_scale: Some(vec![0.0, 0.0, 0.05, 0.1, 0.1, 0.15]),
                    // A plan need not be optimal to 1e-8: measured on the
                    // 12 + 12 experiment, these bring a trial from ≈ 5 s to
                    // ≈ 2 s with better outcomes (fewer wasted re-plans).
                    // And 30 iterations with Clarabel's own QP tolerance
                    // (1e-8) instead of 60 and 1e-10: measured on seeds
                    // 0-143 of each contingency, the same outcomes (easy
                    // 143 / 144 against 142, hard 96 / 144 against 97,
                    // failures of 10 cm or more 12 against 15) with the
                    // 12 + 12 experiment's planning CPU at 0.73 of before.
                    sqp: SqpSettings {
                        optimality_tolerance: 1e-4,
                        max_iterations: 30,
                        qp_tolerance: 1e-8,
                        ..SqpSettings::default()
                    },
                    ..PlannerSettings::default()
                },
                goal_radius: 0.01,
                // ω (the paper's 0.5). 0.9 was measured on 2026-12-23
                // against 0.5 (hard seeds 0–719: 555 / 720 against 510, 66
                // trials won and 21 lost). 0.99 on 2026-12-24 against 0.9,
                // first on hard seeds 432–719 (where settings are compared
                // since 2026-12-23): 251 / 288 against 240 (11 won, 0 lost),
                // then 144–431 246 against 222 (26 / 2) and 0–143 129
                // against 127 (4 / 2): 626 / 720 against 589 (41 / 4);
                // failures of 10 cm or more 28 against 25; median updates
                // 184.5 against 172 (every block of 144 at most 198). Then
                // on the fresh seeds 720–1007: 240 / 288 against 235 (8 /
                // 3), failures of 10 cm or more 23 against 17. Easy seeds
                // 0–143 and the paper's seeds 0–11 (easy and hard): the
                // same trials. 0.999 gave 632 / 720 on 0–719, 12 won and 6
                // lost against 0.99 (not significant), at a median 189
                // updates, two blocks above 200 (docs/measurements.md).
                goal_probability: 0.99,
                // The paper's (see `GoalTest`). Measured on seeds 0–143:
                // `EveryUpdate` gives hard 90 / 144 against 100 (failures of
                // 10 cm or more 3 against 7, median updates 188.5 against
                // 253.5), easy 143 / 144 either way: stopped at `Θ ≥ 0.5`,
                // its lost trials end 2–7 cm off.
                goal_test: GoalTest::BetweenPlans,
                divergence: DivergenceTest::HypothesisRatio { threshold: 0.8 },
                min_information: 0.05,
                // Measured (2026-12-21): of the 38 hard trials of seeds
                // 0–431 that reached 400 updates, 17 succeed by 600 (after
                // 416–576 updates) and one more by 1000.
                max_updates: 600,
                max_plans: 40,
                // Measured on the 12 + 12 experiment: `shrinking` with
                // `min_actions = 5` gives easy 12/12 at a median of 96
                // updates (fixed: 113.5) but hard 4/12 (fixed: 10/12), its
                // re-plans reaching for a wrong corner before a push.
                replan_horizon: ReplanHorizon::Fixed,
            },
            model: PlanningModelConfig::default(),
            action_repeat: 5,
            execute_at_speed_limit: true,
            seeds: true,
            target_guard_probability: 0.05,
            max_tip_depth_m: 0.04,
            relocalise: RelocaliseConfig::default(),
        }
    }
}

impl BoxPlannerConfig {
    /// Checks every field, naming the first bad one (`planner.…`).
    pub fn validate(&self) -> Result<(), SimError> {
        self.controller.validate().map_err(|e| match e {
            slag_core::Error::InvalidArgument { field, reason } => {
                SimError::invalid_config(format!("planner.controller.{field}"), reason)
            }
            other => SimError::invalid_config("planner.controller", other.to_string()),
        })?;
        if let Some(scale) = &self.controller.planner.region_scale
            && scale.len() != 6
        {
            return Err(SimError::invalid_config(
                "planner.controller.planner.region_scale",
                format!(
                    "need 6 lengths (tip x, tip y, s, dx, dy, dθ), got {}",
                    scale.len()
                ),
            ));
        }
        if !(1..=MAX_ACTION_REPEAT).contains(&self.action_repeat) {
            return Err(SimError::invalid_config(
                "planner.action_repeat",
                format!(
                    "need 1 to {MAX_ACTION_REPEAT} control steps per planning step, got {}",
                    self.action_repeat
                ),
            ));
        }
        let m = &self.model;
        if !(m.smoothing_m.is_finite() && m.smoothing_m > 0.0) {
            return Err(SimError::invalid_config(
                "planner.model.smoothing_m",
                format!("need a length > 0, got {}", m.smoothing_m),
            ));
        }
        // (Below a micrometre the noise covariance's inverse overflows.)
        if !(m.ray_noise_std_m.is_finite() && (1e-6..=1e3).contains(&m.ray_noise_std_m)) {
            return Err(SimError::invalid_config(
                "planner.model.ray_noise_std_m",
                format!(
                    "need a length from 1e-6 to 1e3 m, got {:e}",
                    m.ray_noise_std_m
                ),
            ));
        }
        let p = self.target_guard_probability;
        if !(0.0..1.0).contains(&p) {
            return Err(SimError::invalid_config(
                "planner.target_guard_probability",
                format!("need 0 ≤ p < 1, got {p}"),
            ));
        }
        let d = self.max_tip_depth_m;
        if d.is_nan() || d <= 0.0 {
            return Err(SimError::invalid_config(
                "planner.max_tip_depth_m",
                format!("need a depth > 0 (inf: no limit), got {d}"),
            ));
        }
        self.relocalise.validate()
    }
}
