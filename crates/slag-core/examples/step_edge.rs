//! The step-edge benchmark of slag-core: seeded trials of the re-planning
//! controller with each belief type, reporting the success rate
//! (`|q − e| < r` at the end) and the median number of filter updates.
//!
//! ```sh
//! cargo run --release -p slag-core --example step_edge            # 100 trials each
//! cargo run --release -p slag-core --example step_edge -- 20 -v    # 20 trials each, per-trial lines
//! ```

use std::time::Instant;

use slag_core::domains::step_edge::{BeliefKind, run_trial, trial_settings};

fn median(mut v: Vec<usize>) -> f64 {
    v.sort_unstable();
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2] as f64
    } else {
        (v[n / 2 - 1] + v[n / 2]) as f64 / 2.0
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let trials: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100);
    let verbose = args.iter().any(|a| a == "-v");
    let settings = trial_settings();
    println!(
        "step-edge: {trials} seeded trials per belief (seeds 0..{trials}), k = {}, T = {}, r = {}, ω = {}",
        settings.planner.samples,
        settings.planner.horizon,
        settings.goal_radius,
        settings.goal_probability
    );
    for kind in [BeliefKind::Histogram, BeliefKind::Particle { count: 500 }] {
        let start = Instant::now();
        let mut successes = 0;
        let mut updates = Vec::new();
        let mut plans = Vec::new();
        for seed in 0..trials {
            let outcome = run_trial(kind, seed, &settings)?;
            if verbose {
                println!(
                    "  seed {seed:3}: edge {:+.4} sensor {:+.4} error {:.4} updates {:3} plans {:2} {:?}",
                    outcome.edge,
                    outcome.sensor,
                    outcome.final_error,
                    outcome.updates,
                    outcome.plans,
                    outcome.termination
                );
            }
            successes += usize::from(outcome.success);
            updates.push(outcome.updates);
            plans.push(outcome.plans);
        }
        println!(
            "{kind:?}: success {successes}/{trials}, median filter updates {}, median plans {}, {:.2} s",
            median(updates),
            median(plans),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
