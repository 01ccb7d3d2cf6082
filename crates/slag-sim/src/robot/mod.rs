//! The robot's own models of the two-box problem, implementing slag-core's
//! traits: what the robot believes, how it plans, how it filters.
//!
//! The robot never reads the simulation's truth. Its state is
//! `x = (tip_x, tip_y | s, dx, dy, dθ)`:
//! * known: the paddle tip in the world frame;
//! * uncertain (the 4-D histogram of the paper), relative to the target's
//!   front-face line that RANSAC fits on the first scan ([`FrontLine`]):
//!   `s` the target's front-left corner along that line, and `(dx, dy, dθ)`
//!   the occluder's front-right corner and orientation in the target's box
//!   frame.

mod planning;
mod prior;
mod push;
mod ransac;
mod seeds;
mod state;
mod tracking;

pub use planning::{PlanningModel, PlanningModelConfig};
pub use prior::initial_belief;
pub use push::PushModel;
pub use ransac::{FrontFaceFit, average_scans, fit_front_face, fit_front_line, refit_front_face};
pub use seeds::BoxSeeds;
pub use state::{BeliefGeometry, FrontLine, UNCERTAIN_DIM};
pub use tracking::{BoxTracking, FaceId, KNOWN_DIM, RayMixture, RaySurface};
