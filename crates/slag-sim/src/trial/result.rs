//! What a box trial reports: a trace per filter update, a record per plan
//! and a summary.

use serde::{Deserialize, Serialize};
use slag_core::nlp::SqpStatus;
use slag_core::planner::{PlanEnd, Termination};

use crate::contingency::{Contingency, TrueScene};
use crate::geometry::BoxPose;
use crate::robot::FrontLine;

/// One filter update.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UpdateRecord {
    /// 1-based filter-update count (the first scan, before any motion, is 1).
    pub update: usize,
    /// Distance between the target corner implied by the MAP estimate and
    /// the true corner (m).
    pub map_error_m: f64,
    /// `Θ(b, r, x_g)` after the update.
    pub goal_probability: f64,
    /// The MAP estimate `(s, dx, dy, dθ)`.
    pub map: [f64; 4],
    /// The hypothesis of the plan being executed (the MAP when it was made).
    pub hypothesis: Option<[f64; 4]>,
    /// The paddle tip (world frame, m).
    pub tip: [f64; 2],
    /// The scan's ranges (m).
    pub scan: Vec<f64>,
    /// Simulated time of the scan (s): 0 for the first scan, then one
    /// control step (`scenario.control.dt_s`) per update.
    #[serde(default)]
    pub time_s: f64,
    /// The target's true pose at the scan (for logs and figures; the robot
    /// never reads it).
    #[serde(default)]
    pub true_target: Option<BoxPose>,
    /// The occluder's true pose at the scan.
    #[serde(default)]
    pub true_occluder: Option<BoxPose>,
    /// The paddle pushed on the occluder during the control step before
    /// the scan (never for the first scan).
    #[serde(default)]
    pub pushing_occluder: bool,
    /// The belief's marginal over each uncertain coordinate
    /// `(s, dx, dy, dθ)` after the update: bin probabilities in the order
    /// of the grid's axis centres (`scenario.filter.grid`).
    #[serde(default)]
    pub marginals: Vec<Vec<f64>>,
}

/// One plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// 0-based plan index.
    pub index: usize,
    /// The filter update after which it was made.
    pub after_update: usize,
    /// The whole-state samples, `[0]` the hypothesis.
    pub samples: Vec<Vec<f64>>,
    /// The planned actions (m/s per planning step).
    pub actions: Vec<[f64; 2]>,
    /// The hypothesis's planned tip path (knots).
    pub nominal_tip_path: Vec<[f64; 2]>,
    /// `J` of the executed plan.
    pub cost: f64,
    /// The SQP's stop reason for the executed plan.
    pub status: SqpStatus,
    /// SQP iterations of the executed plan.
    pub iterations: usize,
    /// Why its execution ended.
    pub end: Option<PlanEnd>,
    /// Planning steps executed.
    pub steps_executed: usize,
}

/// Wall-clock time of a trial, split by kind (s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WallTime {
    /// Filter updates (measurement and process).
    pub filtering_s: f64,
    /// Planning (SQP solves and everything else in the controller; not
    /// the time spent in a [`super::TrialSink`]).
    pub planning_s: f64,
    /// Physics steps and ray casting.
    pub physics_s: f64,
    /// The whole trial (a [`super::TrialSink`]'s time included).
    pub total_s: f64,
}

/// A trial succeeds when its final error is below this (m): 2 cm, the
/// paper's.
pub const SUCCESS_RADIUS_M: f64 = 0.02;

/// The summary of a trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialSummary {
    /// The contingency.
    pub contingency: Contingency,
    /// The seed.
    pub seed: u64,
    /// Distance from the paddle tip to the true target corner at the end (m).
    pub final_error_m: f64,
    /// Final error below [`SUCCESS_RADIUS_M`] (2 cm).
    pub success: bool,
    /// Filter updates (scans incorporated).
    pub filter_updates: usize,
    /// Plans made after the first.
    pub replans: usize,
    /// Episodes of contact between the paddle and the occluder.
    pub pushes: usize,
    /// How far the target's front-left corner moved during the trial (m;
    /// truth, for metrics: the robot's models hold the target fixed, so a
    /// trial that moved it localises against a frame that is gone unless
    /// it re-localises).
    #[serde(default)]
    pub target_moved_m: f64,
    /// How far the target turned during the trial (rad, in `(−π, π]`;
    /// truth, for metrics).
    #[serde(default)]
    pub target_turned_rad: f64,
    /// Re-localisations made (`planner.relocalise`): the robot saw the
    /// target off its line and refitted its face.
    #[serde(default)]
    pub relocalisations: usize,
    /// The controller's stop reason.
    pub termination: Termination,
    /// `Θ` at the end.
    pub goal_probability: f64,
    /// Time split.
    pub wall: WallTime,
}

