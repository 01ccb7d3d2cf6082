//! The scenario's settings: one [`ScenarioConfig`], TOML-friendly, split by
//! concern.
//!
//! Every field has a default and documents its unit and source: "(paper)"
//! for numbers from the paper, "(choice)" for defaults chosen here. Missing
//! keys take their default; unknown keys are an error that names them.
//! [`ScenarioConfig::validate`] returns [`SimError::InvalidConfig`] naming
//! the dotted field (`laser.fov_rad`).
//!
//! ```
//! use slag_sim::ScenarioConfig;
//!
//! let config = ScenarioConfig::from_toml_str("[laser]\nnum_rays = 30\n")?;
//! assert_eq!(config.laser.num_rays, 30);
//! assert_eq!(config.control.dt_s, 0.1); // default
//! # Ok::<(), slag_sim::SimError>(())
//! ```

mod clearance;
mod control;
mod filter;
mod geometry;
mod interval;
mod laser;
mod physics;
mod placement;

pub use clearance::ANGLE_STEP_RAD as CLEARANCE_ANGLE_STEP_RAD;
pub use control::ControlConfig;
pub use filter::{
    BeamConfig, FilterConfig, FilterGridConfig, GridAxis, MAX_INITIAL_SCANS, MAX_RANSAC_ITERATIONS,
    OccluderOffset, OffsetMemoryReset, ProcessNoiseConfig, RansacConfig,
};
pub use geometry::GeometryConfig;
pub use interval::Interval;
pub use laser::{LaserConfig, MAX_RAYS};
pub use physics::{
    MAX_CENTRE_OF_FRICTION_FRAC, MAX_QUADRATURE_POINTS, MAX_SUBSTEPS, PhysicsConfig,
};
pub use placement::{
    EasyConfig, HardConfig, MAX_PLACEMENT_ATTEMPTS, OccluderPlacement, TargetPlacement,
};

pub(crate) use clearance::start_keep_out;

use serde::{Deserialize, Serialize};

use crate::SimError;

/// Everything that defines the simulated two-box scenario. Planner
/// settings live elsewhere.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioConfig {
    /// Box and paddle sizes, start and nominal positions.
    pub geometry: GeometryConfig,
    /// The wrist laser scanner.
    pub laser: LaserConfig,
    /// Control period and velocity limit.
    pub control: ControlConfig,
    /// Simulation resolution and per-trial physical randomisation.
    pub physics: PhysicsConfig,
    /// The easy contingency's placement regions.
    pub easy: EasyConfig,
    /// The hard contingency's placement region.
    pub hard: HardConfig,
    /// The robot's tracking settings: histogram grid, beam likelihood,
    /// push model, RANSAC.
    pub filter: FilterConfig,
}

impl ScenarioConfig {
    /// Parses a TOML text (missing keys take their defaults) and validates
    /// it. Syntax errors, wrong types and unknown keys are
    /// [`SimError::Parse`] with the parser's message, which names the key;
    /// a value or array in place of a table (which serde would read by
    /// position) is an invalid configuration naming it.
    pub fn from_toml_str(text: &str) -> Result<Self, SimError> {
        let parse = |e: &dyn std::fmt::Display| SimError::Parse {
            reason: e.to_string(),
        };
        let patch: toml::Table = toml::from_str(text).map_err(|e| parse(&e))?;
        let base = toml::Table::try_from(Self::default()).map_err(|e| parse(&e))?;
        check_groups(&base, &patch, "")?;
        let config: Self = toml::from_str(text).map_err(|e| parse(&e))?;
        config.validate()?;
        Ok(config)
    }

    /// The configuration as TOML text (every field written out).
    pub fn to_toml_string(&self) -> Result<String, SimError> {
        toml_text(self)
    }

