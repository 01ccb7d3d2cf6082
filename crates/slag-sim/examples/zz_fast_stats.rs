//! scratch (to be deleted)
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::TrackingModel;
use slag_sim::robot::{BoxTracking, fit_front_line};
use slag_sim::{Contingency, PhysicsWorld, ScenarioConfig, sample_scene};
fn main() {
    let config = ScenarioConfig::default();
    let only_fast = std::env::var("ONLY_FAST").is_ok();
    for (c, seed) in [
        (Contingency::Easy, 3),
        (Contingency::Hard, 3),
        (Contingency::Easy, 5),
        (Contingency::Hard, 7),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let scene = sample_scene(&config, c, &mut rng).unwrap();
        let world = PhysicsWorld::new(&config, &scene).unwrap();
        let scan = world.scan(&mut rng);
        let line = fit_front_line(&scan, &world.laser_origin(), &config).unwrap();
        let model = BoxTracking::new(&config, line).unwrap();
        let centres = model.grid().all_centres();
        let mut out = vec![0.0; model.grid().cell_count()];
        let mut generic = vec![0.0; model.grid().cell_count()];
        let tip = world.paddle_tip();
        let k = [tip.x, tip.y];
        let mut times = vec![];
        for _ in 0..if only_fast {
            std::env::var("REPS")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(300)
        } else {
            60
        } {
            let t = std::time::Instant::now();
            model
                .log_likelihood_batch(&k, &centres, &scan.ranges, &mut out)
                .unwrap();
            times.push(t.elapsed());
        }
        times.sort();
        if only_fast {
            println!(
                "{c:?} {seed}: min {:?} median {:?}",
                times[0],
                times[times.len() / 2]
            );
            continue;
        }
        let t = std::time::Instant::now();
        model
            .log_likelihood_batch_generic(&k, &centres, &scan.ranges, &mut generic)
            .unwrap();
        let g = t.elapsed();
        let (mut worst, mut wi) = (0.0f64, 0);
        for i in 0..out.len() {
            let d = (out[i] - generic[i]).abs();
            if d > worst {
                worst = d;
                wi = i;
            }
        }
        println!(
            "{c:?} {seed}: fast min {:?} median {:?}; generic {g:?}; max diff {worst:e} at {wi}",
            times[0], times[30]
        );
    }
}
