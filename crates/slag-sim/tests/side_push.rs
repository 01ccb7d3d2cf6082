//! The filter's side push (`filter.side_pushes`, `robot::PushModel`)
//! against rapier: the paddle, its tip at a tilted line, moves left along
//! it past an occluder's front-right corner; its front edge's left corner,
//! behind the line, catches the occluder's right side face and pushes it
//! (what hard seed 2's paddle did, turning its occluder 0.19 rad).

mod common;

use nalgebra::Point2;
use slag_sim::robot::{BeliefGeometry, FrontLine, PushModel};
use slag_sim::{ScenarioConfig, SimError};

/// The occluder's face direction (rad), as the hard scenes' lines are
/// tilted (hard seed 2: 0.34 rad).
const ANGLE: f64 = 0.34;

#[test]
fn a_side_push_moves_the_occluder_with_the_paddle_edge_as_rapier_does() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let size = config.filter.nominal_size(&config);
    let line = FrontLine {
        origin: Point2::new(0.0, 0.35),
        angle_rad: ANGLE,
    };
    let (along, normal) = (line.along(), line.normal());
    let corner = line.origin;
    let mut world = common::lone_occluder(&line, size)?;
    // The tip on the line, 2 cm right of the corner: the edge's left corner
    // is (w/2) sin θ ≈ 1.7 mm behind the line and 1.5 cm right of the side.
    common::drive_to(&mut world, corner + 0.02 * along)?;
    let start = world.truth().occluder;
    assert!((start.corner - corner).norm() < 1e-9, "touched on the way");

    let model = PushModel::new(&config);
    let geometry = BeliefGeometry::new(line);
    let mut w = [0.0, 0.0, 0.0, 0.0];
    let v = -0.02 * along;
    let mut pushed_steps = 0;
    for _ in 0..20 {
        let before = world.paddle_tip();
        // Held on the line, as the target guard holds it.
        let depth = (before - corner).dot(&normal);
        world.step(v - depth / config.control.dt_s * normal)?;
        let after = world.paddle_tip();
        if let Some(next) = model.push(&geometry, &w, &before, &after) {
            w = next;
            pushed_steps += 1;
        }
    }
    let truth = world.truth().occluder;
    let true_shift = (truth.corner - corner).dot(&along);
    let model_shift = (geometry.occluder_corner(&w) - corner).dot(&along);
    let travel = (world.paddle_tip() - (corner + 0.02 * along)).dot(&along);
    eprintln!(
        "travel {travel:.4} m, pushed {pushed_steps} steps; corner along the line: model {model_shift:.4}, rapier {true_shift:.4} m (normal {:.4}); rapier turned {:.4} rad",
        (truth.corner - corner).dot(&normal),
        truth.angle_rad - ANGLE
    );
    // Rapier's occluder moves 2.5 cm along the line and turns 0.12 rad
    // clockwise (measured), which the model leaves to the process noise. Its
    // corner is where the paddle's edge meets it, so the model's translation
    // puts the corner where rapier does: 0.1 mm apart (measured); 2 mm is
    // a tenth of the shift, and a front push at the corner instead (the
    // model before its side faces) would move it along the line by nothing.
    assert!(pushed_steps > 5, "the model pushed on {pushed_steps} steps");
    assert!(true_shift < -0.02, "rapier's occluder moved {true_shift} m");
    assert!(
        (model_shift - true_shift).abs() < 2e-3,
        "model {model_shift} m, rapier {true_shift} m"
    );
    Ok(())
}
