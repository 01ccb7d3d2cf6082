//! The tracking model against independent truth: the world's scans (parry
//! ray casts against the rapier colliders), the filter's convergence on
//! known scenes, the fast grid path against the state-by-state path, and
//! typed errors.
#![allow(clippy::unwrap_used)]

mod common;

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::{
    Belief, Grid, HistogramBelief, HistogramFilter, TrackingModel, Transition,
};
use slag_sim::config::{FilterGridConfig, OccluderOffset};
use slag_sim::robot::{BeliefGeometry, BoxTracking, FrontLine};
use slag_sim::{
    BoxPose, Contingency, PhysicsWorld, ScenarioConfig, SimError, TrueScene, sample_scene,
};
use std::sync::Arc;

/// Exact geometry agrees to this (m): parry and the closed forms differ by
/// rounding only.
const GEOMETRY_TOLERANCE_M: f64 = 1e-6;

/// The target's true front line, with the nominal corner's projection as
/// origin (what a perfect RANSAC fit would return).
fn true_line(config: &ScenarioConfig, scene: &TrueScene) -> FrontLine {
    let angle = scene.target.angle_rad;
    let along = Vector2::new(angle.cos(), angle.sin());
    let nominal = config.geometry.nominal_target_corner_m;
    let origin = scene.target.corner + (nominal - scene.target.corner).dot(&along) * along;
    FrontLine {
        origin,
        angle_rad: angle,
    }
}

/// The scene's truth in the robot's coordinates.
fn truth_of(geometry: &BeliefGeometry, scene: &TrueScene) -> [f64; 4] {
    geometry.coordinates_of(
        &scene.target.corner,
        &scene.occluder.corner,
        scene.occluder.angle_rad,
    )
}

fn tip_of(world: &PhysicsWorld) -> [f64; 2] {
    let t = world.paddle_tip();
    [t.x, t.y]
}

#[test]
fn expected_scan_equals_the_worlds_scan_at_the_truth() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    for contingency in Contingency::ALL {
        for seed in 0..8 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let scene = sample_scene(&config, contingency, &mut rng)?;
            let mut world = PhysicsWorld::new(&config, &scene)?;
            let model = BoxTracking::new(&config, true_line(&config, &scene))?;
            let w = truth_of(model.geometry(), &scene);
            // From the start and from a paddle moved to the right and forward.
            for step in 0..2 {
                let tip = tip_of(&world);
                let expected = model
                    .expected_scan_with_sizes(&tip, &w, &scene.target_size, &scene.occluder_size)
                    .unwrap();
                let scan = world.noiseless_scan();
                for (r, (e, s)) in expected.iter().zip(&scan.ranges).enumerate() {
                    assert!(
                        (e - s).abs() < GEOMETRY_TOLERANCE_M,
                        "{contingency} seed {seed} step {step} ray {r}: model {e}, world {s}"
                    );
                }
                for _ in 0..5 {
                    world.step(Vector2::new(0.05, 0.02))?;
                }
            }
        }
    }
    Ok(())
}

#[test]
fn expected_observation_uses_the_nominal_sizes() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let nominal = config.filter.nominal_size(&config);
    let target = BoxPose::target(Point2::new(0.02, 0.36), 0.12);
    let e1 = Vector2::new(0.12f64.cos(), 0.12f64.sin());
    let e2 = Vector2::new(-e1.y, e1.x);
    let occluder = BoxPose::occluder(target.corner - 0.06 * e1 + 0.03 * e2, 0.12 + 0.05);
    let scene = common::scene(target, nominal, occluder, nominal);
    let world = common::world(&scene)?;
    let model = BoxTracking::new(&config, true_line(&config, &scene))?;
    let w = truth_of(model.geometry(), &scene);
    let expected = model.expected_observation(&tip_of(&world), &w).unwrap();
    let scan = world.noiseless_scan();
    let misses = scan.ranges.iter().filter(|r| **r >= 1.0).count();
    assert!(
        misses > 3 && misses < 50,
        "{misses} misses: a poor test scene"
    );
    for (r, (e, s)) in expected.iter().zip(&scan.ranges).enumerate() {
        assert!(
            (e - s).abs() < GEOMETRY_TOLERANCE_M,
            "ray {r}: model {e}, world {s}"
        );
    }
    Ok(())
}

