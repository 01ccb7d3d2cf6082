//! Pushing a box with the kinematic paddle, against closed-form mechanics:
//! a pushed box moves with the paddle, a released box slides to rest within
//! `v² / (2 μ g)`, an off-centre push turns it the expected way.

mod common;

use nalgebra::{Point2, Vector2};
use slag_sim::world::STANDARD_GRAVITY_MPS2;
use slag_sim::{BoxPose, BoxSize, PhysicsWorld, SimError, TrueScene};

const SIZE: BoxSize = BoxSize {
    width_m: 0.15,
    depth_m: 0.12,
};

/// A target whose front face is `gap_m` ahead of the paddle tip, its centre
/// `lateral_m` to the right of the tip (the paddle pushes `lateral_m` left of
/// the centre).
fn target_ahead(gap_m: f64, lateral_m: f64) -> TrueScene {
    let (occ, occ_size) = common::parked_occluder();
    let corner = Point2::new(lateral_m - 0.5 * SIZE.width_m, gap_m);
    common::scene(BoxPose::target(corner, 0.0), SIZE, occ, occ_size)
}

fn centre(world: &PhysicsWorld) -> Point2<f64> {
    world.truth().target.centre(&SIZE)
}

#[test]
fn centred_push_moves_the_box_with_the_paddle() -> Result<(), SimError> {
    let scene = target_ahead(0.01, 0.0);
    let mut world = common::world(&scene)?;
    let start = centre(&world);
    // 0.5 s to reach the box, then 1.5 s (0.03 m) of pushing.
    let before = common::drive(&mut world, Vector2::new(0.0, 0.02), 4)?;
    let during = common::drive(&mut world, Vector2::new(0.0, 0.02), 16)?;
    assert!(!before, "touched before reaching the box");
    assert!(during, "never touched the box");
    assert!((world.paddle_tip() - Point2::new(0.0, 0.04)).norm() < 1e-12);
    let moved = centre(&world) - start;
    let angle = world.truth().target.angle_rad;
    eprintln!("moved {moved:?}, angle {angle:e}");
    // Travel after contact is 0.03 m; the box coasts v²/(2μg) = 0.05 mm.
    assert!((moved.y - 0.03).abs() < 5e-4, "moved {moved:?}");
    assert!(moved.x.abs() < 1e-6, "moved {moved:?}");
    assert!(angle.abs() < 1e-6, "angle {angle}");
    Ok(())
}

#[test]
fn released_box_slides_to_rest_within_coulomb_distance() -> Result<(), SimError> {
    let mut scene = target_ahead(0.005, 0.0);
    let mu = 0.02; // slippery, so the slide is long enough to measure
    scene.physics.target.table_friction = mu;
    let mut world = common::world(&scene)?;
    common::drive(&mut world, Vector2::new(0.0, 0.05), 10)?;
    let (v_release, _) = world.target_velocity();
    let released_at = centre(&world);
    let mut last_y = released_at.y;
    for _ in 0..30 {
        world.step(Vector2::zeros())?;
        let y = centre(&world).y;
        assert!(y >= last_y - 1e-12, "the box moved backwards");
        last_y = y;
    }
    let (v_end, w_end) = world.target_velocity();
    let slide = centre(&world).y - released_at.y;
    let v = v_release.norm();
    let continuous = v * v / (2.0 * mu * STANDARD_GRAVITY_MPS2);
    // Friction is applied as an impulse before each physics step of
    // h = 0.01 s (semi-implicit Euler), which shortens the slide by exactly
    // v h / 2 (0.25 mm of 6.4 mm): sum_k h (v - k μ g h) = v²/(2μg) - v h/2.
    let h = 0.01;
    let discrete = continuous - 0.5 * v * h;
    eprintln!("v_release {v_release:?}, slide {slide}, v²/2μg {continuous}, discrete {discrete}");
    assert!(
        (v_release.y - 0.05).abs() < 2e-3,
        "released at {v_release:?}"
    );
    assert!(
        (slide - continuous).abs() < 0.05 * continuous,
        "slid {slide}, v²/2μg {continuous}"
    );
    assert!(
        (slide - discrete).abs() < 0.01 * discrete,
        "slid {slide}, discrete {discrete}"
    );
    assert!(
        v_end.norm() < 1e-12 && w_end.abs() < 1e-12,
        "still moving: {v_end:?}, {w_end}"
    );
    Ok(())
}

