//! Where the two contingencies put the boxes (the paper's two experiments).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::interval::{Interval, check_count_at_most};
use crate::SimError;

/// Placement region of the target, relative to
/// [`crate::GeometryConfig::nominal_target_corner_m`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetPlacement {
    /// World-`x` offset of the target's front-left corner from the nominal
    /// corner (m). Default `[-0.08, 0.08]` (paper: a 16 × 16 cm region).
    pub offset_x_m: Interval,
    /// World-`y` offset of the target's front-left corner from the nominal
    /// corner (m). Default `[-0.08, 0.08]` (paper: a 16 × 16 cm region).
    pub offset_y_m: Interval,
    /// Orientation of the target (rad). Default `[-π/8, π/8]` (paper: a
    /// 45° range).
    pub angle_rad: Interval,
}

impl Default for TargetPlacement {
    fn default() -> Self {
        Self {
            offset_x_m: Interval::centred(0.0, 0.08),
            offset_y_m: Interval::centred(0.0, 0.08),
            angle_rad: Interval::centred(0.0, PI / 8.0),
        }
    }
}

impl TargetPlacement {
    fn validate(&self, prefix: &str) -> Result<(), SimError> {
        self.offset_x_m.check(&format!("{prefix}.offset_x_m"))?;
        self.offset_y_m.check(&format!("{prefix}.offset_y_m"))?;
        check_angle_range(&format!("{prefix}.angle_rad"), &self.angle_rad)
    }
}

/// Placement region of the occluder relative to the target: its front-right
/// corner in the *target's box frame* (origin at the target's front-left
/// corner, `x` along the target's front face, `y` into the target), and its
/// orientation relative to the target's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OccluderPlacement {
    /// Target-frame `x` of the occluder's front-right corner (m): negative
    /// is to the target's left. Default `[-0.20, 0.0]` (paper: a 20 × 20 cm
    /// region; its position relative to the target is a choice).
    pub offset_x_m: Interval,
    /// Target-frame `y` of the occluder's front-right corner (m): positive
    /// is further from the robot than the target's front face. Default
    /// `[-0.10, 0.10]` (paper: a 20 × 20 cm region; its position is a
    /// choice).
    pub offset_y_m: Interval,
    /// Orientation of the occluder relative to the target (rad). Default
    /// `[-π/18, π/18]` (paper: a 20° range).
    pub angle_rad: Interval,
}

impl Default for OccluderPlacement {
    fn default() -> Self {
        Self {
            offset_x_m: Interval::new(-0.20, 0.0),
            offset_y_m: Interval::centred(0.0, 0.10),
            angle_rad: Interval::centred(0.0, PI / 18.0),
        }
    }
}

/// The easy contingency (`[easy]` in TOML): the boxes are placed
/// independently and are usually separated by a visible gap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EasyConfig {
    /// The target's placement region (paper).
    pub target: TargetPlacement,
    /// The occluder's placement region relative to the target (paper).
    pub occluder: OccluderPlacement,
    /// How many joint placements rejection sampling draws before it gives
    /// up on finding one without overlap, in `[1, MAX_PLACEMENT_ATTEMPTS]`
    /// (a million). Default `1000` (choice; with the default regions 2.6 %
    /// of draws overlap).
    pub max_attempts: usize,
}

impl Default for EasyConfig {
    fn default() -> Self {
        Self {
            target: TargetPlacement::default(),
            occluder: OccluderPlacement::default(),
            max_attempts: 1000,
        }
    }
}

impl EasyConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SimError> {
        self.target.validate("easy.target")?;
        self.occluder.offset_x_m.check("easy.occluder.offset_x_m")?;
        self.occluder.offset_y_m.check("easy.occluder.offset_y_m")?;
        check_angle_range("easy.occluder.angle_rad", &self.occluder.angle_rad)?;
        check_count_at_most(
            "easy.max_attempts",
            self.max_attempts,
            MAX_PLACEMENT_ATTEMPTS,
        )
    }
}

/// The most joint placements the easy contingency's rejection sampling may
/// draw: a count that only costs time, bounded so that a typo is an error
/// rather than a draw that never ends.
pub const MAX_PLACEMENT_ATTEMPTS: usize = 1_000_000;

/// The hard contingency (`[hard]` in TOML): the occluder is pressed against
/// the target's left side with their front faces aligned (zero relative
/// offset and orientation), and the pair is placed as the easy target is.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HardConfig {
    /// The pair's placement region, given for the target (paper: the same
    /// 16 × 16 cm, 45° region as the easy target).
    pub target: TargetPlacement,
}

impl HardConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SimError> {
        self.target.validate("hard.target")
    }
}

/// An orientation range must be a checked interval inside `(-π/2, π/2)`:
/// beyond that the "front" face no longer faces the robot.
fn check_angle_range(field: &str, range: &Interval) -> Result<(), SimError> {
    range.check(field)?;
    if range.min <= -PI / 2.0 || range.max >= PI / 2.0 {
        return Err(SimError::invalid_config(
            field,
            format!(
                "must lie inside (-π/2, π/2), got [{}, {}]",
                range.min, range.max
            ),
        ));
    }
    Ok(())
}