/// The likelihood's own geometry (the faces' ranges, not the expected
/// scan's ray casts): every ray the model is certain about at the truth
/// reads, without noise, the range the model expects.
#[test]
fn likelihood_surfaces_match_the_worlds_ranges() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let mut checked = 0;
    for contingency in Contingency::ALL {
        for seed in 0..8 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let scene = sample_scene(&config, contingency, &mut rng)?;
            let world = PhysicsWorld::new(&config, &scene)?;
            let model = BoxTracking::new(&config, true_line(&config, &scene))?;
            let w = truth_of(model.geometry(), &scene);
            let mixtures = model.ray_mixtures(&tip_of(&world), &w).unwrap();
            let scan = world.noiseless_scan();
            for (r, (mixture, s)) in mixtures.iter().zip(&scan.ranges).enumerate() {
                if let [surface] = mixture.surfaces.as_slice()
                    && surface.probability == 1.0
                {
                    checked += 1;
                    assert!(
                        (surface.range_m - s).abs() < GEOMETRY_TOLERANCE_M,
                        "{contingency} seed {seed} ray {r}: {surface:?}, world {s}"
                    );
                }
            }
        }
    }
    assert!(checked > 300, "only {checked} rays checked");
    Ok(())
}

/// The per-ray terms, against the model's definition (`ρ = 1 + Σ π β`,
/// divided by the same mixture with no surface): a ray that meets no
/// modelled surface and reads a no return has `ln ρ = 0`; a ray whose only
/// surface is certain and read at its expected range has `ln ρ > 0`; and
/// without the offset factor (`occluder_offset = "per_ray"`) the terms sum
/// to the state's log-likelihood.
#[test]
fn ray_terms_follow_the_mixture_and_sum_to_the_likelihood() -> Result<(), SimError> {
    let mut config = ScenarioConfig::default();
    config.filter.beam.occluder_offset = OccluderOffset::PerRay;
    let (mut empty, mut certain) = (0, 0);
    for contingency in Contingency::ALL {
        for seed in 0..4 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let scene = sample_scene(&config, contingency, &mut rng)?;
            let world = PhysicsWorld::new(&config, &scene)?;
            let model = BoxTracking::new(&config, true_line(&config, &scene))?;
            let w = truth_of(model.geometry(), &scene);
            let tip = tip_of(&world);
            let z = world.noiseless_scan().ranges;
            let terms = model.ray_log_likelihoods(&tip, &w, &z).unwrap();
            let mixtures = model.ray_mixtures(&tip, &w).unwrap();
            for (r, (term, mixture)) in terms.iter().zip(&mixtures).enumerate() {
                if mixture.surfaces.is_empty() && z[r] >= config.laser.max_range_m {
                    empty += 1;
                    assert_eq!(*term, 0.0, "{contingency} seed {seed} ray {r}");
                }
                if let [surface] = mixture.surfaces.as_slice()
                    && surface.probability == 1.0
                {
                    certain += 1;
                    assert!(*term > 0.0, "{contingency} seed {seed} ray {r}: {term}");
                }
            }
            let mut whole = [0.0];
            model
                .log_likelihood_batch_generic(&tip, &w, &z, &mut whole)
                .unwrap();
            let sum: f64 = terms.iter().sum();
            assert!((sum - whole[0]).abs() < 1e-9, "{sum} against {}", whole[0]);
        }
    }
    assert!(
        empty > 20 && certain > 100,
        "{empty} empty, {certain} certain rays"
    );
    Ok(())
}

/// The fast grid path and the state-by-state path are one model: on noisy
/// scans of random scenes, from the start and after the paddle has moved,
/// the two agree on every cell up to the scan's constant.
#[test]
fn fast_grid_path_matches_the_state_by_state_path() -> Result<(), SimError> {
    // The defaults, and the corners spread per ray on the paper's grid
    // with the flush prior on.
    let mut spread = ScenarioConfig::default();
    spread.filter.beam.corner_spread = true;
    spread.filter.beam.flush_probability = 0.3;
    spread.filter.grid = FilterGridConfig::paper();
    for config in [ScenarioConfig::default(), spread] {
        fast_grid_path_matches_for(&config, Vector2::new(0.03, 0.03), 2)?;
    }
    Ok(())
}

