//! The user's models: process dynamics, observation, goal, and the state layout they share.
//!
//! In belief-space planning part of the state is known exactly (the robot's
//! own configuration) and part is uncertain (the world's). [`StateLayout`]
//! names the split: a state vector is `x = (known, uncertain)`, known part
//! first. The planning models ([`Dynamics`], [`Observation`], [`Goal`]) act
//! on the whole state; beliefs are over the uncertain part only.

mod derivative_check;
mod dynamics;
mod finite_difference;
mod goal;
mod layout;
mod observation;

pub use derivative_check::{
    DEFAULT_TOLERANCE, DerivativeCheck, check_dynamics, check_goal, check_model, check_observation,
};
pub use dynamics::{ActionBounds, Dynamics};
pub(crate) use dynamics::{checked_jacobians, checked_step};
pub use finite_difference::{finite_difference_jacobian, finite_difference_jacobian_derivatives};
pub use goal::Goal;
pub use layout::StateLayout;
pub use observation::{Observation, validate_covariance};
pub(crate) use observation::{checked_observation_jacobian, checked_observe};
