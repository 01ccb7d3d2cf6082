//! The filter's turning front push (`filter.push_turns`,
//! `robot::PushModel`) against rapier: the paddle pushes a lone occluder's
//! front face along its normal at points off its centre of friction, and
//! the box turns about it (rapier's table friction is the Coulomb wrench of
//! the footprint's pressure, `world::friction`).

mod common;

use nalgebra::Point2;
use slag_sim::robot::{BeliefGeometry, FrontLine, PushModel};
use slag_sim::{ScenarioConfig, SimError};

/// Pushes the occluder (its front-right corner at the line's origin, face
/// along the line at `angle`) with the tip starting 1 cm in front of the
/// face at `a` along it, 2 cm past the face; returns rapier's and the
/// model's `(turn, corner shift along the face, along the normal)`, and
/// the model's without the turn.
fn push(angle: f64, a: f64) -> Result<[[f64; 3]; 3], SimError> {
    let mut config = ScenarioConfig::default();
    config.filter.push_turns = true;
    let size = config.filter.nominal_size(&config);
    let line = FrontLine {
        origin: Point2::new(0.0, 0.35),
        angle_rad: angle,
    };
    let (along, normal) = (line.along(), line.normal());
    let corner = line.origin;
    let mut world = common::lone_occluder(&line, size)?;
    common::drive_to(&mut world, corner + a * along - 0.01 * normal)?;
    assert!((world.truth().occluder.corner - corner).norm() < 1e-9);

    // The scene's paddle friction.
    let turning = PushModel {
        contact_friction: common::CONTACT_FRICTION,
        ..PushModel::new(&config)
    };
    config.filter.push_turns = false;
    let translating = PushModel::new(&config);
    let geometry = BeliefGeometry::new(line);
    let (mut w, mut w_plain) = ([0.0; 4], [0.0; 4]);
    for _ in 0..2000 {
        let before = world.paddle_tip();
        if (before - corner).dot(&normal) >= 0.02 {
            break;
        }
        world.step(0.02 * normal)?;
        let after = world.paddle_tip();
        if let Some(next) = turning.push(&geometry, &w, &before, &after) {
            w = next;
        }
        if let Some(next) = translating.push(&geometry, &w_plain, &before, &after) {
            w_plain = next;
        }
    }
    let truth = world.truth().occluder;
    let describe = |turn: f64, moved: Point2<f64>| {
        [
            turn,
            (moved - corner).dot(&along),
            (moved - corner).dot(&normal),
        ]
    };
    Ok([
        describe(truth.angle_rad - angle, truth.corner),
        describe(w[3], geometry.occluder_corner(&w)),
        describe(w_plain[3], geometry.occluder_corner(&w_plain)),
    ])
}

#[test]
fn an_off_centre_front_push_turns_the_occluder_as_rapier_does() -> Result<(), SimError> {
    // Over the face of the nominal 18.5 cm box (its centre at −9.25 cm),
    // on a level and a tilted line.
    let mut failures = Vec::new();
    for angle in [0.0, 0.3] {
        for a in [-0.17, -0.13, -0.05, -0.01] {
            let [rapier, model, plain] = push(angle, a)?;
            eprintln!(
                "angle {angle:+.2} a {a:+.3}: rapier turn {:+.4} corner ({:+.4}, {:+.4}); \
                 model {:+.4} ({:+.4}, {:+.4}); translation only ({:+.4}, {:+.4})",
                rapier[0], rapier[1], rapier[2], model[0], model[1], model[2], plain[1], plain[2]
            );
            // Measured (2 cm pushes): 8 cm from the centre the model's turn
            // is within 0.008 rad of rapier's 0.14–0.15 rad; 4 cm from it,
            // near where the model's contact changes from sticking to
            // sliding, it turns 0.067–0.085 rad where rapier turns
            // 0.092–0.127 (a guess: the true limit surface is not the
            // ellipsoid).
            // So 40 %.
            if (model[0] - rapier[0]).abs() >= 0.4 * rapier[0].abs() + 0.005 {
                failures.push(format!(
                    "angle {angle} a {a}: turn {} against {}",
                    model[0], rapier[0]
                ));
            }
            // The corner, where the scans see the box: measured within 0.1–6.3
            // mm of rapier's (half the paper's 1.2 cm `s` bin), where the
            // translation alone is 6.5–27 mm off.
            let miss = (model[1] - rapier[1]).hypot(model[2] - rapier[2]);
            let plain_miss = (plain[1] - rapier[1]).hypot(plain[2] - rapier[2]);
            eprintln!("  corner miss {miss:.4}, translation only {plain_miss:.4}");
            if miss >= 7e-3 || miss >= plain_miss {
                failures.push(format!(
                    "angle {angle} a {a}: corner {miss} (plain {plain_miss})"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    Ok(())
}