/// With the occluder's far side modelled, the two paths agree too, with
/// the paddle moving left past the pair's far end so that rays meet it;
/// and they differ from the model without it (the far side is met).
#[test]
fn fast_grid_path_matches_with_the_far_side() -> Result<(), SimError> {
    let far = ScenarioConfig::default();
    assert!(
        far.filter.beam.occluder_far_side,
        "the far side is on by default"
    );
    let left = Vector2::new(-0.05, 0.01);
    let with = fast_grid_path_matches_for(&far, left, 5)?;
    let mut no_far = ScenarioConfig::default();
    no_far.filter.beam.occluder_far_side = false;
    let without = fast_grid_path_matches_for(&no_far, left, 5)?;
    let changed = with
        .iter()
        .zip(&without)
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| (x - y).abs() > 1e-6))
        .count();
    assert!(changed > 0, "the far side changed no scan's likelihoods");
    Ok(())
}

/// With the occluder's width one unknown per cell, the two paths agree
/// (on a scan's first evidence), with the paddle moving left past the
/// pair's far end; and they differ from the per-ray width (the width
/// model is used).
#[test]
fn fast_grid_path_matches_with_a_shared_width() -> Result<(), SimError> {
    let mut shared = ScenarioConfig::default();
    shared.filter.beam.shared_occluder_width = true;
    let left = Vector2::new(-0.05, 0.01);
    let with = fast_grid_path_matches_for(&shared, left, 4)?;
    let per_ray = fast_grid_path_matches_for(&ScenarioConfig::default(), left, 4)?;
    let changed = with
        .iter()
        .zip(&per_ray)
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| (x - y).abs() > 1e-6))
        .count();
    assert!(
        changed > 0,
        "the shared width changed no scan's likelihoods"
    );
    Ok(())
}

/// Checks the fast path against the state-by-state one on an easy and a
/// hard scene, at `steps` poses `velocity` apart (one second each);
/// returns the fast path's log-likelihoods per scene and pose.
fn fast_grid_path_matches_for(
    config: &ScenarioConfig,
    velocity: Vector2<f64>,
    steps: usize,
) -> Result<Vec<Vec<f64>>, SimError> {
    let mut scans = Vec::new();
    let config = config.clone();
    let grid = Arc::new(config.filter.grid.to_grid()?);
    for (contingency, seed) in [(Contingency::Easy, 3), (Contingency::Hard, 5)] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let scene = sample_scene(&config, contingency, &mut rng)?;
        let mut world = PhysicsWorld::new(&config, &scene)?;
        let model = BoxTracking::new(&config, true_line(&config, &scene))?;
        let filter = HistogramFilter::new(model, grid.clone())?;
        let states = filter.centres().to_vec();
        for step in 0..steps {
            let tip = tip_of(&world);
            let z = world.scan(&mut rng).ranges;
            let n = grid.cell_count();
            let (mut fast, mut slow) = (vec![0.0; n], vec![0.0; n]);
            // (The grid's batch remembers the scans' offset evidence; the
            // state-by-state path is that of one scan.)
            filter.model().forget_offsets();
            filter
                .model()
                .log_likelihood_batch(&tip, &states, &z, &mut fast)?;
            filter
                .model()
                .log_likelihood_batch_generic(&tip, &states, &z, &mut slow)?;
            let max = slow.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let offset = fast[0] - slow[0];
            for (c, (f, s)) in fast.iter().zip(&slow).enumerate() {
                // Relative to the cell's distance from the best: cells the
                // filter can tell apart from the MAP must agree to rounding.
                let tolerance = 1e-9 * (1.0 + (max - s).abs());
                assert!(
                    (f - s - offset).abs() < tolerance,
                    "{contingency} seed {seed} step {step} cell {c}: fast {f}, generic {s}"
                );
            }
            scans.push(fast);
            for _ in 0..10 {
                world.step(velocity)?;
            }
        }
    }
    Ok(scans)
}

