//! The physical world as the controller sees it: actions in, scans out.

use std::time::{Duration, Instant};

use nalgebra::{DVector, Point2, Vector2, dvector};
use rand_chacha::ChaCha8Rng;
use slag_core::planner::{Measurement, World};

use super::guard::TargetGuard;
use crate::error::SimError;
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
    /// With `Some(v)`, a step's motion runs at up to `v` (`‖·‖∞`, m/s) in
    /// fewer control steps (see [`BoxWorld::at_speed_limit`]).
    speed_limit: Option<f64>,
    /// Per control step, for metrics.
    pub truth: Vec<StepTruth>,
    /// The scans taken, in order.
    pub scans: Vec<Vec<f64>>,
    /// Time spent in physics and ray casting.
    pub physics_time: Duration,
    guard: Option<TargetGuard>,
    /// With `Some(n)`, actions take at most `n` scans in all (see
    /// [`BoxWorld::with_scan_budget`]).
    scans_left: Option<usize>,
}

impl BoxWorld {
    /// Wraps `world`; `noise` draws the laser noise.
    pub fn new(world: PhysicsWorld, noise: ChaCha8Rng, repeat: usize) -> Self {
        Self {
            world,
            noise,
            repeat,
            speed_limit: None,
            truth: Vec::new(),
            scans: Vec::new(),
            physics_time: Duration::ZERO,
            guard: None,
            scans_left: None,
        }
    }

    /// Stops executing once actions have taken `n` scans: an action that
    /// would take more runs only the control steps whose scans are left,
    /// so the world never moves past the last measurement a controller
    /// limited to `n` filter updates takes in (the trial's end is then
    /// where its last update was made). An action asked for with none
    /// left still takes one step (the `World` contract).
    pub fn with_scan_budget(mut self, n: usize) -> Self {
        self.scans_left = Some(n);
        self
    }

    /// Executes each action's motion (`repeat` control steps at `u`) at up
    /// to `max_speed` (`‖·‖∞`, m/s): in `n = max(1, ⌈repeat ‖u‖∞ /
    /// max_speed⌉)` control steps at `u · repeat / n`, each with a scan
    /// (`n ≤ repeat` for an action within the bound). The same path in
    /// fewer scans. A `max_speed` that is not a positive number is an
    /// error naming `control.max_speed_mps`.
    pub fn at_speed_limit(mut self, max_speed: f64) -> Result<Self, SimError> {
        if !(max_speed.is_finite() && max_speed > 0.0) {
            return Err(SimError::invalid_config(
                "control.max_speed_mps",
                format!("need a speed > 0 to execute at, got {max_speed}"),
            ));
        }
        self.speed_limit = Some(max_speed);
        Ok(self)
    }

    /// The control steps an action `u` takes, and the velocity held over
    /// them (see [`BoxWorld::at_speed_limit`]).
    fn steps_for(&self, u: Vector2<f64>) -> (usize, Vector2<f64>) {
        let Some(limit) = self.speed_limit else {
            return (self.repeat, u);
        };
        let needed = self.repeat as f64 * u.amax() / limit;
        // (A relative slack so an action at the bound is not rounded up
        // past `repeat`; NaN falls to `repeat`, and `step` rejects it.)
        let n = if needed.is_finite() {
            ((needed * (1.0 - 1e-12)).ceil() as usize).clamp(1, self.repeat)
        } else {
            self.repeat
        };
        (n, u * (self.repeat as f64 / n as f64))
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
        let (steps, v) = self.steps_for(Vector2::new(u[0], u[1]));
        let steps = match &mut self.scans_left {
            Some(left) => {
                let steps = steps.min(*left).max(1);
                *left = left.saturating_sub(steps);
                steps
            }
            None => steps,
        };
        let mut out = Vec::with_capacity(steps);
        for _ in 0..steps {
            let start = Instant::now();
            let report = self
                .world
                .step(match &self.guard {
                    Some(g) => g.clip(self.world.paddle_tip(), v),
                    None => v,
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

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::{Contingency, ScenarioConfig, sample_scene};

    /// A world whose paddle moves freely backwards (away from the boxes).
    fn world(config: &ScenarioConfig) -> BoxWorld {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let scene = sample_scene(config, Contingency::Easy, &mut rng).unwrap();
        BoxWorld::new(PhysicsWorld::new(config, &scene).unwrap(), rng, 5)
    }

    #[test]
    fn at_the_speed_limit_an_action_moves_as_far_in_fewer_scans() {
        let config = ScenarioConfig::default();
        let (v_max, dt) = (config.control.max_speed_mps, config.control.dt_s);
        // (planned velocity, control steps expected: ⌈5 ‖u‖∞ / v_max⌉)
        for (u, steps) in [
            ([0.0, -v_max], 5),
            ([0.3 * v_max, -0.5 * v_max], 3),
            ([0.01 * v_max, -0.2 * v_max], 1),
            ([0.0, 0.0], 1),
            ([-0.81 * v_max, -0.1 * v_max], 5),
        ] {
            let u = dvector![u[0], u[1]];
            let mut held = world(&config);
            let mut fast = world(&config).at_speed_limit(v_max).unwrap();
            let before = fast.known_state();
            let a = held.execute(&u).unwrap();
            let b = fast.execute(&u).unwrap();
            assert_eq!(a.len(), 5);
            assert_eq!(b.len(), steps, "u = {u:?}");
            // The same displacement, `5 dt u`, both ways (a free paddle
            // moves as commanded), and never faster than the limit.
            let planned = &before + &u * (5.0 * dt);
            let ends = [&a.last().unwrap().known, &b.last().unwrap().known];
            for end in ends {
                assert!(
                    (end - &planned).amax() < 1e-9,
                    "u = {u:?}: {end} vs {planned}"
                );
            }
            let mut tip = before.clone();
            for m in &b {
                assert!((&m.known - &tip).amax() <= v_max * dt * (1.0 + 1e-9));
                tip = m.known.clone();
            }
            assert_eq!(fast.truth.len(), steps);
        }
        for bad in [0.0, -0.05, f64::NAN, f64::INFINITY] {
            let err = world(&config).at_speed_limit(bad).err().unwrap();
            assert!(
                matches!(&err, SimError::InvalidConfig { field, .. } if field == "control.max_speed_mps"),
                "{bad}: {err}"
            );
        }
    }

    /// With a scan budget, the world stops moving at the last scan it may
    /// give: 12 scans of 5-step actions are two whole actions and two steps
    /// of the third, which ends where those two steps take the paddle.
    #[test]
    fn a_scan_budget_stops_the_world_at_its_last_scan() {
        let config = ScenarioConfig::default();
        let u = dvector![0.0, -0.5 * config.control.max_speed_mps];
        let mut free = world(&config);
        let mut limited = world(&config).with_scan_budget(12);
        let counts: Vec<usize> = (0..3)
            .map(|_| {
                free.execute(&u).unwrap();
                limited.execute(&u).unwrap().len()
            })
            .collect();
        assert_eq!(counts, vec![5, 5, 2]);
        assert_eq!(limited.truth.len(), 12);
        assert_eq!(limited.truth[..], free.truth[..12]);
        // Asked again with none left: one step, as the trait requires.
        assert_eq!(limited.execute(&u).unwrap().len(), 1);
    }
}
