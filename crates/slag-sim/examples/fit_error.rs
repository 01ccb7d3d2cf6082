//! Diagnostic: how far the target's front line, fitted at the start of a
//! trial (RANSAC on `filter.ransac.initial_scans` averaged scans from the
//! start pose: `slag_sim::trial::initial_fit`, as `run_trial` does), lies from the true target face, for
//! seeds `0..N` of a contingency. The filter holds the target on that line
//! for the whole trial, so its error is charged on every later ray (see
//! docs/measurements.md, 2026-12-23, "the fitted line's error").
//!
//! ```sh
//! cargo run --release -p slag-sim --example fit_error -- N [easy|hard] [CONFIG.toml]
//! ```
//!
//! Prints one line per seed: the seed, the fit's angle error (rad), and
//! the true face's distance from the fitted line at the target's corner
//! and at its right end (m, along the line's normal).

use slag_sim::trial::{BoxWorld, TrialConfig, initial_fit, trial_stream};
use slag_sim::{Contingency, PhysicsWorld, sample_scene};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: fit_error N [easy|hard] [CONFIG.toml]";
    let n: u64 = args.get(1).ok_or(usage)?.parse()?;
    let contingency = match args.get(2).map(String::as_str) {
        None | Some("hard") => Contingency::Hard,
        Some("easy") => Contingency::Easy,
        Some(other) => return Err(format!("contingency `{other}`: easy or hard").into()),
    };
    let config = match args.get(3) {
        Some(path) => TrialConfig::from_toml_str(&std::fs::read_to_string(path)?)?,
        None => TrialConfig::default(),
    };
    let scenario = &config.scenario;
    for seed in 0..n {
        let scene = sample_scene(scenario, contingency, &mut trial_stream(seed, 0))?;
        let physics = PhysicsWorld::new(scenario, &scene)?;
        let mut world = BoxWorld::new(physics, trial_stream(seed, 1), config.planner.action_repeat);
        let line = initial_fit(&mut world, scenario)?.line;
        let normal = line.normal();
        let corner = scene.target.corner;
        let a = scene.target.angle_rad;
        let right = corner + nalgebra::Vector2::new(a.cos(), a.sin()) * scene.target_size.width_m;
        println!(
            "{seed} {:.6} {:.6} {:.6}",
            line.angle_rad - a,
            (corner - line.origin).dot(&normal),
            (right - line.origin).dot(&normal)
        );
    }
    Ok(())
}