/// The grid batch of selected cells alone (as a filter skipping
/// negligible cells asks it) is the whole batch's on those cells (to
/// rounding), with the
/// offset memory of the unselected ones forgotten: on a third scan, a
/// cell skipped on the second scores as if it had seen the third alone,
/// and a cell never skipped as if it had seen all three (checked against
/// models fed those scans).
#[test]
fn a_selected_grid_batch_is_the_whole_batch_on_the_selected_cells() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let grid = Arc::new(config.filter.grid.to_grid()?);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let scene = sample_scene(&config, Contingency::Hard, &mut rng)?;
    let world = PhysicsWorld::new(&config, &scene)?;
    let line = true_line(&config, &scene);
    let fresh = || BoxTracking::new(&config, line);
    let states = HistogramFilter::new(fresh()?, grid.clone())?
        .centres()
        .to_vec();
    let tip = tip_of(&world);
    let scans: Vec<Vec<f64>> = (0..3).map(|_| world.scan(&mut rng).ranges).collect();
    let n = grid.cell_count();
    // A band of `s` bins with every third `(s, dx)` pair in it left out,
    // at 7 of the 11 orientations: some `(dθ, dy)` have no selected cell,
    // the others a narrow range of occluder positions with gaps.
    let selected: Vec<bool> = (0..n)
        .map(|c| {
            let (l, pair) = (c % 11, c / 110);
            let s_bin = pair / 10;
            l >= 4 && (12..24).contains(&s_bin) && pair % 3 != 0
        })
        .collect();
    let batch = |model: &BoxTracking, z: &[f64], pick: Option<&[bool]>| {
        let mut out = vec![f64::NAN; n];
        match pick {
            None => model.log_likelihood_batch(&tip, &states, z, &mut out),
            Some(pick) => model.log_likelihood_batch_selected(&tip, &states, z, pick, &mut out),
        }
        .map(|()| out)
    };
    let model = fresh()?;
    batch(&model, &scans[0], None)?;
    let second = batch(&model, &scans[1], Some(&selected))?;
    let third = batch(&model, &scans[2], None)?;
    // The references: every scan whole, and the third scan alone.
    let all = fresh()?;
    batch(&all, &scans[0], None)?;
    let all_second = batch(&all, &scans[1], None)?;
    let all_third = batch(&all, &scans[2], None)?;
    let alone = batch(&fresh()?, &scans[2], None)?;
    // (Evaluating fewer positions changes where a Gaussian recurrence along
    // them starts: rounding.)
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
    let mut differ = 0;
    for c in 0..n {
        if selected[c] {
            assert!(
                close(second[c], all_second[c]),
                "cell {c} on the second scan: {} against {}",
                second[c],
                all_second[c]
            );
            assert!(
                close(third[c], all_third[c]),
                "cell {c} on the third scan: {} against {}",
                third[c],
                all_third[c]
            );
        } else {
            assert!(second[c].is_nan(), "cell {c} was written though unselected");
            assert_eq!(third[c], alone[c], "cell {c}: its memory was not forgotten");
            differ += usize::from(all_third[c] != alone[c]);
        }
    }
    // The memory matters for the skipped cells (else the test shows
    // nothing).
    assert!(
        differ > n / 10,
        "only {differ} skipped cells depend on the memory"
    );
    Ok(())
}

/// The cell of the grid that holds `w`.
fn cell_of(grid: &Grid, w: &[f64; 4]) -> Vec<usize> {
    (0..4)
        .map(|d| {
            let i = ((w[d] - grid.lower()[d]) / grid.widths()[d]).floor();
            (i.max(0.0) as usize).min(grid.bins()[d] - 1)
        })
        .collect()
}

/// The filter concentrates on the truth in a static easy scene: after ten
/// noisy scans from the start pose, the MAP cell is within one cell of the
/// truth's in `s`, `dx` and `dy` and within two in `dθ` (the occluder's
/// orientation is weakly observed from the start pose: on seed 1's
/// noiseless scan the log-likelihood rises by only 1.4 nats over the two
/// bins above the truth's), and most of the posterior mass in the
/// target's position `s` (the quantity the reach needs) is within two cells
/// of it.
#[test]
fn filter_concentrates_on_the_truth_in_a_static_easy_scene() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let grid = Arc::new(config.filter.grid.to_grid()?);
    for seed in 0..4 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let scene = sample_scene(&config, Contingency::Easy, &mut rng)?;
        let world = PhysicsWorld::new(&config, &scene)?;
        let model = BoxTracking::new(&config, true_line(&config, &scene))?;
        let truth = truth_of(model.geometry(), &scene);
        let filter = HistogramFilter::new(model, grid.clone())?;
        let mut belief = HistogramBelief::uniform(grid.clone());
        let tip = tip_of(&world);
        for _ in 0..10 {
            let z = world.scan(&mut rng).ranges;
            filter.correct(&mut belief, &tip, &z)?;
        }
        let truth_cell = cell_of(&grid, &truth);
        let mode = belief.mode();
        let map_cell = cell_of(&grid, &[mode[0], mode[1], mode[2], mode[3]]);
        let s_marginal = belief.marginal(0)?;
        let near: f64 = s_marginal
            .iter()
            .enumerate()
            .filter(|(i, _)| i.abs_diff(truth_cell[0]) <= 2)
            .map(|(_, p)| p)
            .sum();
        println!(
            "seed {seed}: truth {truth:?} cell {truth_cell:?}, MAP cell {map_cell:?}, P(|s bin| <= 2) {near:.3}"
        );
        assert!(
            map_cell
                .iter()
                .zip(&truth_cell)
                .zip([1, 1, 1, 2])
                .all(|((m, t), tolerance)| m.abs_diff(*t) <= tolerance),
            "seed {seed}: MAP cell {map_cell:?}, truth cell {truth_cell:?}"
        );
        assert!(
            near > 0.9,
            "seed {seed}: only {near} of the mass near the truth in s"
        );
    }
    Ok(())
}

