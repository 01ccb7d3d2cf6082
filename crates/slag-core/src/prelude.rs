//! The names a problem of one's own needs, in one import:
//! `use slag_core::prelude::*;`.
//!
//! It brings the model traits, the beliefs and filters, the controller
//! and its settings, the error type, and `nalgebra`'s vectors and
//! matrices, with the [`nalgebra`] crate itself in scope, which the
//! `dvector!` and `dmatrix!` macros need (they expand to `nalgebra::…`
//! paths): a crate that depends on slag-core alone can write
//! `dvector![0.0, 1.0]`.
//!
//! ```
//! use slag_core::prelude::*;
//!
//! struct Slide;
//! impl Dynamics for Slide {
//!     fn layout(&self) -> StateLayout { StateLayout::new(1, 1) }
//!     fn action_dim(&self) -> usize { 1 }
//!     fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
//!         Ok(dvector![x[0] + u[0], x[1]])
//!     }
//! }
//! let next = Slide.step(&dvector![0.0, 1.0], &dvector![0.5]).unwrap();
//! assert_eq!(next, dvector![0.5, 1.0]);
//! ```

pub use crate::belief::{
    BayesFilter, Belief, GaussianTracking, Grid, HistogramBelief, HistogramFilter, ParticleBelief,
    ParticleFilter, ParticleFilterSettings, TrackingModel, UncertainMotion,
};
pub use crate::model::{
    ActionBounds, DEFAULT_TOLERANCE, Dynamics, Goal, Observation, StateLayout, check_model,
};
pub use crate::nalgebra::{self, DMatrix, DVector, dmatrix, dvector};
pub use crate::planner::{
    Controller, ControllerSettings, GoalTest, Measurement, NoObserver, Observer, PlannerSettings,
    RunSummary, Termination, World,
};
pub use crate::{Error, Result};
