//! The smooth planning models against exact geometry and against rapier:
//! as the softening length shrinks, the forward ray matches the
//! closed-form ray–rectangle distance, and a slow centred push moves the
//! occluder as the rapier world does.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

mod common;

use nalgebra::{Point2, Vector2, dvector};
use slag_core::model::{Dynamics, Goal, Observation};
use slag_sim::robot::{BeliefGeometry, FrontLine, PlanningModel, PlanningModelConfig};
use slag_sim::{BoxPose, BoxSize, ScenarioConfig};

fn model(line: FrontLine, smoothing_m: f64) -> PlanningModel {
    let c = ScenarioConfig::default();
    PlanningModel {
        geometry: BeliefGeometry::new(line),
        step_s: 0.1,
        max_speed_mps: c.control.max_speed_mps,
        laser_offset_m: c.laser.mount_offset_m,
        max_range_m: c.laser.max_range_m,
        paddle_half_width_m: 0.5 * c.geometry.paddle_width_m,
        config: PlanningModelConfig {
            smoothing_m,
            ..PlanningModelConfig::default()
        },
    }
}

/// The true front line of a target pose, with its origin at the
/// projection of the nominal corner (as RANSAC would report it).
fn true_line(target: &BoxPose) -> FrontLine {
    let raw = FrontLine {
        origin: target.corner,
        angle_rad: target.angle_rad,
    };
    let nominal = ScenarioConfig::default().geometry.nominal_target_corner_m;
    FrontLine {
        origin: raw.point_at(raw.coordinate_of(&nominal)),
        angle_rad: target.angle_rad,
    }
}

#[test]
fn forward_ray_matches_exact_geometry_on_both_faces() {
    for (target_angle, occluder_angle, dy) in
        [(0.0, 0.0, 0.0), (0.2, 0.1, 0.04), (-0.3, -0.35, -0.05)]
    {
        let target = BoxPose::target(Point2::new(0.02, 0.36), target_angle);
        let line = true_line(&target);
        let geometry = BeliefGeometry::new(line);
        // The occluder 6 cm to the left and `dy` back, in the target frame.
        let corner = target.corner - 0.06 * line.along() + dy * line.normal();
        let occluder = BoxPose::occluder(corner, occluder_angle);
        let w = geometry.coordinates_of(&target.corner, &occluder.corner, occluder_angle);
        let size = BoxSize::new(0.2, 0.15);
        let scene = common::scene(target, size, occluder, size);
        let rects = [scene.target_rectangle(), scene.occluder_rectangle()];
        let m = model(line, 1e-5);
        // Laser positions over each face, 1–10 cm in from its corner (the
        // model ignores side faces, which a ray next to a corner can hit).
        let xs = [0.01, 0.05, 0.1].map(|d| target.corner.x + d);
        let xo = [0.01, 0.05, 0.1].map(|d| occluder.corner.x - d);
        for x in xs.into_iter().chain(xo) {
            let tip = Point2::new(x, 0.1);
            let origin = m.laser_origin(&tip);
            let exact = rects
                .iter()
                .filter_map(|r| r.ray_distance(&origin, &Vector2::new(0.0, 1.0), 1.0))
                .fold(1.0_f64, f64::min);
            let smooth = m.ray_range(&tip, &w);
            assert!(
                (smooth - exact).abs() < 1e-6,
                "angles ({target_angle}, {occluder_angle}), x = {x}: {smooth} vs {exact}"
            );
        }
        // The goal residual is zero with the tip on the corner.
        let x = dvector![target.corner.x, target.corner.y, w[0], w[1], w[2], w[3]];
        assert!(m.residual(&x).unwrap().amax() < 1e-12);
    }
}

#[test]
fn a_wide_gap_reads_max_range_and_pressed_boxes_read_one_face() {
    let target = BoxPose::target(Point2::new(0.0, 0.35), 0.0);
    let line = true_line(&target);
    let m = model(line, 0.005);
    let gap = [0.0, -0.1, 0.0, 0.0];
    let pressed = [0.0, 0.0, 0.0, 0.0];
    // Laser 5 cm left of the target corner: in the gap, or over the occluder.
    let tip = Point2::new(-0.05, 0.1);
    assert!((m.ray_range(&tip, &gap) - 1.0).abs() < 1e-3);
    let face = 0.35 - (0.1 - m.laser_offset_m);
    assert!((m.ray_range(&tip, &pressed) - face).abs() < 1e-5);
    // Over the shared corner of pressed boxes the face is continuous: no
    // spike towards max range.
    for x in [-0.004, -0.001, 0.0, 0.002, 0.005] {
        let r = m.ray_range(&Point2::new(x, 0.1), &pressed);
        assert!((r - face).abs() < 0.02 * (1.0 - face), "x = {x}: {r}");
    }
}