/// Bad input to the tracking model is a typed error naming the input.
#[test]
fn tracking_model_rejects_bad_input_by_name() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let scene = sample_scene(&config, Contingency::Easy, &mut rng)?;
    let world = PhysicsWorld::new(&config, &scene)?;
    let model = BoxTracking::new(&config, true_line(&config, &scene))?;
    let tip = tip_of(&world);
    let z = world.noiseless_scan().ranges;
    let w = [0.0; 4];
    let message = |r: Result<f64, slag_core::Error>| r.unwrap_err().to_string();
    let short = message(model.log_likelihood(&tip, &w, &z[..10]));
    assert!(short.contains("measurement z"), "{short}");
    let mut nan = z.clone();
    nan[7] = f64::NAN;
    let nan = message(model.log_likelihood(&tip, &w, &nan));
    assert!(nan.contains("measurement z"), "{nan}");
    let known = message(model.log_likelihood(&tip[..1], &w, &z));
    assert!(known.contains("known state"), "{known}");
    let state = message(model.log_likelihood(&tip, &[0.0; 3], &z));
    assert!(state.contains("uncertain state"), "{state}");
    let mut out = [0.0; 3];
    let batch = model
        .log_likelihood_batch(&tip, &[0.0; 8], &z, &mut out)
        .unwrap_err()
        .to_string();
    assert!(batch.contains("batch"), "{batch}");
    Ok(())
}

/// `may_move` is conservative: over random paddle moves near and into the
/// occluders of the grid, whenever some cell's occluder is pushed it says
/// `true`; and it does say `false` for moves away from the boxes (so the
/// filter skips the process update there).
#[test]
fn may_move_never_hides_a_push() -> Result<(), SimError> {
    use rand::Rng;
    let config = ScenarioConfig::default();
    let grid = Arc::new(config.filter.grid.to_grid()?);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let scene = sample_scene(&config, Contingency::Hard, &mut rng)?;
    let model = BoxTracking::new(&config, true_line(&config, &scene))?;
    let filter = HistogramFilter::new(model, grid)?;
    let centres = filter.centres().to_vec();
    let model = filter.model();
    let corner = scene.target.corner;
    let (mut pushes, mut skipped) = (0, 0);
    for _ in 0..400 {
        let before = [
            corner.x + rng.random_range(-0.3..0.15),
            corner.y + rng.random_range(-0.25..0.15),
        ];
        let after = [
            before[0] + rng.random_range(-0.03..0.03),
            before[1] + rng.random_range(-0.03..0.03),
        ];
        let transition = Transition {
            known_before: &before,
            action: &[0.0, 0.0],
            known_after: &after,
        };
        let may = model.may_move(&transition, &centres)?;
        let mut out = [0.0; 4];
        let mut moved = false;
        for w in centres.chunks_exact(4) {
            moved |= model.propagate(&transition, w, &mut out)?;
        }
        assert!(may || !moved, "a push hidden: {before:?} -> {after:?}");
        pushes += usize::from(moved);
        skipped += usize::from(!may);
    }
    assert!(
        pushes > 20 && skipped > 20,
        "{pushes} pushes, {skipped} skipped"
    );
    Ok(())
}

