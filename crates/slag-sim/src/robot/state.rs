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
///
/// The line's direction `e₁` is computed once, in [`BeliefGeometry::new`]:
/// the filter's process update and `Θ` turn every cell of the grid into
/// corners, and a sine and cosine per cell were ~4 % of a trial's time.
/// The corners are the same bits as from [`FrontLine::point_at`] and
/// [`FrontLine::along`]. (Serialised as `{ line }`, as before.)
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "GeometryRecord", into = "GeometryRecord")]
pub struct BeliefGeometry {
    line: FrontLine,
    /// `line.along()`.
    e1: Vector2<f64>,
}

/// [`BeliefGeometry`]'s serialised form: the line alone.
#[derive(Clone, Copy, Serialize, Deserialize)]
struct GeometryRecord {
    line: FrontLine,
}

impl From<GeometryRecord> for BeliefGeometry {
    fn from(record: GeometryRecord) -> Self {
        Self::new(record.line)
    }
}

impl From<BeliefGeometry> for GeometryRecord {
    fn from(geometry: BeliefGeometry) -> Self {
        Self {
            line: geometry.line,
        }
    }
}

impl BeliefGeometry {
    /// The belief frame of the target's front-face line `line`.
    pub fn new(line: FrontLine) -> Self {
        Self {
            line,
            e1: line.along(),
        }
    }

    /// The target's front-face line.
    pub fn line(&self) -> &FrontLine {
        &self.line
    }

    /// `e₁`, the line's [`FrontLine::along`].
    pub fn along(&self) -> Vector2<f64> {
        self.e1
    }

    /// `e₂`, the line's [`FrontLine::normal`].
    pub fn normal(&self) -> Vector2<f64> {
        Vector2::new(-self.e1.y, self.e1.x)
    }

    /// The target's front-left corner for `w = (s, dx, dy, dθ)`.
    pub fn target_corner(&self, w: &[f64]) -> Point2<f64> {
        self.line.origin + w[0] * self.e1
    }

    /// The target's orientation (its front face's direction).
    pub fn target_angle(&self) -> f64 {
        self.line.angle_rad
    }

    /// The occluder's front-right corner for `w = (s, dx, dy, dθ)`.
    pub fn occluder_corner(&self, w: &[f64]) -> Point2<f64> {
        let (e1, e2) = (self.e1, self.normal());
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
        let s = (target_corner - self.line.origin).dot(&self.e1);
        let rel = occluder_corner - self.target_corner(&[s]);
        [
            s,
            rel.dot(&self.e1),
            rel.dot(&self.normal()),
            occluder_angle_rad - self.line.angle_rad,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> FrontLine {
        FrontLine {
            origin: Point2::new(0.013, 0.352),
            angle_rad: -0.0417,
        }
    }

    #[test]
    fn cached_direction_gives_the_lines_corners_bit_for_bit() {
        let (line, geometry) = (line(), BeliefGeometry::new(line()));
        assert_eq!(geometry.along(), line.along());
        assert_eq!(geometry.normal(), line.normal());
        let w = [0.071, -0.163, 0.0042, 0.12];
        assert_eq!(geometry.target_corner(&w), line.point_at(w[0]));
        let occluder = line.point_at(w[0]) + w[1] * line.along() + w[2] * line.normal();
        assert!((geometry.occluder_corner(&w) - occluder).norm() < 1e-15);
        let back = geometry.coordinates_of(
            &geometry.target_corner(&w),
            &geometry.occluder_corner(&w),
            geometry.occluder_angle(&w),
        );
        for (b, v) in back.iter().zip(w) {
            assert!((b - v).abs() < 1e-15, "{back:?} against {w:?}");
        }
    }

    #[test]
    fn serialises_as_its_line_alone_and_recomputes_the_direction() {
        let geometry = BeliefGeometry::new(line());
        let json = serde_json::to_value(geometry).unwrap();
        assert_eq!(
            json,
            serde_json::json!({ "line": serde_json::to_value(line()).unwrap() })
        );
        let back: BeliefGeometry = serde_json::from_value(json).unwrap();
        assert_eq!(back, geometry);
    }
}
