//! The paddle: a thin rectangle pointing `+y` whose front end is the tip.

use nalgebra::{Isometry2, Point2, Translation2, Vector2};
use serde::{Deserialize, Serialize};

use super::Rectangle;

/// Footprint of the paddle.
///
/// The *paddle frame* has its origin at the tip (the paddle's front end,
/// the point the task puts on the target's corner) and `y` pointing along
/// the paddle, forward; the paddle occupies
/// `[-width/2, width/2] × [-length, 0]` in it. The paddle never rotates, so
/// `world_from_paddle` is a pure translation to the tip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaddleGeometry {
    /// Extent across the paddle, along world `x` (m).
    pub width_m: f64,
    /// Extent along the paddle, along world `y` (m).
    pub length_m: f64,
}

impl PaddleGeometry {
    /// The paddle frame in the world when the tip is at `tip`.
    pub fn world_from_paddle(tip: &Point2<f64>) -> Isometry2<f64> {
        Isometry2::from_parts(
            Translation2::from(tip.coords),
            nalgebra::UnitComplex::identity(),
        )
    }

    /// The paddle's centre in the paddle frame (m).
    pub fn centre_in_paddle(&self) -> Vector2<f64> {
        Vector2::new(0.0, -0.5 * self.length_m)
    }

    /// The paddle's footprint when the tip is at `tip`.
    pub fn rectangle(&self, tip: &Point2<f64>) -> Rectangle {
        let world_from_paddle = Self::world_from_paddle(tip);
        let centre = world_from_paddle * Point2::from(self.centre_in_paddle());
        Rectangle::new(
            Isometry2::new(centre.coords, 0.0),
            Vector2::new(0.5 * self.width_m, 0.5 * self.length_m),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tip_is_the_front_end() {
        let paddle = PaddleGeometry {
            width_m: 0.01,
            length_m: 0.1,
        };
        let rect = paddle.rectangle(&Point2::new(0.2, 0.3));
        let max_y = rect.corners().iter().map(|c| c.y).fold(f64::MIN, f64::max);
        let min_y = rect.corners().iter().map(|c| c.y).fold(f64::MAX, f64::min);
        assert!((max_y - 0.3).abs() < 1e-12);
        assert!((min_y - 0.2).abs() < 1e-12);
        assert!(rect.contains_point(&Point2::new(0.2, 0.25)));
    }
}
