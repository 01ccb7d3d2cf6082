//! A box on the table, parametrised by the front corner that matters.
//!
//! Both boxes have unknown widths, so a box's far edge says nothing about
//! the corner the task cares about. The *target* is therefore placed by its
//! front-left corner and extends `+width` along its local `x` (to the
//! right) and `+depth` along its local `y` (away from the robot); the
//! *occluder* is placed by its front-right corner and extends `-width`
//! along its local `x` (to the left) and `+depth` along `y`.

use nalgebra::{Isometry2, Point2, Vector2};
use serde::{Deserialize, Serialize};

use super::Rectangle;

/// Which front corner a [`BoxPose`] is anchored at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxAnchor {
    /// The front-left corner (the target's): the box extends to the right.
    FrontLeft,
    /// The front-right corner (the occluder's): the box extends to the left.
    FrontRight,
}

/// Side lengths of a box's footprint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxSize {
    /// Length of the front face, along the box's local `x` (m).
    pub width_m: f64,
    /// Length of the sides, along the box's local `y`, away from the robot (m).
    pub depth_m: f64,
}

impl BoxSize {
    /// A size from width and depth (m).
    pub fn new(width_m: f64, depth_m: f64) -> Self {
        Self { width_m, depth_m }
    }

    /// Half the side lengths, `(width/2, depth/2)` (m).
    pub fn half_extents(&self) -> Vector2<f64> {
        Vector2::new(0.5 * self.width_m, 0.5 * self.depth_m)
    }
}

/// The four corners of a box in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxCorners {
    /// Front face, left end (the target's anchor).
    pub front_left: Point2<f64>,
    /// Front face, right end (the occluder's anchor).
    pub front_right: Point2<f64>,
    /// Back face, right end.
    pub back_right: Point2<f64>,
    /// Back face, left end.
    pub back_left: Point2<f64>,
}

impl BoxCorners {
    /// The corners counter-clockwise from the front-left one.
    pub fn to_array(&self) -> [Point2<f64>; 4] {
        [
            self.front_left,
            self.front_right,
            self.back_right,
            self.back_left,
        ]
    }
}

/// The pose of a box: the world position of its anchor corner and the
/// orientation of its front face.
///
/// The *box frame* has its origin at the anchor corner, `x` along the front
/// face to the right and `y` into the box, away from the robot. At
/// `angle_rad = 0` the front face is parallel to the world `x` axis and
/// faces the robot (`-y`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxPose {
    /// Which corner [`Self::corner`] is.
    pub anchor: BoxAnchor,
    /// World position of the anchor corner (m).
    pub corner: Point2<f64>,
    /// Counter-clockwise angle of the box frame from the world frame (rad).
    pub angle_rad: f64,
}

impl BoxPose {
    /// A target box: anchored at its front-left corner.
    pub fn target(corner: Point2<f64>, angle_rad: f64) -> Self {
        Self {
            anchor: BoxAnchor::FrontLeft,
            corner,
            angle_rad,
        }
    }

    /// An occluder box: anchored at its front-right corner.
    pub fn occluder(corner: Point2<f64>, angle_rad: f64) -> Self {
        Self {
            anchor: BoxAnchor::FrontRight,
            corner,
            angle_rad,
        }
    }

    /// The box frame (origin at the anchor corner) in the world.
    pub fn world_from_box(&self) -> Isometry2<f64> {
        Isometry2::new(self.corner.coords, self.angle_rad)
    }

    /// The box's centre in the box frame (m).
    pub fn centre_in_box(&self, size: &BoxSize) -> Vector2<f64> {
        let sign = match self.anchor {
            BoxAnchor::FrontLeft => 1.0,
            BoxAnchor::FrontRight => -1.0,
        };
        Vector2::new(sign * 0.5 * size.width_m, 0.5 * size.depth_m)
    }

    /// The frame at the box's centre, axes parallel to the box frame.
    pub fn world_from_centre(&self, size: &BoxSize) -> Isometry2<f64> {
        let world_from_box = self.world_from_box();
        Isometry2::from_parts(
            (world_from_box * Point2::from(self.centre_in_box(size)))
                .coords
                .into(),
            world_from_box.rotation,
        )
    }