/// A pressed pair of nominal-size boxes, front faces on one line (the
/// occluder's corner 2 mm left of the target's), and its world.
fn flush_scene() -> Result<(TrueScene, PhysicsWorld), SimError> {
    let config = ScenarioConfig::default();
    let nominal = config.filter.nominal_size(&config);
    let target = BoxPose::target(Point2::new(0.02, 0.36), 0.05);
    let e1 = Vector2::new(0.05f64.cos(), 0.05f64.sin());
    let occluder = BoxPose::occluder(target.corner - 0.002 * e1, 0.05);
    let scene = common::scene(target, nominal, occluder, nominal);
    let world = common::world(&scene)?;
    Ok((scene, world))
}

/// Where the occluder's front face is flush with the target's (the hard
/// case's pressed boxes), a scan cannot tell where one box ends and the
/// other begins: moving both corners together along the face (the unknown
/// widths absorb the move) must leave the likelihood flat. Charging the cell's
/// `dy` spread to every occluder ray made it slope ≈ 0.8 nats per cm
/// toward giving the rays to the target (measured; here with the shared
/// offset turned off, as a check that the scene exposes the bias). One
/// state's likelihood is the per-scan one whatever `occluder_offset` says
/// (only the grid's batch remembers scans). The corners are spread along
/// the faces here (`corner_spread = true`), which isolates the occluder's
/// offset: with sharp corners the scene's 2 mm gap between the boxes moves
/// from ray to ray as the pair moves, a step of up to 1.3 nats (measured)
/// that has nothing to do with the offset's account.
#[test]
fn a_flush_occluder_leaves_the_target_corner_unobserved() -> Result<(), SimError> {
    let (scene, world) = flush_scene()?;
    let tip = tip_of(&world);
    let z = world.noiseless_scan().ranges;
    let spread_of = |offset: OccluderOffset| -> Result<f64, SimError> {
        let mut config = ScenarioConfig::default();
        config.filter.beam.corner_spread = true;
        config.filter.beam.occluder_offset = offset;
        let model = BoxTracking::new(&config, true_line(&config, &scene))?;
        let truth = truth_of(model.geometry(), &scene);
        let mut lls = Vec::new();
        for k in -6..=6 {
            let ds = 0.005 * k as f64;
            let w = [truth[0] + ds, truth[1], truth[2], truth[3]];
            lls.push(model.log_likelihood(&tip, &w, &z)?);
        }
        println!("{offset:?}: {lls:.2?}");
        let (lo, hi) = lls
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        Ok(hi - lo)
    };
    let per_ray = spread_of(OccluderOffset::PerRay)?;
    let shared = spread_of(OccluderOffset::PerScan)?;
    assert!(per_ray > 3.0, "the scene does not show the bias: {per_ray}");
    assert!(shared < 0.5, "the likelihood varies by {shared} nats");
    Ok(())
}

