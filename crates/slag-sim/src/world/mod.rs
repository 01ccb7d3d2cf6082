//! The physical world of one trial: two dynamic boxes sliding on a table
//! and a kinematic paddle carrying the laser, simulated with rapier2d.
//!
//! The robot reaches the world only through [`PhysicsWorld::step`] (a
//! velocity command held for one control period) and [`PhysicsWorld::scan`]
//! (one noisy laser scan). [`PhysicsWorld::truth`] is for metrics.
//!
//! * Top-down table: no gravity in the plane; the table's friction on each
//!   box is an explicit Coulomb force and torque ([`TableFriction`]),
//!   applied as an impulse before every physics step.
//! * The paddle is a position-based kinematic body: each physics step it
//!   moves by `u h` exactly, whatever resists it (infinite mass, so a
//!   pushed box moves with the paddle whatever the friction).
//! * Paddle–box and box–box contacts use rapier's Coulomb contact friction
//!   with the trial's [`crate::PhysicsParams::contact_friction`].
//! * The laser casts parry rays against the two box colliders only, never
//!   the paddle (the scan plane is taken to pass above the paddle; a ray
//!   starting inside the paddle would otherwise read 0).
//!
//! Deterministic: rapier runs single-threaded, nothing iterates a hash
//! map, and all randomness comes from the caller's random source.

mod bodies;
mod convert;
mod friction;

pub use friction::{STANDARD_GRAVITY_MPS2, TableFriction};

use nalgebra::{Isometry2, Point2, Vector2};
use rand::Rng;
use rapier2d_f64::parry::query::Ray;
use rapier2d_f64::pipeline::PhysicsWorld as RapierWorld;
use rapier2d_f64::prelude::{ColliderHandle, RigidBodyHandle};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::config::ScenarioConfig;
use crate::contingency::TrueScene;
use crate::geometry::{BoxPose, PaddleGeometry};
use crate::laser::{Laser, Scan};
use bodies::{SimBox, apply_table_friction, insert_box, insert_paddle};
use convert::{from_rapier_pose, from_rapier_vector, to_rapier_point, to_rapier_vector};

/// rapier's length scale (m): its slop (0.5 mm) and contact prediction
/// distance (2 mm) are fractions of it. The boxes are ~0.1–0.25 m.
const LENGTH_UNIT_M: f64 = 0.1;

/// What happened during one control step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// The velocity actually applied, after clipping (m/s).
    pub applied_velocity_mps: Vector2<f64>,
    /// Whether the command exceeded `control.max_speed_mps` and was clipped.
    pub clipped: bool,
    /// Whether the paddle pushed on the target during the step (a contact
    /// with a positive normal impulse in some physics step).
    pub touched_target: bool,
    /// Whether the paddle pushed on the occluder during the step.
    pub touched_occluder: bool,
    /// Whether the two boxes pushed on each other during the step.
    pub boxes_touched: bool,
}

/// The world's state now, for metrics only: the robot never reads it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrueState {
    /// The target's pose (front-left corner).
    pub target: BoxPose,
    /// The occluder's pose (front-right corner).
    pub occluder: BoxPose,
    /// The paddle tip (m).
    pub paddle_tip: Point2<f64>,
    /// Simulated time since the start (s).
    pub time_s: f64,
}

/// The simulated two-box world of one trial.
pub struct PhysicsWorld {
    rapier: RapierWorld,
    target: SimBox,
    occluder: SimBox,
    paddle_collider: ColliderHandle,
    paddle_body: RigidBodyHandle,
    paddle: PaddleGeometry,
    paddle_tip: Point2<f64>,
    laser: Laser,
    dt_s: f64,
    substeps: usize,
    max_speed_mps: f64,
    time_s: f64,
}

impl std::fmt::Debug for PhysicsWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhysicsWorld")
            .field("truth", &self.truth())
            .finish_non_exhaustive()
    }
}

impl PhysicsWorld {
    /// Builds the world of `scene` with the paddle tip at
    /// `geometry.paddle_tip_start_m`, after checking `config`
    /// ([`ScenarioConfig::validate`], ~10 ms in a debug build) and the scene
    /// ([`TrueScene::check`]).
    pub fn new(config: &ScenarioConfig, scene: &TrueScene) -> Result<Self, SimError> {
        config.validate()?;
        scene.check(config)?;
        let mut rapier = RapierWorld::new();
        rapier.gravity = rapier2d_f64::math::Vector::ZERO;
        let params = &mut rapier.integration_parameters;
        params.dt = config.physics_dt_s();
        params.length_unit = LENGTH_UNIT_M;
        // Recycled contacts may be stale by 5 mm of drift: too coarse for a
        // 1 cm paddle. This scene is small; always recompute.
        params.contact_recycling = false;

        let mu = scene.physics.contact_friction;
        let n = config.physics.friction_quadrature_points;
        let target = insert_box(
            &mut rapier,
            &scene.target,
            &scene.target_size,
            &scene.physics.target,
            mu,
            n,
        );
        let occluder = insert_box(
            &mut rapier,
            &scene.occluder,
            &scene.occluder_size,
            &scene.physics.occluder,
            mu,
            n,
        );

        let paddle = config.geometry.paddle();
        let tip = config.geometry.paddle_tip_start_m;
        let (paddle_body, paddle_collider) = insert_paddle(&mut rapier, &paddle, &tip, mu);

        Ok(Self {
            rapier,
            target,
            occluder,
            paddle_collider,
            paddle_body,
            paddle,
            paddle_tip: tip,
            laser: Laser::new(&config.laser)?,
            dt_s: config.control.dt_s,
            substeps: config.physics.substeps,
            max_speed_mps: config.control.max_speed_mps,
            time_s: 0.0,
        })
    }

