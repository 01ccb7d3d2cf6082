//! The world's laser (parry ray casts against rapier colliders) against the
//! closed-form slab-method distances to the true rectangles.

mod common;

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_sim::{BoxPose, BoxSize, PhysicsWorld, Scan, SimError, TrueScene};

/// Ranges agree to this (m): both are exact up to rounding.
const TOLERANCE_M: f64 = 1e-9;

fn analytic(world: &PhysicsWorld, scene_now: &TrueScene) -> Scan {
    let rects = [scene_now.target_rectangle(), scene_now.occluder_rectangle()];
    world
        .laser()
        .noiseless_against(&world.laser_origin(), &rects)
}

fn assert_same(simulated: &Scan, expected: &Scan) {
    assert_eq!(simulated.angles, expected.angles);
    for (i, (s, e)) in simulated.ranges.iter().zip(&expected.ranges).enumerate() {
        assert!(
            (s - e).abs() < TOLERANCE_M,
            "ray {i}: world {s}, closed form {e}"
        );
    }
}

fn count_misses(scan: &Scan, max: f64) -> usize {
    scan.ranges.iter().filter(|r| **r == max).count()
}

#[test]
fn straight_box_ahead_with_rays_that_miss() -> Result<(), SimError> {
    let (occ, occ_size) = common::parked_occluder();
    let scene = common::scene(
        BoxPose::target(Point2::new(-0.05, 0.35), 0.0),
        BoxSize::new(0.2, 0.15),
        occ,
        occ_size,
    );
    let world = common::world(&scene)?;
    let scan = world.noiseless_scan();
    assert_same(&scan, &analytic(&world, &scene));
    let misses = count_misses(&scan, 1.0);
    assert!(misses > 5 && misses < 55, "{misses} misses");
    // The centre ray leaves from the paddle's back end and must not see the
    // paddle: it reads the front face, 0.45 m ahead.
    assert!(scan.ranges.iter().all(|r| *r > 0.4));
    Ok(())
}

#[test]
fn box_rotated_by_twenty_degrees() -> Result<(), SimError> {
    let (occ, occ_size) = common::parked_occluder();
    let scene = common::scene(
        BoxPose::target(Point2::new(-0.1, 0.3), 20f64.to_radians()),
        BoxSize::new(0.22, 0.12),
        occ,
        occ_size,
    );
    let world = common::world(&scene)?;
    let scan = world.noiseless_scan();
    assert_same(&scan, &analytic(&world, &scene));
    // Rotated, the front face's range varies along the fan.
    let hits: Vec<f64> = scan.ranges.iter().copied().filter(|r| *r < 1.0).collect();
    let spread = hits.iter().copied().fold(f64::MIN, f64::max)
        - hits.iter().copied().fold(f64::MAX, f64::min);
    assert!(
        hits.len() > 20 && spread > 0.05,
        "{} hits, spread {spread}",
        hits.len()
    );
    Ok(())
}

#[test]
fn nearer_of_two_boxes_wins() -> Result<(), SimError> {
    // The occluder stands in front of the target's middle.
    let target = BoxPose::target(Point2::new(-0.1, 0.45), 0.0);
    let occluder = BoxPose::occluder(Point2::new(0.05, 0.3), -0.1);
    let scene = common::scene(
        target,
        BoxSize::new(0.2, 0.15),
        occluder,
        BoxSize::new(0.1, 0.1),
    );
    let world = common::world(&scene)?;
    let scan = world.noiseless_scan();
    assert_same(&scan, &analytic(&world, &scene));
    let centre = scan.ranges[scan.len() / 2];
    assert!(
        centre < 0.45,
        "centre ray reads {centre}, the target is 0.55 away"
    );
    let target_only = world
        .laser()
        .noiseless_against(&world.laser_origin(), &[scene.target_rectangle()]);
    let occluded = scan
        .ranges
        .iter()
        .zip(&target_only.ranges)
        .filter(|(both, target)| *both < *target)
        .count();
    assert!(occluded >= 5, "only {occluded} rays occluded");
    Ok(())
}

#[test]
fn scan_follows_the_paddle_and_the_boxes() -> Result<(), SimError> {
    let (occ, occ_size) = common::parked_occluder();
    let scene = common::scene(
        BoxPose::target(Point2::new(0.02, 0.4), -0.2),
        BoxSize::new(0.15, 0.15),
        occ,
        occ_size,
    );
    let mut world = common::world(&scene)?;
    for _ in 0..10 {
        world.step(Vector2::new(0.05, 0.02))?;
    }
    // The boxes have not been touched: the truth is unchanged, the laser has moved.
    let truth = world.truth();
    assert!((truth.target.corner - scene.target.corner).norm() < 1e-12);
    assert!((world.paddle_tip() - Point2::new(0.05, 0.02)).norm() < 1e-12);
    let now = TrueScene {
        target: truth.target,
        occluder: truth.occluder,
        ..scene
    };
    assert_same(&world.noiseless_scan(), &analytic(&world, &now));
    Ok(())
}

#[test]
fn noisy_scan_scatters_around_the_truth() -> Result<(), SimError> {
    let (occ, occ_size) = common::parked_occluder();
    let scene = common::scene(
        BoxPose::target(Point2::new(-0.1, 0.35), 0.0),
        BoxSize::new(0.2, 0.15),
        occ,
        occ_size,
    );
    let world = common::world(&scene)?;
    let clean = world.noiseless_scan();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut errors = Vec::new();
    for _ in 0..50 {
        let noisy = world.scan(&mut rng);
        for (n, c) in noisy.ranges.iter().zip(&clean.ranges) {
            if *c < 1.0 {
                errors.push(n - c);
            } else {
                assert_eq!(*n, 1.0, "a miss reads max range exactly");
            }
        }
    }
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    // n ≈ 1000 readings: the standard error of the sd is ~2.2e-4.
    assert!(
        mean.abs() < 1.5e-3 && (sd - 0.01).abs() < 1e-3,
        "mean {mean}, sd {sd}"
    );
    Ok(())
}
