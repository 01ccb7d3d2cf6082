//! # slag-core
//!
//! Belief-space planning for robots that act to see: the method of Platt,
//! Kaelbling, Lozano-Pérez and Tedrake, "Simultaneous localization and
//! grasping as a belief space control problem" (ISRR 2011), generic over
//! the user's models.
//!
//! * [`model`]: the user's process dynamics, observation and goal, over a
//!   state whose known part (the robot) comes first.
//! * [`belief`]: beliefs (histogram, particle) and their Bayes filters.
//! * [`planner`]: plan creation ([`planner::Planner`], the paper's
//!   `CreatePlan`) and the re-planning loop ([`planner::Controller`], its
//!   Algorithm 1), which plans, executes on a [`planner::World`] (your
//!   robot), filters and re-plans until the belief is sure the goal is
//!   reached.
//! * [`nlp`]: a generic nonlinear program and its SQP solver (Clarabel QPs).
//! * [`domains`]: complete example domains (`step_edge`, the paper's
//!   illustration).
//! * [`error`]: the one error type, [`Error`], which your models return
//!   too ([`Error::model`] wraps a failure of yours).
//!
//! ## Your own problem
//!
//! Over a state `x = (known, uncertain)`, implement
//!
//! * [`model::Dynamics`]: `layout` (how many known and uncertain
//!   components), `action_dim`, `step` (`f(x, u)`) and, if actions are
//!   bounded, `action_bounds`;
//! * [`model::Observation`]: `observation_dim`, `observe` (`h(x)`) and
//!   `noise_covariance` (`Q`);
//! * [`model::Goal`]: `dim` and `residual` (`g(x)`, zero at the goal);
//! * [`planner::World`]: `known_state` and `execute(u)`, which returns the
//!   measurements taken.
//!
//! Jacobians default to finite differences (override `jacobians` where an
//! analytic form is cheap). Then build a filter
//! ([`belief::HistogramFilter`] over a [`belief::Grid`], or
//! [`belief::ParticleFilter`]) from a [`belief::TrackingModel`], for
//! example [`belief::GaussianTracking`] built from the same models, and
//! call [`planner::Controller::run`]. The crate's example
//! `examples/wall_1d.rs` is such a problem start to finish (`cargo run -p
//! slag-core --example wall_1d`). Two settings matter on a problem of your
//! own: `PlannerSettings::region_scale` (the paper's `S = I` is right for
//! step-edge's units, far too wide for a state in metres: give the
//! belief's resolution) and `ControllerSettings::goal_test` (the paper
//! lets a plan run to its end even once the goal is reached;
//! `GoalTest::EveryUpdate` stops there, what a real robot usually wants).
//!
//! `use slag_core::prelude::*;` brings what such a problem needs (see
//! [`prelude`]). [`nalgebra`], [`rand`], [`rand_chacha`] (the `ChaCha8Rng`
//! whose seed makes a run repeatable) and [`rand_distr`] are re-exported
//! at the versions the API uses.
//!
//! No physics, files or Python here: those live in `slag-sim`, `slag-cli`
//! and `slag-py`.
#![warn(missing_docs)]

pub mod belief;
pub mod domains;
pub mod error;
pub mod model;
pub mod nlp;
pub mod planner;
pub mod prelude;

pub use error::{Error, Result};
pub use {nalgebra, rand, rand_chacha, rand_distr};
