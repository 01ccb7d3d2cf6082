//! The robot's state coordinates and their meaning in the world frame.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

/// Dimension of the uncertain state `(s, dx, dy, dθ)`.
pub const UNCERTAIN_DIM: usize = 4;

/// The target's front-face line as the robot estimates it (RANSAC on the
/// first scan): the face is `origin + a·e₁` with `e₁ = (cos θ, sin θ)` the
/// face direction (towards the target's right) and `e₂ = (−sin θ, cos θ)`
/// pointing into the box, away from the robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontLine {
    /// A point on the face line (world frame, m).
    pub origin: Point2<f64>,
    /// The face direction `θ` (rad, from the world `x` axis).
    pub angle_rad: f64,
}

impl FrontLine {
    /// `e₁`, along the face to the target's right.
    pub fn along(&self) -> Vector2<f64> {
        Vector2::new(self.angle_rad.cos(), self.angle_rad.sin())
    }

    /// `e₂`, the face normal pointing into the box.
    pub fn normal(&self) -> Vector2<f64> {
        Vector2::new(-self.angle_rad.sin(), self.angle_rad.cos())
    }

    /// The point at coordinate `a` along the line.
    pub fn point_at(&self, a: f64) -> Point2<f64> {
        self.origin + a * self.along()
    }

    /// The coordinate along the line of the projection of `p`.
    pub fn coordinate_of(&self, p: &Point2<f64>) -> f64 {
        (p - self.origin).dot(&self.along())
    }
}

/// Turns uncertain-state coordinates into world-frame box corners: the
/// target's front-left corner is at `s` along the [`FrontLine`]; the
/// occluder's front-right corner is `(dx, dy)` from it in the target's box
/// frame (`e₁`, `e₂`), and the occluder is turned by `dθ` from the target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeliefGeometry {
    /// The target's front-face line.
    pub line: FrontLine,
}

impl BeliefGeometry {
    /// The target's front-left corner for `w = (s, dx, dy, dθ)`.
    pub fn target_corner(&self, w: &[f64]) -> Point2<f64> {
        self.line.point_at(w[0])
    }

    /// The target's orientation (its front face's direction).
    pub fn target_angle(&self) -> f64 {
        self.line.angle_rad
    }

    /// The occluder's front-right corner for `w = (s, dx, dy, dθ)`.
    pub fn occluder_corner(&self, w: &[f64]) -> Point2<f64> {
        // `e₂` from `e₁`: one sine and cosine, not three.
        let e1 = self.line.along();
        let e2 = Vector2::new(-e1.y, e1.x);
        self.line.origin + w[0] * e1 + w[1] * e1 + w[2] * e2
    }

    /// The occluder's orientation for `w = (s, dx, dy, dθ)`.
    pub fn occluder_angle(&self, w: &[f64]) -> f64 {
        self.line.angle_rad + w[3]
    }

    /// The uncertain coordinates of a world-frame scene (for metrics and
    /// tests: the truth expressed in the robot's coordinates).
    pub fn coordinates_of(
        &self,
        target_corner: &Point2<f64>,
        occluder_corner: &Point2<f64>,
        occluder_angle_rad: f64,
    ) -> [f64; UNCERTAIN_DIM] {
        let s = self.line.coordinate_of(target_corner);
        let rel = occluder_corner - self.line.point_at(s);
        [
            s,
            rel.dot(&self.line.along()),
            rel.dot(&self.line.normal()),
            occluder_angle_rad - self.line.angle_rad,
        ]
    }
}
