//! Fixtures shared by the integration tests: hand-placed scenes whose truth
//! is known in closed form.
#![allow(dead_code)]

use nalgebra::{Point2, Vector2};
use slag_sim::robot::FrontLine;
use slag_sim::{
    BoxPhysics, BoxPose, BoxSize, Contingency, PhysicsParams, PhysicsWorld, ScenarioConfig,
    SimError, TrueScene,
};

/// Box physics with a centred centre of friction.
pub fn box_physics(mass_kg: f64, table_friction: f64) -> BoxPhysics {
    BoxPhysics {
        mass_kg,
        table_friction,
        centre_of_friction_m: Vector2::zeros(),
    }
}

/// The paddle–box friction of [`scene`]'s scenes.
pub const CONTACT_FRICTION: f64 = 0.3;

/// A scene with the given boxes, 0.5 kg each, table μ 0.4, contact μ
/// [`CONTACT_FRICTION`].
pub fn scene(
    target: BoxPose,
    target_size: BoxSize,
    occluder: BoxPose,
    occluder_size: BoxSize,
) -> TrueScene {
    TrueScene {
        contingency: Contingency::Easy,
        target,
        occluder,
        target_size,
        occluder_size,
        physics: PhysicsParams {
            target: box_physics(0.5, 0.4),
            occluder: box_physics(0.5, 0.4),
            contact_friction: CONTACT_FRICTION,
        },
    }
}

/// An occluder far to the left, out of the way (and out of the laser's fan).
pub fn parked_occluder() -> (BoxPose, BoxSize) {
    (
        BoxPose::occluder(Point2::new(-0.6, 0.6), 0.0),
        BoxSize::new(0.15, 0.15),
    )
}

/// A world of a lone occluder of `size`, its front-right corner at
/// `line`'s origin and its face along `line`, the target parked far right,
/// out of the way.
pub fn lone_occluder(line: &FrontLine, size: BoxSize) -> Result<PhysicsWorld, SimError> {
    let target = BoxPose::target(Point2::new(0.6, 0.6), 0.0);
    let occluder = BoxPose::occluder(line.origin, line.angle_rad);
    world(&scene(target, size, occluder, size))
}

/// A world for `scene` with the default configuration.
pub fn world(scene: &TrueScene) -> Result<PhysicsWorld, SimError> {
    PhysicsWorld::new(&ScenarioConfig::default(), scene)
}

/// Steers the paddle tip to `goal` (proportional control, at most 400
/// steps) and checks that it got there within 1 mm; what it touches on the
/// way is up to the caller's path.
pub fn drive_to(world: &mut PhysicsWorld, goal: Point2<f64>) -> Result<(), SimError> {
    for _ in 0..400 {
        let d = goal - world.paddle_tip();
        if d.norm() < 1e-3 {
            break;
        }
        world.step(d * 10.0)?;
    }
    let miss = (goal - world.paddle_tip()).norm();
    assert!(miss < 1e-3, "the tip stopped {miss} m from {goal}");
    Ok(())
}

/// Runs `steps` control steps of `velocity`; returns whether the paddle
/// touched the target in any of them.
pub fn drive(
    world: &mut PhysicsWorld,
    velocity: Vector2<f64>,
    steps: usize,
) -> Result<bool, SimError> {
    let mut touched = false;
    for _ in 0..steps {
        touched |= world.step(velocity)?.touched_target;
    }
    Ok(touched)
}
