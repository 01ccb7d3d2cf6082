//! The paper's two contingencies and the per-trial truth they draw: box
//! poses, sizes and physical parameters.
//!
//! [`sample_scene`] is deterministic in its random source: the same
//! configuration and the same seeded [`rand_chacha::ChaCha8Rng`] give the
//! same scene, bit for bit.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Isometry2, Point2, Vector2};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::config::{Interval, ScenarioConfig, TargetPlacement, start_keep_out};
use crate::geometry::{BoxPose, BoxSize, Rectangle};

/// How far two boxes may interpenetrate and still count as touching, not
/// overlapping (m): rounding in the hard contingency's exact contact.
pub const OVERLAP_TOLERANCE_M: f64 = 1e-9;

/// Which of the paper's two experiments a trial runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Contingency {
    /// The boxes are placed independently, usually with a visible gap.
    Easy,
    /// The occluder is pressed against the target's left side, front faces
    /// aligned: the scan shows one straight front face.
    Hard,
}

impl Contingency {
    /// Both contingencies, easy first.
    pub const ALL: [Contingency; 2] = [Contingency::Easy, Contingency::Hard];

    /// The lower-case name (`"easy"`, `"hard"`), as in TOML and on the CLI.
    pub fn as_str(&self) -> &'static str {
        match self {
            Contingency::Easy => "easy",
            Contingency::Hard => "hard",
        }
    }
}

impl fmt::Display for Contingency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Contingency {
    type Err = SimError;

    /// Parses `easy` or `hard` (any case).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "easy" => Ok(Contingency::Easy),
            "hard" => Ok(Contingency::Hard),
            _ => Err(SimError::invalid_config(
                "contingency",
                format!("expected `easy` or `hard`, got `{s}`"),
            )),
        }
    }
}

/// One box's physical parameters for a trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxPhysics {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Box–table Coulomb friction coefficient (dimensionless).
    pub table_friction: f64,
    /// Centre of friction (the centroid of the table's pressure, where the
    /// centre of mass sits too) relative to the box's geometric centre, in
    /// the box frame's axes: `x` along the front face, `y` away (m).
    pub centre_of_friction_m: Vector2<f64>,
}

/// The per-trial physical parameters: the real process noise, unknown to
/// the robot's models.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysicsParams {
    /// The target's parameters.
    pub target: BoxPhysics,
    /// The occluder's parameters.
    pub occluder: BoxPhysics,
    /// Coulomb friction coefficient of paddle–box and box–box contacts
    /// (dimensionless).
    pub contact_friction: f64,
}

/// The truth of one trial: where the boxes are, how big and how heavy. The
/// robot never reads it; the world is built from it and metrics compare
/// against it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrueScene {
    /// The contingency the scene was drawn for.
    pub contingency: Contingency,
    /// The target, anchored at its front-left corner.
    pub target: BoxPose,
    /// The occluder, anchored at its front-right corner.
    pub occluder: BoxPose,
    /// The target's footprint.
    pub target_size: BoxSize,
    /// The occluder's footprint.
    pub occluder_size: BoxSize,
    /// Masses, frictions and centres of friction.
    pub physics: PhysicsParams,
}

impl TrueScene {
    /// The target's footprint rectangle.
    pub fn target_rectangle(&self) -> Rectangle {
        self.target.rectangle(&self.target_size)
    }

    /// The occluder's footprint rectangle.
    pub fn occluder_rectangle(&self) -> Rectangle {
        self.occluder.rectangle(&self.occluder_size)
    }

    /// The occluder's box frame in the target's box frame: the relative
    /// pose the robot's filter estimates.
    pub fn target_from_occluder(&self) -> Isometry2<f64> {
        self.target.world_from_box().inverse() * self.occluder.world_from_box()
    }

    /// Checks that the scene is physically possible for `config`: finite
    /// poses, positive sizes and masses, non-negative frictions, centres of
    /// friction inside the admissible band, boxes not overlapping each
    /// other (touching is fine) and clear of the paddle and laser at their
    /// start pose.
    pub fn check(&self, config: &ScenarioConfig) -> Result<(), SimError> {
        let impossible = |reason: String| Err(SimError::InvalidScene { reason });
        let boxes = [
            (
                "target",
                &self.target,
                &self.target_size,
                &self.physics.target,
            ),
            (
                "occluder",
                &self.occluder,
                &self.occluder_size,
                &self.physics.occluder,
            ),
        ];
        for (name, pose, size, physics) in boxes {
            if !(pose.corner.coords.iter().all(|v| v.is_finite()) && pose.angle_rad.is_finite()) {
                return impossible(format!("the {name}'s pose is not finite"));
            }
            if !(size.width_m > 0.0
                && size.depth_m > 0.0
                && size.width_m.is_finite()
                && size.depth_m.is_finite())
            {
                return impossible(format!("the {name}'s size must be positive and finite"));
            }
            if !(physics.mass_kg > 0.0 && physics.mass_kg.is_finite()) {
                return impossible(format!("the {name}'s mass must be positive and finite"));
            }
            if !(physics.table_friction >= 0.0 && physics.table_friction.is_finite()) {
                return impossible(format!("the {name}'s table friction must be >= 0"));
            }
            let c = physics.centre_of_friction_m;
            let band = crate::config::MAX_CENTRE_OF_FRICTION_FRAC;
            let load_offset = c.x.abs() / size.width_m + c.y.abs() / size.depth_m;
            if load_offset.is_nan() || load_offset > 2.0 * band {
                return impossible(format!(
                    "the {name}'s centre of friction must satisfy |x|/width + |y|/depth <= 1/6"
                ));
            }
        }
        let mu = self.physics.contact_friction;
        if !(mu >= 0.0 && mu.is_finite()) {
            return impossible("the contact friction must be >= 0 and finite".into());
        }
        let overlap = self
            .target_rectangle()
            .overlap_depth(&self.occluder_rectangle());
        if overlap > OVERLAP_TOLERANCE_M {
            return impossible(format!("the boxes overlap by {overlap:.3e} m"));
        }
        let keep_out = start_keep_out(config);
        for (name, rect) in [
            ("target", self.target_rectangle()),
            ("occluder", self.occluder_rectangle()),
        ] {
            if rect.overlap_depth(&keep_out) >= 0.0 {
                return impossible(format!(
                    "the {name} touches the paddle or laser at their start pose"
                ));
            }
        }
        Ok(())
    }
}

