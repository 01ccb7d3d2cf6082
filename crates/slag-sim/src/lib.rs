//! # slag-sim
//!
//! The physical world of the SLAG two-box scenario: a robot with a wrist
//! laser must put its paddle tip on the front-left corner of a box (the
//! *target*) while a second box (the *occluder*) may hide that corner.
//! See `docs/spec/SCENARIO.md` for the scenario.
//!
//! * [`config`]: [`ScenarioConfig`], TOML-friendly settings with a
//!   `validate()` that names the bad field.
//! * [`geometry`]: frames, boxes parametrised by the corner that matters,
//!   the paddle, closed-form ray and overlap queries.
//! * [`contingency`]: the paper's easy and hard placements, and the
//!   per-trial truth [`TrueScene`] drawn by [`sample_scene`].
//! * [`laser`]: the wrist laser's fan of rays and its reading model.
//! * [`world`]: [`PhysicsWorld`], rapier2d bodies and table friction; the
//!   robot reaches it only through [`PhysicsWorld::step`] and
//!   [`PhysicsWorld::scan`].
//! * [`trial`], [`experiment`]: one seeded trial, and many in parallel.
//! * [`report`]: MCAP logs, figures and the commented configuration.
//!
//! Units are SI (metres, radians, seconds); the world frame has `x` to the
//! right and `y` away from the robot. The public API speaks nalgebra; glam
//! (rapier 0.36, parry 0.31) appears only inside [`world`].
//!
//! # Example
//!
//! ```
//! use nalgebra::Vector2;
//! use rand::SeedableRng;
//! use rand_chacha::ChaCha8Rng;
//! use slag_sim::{Contingency, PhysicsWorld, ScenarioConfig, sample_scene};
//!
//! let config = ScenarioConfig::default();
//! let mut rng = ChaCha8Rng::seed_from_u64(1);
//! let scene = sample_scene(&config, Contingency::Hard, &mut rng)?;
//! let mut world = PhysicsWorld::new(&config, &scene)?;
//! let scan = world.scan(&mut rng);
//! assert_eq!(scan.len(), 60);
//! world.step(Vector2::new(0.0, 0.05))?;
//! assert!((world.paddle_tip().y - 0.005).abs() < 1e-12);
//! # Ok::<(), slag_sim::SimError>(())
//! ```
#![warn(missing_docs)]

pub mod config;
pub mod contingency;
pub mod error;
pub mod experiment;
pub mod geometry;
pub mod laser;
pub mod report;
pub mod robot;
pub mod trial;
pub mod world;

pub use config::{
    ControlConfig, EasyConfig, GeometryConfig, HardConfig, Interval, LaserConfig,
    OccluderPlacement, PhysicsConfig, ScenarioConfig, TargetPlacement,
};
pub use contingency::{BoxPhysics, Contingency, PhysicsParams, TrueScene, sample_scene};
pub use error::SimError;
pub use geometry::{BoxAnchor, BoxCorners, BoxPose, BoxSize, PaddleGeometry, Rectangle};
pub use laser::{Laser, Scan};
pub use world::{PhysicsWorld, StepReport, TableFriction, TrueState};