#[test]
fn off_centre_push_turns_the_box_away_from_the_pushed_side() -> Result<(), SimError> {
    for (lateral, sign) in [(-0.05, 1.0), (0.05, -1.0)] {
        // lateral < 0: the box centre is left of the paddle, the push is on
        // the box's right: counter-clockwise.
        let scene = target_ahead(0.005, lateral);
        let mut world = common::world(&scene)?;
        common::drive(&mut world, Vector2::new(0.0, 0.03), 20)?;
        let truth = world.truth();
        let angle = truth.target.angle_rad;
        eprintln!("lateral {lateral}: angle {angle}");
        assert!(sign * angle > 0.02, "lateral {lateral}: angle {angle}");
        // The laser sees the moved, turned box where the truth says it is.
        let rects = [
            truth.target.rectangle(&scene.target_size),
            truth.occluder.rectangle(&scene.occluder_size),
        ];
        let expected = world
            .laser()
            .noiseless_against(&world.laser_origin(), &rects);
        let scan = world.noiseless_scan();
        for (s, e) in scan.ranges.iter().zip(&expected.ranges) {
            assert!((s - e).abs() < 1e-9, "world {s}, closed form {e}");
        }
    }
    Ok(())
}

#[test]
fn offset_centre_of_friction_turns_a_centred_push() -> Result<(), SimError> {
    // Friction concentrated to the right of the push: clockwise.
    let mut scene = target_ahead(0.005, 0.0);
    scene.physics.target.centre_of_friction_m = Vector2::new(0.06 * SIZE.width_m, 0.0);
    let mut world = common::world(&scene)?;
    common::drive(&mut world, Vector2::new(0.0, 0.03), 20)?;
    let angle = world.truth().target.angle_rad;
    eprintln!("offset cof: angle {angle}");
    assert!(angle < -1e-3, "angle {angle}");
    Ok(())
}

#[test]
fn paddle_follows_the_clipped_command_exactly() -> Result<(), SimError> {
    let scene = target_ahead(0.01, 0.0);
    let mut world = common::world(&scene)?;
    let report = world.step(Vector2::new(0.1, -0.2))?;
    assert!(report.clipped);
    assert_eq!(report.applied_velocity_mps, Vector2::new(0.05, -0.05));
    assert!((world.paddle_tip() - Point2::new(0.005, -0.005)).norm() < 1e-12);
    assert!(!world.step(Vector2::new(0.01, 0.0))?.clipped);
    assert!(world.step(Vector2::new(f64::NAN, 0.0)).is_err());
    assert!((world.time_s() - 0.2).abs() < 1e-12);
    Ok(())
}

#[test]
fn push_carries_the_box_behind_along() -> Result<(), SimError> {
    // The occluder stands right behind the target, touching its back face.
    let mut scene = target_ahead(0.005, 0.0);
    let back_right = scene.target.corners(&SIZE).back_right;
    scene.occluder = BoxPose::occluder(back_right, 0.0);
    scene.occluder_size = SIZE;
    let mut world = common::world(&scene)?;
    let mut boxes_touched = false;
    let mut touched_occluder = false;
    for _ in 0..20 {
        let report = world.step(Vector2::new(0.0, 0.03))?;
        boxes_touched |= report.boxes_touched;
        touched_occluder |= report.touched_occluder;
    }
    assert!(boxes_touched && !touched_occluder);
    let truth = world.truth();
    let target_moved = truth.target.corner - scene.target.corner;
    let occluder_moved = truth.occluder.corner - scene.occluder.corner;
    eprintln!("target {target_moved:?}, occluder {occluder_moved:?}");
    // 0.06 m of travel, 0.005 m of it before contact.
    for moved in [target_moved, occluder_moved] {
        assert!(
            (moved.y - 0.055).abs() < 1e-3 && moved.x.abs() < 1e-6,
            "{moved:?}"
        );
    }
    Ok(())
}
