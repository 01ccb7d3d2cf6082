//! A known failure of the box model (issue 3, hard seed 8), kept as a
//! reproducer: seen from beside its far end, a pressed pair's seam is
//! still unobserved, yet the belief moves toward the seam at the
//! occluder's *minimum* width from its visible end.
//!
//! Run with `cargo test --release -p slag-sim --test far_end_view --
//! --ignored --nocapture`; it prints `log p` of the pressed cells per scan
//! batch.
#![allow(clippy::unwrap_used)]

mod common;

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::{HistogramBelief, HistogramFilter};
use slag_sim::robot::{BoxTracking, FrontLine, initial_belief};
use slag_sim::{BoxPose, BoxSize, ScenarioConfig, SimError};
use std::sync::Arc;

/// Hard seed 8's pair: a 22.8 cm occluder pressed against a 12.9 cm
/// target, front faces on one line (the fitted line is the true one here).
/// The paddle scans first from in front of the seam, then from 29 cm left
/// of it and 15 cm in front of the line (where seed 8's paddle was during
/// updates 44–75, without touching anything). Every seam from the
/// occluder's end plus its minimum width (12 cm) to the end plus its
/// maximum (25 cm) explains the scans; the pressed cells (`dx = dy = dθ =
/// 0`) of those seams should stay within a few nats of each other.
///
/// Measured 2026-12-17 (defaults): after 40 scans beside the end the
/// spread is far larger, and it grows with the scans (see the printout).
/// On seed 8 itself, the per-update `log p` of the two pressed cells at
/// `s = −0.081` and `s = +0.015` is identical ray by ray at the cell
/// centres; the whole difference is the occluder-offset factor `F`
/// (`filter.beam.occluder_offset = "across_scans"`), which rises by
/// 0.1–0.5 nats a scan more for the short-occluder cell. Replacing the
/// fitted line by the true one does not remove it; neither does leaving
/// out of `F` the rays more than 3σ from the face, nor ending the front
/// face at the first two readings behind it. On this scene, the spread
/// after 40 scans is 8.1 nats with the defaults; 7.1 with
/// `occluder_far_side`, 7.3 with `flush_probability = 0.3`, 7.5 with a
/// per-scan offset, 4.3 without `bin_width_spread`, 9.9 with
/// `occluder_faces_at_centre`, and 29–34 with the corners or the offset
/// spread per ray (795 with the widths averaged, not profiled). With the
/// defaults the seams within 1 cm of the true one end 2.4–3.4 nats below
/// the best ones (3.5 and 10 cm left of it), and the seam 1.3 cm right of
/// it (the occluder 1.3 cm from its maximum width) 8 nats below; on seed 8
/// the belief settles 10 cm left of the true seam.
#[test]
#[ignore = "known failure (issue 3, hard seed 8): the belief drifts to the occluder's minimum width"]
fn beside_the_far_end_a_pressed_pairs_seam_stays_unobserved() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let nominal = config.filter.nominal_size(&config);
    let angle = 0.0f64;
    let e1 = Vector2::new(angle.cos(), angle.sin());
    let e2 = Vector2::new(-e1.y, e1.x);
    let seam = Point2::new(0.02, 0.36);
    let target = BoxPose::target(seam, angle);
    let occluder = BoxPose::occluder(seam, angle);
    let occluder_width = 0.228;
    let scene = common::scene(
        target,
        BoxSize {
            width_m: 0.129,
            depth_m: nominal.depth_m,
        },
        occluder,
        BoxSize {
            width_m: occluder_width,
            depth_m: nominal.depth_m,
        },
    );
    let mut world = common::world(&scene)?;
    // The true line, with the start pose's foot as origin.
    let start = world.paddle_tip();
    let origin = seam + (start - seam).dot(&e1) * e1;
    let line = FrontLine {
        origin,
        angle_rad: angle,
    };
    let grid = Arc::new(config.filter.grid.to_grid()?);
    let model = BoxTracking::new(&config, line)?;
    let filter = HistogramFilter::new(model, grid.clone())?;
    let mut belief: HistogramBelief = initial_belief(&config, grid.clone())?;
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let tip = |w: &slag_sim::PhysicsWorld| {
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
    let seam_s = (seam - origin).dot(&e1);
    let end_s = seam_s - occluder_width;
    // The pressed cells of the admissible seams, a bin inside each limit.
    let centres = grid.axis_centres(0)?;
    let cells: Vec<(f64, usize)> = centres
        .iter()
        .filter(|s| **s > end_s + 0.12 + 0.006 && **s < end_s + 0.25 - 0.006)
        .map(|&s| (s, grid.index_of(&[s, 0.0, 0.0, 0.0]).unwrap()))
        .collect();
    assert!(cells.len() >= 10, "{} cells", cells.len());
    let spread = |belief: &HistogramBelief| {
        let lp = belief.log_probabilities();
        let v: Vec<f64> = cells.iter().map(|(_, c)| lp[*c]).collect();
        let hi = v.iter().copied().fold(f64::MIN, f64::max);
        let lo = v.iter().copied().fold(f64::MAX, f64::min);
        (hi - lo, v)
    };
    let mut last = 0.0;
    for batch in 0..4 {
        for _ in 0..10 {
            let z = world.scan(&mut rng).ranges;
            filter.correct(&mut belief, &tip(&world), &z)?;
        }
        let (width, v) = spread(&belief);
        println!(
            "after {} scans beside the end: spread {width:.2} nats; log p by seam (s − seam, m): {:?}",
            10 * (batch + 1),
            cells
                .iter()
                .zip(&v)
                .map(|((s, _), l)| format!("{:+.3}:{l:.1}", s - seam_s))
                .collect::<Vec<_>>()
        );
        last = width;
    }
    assert!(last < 3.0, "the pressed cells spread {last:.2} nats apart");
    Ok(())
}