    /// Holds the paddle velocity `velocity` (m/s) for one control step,
    /// clipped to `‖u‖∞ <= control.max_speed_mps`, in `physics.substeps`
    /// physics steps. Errors on a non-finite command
    /// ([`SimError::InvalidCommand`]) or state ([`SimError::Physics`]).
    pub fn step(&mut self, velocity: Vector2<f64>) -> Result<StepReport, SimError> {
        if !velocity.iter().all(|v| v.is_finite()) {
            return Err(SimError::InvalidCommand {
                reason: format!("velocity must be finite, got {velocity:?}"),
            });
        }
        let limit = self.max_speed_mps;
        let applied = velocity.map(|v| v.clamp(-limit, limit));
        let h = self.dt_s / self.substeps as f64;
        let mut report = StepReport {
            applied_velocity_mps: applied,
            clipped: applied != velocity,
            touched_target: false,
            touched_occluder: false,
            boxes_touched: false,
        };
        for _ in 0..self.substeps {
            for sim_box in [&self.target, &self.occluder] {
                apply_table_friction(&mut self.rapier, sim_box, h);
            }
            self.paddle_tip += applied * h;
            if let Some(body) = self.rapier.bodies.get_mut(self.paddle_body) {
                body.set_next_kinematic_translation(to_rapier_point(&self.paddle_tip));
            }
            self.rapier.step();
            report.touched_target |= self.pushing(self.paddle_collider, self.target.collider);
            report.touched_occluder |= self.pushing(self.paddle_collider, self.occluder.collider);
            report.boxes_touched |= self.pushing(self.target.collider, self.occluder.collider);
        }
        self.time_s += self.dt_s;
        let truth = self.truth();
        let finite =
            |p: &BoxPose| p.corner.coords.iter().all(|v| v.is_finite()) && p.angle_rad.is_finite();
        if !(finite(&truth.target) && finite(&truth.occluder)) {
            return Err(SimError::Physics {
                reason: format!("non-finite box pose at t = {} s", self.time_s),
            });
        }
        Ok(report)
    }

    /// One laser scan with the reading model's noise (see [`crate::laser`]).
    pub fn scan<R: Rng + ?Sized>(&self, rng: &mut R) -> Scan {
        self.laser.add_noise(&self.noiseless_scan(), rng)
    }

    /// The scan without noise: the range to the nearest box along each ray,
    /// `max_range` where a ray hits nothing.
    pub fn noiseless_scan(&self) -> Scan {
        let origin = self.laser.origin(&self.paddle_tip);
        let colliders = [self.target.collider, self.occluder.collider];
        self.laser.noiseless_with(&origin, |o, d, max| {
            let ray = Ray::new(to_rapier_point(o), to_rapier_vector(d));
            colliders
                .iter()
                .filter_map(|h| self.rapier.colliders.get(*h))
                .filter_map(|c| c.shape().cast_ray(c.position(), &ray, max, true))
                .reduce(f64::min)
        })
    }

    /// The paddle tip (m).
    pub fn paddle_tip(&self) -> Point2<f64> {
        self.paddle_tip
    }

    /// The laser's origin (m).
    pub fn laser_origin(&self) -> Point2<f64> {
        self.laser.origin(&self.paddle_tip)
    }

    /// The laser.
    pub fn laser(&self) -> &Laser {
        &self.laser
    }

    /// The paddle's footprint.
    pub fn paddle(&self) -> &PaddleGeometry {
        &self.paddle
    }

    /// Simulated time since the start (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The boxes' poses and the paddle now, for metrics only.
    pub fn truth(&self) -> TrueState {
        TrueState {
            target: self.box_pose(&self.target),
            occluder: self.box_pose(&self.occluder),
            paddle_tip: self.paddle_tip,
            time_s: self.time_s,
        }
    }

    /// The target's (centre-of-mass) linear velocity (m/s) and angular
    /// velocity (rad/s), for tests and metrics.
    pub fn target_velocity(&self) -> (Vector2<f64>, f64) {
        self.velocity(&self.target)
    }

    /// The occluder's (centre-of-mass) linear velocity (m/s) and angular
    /// velocity (rad/s), for tests and metrics.
    pub fn occluder_velocity(&self) -> (Vector2<f64>, f64) {
        self.velocity(&self.occluder)
    }

    fn box_pose(&self, sim_box: &SimBox) -> BoxPose {
        let world_from_centre = self
            .rapier
            .bodies
            .get(sim_box.body)
            .map_or_else(Isometry2::identity, |b| from_rapier_pose(b.position()));
        BoxPose::from_world_from_centre(sim_box.anchor, &sim_box.size, &world_from_centre)
    }

    fn velocity(&self, sim_box: &SimBox) -> (Vector2<f64>, f64) {
        self.rapier
            .bodies
            .get(sim_box.body)
            .map_or((Vector2::zeros(), 0.0), |b| {
                (from_rapier_vector(b.linvel()), b.angvel())
            })
    }

    /// Whether the contact between two colliders transmitted a positive
    /// normal impulse in the last physics step.
    fn pushing(&self, a: ColliderHandle, b: ColliderHandle) -> bool {
        self.rapier
            .narrow_phase
            .contact_pair(a, b)
            .is_some_and(|pair| pair.total_impulse_magnitude() > 0.0)
    }
}