#[test]
fn smooth_push_matches_rapier_for_a_slow_centred_push() {
    // Occluder alone in front of the paddle, its face 2 cm ahead of the tip.
    let size = BoxSize::new(0.2, 0.15);
    let occluder = BoxPose::occluder(Point2::new(0.1, 0.02), 0.0);
    let target = BoxPose::target(Point2::new(0.5, 0.6), 0.0);
    let scene = common::scene(target, size, occluder, size);
    let mut world = common::world(&scene).unwrap();
    // Rapier: 2 s at 0.02 m/s forward: 4 cm of travel, 2 cm of it pushing.
    for _ in 0..20 {
        world.step(Vector2::new(0.0, 0.02)).unwrap();
    }
    let pushed = world.truth().occluder;
    let rapier_push = pushed.corner.y - occluder.corner.y;
    // The planning model in the target's frame (angle 0), same motion.
    let line = FrontLine {
        origin: target.corner,
        angle_rad: 0.0,
    };
    let geometry = BeliefGeometry::new(line);
    let w = geometry.coordinates_of(&target.corner, &occluder.corner, 0.0);
    let m = model(line, 1e-4);
    let mut x = dvector![0.0, 0.0, w[0], w[1], w[2], w[3]];
    for _ in 0..20 {
        x = m.step(&x, &dvector![0.0, 0.02]).unwrap();
    }
    let model_push = x[4] - w[2];
    // Rapier lags the paddle by its contact slop (≈ 0.03 mm measured) and the
    // smoothing adds ≲ L·ln 2; 0.5 mm covers both with margin.
    assert!(
        (rapier_push - 0.02).abs() < 5e-4,
        "rapier pushed {rapier_push}"
    );
    assert!(
        (model_push - rapier_push).abs() < 5e-4,
        "model {model_push} vs rapier {rapier_push}"
    );
    // A centred push does not turn the box (rapier) and the model never does.
    assert!(pushed.angle_rad.abs() < 1e-3);
    assert_eq!(x[5], w[3]);
    // The observation of the pushed face agrees too.
    let tip = world.paddle_tip();
    let exact = 0.02 + rapier_push - (tip.y - m.laser_offset_m);
    let predicted = m.observe(&x).unwrap()[0];
    assert!((predicted - exact).abs() < 1e-3, "{predicted} vs {exact}");
}

/// The planned tip path is the executed one: the world's kinematic paddle
/// goes where it is commanded, even into the target's face (which it then
/// pushes), and the planning dynamics move the tip the same way.
#[test]
fn planned_tip_moves_as_the_world_paddle_does_even_into_the_target() {
    let target = BoxPose::target(Point2::new(0.02, 0.36), 0.1);
    let line = true_line(&target);
    let geometry = BeliefGeometry::new(line);
    let (occluder, occluder_size) = common::parked_occluder();
    let w = geometry.coordinates_of(&target.corner, &occluder.corner, occluder.angle_rad);
    let scene = common::scene(target, BoxSize::new(0.2, 0.15), occluder, occluder_size);
    let mut world = common::world(&scene).unwrap();
    let m = model(line, 0.005);
    let start = world.paddle_tip();
    // Aim 3 cm past the corner, into the face, at full speed along y.
    let mut x = dvector![start.x, start.y, w[0], w[1], w[2], w[3]];
    let u = dvector![0.004, 0.05];
    let mut touched = false;
    let steps = ((target.corner.y + 0.03 - start.y) / (0.05 * 0.1)).ceil() as usize;
    for _ in 0..steps {
        x = m.step(&x, &u).unwrap();
        touched |= world.step(Vector2::new(u[0], u[1])).unwrap().touched_target;
        let tip = world.paddle_tip();
        assert!(
            (tip.x - x[0]).abs() < 1e-9 && (tip.y - x[1]).abs() < 1e-9,
            "world tip {tip:?}, planned ({}, {})",
            x[0],
            x[1]
        );
    }
    assert!(touched, "the test drive never reached the target");
}