    /// The pose of a box of `size` anchored at `anchor` whose centre frame is
    /// `world_from_centre` (the inverse of [`Self::world_from_centre`]).
    pub fn from_world_from_centre(
        anchor: BoxAnchor,
        size: &BoxSize,
        world_from_centre: &Isometry2<f64>,
    ) -> Self {
        let angle_rad = world_from_centre.rotation.angle();
        let probe = Self {
            anchor,
            corner: Point2::origin(),
            angle_rad,
        };
        let corner = world_from_centre * Point2::from(-probe.centre_in_box(size));
        Self {
            anchor,
            corner,
            angle_rad,
        }
    }

    /// The box's centre in the world (m).
    pub fn centre(&self, size: &BoxSize) -> Point2<f64> {
        self.world_from_box() * Point2::from(self.centre_in_box(size))
    }

    /// The four corners in the world (m).
    pub fn corners(&self, size: &BoxSize) -> BoxCorners {
        let (w, d) = (size.width_m, size.depth_m);
        let (left, right) = match self.anchor {
            BoxAnchor::FrontLeft => (0.0, w),
            BoxAnchor::FrontRight => (-w, 0.0),
        };
        let world_from_box = self.world_from_box();
        BoxCorners {
            front_left: world_from_box * Point2::new(left, 0.0),
            front_right: world_from_box * Point2::new(right, 0.0),
            back_right: world_from_box * Point2::new(right, d),
            back_left: world_from_box * Point2::new(left, d),
        }
    }

    /// The box's footprint as an oriented [`Rectangle`].
    pub fn rectangle(&self, size: &BoxSize) -> Rectangle {
        Rectangle::new(self.world_from_centre(size), size.half_extents())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const SIZE: BoxSize = BoxSize {
        width_m: 0.2,
        depth_m: 0.1,
    };

    fn close(a: Point2<f64>, b: Point2<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn target_extends_right_and_away() {
        let c = BoxPose::target(Point2::new(1.0, 2.0), 0.0).corners(&SIZE);
        assert!(close(c.front_left, Point2::new(1.0, 2.0)));
        assert!(close(c.front_right, Point2::new(1.2, 2.0)));
        assert!(close(c.back_right, Point2::new(1.2, 2.1)));
        assert!(close(c.back_left, Point2::new(1.0, 2.1)));
    }

    #[test]
    fn occluder_extends_left_and_away() {
        let pose = BoxPose::occluder(Point2::new(1.0, 2.0), 0.0);
        let c = pose.corners(&SIZE);
        assert!(close(c.front_right, Point2::new(1.0, 2.0)));
        assert!(close(c.front_left, Point2::new(0.8, 2.0)));
        assert!(close(pose.centre(&SIZE), Point2::new(0.9, 2.05)));
    }

    #[test]
    fn rotation_turns_the_front_face() {
        // A quarter turn counter-clockwise: the front face now points +x.
        let c = BoxPose::target(Point2::origin(), FRAC_PI_2).corners(&SIZE);
        assert!(close(c.front_right, Point2::new(0.0, 0.2)));
        assert!(close(c.back_left, Point2::new(-0.1, 0.0)));
    }

    #[test]
    fn centre_frame_round_trips() {
        for pose in [
            BoxPose::target(Point2::new(0.1, 0.4), 0.3),
            BoxPose::occluder(Point2::new(-0.1, 0.3), -0.2),
        ] {
            let back =
                BoxPose::from_world_from_centre(pose.anchor, &SIZE, &pose.world_from_centre(&SIZE));
            assert!(close(back.corner, pose.corner));
            assert!((back.angle_rad - pose.angle_rad).abs() < 1e-12);
        }
    }

    #[test]
    fn rectangle_corners_match_box_corners() {
        let pose = BoxPose::occluder(Point2::new(0.3, 0.5), 0.4);
        let rect = pose.rectangle(&SIZE).corners();
        let boxc = pose.corners(&SIZE).to_array();
        for (r, b) in rect.iter().zip(boxc.iter()) {
            assert!(close(*r, *b));
        }
    }
}
