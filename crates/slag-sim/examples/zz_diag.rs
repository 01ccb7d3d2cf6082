#![allow(missing_docs, clippy::unwrap_used)]
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::TrackingModel;
use slag_sim::robot::{BoxTracking, FrontLine};
use slag_sim::{Contingency, PhysicsWorld, ScenarioConfig, sample_scene};
fn main() {
    for seed in [1u64, 10] {
        for profile in [false, true] {
            let mut config = ScenarioConfig::default();
            config.filter.beam.profile_box_widths = profile;
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let scene = sample_scene(&config, Contingency::Hard, &mut rng).unwrap();
            let world = PhysicsWorld::new(&config, &scene).unwrap();
            let angle = scene.target.angle_rad;
            let along = Vector2::new(angle.cos(), angle.sin());
            let nominal = config.geometry.nominal_target_corner_m;
            let origin = scene.target.corner + (nominal - scene.target.corner).dot(&along) * along;
            let line = FrontLine {
                origin,
                angle_rad: angle,
            };
            let model = BoxTracking::new(&config, line).unwrap();
            let truth = model.geometry().coordinates_of(
                &scene.target.corner,
                &scene.occluder.corner,
                scene.occluder.angle_rad,
            );
            let tip = world.paddle_tip();
            let z = world.noiseless_scan().ranges;
            let mut row = vec![];
            for k in -10..=10 {
                let w = [truth[0] + 0.01 * k as f64, truth[1], truth[2], truth[3]];
                row.push(format!(
                    "{:+.1}",
                    model.log_likelihood(&[tip.x, tip.y], &w, &z).unwrap()
                ));
            }
            println!(
                "seed {seed} profile {profile}: sizes t {:?} o {:?} truth {:.3?}: {}",
                scene.target_size,
                scene.occluder_size,
                truth,
                row.join(" ")
            );
        }
    }
}
