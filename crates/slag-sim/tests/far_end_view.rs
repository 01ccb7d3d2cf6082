//! A known failure of the box model (issue 3, hard seed 8), kept as a
//! reproducer: seen from beside its far end, a pressed pair's seam is
//! still unobserved, yet the belief moves to the seam at the occluder's
//! *minimum* width from its visible end.
//!
//! Run with `cargo test --release -p slag-sim --test far_end_view --
//! --ignored --nocapture` (under a second); it prints `P(s)` per ten scans.
#![allow(clippy::unwrap_used)]

mod common;

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::{HistogramBelief, HistogramFilter};
use slag_sim::robot::{BoxTracking, FrontLine, initial_belief};
use slag_sim::{BoxPose, BoxSize, PhysicsWorld, ScenarioConfig, SimError};
use std::sync::Arc;

/// `P(s)` of hard seed 8's pair, seen through the filter of `config`: a
/// 22.8 cm occluder pressed against a 12.9 cm target, front faces on one
/// line (the fitted line is the true one here). The paddle scans ten times
/// from the start pose in front of the seam, then forty times from 29 cm
/// left of the seam and 15 cm in front of the line (where seed 8's paddle
/// was during its updates 44–75, touching nothing). Also returns the
/// seam's and the occluder's far end's `s`.
fn beside_the_far_end(config: &ScenarioConfig) -> Result<(Vec<f64>, f64, f64), SimError> {
    let nominal = config.filter.nominal_size(config);
    let e1 = Vector2::new(1.0_f64, 0.0);
    let e2 = Vector2::new(0.0_f64, 1.0);
    let seam = Point2::new(0.02, 0.36);
    let occluder_width = 0.228;
    let scene = common::scene(
        BoxPose::target(seam, 0.0),
        BoxSize {
            width_m: 0.129,
            depth_m: nominal.depth_m,
        },
        BoxPose::occluder(seam, 0.0),
        BoxSize {
            width_m: occluder_width,
            depth_m: nominal.depth_m,
        },
    );
    let mut world = common::world(&scene)?;
    // The true line, with the start pose's foot as origin (as RANSAC's).
    let start = world.paddle_tip();
    let origin = seam + (start - seam).dot(&e1) * e1;
    let line = FrontLine {
        origin,
        angle_rad: 0.0,
    };
    let grid = Arc::new(config.filter.grid.to_grid()?);
    let filter = HistogramFilter::new(BoxTracking::new(config, line)?, grid.clone())?;
    let mut belief: HistogramBelief = initial_belief(config, grid)?;
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let tip = |w: &PhysicsWorld| {
        let t = w.paddle_tip();
        [t.x, t.y]
    };
    for _ in 0..10 {
        let z = world.scan(&mut rng).ranges;
        filter.correct(&mut belief, &tip(&world), &z)?;
    }
    let goal = seam - 0.29 * e1 - 0.15 * e2;
    for _ in 0..400 {
        let d = goal - world.paddle_tip();
        if d.norm() < 1e-3 {
            break;
        }
        world.step(d * 10.0)?;
    }
    assert!((goal - world.paddle_tip()).norm() < 1e-3);
    for batch in 1..=4 {
        for _ in 0..10 {
            let z = world.scan(&mut rng).ranges;
            filter.correct(&mut belief, &tip(&world), &z)?;
        }
        println!(
            "after {} scans beside the end: P(s) = {:.2?}",
            10 * batch,
            belief.marginal(0)?
        );
    }
    let seam_s = (seam - origin).dot(&e1);
    Ok((belief.marginal(0)?, seam_s, seam_s - occluder_width))
}

/// Every seam from the occluder's end plus its minimum width (12 cm) to
/// the end plus its maximum (25 cm) explains the scans, so `P(s)` must
/// stay spread over that range: no bin above 0.25, at least eight above
/// 2 %.
///
/// Measured 2026-12-17 with the defaults: the largest bin holds 0.53, at
/// `s` = end + 12.1 cm (10.7 cm left of the true seam; seed 8 fails by
/// 9.9 cm), its occluder turned one `dθ` bin. On seed 8 itself the
/// per-update log-likelihoods of the pressed cells at `s = −0.081` and `s
/// = +0.015` are identical ray by ray; the difference is the occluder
/// offset's factor `F` (`occluder_offset = "across_scans"`): the readings
/// of the occluder's far side (its left side face, seen from the left,
/// 0–3 cm behind the front line at its end) are taken as front-face hits,
/// and pull the offset of the cells that can turn their occluder's end
/// toward them. A cell whose occluder's corner region the start-pose scans
/// pinned cannot, so the cells with the seam nearest the end win. Not a
/// bug of the fast path: the state-by-state path with the same memory
/// gives the same values. With `occluder_far_side` on, `P(s)` stays spread
/// here (largest bin 0.12), yet seed 8 still fails (9.28 cm).
#[test]
#[ignore = "known failure (issue 3, hard seed 8): the belief moves to the occluder's minimum width"]
fn beside_the_far_end_a_pressed_pairs_seam_stays_unobserved() -> Result<(), SimError> {
    let (p, seam_s, end_s) = beside_the_far_end(&ScenarioConfig::default())?;
    let largest = p.iter().copied().fold(0.0, f64::max);
    let supported = p.iter().filter(|v| **v > 0.02).count();
    println!("seam at s = {seam_s:.3}, occluder's end at {end_s:.3}");
    assert!(
        largest < 0.25 && supported >= 8,
        "P(s) = {p:.2?}: largest {largest:.2}, {supported} bins above 2 %"
    );
    Ok(())
}
