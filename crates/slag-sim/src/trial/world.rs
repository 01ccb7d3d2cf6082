//! The physical world as the controller sees it: actions in, scans out.

use std::time::{Duration, Instant};

use nalgebra::{DVector, Point2, Vector2, dvector};
use rand_chacha::ChaCha8Rng;
use slag_core::planner::{Measurement, World};

use super::guard::TargetGuard;
use crate::geometry::BoxPose;
use crate::world::PhysicsWorld;

/// What the world did at one control step, kept for metrics (the robot
/// never reads it).
#[derive(Clone, Debug, PartialEq)]
pub struct StepTruth {
    /// The true target front-left corner after the step.
    pub target_corner: Point2<f64>,
    /// The paddle tip after the step.
    pub tip: Point2<f64>,
    /// The paddle touched the occluder during the step.
    pub touched_occluder: bool,
    /// The paddle touched the target during the step.
    pub touched_target: bool,
    /// The target's pose after the step.
    pub target: BoxPose,
    /// The occluder's pose after the step.
    pub occluder: BoxPose,
    /// Simulated time after the step (s).
    pub time_s: f64,
}

/// [`PhysicsWorld`] behind slag-core's [`World`] trait: each planned action
/// is held for `repeat` control steps, each followed by a scan (one filter
/// update each).
pub struct BoxWorld {
    world: PhysicsWorld,
    noise: ChaCha8Rng,
    repeat: usize,
    /// Per control step, for metrics.
    pub truth: Vec<StepTruth>,
    /// The scans taken, in order.
    pub scans: Vec<Vec<f64>>,
    /// Time spent in physics and ray casting.
    pub physics_time: Duration,
    guard: Option<TargetGuard>,
}

impl BoxWorld {
    /// Wraps `world`; `noise` draws the laser noise.
    pub fn new(world: PhysicsWorld, noise: ChaCha8Rng, repeat: usize) -> Self {
        Self {
            world,
            noise,
            repeat,
            truth: Vec::new(),
            scans: Vec::new(),
            physics_time: Duration::ZERO,
            guard: None,
        }
    }

    /// Guards every control step's motion with `guard`.
    pub(crate) fn set_guard(&mut self, guard: TargetGuard) {
        self.guard = Some(guard);
    }

    /// The wrapped world (truth accessors for metrics).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.world
    }

    /// One scan at the current pose.
    pub fn scan(&mut self) -> Vec<f64> {
        let start = Instant::now();
        let ranges = self.world.scan(&mut self.noise).ranges;
        self.physics_time += start.elapsed();
        self.scans.push(ranges.clone());
        ranges
    }

    /// Episodes of contact with the occluder (rising edges).
    pub fn pushes(&self) -> usize {
        let mut count = 0;
        let mut before = false;
        for t in &self.truth {
            if t.touched_occluder && !before {
                count += 1;
            }
            before = t.touched_occluder;
        }
        count
    }
}

impl World for BoxWorld {
    fn known_state(&self) -> DVector<f64> {
        let tip = self.world.paddle_tip();
        dvector![tip.x, tip.y]
    }

    fn execute(&mut self, u: &DVector<f64>) -> slag_core::Result<Vec<Measurement>> {
        slag_core::error::check_len("box action", 2, u.len())?;
        let mut out = Vec::with_capacity(self.repeat);
        for _ in 0..self.repeat {
            let start = Instant::now();
            let report = self
                .world
                .step(match &self.guard {
                    Some(g) => g.clip(self.world.paddle_tip(), Vector2::new(u[0], u[1])),
                    None => Vector2::new(u[0], u[1]),
                })
                .map_err(|e| slag_core::Error::model("world", e))?;
            self.physics_time += start.elapsed();
            let truth = self.world.truth();
            self.truth.push(StepTruth {
                target_corner: truth.target.corner,
                tip: truth.paddle_tip,
                touched_occluder: report.touched_occluder,
                touched_target: report.touched_target,
                target: truth.target,
                occluder: truth.occluder,
                time_s: truth.time_s,
            });
            let z = self.scan();
            let known = self.known_state();
            out.push(Measurement {
                known,
                z: DVector::from_vec(z),
            });
        }
        Ok(out)
    }
}