/// The same flush scene through the histogram filter: thirty noisy scans
/// from the start pose cannot say where the target's corner is along the
/// face, so the belief over `s` must stay spread over the positions the
/// unknown widths allow (the truth is in bin 11; widths allow ±6.5 cm).
///
/// With the corners spread along the faces on every ray
/// (`filter.beam.corner_spread = true`, the default until 2026-12-17) on the
/// paper's grid this is a known failure, tracked in issue 3; the default
/// passes (next test). Measured: with `dy` bins over
/// `[-0.12, 0.12]` (the truth's `dy = 0` on a bin edge) `per_ray` and
/// `per_scan` put 1.00 and 0.98 in one bin and `across_scans` spread the
/// belief (largest bin 0.46); with the default bins (`dy = 0` a bin centre,
/// which took the hard trials from 7/12 to 10/12) `per_ray` gives 0.77,
/// `per_scan` 0.80 and `across_scans` 0.82 in bin 13.
///
/// Cause (measured 2026-12-17 on these 30 scans, cells `dx = 0`, `dy = 0`,
/// `dθ = ±0.018`): the exact cell likelihood — the sharp model integrated
/// over the cell by quadrature — is flat in `s` to 0.3 nats over bins
/// 6–16. The offset bound is not the cause: on a like scene (30 noisy
/// expected scans) it is within 0.6 nats of a quadrature of the same
/// linearised ray mixtures over those bins (1.7 at the grid's edge), and
/// the mixtures themselves are not flat. What makes them uneven is the
/// per-ray spread of the two *corners* along the face (`s` and `s +
/// dx` spread independently on every ray): a ray near the pressed corners
/// is given a gap between the boxes with some probability, scan after scan,
/// and how many rays fall there changes with `s` (±3–7 nats alternating
/// between neighbouring bins after 30 scans). With that along-face spread
/// turned off the test passes (largest bin 0.28, 11 bins above 2 %), but
/// the 12 + 12 experiment then gives easy 11/12 and hard 8/12 (defaults:
/// 12/12, 10/12); spreading only the target's corner, or only `s`, gives
/// hard 6/12. The fix is to marginalise the corners' in-cell offsets once
/// per cell and across scans, as the occluder's `dy`, `dθ` offset is.
#[ignore = "known failure of corner_spread = true, issue 3: the belief concentrates on s bin 13 (0.82)"]
#[test]
fn with_corners_spread_per_ray_a_flush_occluder_keeps_the_belief_spread() -> Result<(), SimError> {
    let mut config = ScenarioConfig::default();
    config.filter.beam.corner_spread = true;
    config.filter.beam.offset_memory_reset = slag_sim::config::OffsetMemoryReset::AllCells;
    config.filter.grid = FilterGridConfig::paper();
    let by = |offset: OccluderOffset| -> Result<Vec<f64>, SimError> {
        let mut config = config.clone();
        config.filter.beam.occluder_offset = offset;
        let s = flush_marginal_after_30_scans(&config)?;
        println!("{offset:?}: P(s) = {s:.2?}");
        Ok(s)
    };
    // For comparison (printed): the per-ray and per-scan accounts.
    let per_ray = by(OccluderOffset::PerRay)?;
    println!("largest bin per ray: {}", largest(&per_ray));
    by(OccluderOffset::PerScan)?;
    // Remembered across scans: should spread over several bins.
    assert_spread(&by(OccluderOffset::AcrossScans)?);
    Ok(())
}

/// The same test with the defaults, whose corners are not spread along
/// the faces (`filter.beam.corner_spread = false`), which removes the
/// per-ray gaps between the pressed corners: the belief stays spread
/// (measured on the paper's grid: largest bin 0.28, 11 of 20 bins above
/// 2 %; on the default grid the same test is run here).
#[test]
fn a_flush_occluder_keeps_the_belief_over_the_corner_spread() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let s = flush_marginal_after_30_scans(&config)?;
    println!("P(s) = {s:.2?}");
    assert_spread(&s);
    Ok(())
}

/// Near the face of a pressed pair (the paddle 2 cm in front of it and
/// 2 cm left of the seam, the laser 10 cm back, so the seam is in view on
/// ~30 rays per scan) the scans still cannot say where the target's corner
/// is: the belief must stay spread. Measured on these scans: the paper's
/// grid with the corners spread per ray (the defaults until 2026-12-17)
/// puts 0.98 in one bin 6 cm from the truth after 30 scans near the face;
/// the defaults (corners at the cell centre, 40 `s` bins, 11 centred `dθ`
/// bins) keep the largest bin at 0.23, and 0.18 with `flush_probability =
/// 0.3`.
#[test]
fn near_the_face_a_flush_pair_keeps_the_belief_spread() -> Result<(), SimError> {
    for flush in [0.0, 0.3] {
        let mut config = ScenarioConfig::default();
        config.filter.beam.flush_probability = flush;
        config.validate()?;
        let nominal = config.filter.nominal_size(&config);
        let target = BoxPose::target(Point2::new(0.02, 0.36), 0.05);
        let e1 = Vector2::new(0.05f64.cos(), 0.05f64.sin());
        let e2 = Vector2::new(-e1.y, e1.x);
        let occluder = BoxPose::occluder(target.corner, 0.05);
        let scene = common::scene(target, nominal, occluder, nominal);
        let mut world = common::world(&scene)?;
        let grid = Arc::new(config.filter.grid.to_grid()?);
        let model = BoxTracking::new(&config, true_line(&config, &scene))?;
        let filter = HistogramFilter::new(model, grid.clone())?;
        let mut belief = HistogramBelief::uniform(grid);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..10 {
            let z = world.scan(&mut rng).ranges;
            filter.correct(&mut belief, &tip_of(&world), &z)?;
        }
        // Drive (without touching) to the pose in front of the seam.
        let goal = scene.target.corner - 0.02 * e1 - 0.02 * e2;
        common::drive_to(&mut world, goal)?;
        for _ in 0..30 {
            let z = world.scan(&mut rng).ranges;
            filter.correct(&mut belief, &tip_of(&world), &z)?;
        }
        let s = belief.marginal(0)?;
        println!("flush {flush}: P(s) = {s:.2?}");
        assert_spread(&s);
    }
    Ok(())
}

