//! A trial's records seen in the world frame: the boxes (true, estimated,
//! hypothesised), the paddle and the laser rays at each filter update. The
//! log and the figure draw from it.

use nalgebra::Point2;

use crate::SimError;
use crate::contingency::TrueScene;
use crate::geometry::{BoxPose, BoxSize, PaddleGeometry, Rectangle};
use crate::laser::Laser;
use crate::robot::{BeliefGeometry, FrontLine};
use crate::trial::{PlanRecord, TrialConfig, TrialResult, UpdateRecord};

/// The two boxes of one state of the world, as footprints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxPair {
    /// The target (anchored at its front-left corner).
    pub target: BoxPose,
    /// The occluder (anchored at its front-right corner).
    pub occluder: BoxPose,
}

/// What it takes to place a trial's records in the world: known when the
/// trial starts (the scene and the fitted front face), so a live log can
/// use it before there is a result.
///
/// The robot estimates the boxes' corners and the occluder's turn, not
/// their widths or depths: estimated and hypothesised boxes are drawn with
/// the true sizes, so they coincide with the true boxes exactly when the
/// estimate is right.
#[derive(Clone, Debug)]
pub struct TrialView<'a> {
    /// The configuration the trial ran with.
    pub config: &'a TrialConfig,
    /// The scene drawn for the trial (initial poses and sizes).
    pub scene: TrueScene,
    /// The belief's coordinates in the world.
    pub geometry: BeliefGeometry,
    /// The wrist laser.
    pub laser: Laser,
    /// The paddle's footprint.
    pub paddle: PaddleGeometry,
}

impl<'a> TrialView<'a> {
    /// A view of `result`, which ran with `config` (an error if its laser
    /// settings are invalid).
    pub fn new(config: &'a TrialConfig, result: &TrialResult) -> Result<Self, SimError> {
        Self::of_scene(config, &result.scene, &result.line)
    }

    /// A view of a trial running with `config` in `scene`, its belief's
    /// coordinates placed by the front face `line` (an error if its laser
    /// settings are invalid).
    pub fn of_scene(
        config: &'a TrialConfig,
        scene: &TrueScene,
        line: &FrontLine,
    ) -> Result<Self, SimError> {
        Ok(Self {
            config,
            scene: *scene,
            geometry: BeliefGeometry::new(*line),
            laser: Laser::new(&config.scenario.laser)?,
            paddle: config.scenario.geometry.paddle(),
        })
    }

    /// This view with the belief's coordinates placed by `line` instead
    /// (after a re-localisation: [`TrialResult::line_of_plan`]).
    pub fn on_line(&self, line: &FrontLine) -> Self {
        Self {
            geometry: BeliefGeometry::new(*line),
            ..self.clone()
        }
    }

    /// The target's size.
    pub fn target_size(&self) -> BoxSize {
        self.scene.target_size
    }

    /// The occluder's size.
    pub fn occluder_size(&self) -> BoxSize {
        self.scene.occluder_size
    }

    /// The true boxes at `update` (the scene's initial poses where the
    /// record carries no truth).
    pub fn true_boxes(&self, update: &UpdateRecord) -> BoxPair {
        let scene = &self.scene;
        BoxPair {
            target: update.true_target.unwrap_or(scene.target),
            occluder: update.true_occluder.unwrap_or(scene.occluder),
        }
    }

    /// The boxes the belief coordinates `w = (s, dx, dy, dθ)` describe.
    pub fn boxes_at(&self, w: &[f64]) -> BoxPair {
        let g = &self.geometry;
        BoxPair {
            target: BoxPose::target(g.target_corner(w), g.target_angle()),
            occluder: BoxPose::occluder(g.occluder_corner(w), g.occluder_angle(w)),
        }
    }

    /// The footprints of `boxes` (target, occluder).
    pub fn rectangles(&self, boxes: &BoxPair) -> [Rectangle; 2] {
        [
            boxes.target.rectangle(&self.target_size()),
            boxes.occluder.rectangle(&self.occluder_size()),
        ]
    }

    /// The paddle tip at `update`.
    pub fn tip(update: &UpdateRecord) -> Point2<f64> {
        Point2::new(update.tip[0], update.tip[1])
    }

    /// The laser's origin at `update`.
    pub fn laser_origin(&self, update: &UpdateRecord) -> Point2<f64> {
        self.laser.origin(&Self::tip(update))
    }

    /// Each ray of `update`'s scan as (origin, end point); rays that read
    /// the maximum range (no return) are left out when `hits_only`.
    pub fn rays(&self, update: &UpdateRecord, hits_only: bool) -> Vec<(Point2<f64>, Point2<f64>)> {
        let origin = self.laser_origin(update);
        let max = self.config.scenario.laser.max_range_m;
        update
            .scan
            .iter()
            .zip(self.laser.angles())
            .filter(|(r, _)| !hits_only || **r < max)
            .map(|(r, a)| (origin, origin + Laser::direction(*a) * *r))
            .collect()
    }

    /// The hypothesis `(s, dx, dy, dθ)` of `plan` (its first sample after
    /// the known coordinates).
    pub fn plan_hypothesis(plan: &PlanRecord) -> Option<[f64; 4]> {
        let sample = plan.samples.first()?;
        let w = sample.get(sample.len().checked_sub(4)?..)?;
        Some([w[0], w[1], w[2], w[3]])
    }
}
