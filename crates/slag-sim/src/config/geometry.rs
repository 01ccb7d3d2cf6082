//! Sizes and nominal positions of the boxes and the paddle.

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use super::interval::{Interval, check_finite, check_non_negative, check_positive};
use crate::SimError;
use crate::geometry::PaddleGeometry;

/// Geometry of the scene (`[geometry]` in TOML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeometryConfig {
    /// Range each box's width (front face) is drawn from per trial (m).
    /// Default `[0.12, 0.25]` (choice; the paper's boxes are "of unknown
    /// dimensions").
    pub box_width_m: Interval,
    /// Range each box's depth (side faces) is drawn from per trial (m).
    /// Default `[0.10, 0.20]` (choice).
    pub box_depth_m: Interval,
    /// Paddle extent across, along world `x` (m). Default `0.01` (choice).
    pub paddle_width_m: f64,
    /// Paddle extent along, world `y` (m). Default `0.10` (choice).
    pub paddle_length_m: f64,
    /// World position of the paddle tip at the start of a trial (m).
    /// Default `[0.0, 0.0]` (choice).
    pub paddle_tip_start_m: Point2<f64>,
    /// Nominal world position of the target's front-left corner, the centre
    /// of its placement region (m). Default `[0.0, 0.35]`, ~0.35 m ahead of
    /// the paddle's start (choice).
    pub nominal_target_corner_m: Point2<f64>,
    /// Least distance every possible box placement must keep from the
    /// paddle and laser at their start pose (m); checked by
    /// [`crate::ScenarioConfig::validate`]. Default `0.03` (choice).
    pub start_clearance_m: f64,
}

impl Default for GeometryConfig {
    fn default() -> Self {
        Self {
            box_width_m: Interval::new(0.12, 0.25),
            box_depth_m: Interval::new(0.10, 0.20),
            paddle_width_m: 0.01,
            paddle_length_m: 0.10,
            paddle_tip_start_m: Point2::new(0.0, 0.0),
            nominal_target_corner_m: Point2::new(0.0, 0.35),
            start_clearance_m: 0.03,
        }
    }
}

impl GeometryConfig {
    /// The paddle's footprint.
    pub fn paddle(&self) -> PaddleGeometry {
        PaddleGeometry {
            width_m: self.paddle_width_m,
            length_m: self.paddle_length_m,
        }
    }

    /// Checks every field on its own (the placement regions' clearance from
    /// the paddle is checked by [`crate::ScenarioConfig::validate`]).
    pub fn validate(&self) -> Result<(), SimError> {
        self.box_width_m.check_positive("geometry.box_width_m")?;
        self.box_depth_m.check_positive("geometry.box_depth_m")?;
        check_positive("geometry.paddle_width_m", self.paddle_width_m)?;
        check_positive("geometry.paddle_length_m", self.paddle_length_m)?;
        check_finite("geometry.paddle_tip_start_m.x", self.paddle_tip_start_m.x)?;
        check_finite("geometry.paddle_tip_start_m.y", self.paddle_tip_start_m.y)?;
        check_finite(
            "geometry.nominal_target_corner_m.x",
            self.nominal_target_corner_m.x,
        )?;
        check_finite(
            "geometry.nominal_target_corner_m.y",
            self.nominal_target_corner_m.y,
        )?;
        check_non_negative("geometry.start_clearance_m", self.start_clearance_m)
    }
}
