//! The contingency generators: boxes inside their regions, no overlap, the
//! hard case's faces aligned and touching, determinism per seed.

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_sim::{
    Contingency, Interval, PhysicsWorld, ScenarioConfig, SimError, TrueScene, sample_scene,
};

const SEEDS: u64 = 200;

fn draw(
    config: &ScenarioConfig,
    contingency: Contingency,
    seed: u64,
) -> Result<TrueScene, SimError> {
    sample_scene(config, contingency, &mut ChaCha8Rng::seed_from_u64(seed))
}

fn assert_in(range: &Interval, value: f64, what: &str) {
    assert!(
        range.contains(value),
        "{what} = {value} outside [{}, {}]",
        range.min,
        range.max
    );
}

fn assert_common(config: &ScenarioConfig, scene: &TrueScene, target_offset: &Vector2<f64>) {
    let g = &config.geometry;
    for size in [scene.target_size, scene.occluder_size] {
        assert_in(&g.box_width_m, size.width_m, "width");
        assert_in(&g.box_depth_m, size.depth_m, "depth");
    }
    let p = &config.physics;
    for (b, size) in [
        (scene.physics.target, scene.target_size),
        (scene.physics.occluder, scene.occluder_size),
    ] {
        assert_in(&p.box_mass_kg, b.mass_kg, "mass");
        assert_in(&p.table_friction, b.table_friction, "table friction");
        let f = p.centre_of_friction_max_frac;
        assert!(b.centre_of_friction_m.x.abs() <= f * size.width_m);
        assert!(b.centre_of_friction_m.y.abs() <= f * size.depth_m);
    }
    assert_in(
        &p.contact_friction,
        scene.physics.contact_friction,
        "contact friction",
    );
    let placement = match scene.contingency {
        Contingency::Easy => &config.easy.target,
        Contingency::Hard => &config.hard.target,
    };
    assert_in(&placement.offset_x_m, target_offset.x, "target x offset");
    assert_in(&placement.offset_y_m, target_offset.y, "target y offset");
    assert_in(&placement.angle_rad, scene.target.angle_rad, "target angle");
    let overlap = scene
        .target_rectangle()
        .overlap_depth(&scene.occluder_rectangle());
    assert!(overlap <= 1e-9, "boxes overlap by {overlap}");
}

#[test]
fn easy_scenes_lie_in_their_regions_without_overlap() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let mut min_gap = f64::INFINITY;
    for seed in 0..SEEDS {
        let scene = draw(&config, Contingency::Easy, seed)?;
        let offset = scene.target.corner - config.geometry.nominal_target_corner_m;
        assert_common(&config, &scene, &offset);
        // The occluder's corner and angle relative to the target, recovered
        // from the two world poses.
        let relative = scene.target_from_occluder();
        let occ = &config.easy.occluder;
        let t = relative.translation.vector;
        assert_in(&occ.offset_x_m, t.x, "occluder x offset");
        assert_in(&occ.offset_y_m, t.y, "occluder y offset");
        assert_in(&occ.angle_rad, relative.rotation.angle(), "occluder angle");
        min_gap = min_gap.min(
            -scene
                .target_rectangle()
                .overlap_depth(&scene.occluder_rectangle()),
        );
    }
    assert!(min_gap >= -1e-9, "min gap {min_gap}");
    Ok(())
}

#[test]
fn hard_scenes_are_pressed_together_with_front_faces_aligned() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    for seed in 0..SEEDS {
        let scene = draw(&config, Contingency::Hard, seed)?;
        let offset = scene.target.corner - config.geometry.nominal_target_corner_m;
        assert_common(&config, &scene, &offset);
        // In the target's frame the occluder's front face lies on y = 0 (the
        // target's front face) and its right face on x = 0 (the target's left
        // face): the gap between the boxes is zero.
        let target_from_world = scene.target.world_from_box().inverse();
        let c = scene.occluder.corners(&scene.occluder_size);
        let [fl, fr, br] =
            [c.front_left, c.front_right, c.back_right].map(|p| target_from_world * p);
        for (p, what) in [
            (fl.y, "front-left y"),
            (fr.y, "front-right y"),
            (fr.x, "right face x"),
            (br.x, "back-right x"),
        ] {
            assert!(p.abs() < 1e-12, "seed {seed}: occluder {what} = {p}");
        }
        assert!(fl.x < 0.0, "the occluder is on the target's left");
        let overlap = scene
            .target_rectangle()
            .overlap_depth(&scene.occluder_rectangle());
        assert!(overlap.abs() < 1e-9, "seed {seed}: gap {}", -overlap);
    }
    Ok(())
}

#[test]
fn same_seed_same_scene_distinct_seeds_distinct_scenes() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    for contingency in Contingency::ALL {
        let scenes: Vec<TrueScene> = (0..20)
            .map(|s| draw(&config, contingency, s))
            .collect::<Result<_, _>>()?;
        for (seed, scene) in scenes.iter().enumerate() {
            assert_eq!(*scene, draw(&config, contingency, seed as u64)?);
        }
        for i in 0..scenes.len() {
            for j in 0..i {
                assert_ne!(
                    scenes[i].target.corner, scenes[j].target.corner,
                    "{contingency} seeds {i}, {j}"
                );
            }
        }
    }
    Ok(())
}

#[test]
fn touching_hard_scene_rests_in_rapier() -> Result<(), SimError> {
    // Zero gap must not make rapier push the boxes apart.
    let config = ScenarioConfig::default();
    for seed in 0..10 {
        let scene = draw(&config, Contingency::Hard, seed)?;
        let mut world = PhysicsWorld::new(&config, &scene)?;
        for _ in 0..20 {
            let report = world.step(Vector2::zeros())?;
            assert!(!report.touched_target && !report.touched_occluder);
        }
        let truth = world.truth();
        let drift = (truth.target.corner - scene.target.corner).norm()
            + (truth.occluder.corner - scene.occluder.corner).norm();
        assert!(drift < 1e-9, "seed {seed}: boxes drifted {drift} m");
    }
    Ok(())
}

#[test]
fn impossible_region_fails_after_bounded_attempts() {
    let mut config = ScenarioConfig::default();
    // The occluder's corner always inside the target.
    config.easy.occluder.offset_x_m = Interval::new(0.05, 0.1);
    config.easy.occluder.offset_y_m = Interval::new(0.02, 0.08);
    config.easy.max_attempts = 50;
    match draw(&config, Contingency::Easy, 1) {
        Err(SimError::PlacementFailed { attempts, .. }) => assert_eq!(attempts, 50),
        other => panic!("expected PlacementFailed, got {other:?}"),
    }
    // The hard contingency does not use the easy occluder region.
    assert!(draw(&config, Contingency::Hard, 1).is_ok());
}

#[test]
fn hand_made_scene_touching_the_paddle_is_refused() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let mut scene = draw(&config, Contingency::Easy, 0)?;
    scene.target.corner = Point2::new(-0.05, -0.02);
    scene.target.angle_rad = 0.0;
    assert!(matches!(
        PhysicsWorld::new(&config, &scene),
        Err(SimError::InvalidScene { .. })
    ));
    Ok(())
}