/// `P(s)` after thirty noisy scans of the flush scene from the start pose,
/// through the histogram filter of `config`.
fn flush_marginal_after_30_scans(config: &ScenarioConfig) -> Result<Vec<f64>, SimError> {
    let (scene, world) = flush_scene()?;
    let tip = tip_of(&world);
    let grid = Arc::new(config.filter.grid.to_grid()?);
    let model = BoxTracking::new(config, true_line(config, &scene))?;
    let filter = HistogramFilter::new(model, grid.clone())?;
    let mut belief = HistogramBelief::uniform(grid);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..30 {
        let z = world.scan(&mut rng).ranges;
        filter.correct(&mut belief, &tip, &z)?;
    }
    Ok(belief.marginal(0)?)
}

fn largest(p: &[f64]) -> f64 {
    p.iter().copied().fold(0.0, f64::max)
}

/// No bin above 0.6 and at least four above 2 %: the positions the unknown
/// widths allow are not told apart.
fn assert_spread(p: &[f64]) {
    let supported = p.iter().filter(|v| **v > 0.02).count();
    assert!(
        largest(p) < 0.6 && supported >= 4,
        "{p:.3?}: {supported} bins above 2 %"
    );
}

/// A pressed pair looks the same wherever its seam: with the paddle 2 cm
/// in front of the face, every cell of the pressed pose (`dx = dy = dθ =
/// 0`) whose seam the scans show must keep the same probability, scan
/// after scan (the flush prior takes away the Occam factor of the
/// occluder's pinned offset). With `occluder_faces_at_centre` they do, to
/// 0.05 nats after 40 scans; with the occluder's faces spread per ray over
/// its `dy`, `dθ` bins, the side that half the cell has protruding costs the
/// cells whose seam is in view several nats.
#[test]
fn a_pressed_pairs_cells_are_equally_likely_wherever_the_seam() -> Result<(), SimError> {
    let spread_of = |at_centre: bool| -> Result<f64, SimError> {
        let mut config = ScenarioConfig::default();
        config.filter.beam.flush_probability = 0.9;
        config.filter.beam.occluder_faces_at_centre = at_centre;
        config.validate()?;
        let nominal = config.filter.nominal_size(&config);
        let angle = 0.05f64;
        let target = BoxPose::target(Point2::new(0.02, 0.36), angle);
        let e1 = Vector2::new(angle.cos(), angle.sin());
        let e2 = Vector2::new(-e1.y, e1.x);
        let occluder = BoxPose::occluder(target.corner, angle);
        let scene = common::scene(target, nominal, occluder, nominal);
        let mut world = common::world(&scene)?;
        let line = true_line(&config, &scene);
        let grid = Arc::new(config.filter.grid.to_grid()?);
        let model = BoxTracking::new(&config, line)?;
        let filter = HistogramFilter::new(model, grid.clone())?;
        let mut belief = HistogramBelief::uniform(grid.clone());
        // Drive (without touching) to 2 cm in front of the seam, then scan.
        let goal = scene.target.corner - 0.02 * e2;
        common::drive_to(&mut world, goal)?;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..40 {
            let z = world.scan(&mut rng).ranges;
            filter.correct(&mut belief, &tip_of(&world), &z)?;
        }
        // The pressed cells whose seam lies within 4 cm of the tip.
        let tip_along = (world.paddle_tip() - line.origin).dot(&e1);
        let lp = belief.log_probabilities();
        let values: Vec<f64> = grid
            .axis_centres(0)?
            .into_iter()
            .filter(|s| (s - tip_along).abs() < 0.04)
            .map(|s| lp[grid.index_of(&[s, 0.0, 0.0, 0.0]).unwrap()])
            .collect();
        assert!(values.len() >= 12, "{} cells", values.len());
        let (lo, hi) = values
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
        println!("faces at centre {at_centre}: log p {values:.2?}");
        Ok(hi - lo)
    };
    let at_centre = spread_of(true)?;
    assert!(at_centre < 0.05, "spread {at_centre} nats");
    let spread = spread_of(false)?;
    assert!(spread > 1.0, "spread per ray: only {spread} nats");
    Ok(())
}
