//! # slag-core
//!
//! Belief-space planning for robots that act to see: the method of Platt,
//! Kaelbling, Lozano-Pérez and Tedrake, "Simultaneous localization and
//! grasping as a belief space control problem", generic over the user's
//! models.
//!
//! * [`model`]: the user's process dynamics, observation and goal, over a
//!   state whose known part (the robot) comes first.
//! * [`belief`]: beliefs (histogram, particle) and their Bayes filters.
//! * [`nlp`]: a generic nonlinear program and its SQP solver (Clarabel QPs).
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

pub use error::{Error, Result};
