//! Same configuration and seed: bit-identical scenes, scans and poses.

use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_sim::{
    Contingency, PhysicsWorld, Scan, ScenarioConfig, SimError, TrueState, sample_scene,
};

/// A trial's record: every scan and every true state, under a fixed
/// command sequence that pushes the boxes.
fn run(seed: u64, contingency: Contingency) -> Result<(Vec<Scan>, Vec<TrueState>), SimError> {
    let config = ScenarioConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scene = sample_scene(&config, contingency, &mut rng)?;
    let mut world = PhysicsWorld::new(&config, &scene)?;
    let mut scans = Vec::new();
    let mut states = Vec::new();
    // Head for a point 2 cm in front of the occluder's front face, then push.
    let front = scene.occluder.corners(&scene.occluder_size);
    let approach =
        nalgebra::center(&front.front_left, &front.front_right) + Vector2::new(0.0, -0.02);
    let mut pushes = 0;
    for k in 0..230 {
        let u = if k < 150 {
            (approach - world.paddle_tip()) * 5.0
        } else {
            Vector2::new(0.0, 0.04)
        };
        let report = world.step(u)?;
        pushes += usize::from(report.touched_target || report.touched_occluder);
        scans.push(world.scan(&mut rng));
        states.push(world.truth());
    }
    assert!(
        pushes > 5,
        "{contingency}: the paddle pushed in only {pushes} steps"
    );
    Ok((scans, states))
}

#[test]
fn same_seed_gives_bit_identical_trials() -> Result<(), SimError> {
    for contingency in Contingency::ALL {
        let (scans_a, states_a) = run(11, contingency)?;
        let (scans_b, states_b) = run(11, contingency)?;
        assert_eq!(scans_a, scans_b);
        assert_eq!(states_a, states_b);
        let (scans_c, _) = run(12, contingency)?;
        assert_ne!(scans_a, scans_c);
    }
    Ok(())
}