/// The observation's exact derivatives (dual numbers) against central
/// finite differences of the range itself, near both faces, the pressed
/// corner and a gap, where the smoothing makes them largest.
#[test]
fn observation_derivatives_match_finite_differences() {
    use slag_core::model::{finite_difference_jacobian, finite_difference_jacobian_derivatives};
    let target = BoxPose::target(Point2::new(0.02, 0.36), 0.05);
    let m = model(true_line(&target), 0.005);
    let states = [
        // Tip over the target's face, the occluder flush on its left.
        dvector![0.05, 0.1, 0.0, 0.0, 0.0, 0.0],
        // Over the pressed corner, the occluder turned and set back.
        dvector![0.021, 0.2, 0.0, -0.003, 0.01, 0.05],
        // Over a 4 cm gap, occluder in front.
        dvector![-0.01, 0.15, 0.01, -0.05, -0.02, -0.1],
        // Over the occluder's face.
        dvector![-0.1, 0.05, -0.02, -0.01, 0.0, 0.08],
    ];
    for x in &states {
        let exact = Observation::jacobian(&m, x).unwrap();
        let fd = finite_difference_jacobian("H", x, |xp| m.observe(xp)).unwrap();
        assert!(exact.norm() > 0.1, "{x}: the range barely moves: {exact}");
        assert!(
            (&exact - &fd).norm() <= 1e-6 * (1.0 + fd.norm()),
            "{x}: {exact} vs {fd}"
        );
        let second = m.jacobian_derivatives(x).unwrap();
        let fd2 =
            finite_difference_jacobian_derivatives(x, |xp| Observation::jacobian(&m, xp)).unwrap();
        for (j, (e, f)) in second.iter().zip(&fd2).enumerate() {
            assert!(
                (e - f).norm() <= 1e-4 * (1.0 + f.norm()),
                "{x}, d/dx{j}: {e} vs {f}"
            );
        }
    }
}

/// Far from both corners (the paddle can wander a metre or more away:
/// hard seed 3 with pushing disabled planned from 1.6 m left of the
/// target), the ray reads the face under it, with finite derivatives equal
/// to its geometry's: the occluder's face runs on to the left (its far end
/// is not modelled), the target's to the right.
#[test]
fn observation_derivatives_are_finite_and_exact_far_from_the_corners() {
    let angle = 0.05_f64;
    let target = BoxPose::target(Point2::new(0.02, 0.36), angle);
    let m = model(true_line(&target), 0.005);
    let origin = m.geometry.line().origin;
    // Occluder flush (`w = 0` but for `s`), so both faces lie on the line.
    for tip_x in [-1.6, -3.0, -50.0, 1.6, 3.0, 50.0] {
        let x = dvector![tip_x, 0.1, 0.0, 0.0, 0.0, 0.0];
        let laser = m.laser_origin(&Point2::new(tip_x, 0.1));
        // The line at `x = laser.x`, straight ahead of the laser.
        let exact = origin.y + (laser.x - origin.x) * angle.tan() - laser.y;
        let h = m.observe(&x).unwrap()[0];
        assert!((h - exact).abs() < 1e-9, "x = {tip_x}: {h} vs {exact}");
        let jac = Observation::jacobian(&m, &x).unwrap();
        // d/d(tip x) is the line's slope, d/d(tip y) is −1.
        assert!((jac[0] - angle.tan()).abs() < 1e-9, "x = {tip_x}: {jac}");
        assert!((jac[1] + 1.0).abs() < 1e-9, "x = {tip_x}: {jac}");
        let second = m.jacobian_derivatives(&x).unwrap();
        assert!(
            second.iter().all(|d| d.iter().all(|v| v.is_finite())),
            "x = {tip_x}: {second:?}"
        );
        // The range is affine in the tip: no curvature along it.
        assert!(second[0][0].abs() < 1e-9 && second[1][1].abs() < 1e-9);
    }
}

/// The goal's allocation-free squared norm is the squared distance from
/// the tip to the target's corner at `s` along the line, worked out here,
/// and bit for bit the residual's (`Θ` uses it; the trace must not depend
/// on which is called).
#[test]
fn the_goal_norm_is_the_tips_squared_distance_to_the_corner() {
    let (origin, angle) = (Point2::new(0.01, 0.35), 0.2_f64);
    let m = model(
        FrontLine {
            origin,
            angle_rad: angle,
        },
        0.005,
    );
    for k in 0..50 {
        let t = k as f64;
        let x = dvector![
            0.1 * (0.3 * t).sin(),
            0.3 + 0.05 * (0.7 * t).cos(),
            0.1 * (1.1 * t).sin(),
            0.02,
            -0.01,
            0.1
        ];
        let corner = origin + x[2] * Vector2::new(angle.cos(), angle.sin());
        let truth = (Point2::new(x[0], x[1]) - corner).norm_squared();
        let n2 = m.residual_norm_squared(&x).unwrap();
        assert!((n2 - truth).abs() <= 1e-15, "{n2} against {truth}");
        let direct = m.residual(&x).unwrap().norm_squared();
        assert_eq!(n2.to_bits(), direct.to_bits());
    }
    assert!(m.residual_norm_squared(&dvector![0.0, 0.0]).is_err());
}