/// Draws the truth of one trial of `contingency`.
///
/// Sizes are drawn uniformly from `geometry.box_{width,depth}_m`, the
/// target's corner and orientation uniformly from its placement region,
/// and (easy) the occluder's front-right corner and orientation uniformly
/// from its region relative to the target. Easy placements are drawn
/// jointly and rejected while the boxes overlap, so the result is uniform
/// over the non-overlapping placements; after `easy.max_attempts`
/// rejections this returns [`SimError::PlacementFailed`]. Physical
/// parameters are drawn last. The scene is checked with
/// [`TrueScene::check`] before it is returned.
pub fn sample_scene<R: Rng + ?Sized>(
    config: &ScenarioConfig,
    contingency: Contingency,
    rng: &mut R,
) -> Result<TrueScene, SimError> {
    let (target, occluder, target_size, occluder_size) = match contingency {
        Contingency::Hard => {
            let target_size = sample_size(config, rng);
            let occluder_size = sample_size(config, rng);
            let target = sample_target(config, &config.hard.target, rng);
            // Pressed against the target's left side, front faces aligned.
            let occluder = BoxPose::occluder(target.corner, target.angle_rad);
            (target, occluder, target_size, occluder_size)
        }
        Contingency::Easy => sample_easy_placement(config, rng)?,
    };
    let physics = PhysicsParams {
        target: sample_box_physics(config, &target_size, rng),
        occluder: sample_box_physics(config, &occluder_size, rng),
        contact_friction: config.physics.contact_friction.sample(rng),
    };
    let scene = TrueScene {
        contingency,
        target,
        occluder,
        target_size,
        occluder_size,
        physics,
    };
    scene.check(config)?;
    Ok(scene)
}

/// Joint rejection sampling of the easy placement.
fn sample_easy_placement<R: Rng + ?Sized>(
    config: &ScenarioConfig,
    rng: &mut R,
) -> Result<(BoxPose, BoxPose, BoxSize, BoxSize), SimError> {
    let easy = &config.easy;
    let mut overlap = 0.0;
    for _ in 0..easy.max_attempts {
        let target_size = sample_size(config, rng);
        let occluder_size = sample_size(config, rng);
        let target = sample_target(config, &easy.target, rng);
        let offset = Point2::new(
            easy.occluder.offset_x_m.sample(rng),
            easy.occluder.offset_y_m.sample(rng),
        );
        let relative_angle = easy.occluder.angle_rad.sample(rng);
        let occluder = BoxPose::occluder(
            target.world_from_box() * offset,
            target.angle_rad + relative_angle,
        );
        overlap = target
            .rectangle(&target_size)
            .overlap_depth(&occluder.rectangle(&occluder_size));
        if overlap <= OVERLAP_TOLERANCE_M {
            return Ok((target, occluder, target_size, occluder_size));
        }
    }
    Err(SimError::PlacementFailed {
        contingency: Contingency::Easy.to_string(),
        attempts: easy.max_attempts,
        reason: format!("the boxes overlapped (last by {overlap:.3e} m)"),
    })
}

fn sample_size<R: Rng + ?Sized>(config: &ScenarioConfig, rng: &mut R) -> BoxSize {
    BoxSize::new(
        config.geometry.box_width_m.sample(rng),
        config.geometry.box_depth_m.sample(rng),
    )
}

fn sample_target<R: Rng + ?Sized>(
    config: &ScenarioConfig,
    placement: &TargetPlacement,
    rng: &mut R,
) -> BoxPose {
    let nominal = config.geometry.nominal_target_corner_m;
    let offset = Vector2::new(
        placement.offset_x_m.sample(rng),
        placement.offset_y_m.sample(rng),
    );
    BoxPose::target(nominal + offset, placement.angle_rad.sample(rng))
}

fn sample_box_physics<R: Rng + ?Sized>(
    config: &ScenarioConfig,
    size: &BoxSize,
    rng: &mut R,
) -> BoxPhysics {
    let physics = &config.physics;
    let frac = Interval::centred(0.0, physics.centre_of_friction_max_frac);
    BoxPhysics {
        mass_kg: physics.box_mass_kg.sample(rng),
        table_friction: physics.table_friction.sample(rng),
        centre_of_friction_m: Vector2::new(
            frac.sample(rng) * size.width_m,
            frac.sample(rng) * size.depth_m,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contingency_parses_and_prints() {
        for c in Contingency::ALL {
            assert_eq!(c.to_string().parse::<Contingency>(), Ok(c));
        }
        assert_eq!("HARD".parse::<Contingency>(), Ok(Contingency::Hard));
        assert!("medium".parse::<Contingency>().is_err());
    }
}
