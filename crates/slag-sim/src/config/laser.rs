//! The wrist laser scanner's settings.

use serde::{Deserialize, Serialize};

use super::interval::{check_count_at_most, check_non_negative, check_positive, check_within};
use crate::SimError;

/// The laser scanner (`[laser]` in TOML): a planar fan of rays from a point
/// on the paddle, looking `+y`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LaserConfig {
    /// Number of rays in the fan, in `[1, MAX_RAYS]` (100 000). Default
    /// `60` (paper).
    pub num_rays: usize,
    /// Full angle of the fan, centred on `+y` (rad), in `(0, π)`.
    /// Default `π/3` = 60° (paper).
    pub fov_rad: f64,
    /// Maximum range (m): a ray that hits nothing within it reads exactly
    /// this. Default `1.0` (choice).
    pub max_range_m: f64,
    /// Standard deviation of the Gaussian noise added to each hit's range
    /// (m). Default `0.01` (choice).
    pub noise_sigma_m: f64,
    /// Distance of the laser's origin behind the paddle tip, along the
    /// paddle (m); `0.10` puts it at the paddle's back end, the wrist.
    /// Default `0.10` (choice).
    pub mount_offset_m: f64,
}

impl Default for LaserConfig {
    fn default() -> Self {
        Self {
            num_rays: 60,
            fov_rad: std::f64::consts::FRAC_PI_3,
            max_range_m: 1.0,
            noise_sigma_m: 0.01,
            mount_offset_m: 0.10,
        }
    }
}

/// The most rays a fan may have (a real scanner has a few thousand).
pub const MAX_RAYS: usize = 100_000;

/// The longest maximum range (m) a laser may have.
pub const MAX_RANGE_M: f64 = 1_000.0;

impl LaserConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SimError> {
        check_count_at_most("laser.num_rays", self.num_rays, MAX_RAYS)?;
        check_positive("laser.fov_rad", self.fov_rad)?;
        if self.fov_rad >= std::f64::consts::PI {
            return Err(SimError::invalid_config(
                "laser.fov_rad",
                format!("must be below π (180°), got {}", self.fov_rad),
            ));
        }
        check_positive("laser.max_range_m", self.max_range_m)?;
        check_within(
            "laser.max_range_m",
            self.max_range_m,
            (0.0, MAX_RANGE_M),
            "a table-top scanner's",
        )?;
        check_non_negative("laser.noise_sigma_m", self.noise_sigma_m)?;
        check_within(
            "laser.noise_sigma_m",
            self.noise_sigma_m,
            (0.0, 1.0),
            "at most a metre",
        )?;
        check_non_negative("laser.mount_offset_m", self.mount_offset_m)
    }
}
