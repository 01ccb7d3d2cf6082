//! Physics settings of the world and the ranges of its per-trial
//! randomisation (the real process noise, unknown to the robot).

use serde::{Deserialize, Serialize};

use super::interval::{Interval, check_count_at_most, check_non_negative};
use crate::SimError;

/// Largest [`PhysicsConfig::centre_of_friction_max_frac`]: a linear
/// pressure field over a rectangle whose centroid is offset by
/// `(f·width, f·depth)` stays non-negative at every corner only while
/// `12 f <= 1`.
pub const MAX_CENTRE_OF_FRICTION_FRAC: f64 = 1.0 / 12.0;

/// Physics (`[physics]` in TOML): simulation resolution and the ranges the
/// per-trial physical parameters are drawn from. All defaults are (choice):
/// the paper gives no numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Physics steps per control step, in `[1, MAX_SUBSTEPS]` (10 000);
    /// the physics step is `control.dt_s / substeps`. Default `10` (choice:
    /// 10 ms steps, 0.5 mm of paddle travel at full speed).
    pub substeps: usize,
    /// Quadrature points per side of a box's footprint for the table
    /// friction integral (`n × n` points), in `[1, MAX_QUADRATURE_POINTS]`
    /// (1 000). Default `10` (choice: the torque
    /// of a spinning square is then within 0.4 % of its closed form).
    pub friction_quadrature_points: usize,
    /// Range each box's mass is drawn from (kg). Default `[0.2, 1.0]`
    /// (choice).
    pub box_mass_kg: Interval,
    /// Range each box's box–table Coulomb friction coefficient is drawn
    /// from (dimensionless). Default `[0.3, 0.6]` (choice).
    pub table_friction: Interval,
    /// Range the paddle–box (and box–box) contact friction coefficient is
    /// drawn from, one per trial (dimensionless). Default `[0.2, 0.5]`
    /// (choice).
    pub contact_friction: Interval,
    /// Largest offset of a box's centre of friction from its geometric
    /// centre, per axis, as a fraction of the box's width (along `x`) and
    /// depth (along `y`); each offset is drawn uniformly from
    /// `[-f, f]` times the size. At most `1/12` (see
    /// [`MAX_CENTRE_OF_FRICTION_FRAC`]). Default `0.05` (choice).
    pub centre_of_friction_max_frac: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            substeps: 10,
            friction_quadrature_points: 10,
            box_mass_kg: Interval::new(0.2, 1.0),
            table_friction: Interval::new(0.3, 0.6),
            contact_friction: Interval::new(0.2, 0.5),
            centre_of_friction_max_frac: 0.05,
        }
    }
}

/// The most friction quadrature points per side of a box (a million in
/// all).
pub const MAX_QUADRATURE_POINTS: usize = 1_000;

/// The most physics steps per control step (10 µs steps at the default
/// `control.dt_s`): a count that only costs time, bounded so that a typo
/// is an error rather than a trial that never ends.
pub const MAX_SUBSTEPS: usize = 10_000;

impl PhysicsConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SimError> {
        check_count_at_most("physics.substeps", self.substeps, MAX_SUBSTEPS)?;
        check_count_at_most(
            "physics.friction_quadrature_points",
            self.friction_quadrature_points,
            MAX_QUADRATURE_POINTS,
        )?;
        self.box_mass_kg.check_positive("physics.box_mass_kg")?;
        self.table_friction
            .check_non_negative("physics.table_friction")?;
        self.contact_friction
            .check_non_negative("physics.contact_friction")?;
        let frac = self.centre_of_friction_max_frac;
        check_non_negative("physics.centre_of_friction_max_frac", frac)?;
        if frac > MAX_CENTRE_OF_FRICTION_FRAC {
            return Err(SimError::invalid_config(
                "physics.centre_of_friction_max_frac",
                format!(
                    "must be at most 1/12 (the table pressure would turn negative), got {frac}"
                ),
            ));
        }
        Ok(())
    }
}
