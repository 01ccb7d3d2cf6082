//! Planar geometry of the scene: rectangles, boxes parametrised by the
//! corner that matters, and the paddle.
//!
//! Frames and units: SI (metres, radians); the world frame has `x` to the
//! right and `y` away from the robot; angles are counter-clockwise. A
//! transform is named after the frames it maps between: `world_from_box`
//! maps box coordinates to world coordinates.
//!
//! Everything here is closed-form and independent of the physics engine, so
//! tests can use it as truth for what rapier and parry compute (for
//! example [`Rectangle::ray_distance`], a slab-method ray cast).

mod box_pose;
mod paddle;
mod rectangle;

pub use box_pose::{BoxAnchor, BoxCorners, BoxPose, BoxSize};
pub use paddle::PaddleGeometry;
pub use rectangle::Rectangle;