/// Whether `p`, read from a record, is a probability: in `[0, 1]`, or
/// above 1 by rounding (up to 1e-9), as earlier versions of slag could
/// write `Θ` (a mass summed over cells; it is clamped now).
pub(crate) fn is_recorded_probability(p: f64) -> bool {
    (0.0..=1.0 + 1e-9).contains(&p)
}

impl TrialSummary {
    /// Why this record cannot be the summary of `contingency` seed `seed`
    /// (a file on disk, say): another trial's, a final error that is not a
    /// distance, a success that disagrees with it, no filter update, or a
    /// `Θ` outside `[0, 1]`. `None` if it can.
    pub fn inconsistency(&self, contingency: Contingency, seed: u64) -> Option<String> {
        if (self.contingency, self.seed) != (contingency, seed) {
            return Some(format!(
                "it holds {} seed {}, not {contingency} seed {seed}",
                self.contingency, self.seed
            ));
        }
        if !(self.final_error_m.is_finite() && self.final_error_m >= 0.0) {
            return Some(format!(
                "its final error {} m is not a distance",
                self.final_error_m
            ));
        }
        if self.success != (self.final_error_m < SUCCESS_RADIUS_M) {
            return Some(format!(
                "its success ({}) disagrees with its final error ({} m)",
                self.success, self.final_error_m
            ));
        }
        if self.filter_updates == 0 {
            return Some("it has no filter update".into());
        }
        if !is_recorded_probability(self.goal_probability) {
            return Some(format!(
                "its goal probability {} is not a probability",
                self.goal_probability
            ));
        }
        None
    }
}

/// Everything a trial reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Per filter update.
    pub trace: Vec<UpdateRecord>,
    /// Per plan.
    pub plans: Vec<PlanRecord>,
    /// The summary.
    pub summary: TrialSummary,
    /// The scene drawn for the trial: the boxes' initial poses, their sizes
    /// and physics.
    pub scene: TrueScene,
    /// The target's front-face line fitted on the first scan: the frame in
    /// which the belief's coordinates `(s, dx, dy, dθ)` place the boxes
    /// ([`crate::robot::BeliefGeometry`]), until a re-localisation (see
    /// [`TrialResult::line_of_update`]).
    pub line: FrontLine,
    /// The re-localisations (`planner.relocalise`), in order: each refitted
    /// the target's face after a filter update, and the later records'
    /// coordinates are on its line.
    #[serde(default)]
    pub relocalisations: Vec<Relocalisation>,
}

/// A re-localisation: the target was seen off its line and its face
/// refitted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Relocalisation {
    /// The filter update (1-based) whose scan showed it; records after it
    /// are on `line`.
    pub after_update: usize,
    /// The refitted front face.
    pub line: FrontLine,
}

impl TrialResult {
    /// The line on which filter update `update`'s record (1-based) places
    /// the boxes: the update that showed the target moved is still on the
    /// old line.
    pub fn line_of_update(&self, update: usize) -> FrontLine {
        self.relocalisations
            .iter()
            .rev()
            .find(|r| r.after_update < update)
            .map_or(self.line, |r| r.line)
    }

    /// The line on which `plan`'s hypothesis and samples place the boxes:
    /// a plan made after the update that showed the target moved is on the
    /// new line.
    pub fn line_of_plan(&self, plan: &PlanRecord) -> FrontLine {
        self.relocalisations
            .iter()
            .rev()
            .find(|r| r.after_update <= plan.after_update)
            .map_or(self.line, |r| r.line)
    }
}
