//! The robot's command interface: control period and velocity limit.

use serde::{Deserialize, Serialize};

use super::interval::{check_positive, check_within};
use crate::SimError;

/// Control settings (`[control]` in TOML). The robot commands a planar
/// Cartesian paddle velocity `u = (v_x, v_y)` (paper), held for one control
/// step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlConfig {
    /// Control period: how long one command is held, and the time between
    /// two scans (s). Default `0.1` (choice).
    pub dt_s: f64,
    /// Bound on each velocity component, `‖u‖∞ <= max_speed_mps` (m/s);
    /// larger commands are clipped. Default `0.05` (choice).
    pub max_speed_mps: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            dt_s: 0.1,
            max_speed_mps: 0.05,
        }
    }
}

impl ControlConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SimError> {
        check_positive("control.dt_s", self.dt_s)?;
        check_within(
            "control.dt_s",
            self.dt_s,
            (0.0, 10.0),
            "a control period, at most 10 s",
        )?;
        check_positive("control.max_speed_mps", self.max_speed_mps)?;
        check_within(
            "control.max_speed_mps",
            self.max_speed_mps,
            (0.0, 10.0),
            "a paddle's speed, at most 10 m/s",
        )
    }
}
