//! Hard seed 8's pair seen from beside the occluder's far end: the seam is
//! still unobserved there, and the belief must stay spread over the seams
//! the unknown widths allow. Without the occluder's far side modelled it
//! moves to the seam at the occluder's *minimum* width from its visible end
//! (seed 8's failure). `--nocapture` prints `P(s)` per ten scans.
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
    common::drive_to(&mut world, goal)?;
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

fn largest(p: &[f64]) -> f64 {
    p.iter().copied().fold(0.0, f64::max)
}

/// Every seam from the occluder's end plus its minimum width (12 cm) to
/// the end plus its maximum (25 cm) explains the scans, so `P(s)` must
/// stay spread over that range: no bin above 0.25, at least eight above
/// 2 %. It does with the occluder's far side modelled (the default since
/// 2026-12-17; largest bin 0.12 when measured).
#[test]
fn beside_the_far_end_a_pressed_pairs_seam_stays_unobserved() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    assert!(config.filter.beam.occluder_far_side);
    let (p, seam_s, end_s) = beside_the_far_end(&config)?;
    let supported = p.iter().filter(|v| **v > 0.02).count();
    println!("seam at s = {seam_s:.3}, occluder's end at {end_s:.3}");
    assert!(
        largest(&p) < 0.25 && supported >= 8,
        "P(s) = {p:.2?}: largest {:.2}, {supported} bins above 2 %",
        largest(&p)
    );
    Ok(())
}

/// Without the far side, the same scans put half the belief in one `s`
/// bin, at the occluder's end plus its minimum width: hard seed 8's failure
/// (9.90 cm, 10 cm left of the true seam). Measured 2026-12-17: the
/// largest bin holds 0.53, at `s` = end + 12.1 cm, its occluder turned one
/// `dθ` bin. On seed 8 itself the per-update log-likelihoods of the pressed
/// cells at `s = −0.081` and `s = +0.015` are identical ray by ray; the
/// difference is the occluder offset's factor `F` (`occluder_offset =
/// "across_scans"`): the readings of the occluder's far side (its left side
/// face, seen from the left, 0–3 cm behind the front line at its end) are
/// taken as front-face hits, and pull the offset of the cells that can
/// turn their occluder's end toward them, while a cell whose occluder's
/// corner region the start-pose scans pinned cannot. (The state-by-state
/// path with the same memory gives the same values: not a fast-path bug.)
/// With the far side on, seed 8 still fails (9.28 cm): replayed, its belief
/// drifts the same way in the same updates, only slower (the cells near the
/// true seam 7 nats down by update 80), since a far side is taken only for
/// readings at least four hit σ behind the line and most of these are
/// 0–3 cm behind it. With that margin at 2, 1 or 0.5 σ the drift goes to
/// the other extreme (the seam at the occluder's maximum width): one far
/// side placed per ray, not one end shared by the scan.
#[test]
fn without_the_far_side_the_belief_moves_to_the_minimum_width() -> Result<(), SimError> {
    let mut config = ScenarioConfig::default();
    config.filter.beam.occluder_far_side = false;
    let (p, _, end_s) = beside_the_far_end(&config)?;
    let centres = config.filter.grid.to_grid()?.axis_centres(0)?;
    let mode = (0..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
    assert!(largest(&p) > 0.4, "P(s) = {p:.2?}");
    let width = centres[mode] - end_s;
    assert!((width - 0.12).abs() < 0.01, "mode at end + {width:.3} m");
    Ok(())
}
