//! Times the box filter's every-cell measurement update (the grid's fast
//! path, `log_likelihood_batch`) on the paper's 20 000-cell grid, for the
//! same easy and hard scenes as `benches/filter_update.rs`, and prints a
//! checksum of the log-likelihoods and a hash of their bits, so that two
//! builds can be checked to compute the same numbers.
//!
//! Criterion (`cargo bench -p slag-sim --bench filter_update`) is the
//! benchmark; this is for comparing two builds on a shared, noisy machine:
//! `scripts/speed_ratio.sh` runs the two builds' copies of this program
//! alternately and prints the paired ratios of their medians.
//!
//! ```sh
//! cargo run --release -p slag-sim --example filter_timing -- [calls] [paper|default] [shared-width|FILE.toml]
//! ```
//!
//! `shared-width` sets `filter.beam.shared_occluder_width`; a `.toml` file
//! is a configuration patch in `slag config`'s format (`[scenario.filter.beam]`
//! and so on) applied before the grid is set, to time other settings of the
//! model (for example `occluder_offset = "per_ray"`).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::{HistogramFilter, TrackingModel};
use slag_sim::config::FilterGridConfig;
use slag_sim::robot::{BoxTracking, fit_front_line};
use slag_sim::trial::TrialConfig;
use slag_sim::{Contingency, PhysicsWorld, ScenarioConfig, sample_scene};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let calls: usize = match args.get(1) {
        Some(a) => a.parse().map_err(|e| format!("calls `{a}`: {e}"))?,
        None => 300,
    };
    if calls == 0 {
        return Err("calls: need at least 1".into());
    }
    let (mut config, shared_width) = match args.get(3).map(String::as_str) {
        None => (ScenarioConfig::default(), false),
        Some("shared-width") => (ScenarioConfig::default(), true),
        Some(file) if file.ends_with(".toml") => {
            let text = std::fs::read_to_string(file).map_err(|e| format!("{file}: {e}"))?;
            let patched = TrialConfig::from_toml_str(&text).map_err(|e| format!("{file}: {e}"))?;
            (patched.scenario, false)
        }
        Some(other) => {
            return Err(format!("option `{other}`: shared-width, a .toml file or nothing").into());
        }
    };
    match args.get(2).map(String::as_str) {
        None | Some("paper") => config.filter.grid = FilterGridConfig::paper(),
        Some("default") => {}
        Some(other) => return Err(format!("grid `{other}`: paper or default").into()),
    }
    if shared_width {
        config.filter.beam.shared_occluder_width = true;
    }
    let mut total = 0.0;
    for (name, contingency) in [("easy", Contingency::Easy), ("hard", Contingency::Hard)] {
        // The benchmark's set-up: seed 3, the first scan fits the line,
        // the second is the one evaluated.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let scene = sample_scene(&config, contingency, &mut rng)?;
        let world = PhysicsWorld::new(&config, &scene)?;
        let scan = world.scan(&mut rng);
        let line = fit_front_line(&scan, &world.laser_origin(), &config)?;
        let model = BoxTracking::new(&config, line)?;
        let grid = model.grid().clone();
        let filter = HistogramFilter::new(model, grid)?;
        let tip = world.paddle_tip();
        let tip = [tip.x, tip.y];
        let z = world.scan(&mut rng).ranges;
        let mut out = vec![0.0; filter.grid().cell_count()];
        let mut times = Vec::with_capacity(calls);
        for _ in 0..calls {
            // Each call is a scan as the first after a push.
            filter.model().forget_offsets();
            let start = std::time::Instant::now();
            filter
                .model()
                .log_likelihood_batch(&tip, filter.centres(), &z, &mut out)?;
            times.push(start.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        total += median;
        let checksum: f64 = out.iter().filter(|v| v.is_finite()).sum();
        // FNV-1a over every value's bits: equal only if every cell is.
        let bits = out.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, v| {
            (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3)
        });
        println!(
            "{name}: median {:.3} ms over {calls} calls (checksum {checksum:.12e}, bits {bits:016x})",
            median * 1e3
        );
    }
    println!("sum {:.3} ms", total * 1e3);
    Ok(())
}