    /// Checks every field, then that no admissible placement of either
    /// contingency brings a box within `geometry.start_clearance_m` of the
    /// paddle or the laser at their start pose (exact in position and size,
    /// orientations sampled every degree), then the robot's tracking
    /// settings ([`FilterConfig::validate`]: its grid must cover every
    /// placement the contingencies can draw).
    pub fn validate(&self) -> Result<(), SimError> {
        self.geometry.validate()?;
        self.laser.validate()?;
        self.control.validate()?;
        self.physics.validate()?;
        self.easy.validate()?;
        self.hard.validate()?;
        clearance::check_start_clearance(self)?;
        self.filter.validate(self)
    }

    /// The physics step: `control.dt_s / physics.substeps` (s).
    pub fn physics_dt_s(&self) -> f64 {
        self.control.dt_s / self.physics.substeps as f64
    }
}

/// `value` as TOML, with each float that the `toml` crate writes as a long
/// decimal (`1e-250` as 250 digits) written in exponent form instead.
pub(crate) fn toml_text<T: Serialize>(value: &T) -> Result<String, SimError> {
    let text = toml::to_string(value).map_err(|e| SimError::Parse {
        reason: e.to_string(),
    })?;
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        out.push_str(&shorten_float(line));
        out.push('\n');
    }
    Ok(out)
}

/// A number for a message: as written (`0`, `10`, `0.05`) between 1e-3
/// and 1e6, in exponent form (`1e-10`, `2.5e7`) beyond.
pub(crate) fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `key = 0.000…1` as `key = 1e-…` when that is shorter and reads back as
/// the same number; any other line as it is.
fn shorten_float(line: &str) -> std::borrow::Cow<'_, str> {
    let Some((key, value)) = line.split_once(" = ") else {
        return line.into();
    };
    match value.parse::<f64>() {
        Ok(v) if value.len() > 16 => {
            let short = format!("{v:e}");
            if short.len() < value.len() && short.parse::<f64>() == Ok(v) {
                format!("{key} = {short}").into()
            } else {
                line.into()
            }
        }
        _ => line.into(),
    }
}

/// Checks that `patch` gives a table wherever `base` (a configuration
/// written out) has one: serde would read an array or a value in a table's
/// place by position (`planner = [4, 8]` setting the table's first two
/// fields), so that is an error naming the key.
pub(crate) fn check_groups(
    base: &toml::Table,
    patch: &toml::Table,
    path: &str,
) -> Result<(), SimError> {
    for (key, value) in patch {
        let here = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        if let Some(toml::Value::Table(group)) = base.get(key) {
            match value {
                toml::Value::Table(given) => check_groups(group, given, &here)?,
                other => {
                    return Err(SimError::invalid_config(
                        here,
                        format!(
                            "is a table of settings (keys and values), got {}: {other}",
                            other.type_str()
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_numbers_read_as_written_in_the_usual_range() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(10.0), "10");
        assert_eq!(number(0.05), "0.05");
        assert_eq!(number(-2.5), "-2.5");
        assert_eq!(number(1e-10), "1e-10");
        assert_eq!(number(2.5e7), "2.5e7");
        assert_eq!(number(f64::INFINITY), "inf");
    }

    #[test]
    fn default_is_valid() {
        assert_eq!(ScenarioConfig::default().validate(), Ok(()));
    }

    #[test]
    fn placement_near_the_paddle_is_rejected() {
        let mut config = ScenarioConfig::default();
        config.geometry.nominal_target_corner_m.y = 0.05;
        let err = config.validate().err();
        assert_eq!(err.as_ref().and_then(SimError::field), Some("easy.target"));
    }

    #[test]
    fn occluder_region_reaching_the_paddle_is_rejected() {
        let mut config = ScenarioConfig::default();
        // The occluder may now sit 0.30 m in front of the target's corner,
        // i.e. right at the paddle tip.
        config.easy.occluder.offset_y_m = Interval::new(-0.34, 0.1);
        config.easy.occluder.offset_x_m = Interval::new(-0.05, 0.05);
        let err = config.validate().err();
        assert_eq!(
            err.as_ref().and_then(SimError::field),
            Some("easy.occluder")
        );
    }
}
