//! The one error type of slag-sim.
//!
//! Every fallible function of the crate returns [`SimError`]. A variant says
//! what was wrong and, for settings, names the dotted field
//! (`laser.fov_rad`) so a user can fix a configuration file without reading
//! the source. A slag-core model that wraps the simulator can carry a
//! [`SimError`] as `slag_core::Error::model("world", err)`: it is
//! `Send + Sync + 'static`.

/// Everything that can go wrong in slag-sim.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A setting is out of its valid range or inconsistent with another one.
    #[error("invalid configuration `{field}`: {reason}")]
    InvalidConfig {
        /// Dotted path of the field, e.g. `laser.fov_rad`.
        field: String,
        /// Why the value is not acceptable.
        reason: String,
    },
    /// A configuration text could not be parsed (syntax error, wrong type,
    /// unknown key; the parser's message names the key and its line).
    #[error("cannot parse configuration: {reason}")]
    Parse {
        /// The parser's message.
        reason: String,
    },
    /// Rejection sampling of a scene found no admissible placement within
    /// the configured number of attempts.
    #[error("no admissible {contingency} scene after {attempts} attempts: {reason}")]
    PlacementFailed {
        /// Which contingency was being drawn (`easy`, `hard`).
        contingency: String,
        /// How many placements were drawn and rejected.
        attempts: usize,
        /// What the last rejected placement violated.
        reason: String,
    },
    /// A drawn or given scene is physically impossible (e.g. a box overlaps
    /// the paddle's start pose); `ScenarioConfig::validate` should have
    /// excluded it.
    #[error("impossible scene: {reason}")]
    InvalidScene {
        /// What is impossible about it.
        reason: String,
    },
    /// The robot's scan shows no face of the target to fit (its RANSAC
    /// found no line of enough contiguous hits facing the laser): a
    /// configuration whose laser gives a face too few hits
    /// (`laser.num_rays`, `fov_rad`, `max_range_m`) or asks for too many
    /// (`filter.ransac.min_inliers`), or a scene the laser does not reach.
    #[error("the scan shows no front face to fit: {reason}")]
    NoFrontFace {
        /// What the fit found, and the settings that decide it.
        reason: String,
    },
    /// A command given to the world is unusable (NaN or infinite).
    #[error("invalid command: {reason}")]
    InvalidCommand {
        /// What was wrong with it.
        reason: String,
    },
    /// The physics simulation produced a non-finite state.
    #[error("physics simulation failed: {reason}")]
    Physics {
        /// What went wrong.
        reason: String,
    },
    /// slag-core failed (the planner, the filter); the message says why.
    #[error("planning or filtering failed: {reason}")]
    Planning {
        /// slag-core's error message.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("cannot write or read `{path}`: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        reason: String,
    },
    /// The run was interrupted (its sink or progress reporter asked it to
    /// stop, as the Python package does on Ctrl-C); `what` says where it
    /// stopped and what was kept.
    #[error("interrupted {what}")]
    Interrupted {
        /// Where it stopped and what was kept.
        what: String,
    },
    /// One trial of an experiment failed with `error`.
    #[error("{contingency} seed {seed}: {error}")]
    Trial {
        /// The trial's contingency (`easy`, `hard`).
        contingency: String,
        /// The trial's seed.
        seed: u64,
        /// What went wrong.
        error: Box<SimError>,
    },
}

/// A slag-core error (planning, filtering) as a [`SimError`]: a simulator
/// error that travelled through slag-core as `Error::Model` comes back as
/// itself; anything else becomes [`SimError::Planning`] with its message.
impl From<slag_core::Error> for SimError {
    fn from(error: slag_core::Error) -> Self {
        match error {
            slag_core::Error::Model { source, .. } => match source.downcast::<SimError>() {
                Ok(sim) => *sim,
                Err(other) => SimError::Planning {
                    reason: other.to_string(),
                },
            },
            other => SimError::Planning {
                reason: other.to_string(),
            },
        }
    }
}

impl SimError {
    /// A [`SimError::InvalidConfig`] naming the dotted `field`.
    pub fn invalid_config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        SimError::InvalidConfig {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// This error with an [`SimError::InvalidConfig`]'s field placed under
    /// the table `prefix` (`laser.fov_rad` → `scenario.laser.fov_rad`), so
    /// that it names the key as the enclosing file spells it; other
    /// variants are returned unchanged.
    pub fn within(self, prefix: &str) -> Self {
        match self {
            SimError::InvalidConfig { field, reason } => SimError::InvalidConfig {
                field: format!("{prefix}.{field}"),
                reason,
            },
            other => other,
        }
    }

    /// The dotted field an [`SimError::InvalidConfig`] names, `None` for the
    /// other variants.
    pub fn field(&self) -> Option<&str> {
        match self {
            SimError::InvalidConfig { field, .. } => Some(field),
            SimError::Trial { error, .. } => error.field(),
            _ => None,
        }
    }

    /// The error itself, for a [`SimError::Trial`] the one its trial met.
    pub fn innermost(&self) -> &SimError {
        match self {
            SimError::Trial { error, .. } => error.innermost(),
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_config_names_field_in_message() {
        let err = SimError::invalid_config("laser.fov_rad", "must be positive");
        assert_eq!(err.field(), Some("laser.fov_rad"));
        assert!(err.to_string().contains("laser.fov_rad"));
    }

    #[test]
    fn sim_error_can_be_wrapped_by_slag_core() {
        let err = SimError::Physics {
            reason: "NaN".into(),
        };
        let core = slag_core::Error::model("world", err);
        assert!(core.to_string().contains("NaN"));
    }
}
