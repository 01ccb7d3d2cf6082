//! One box trial: `cargo run --release -p slag-sim --example trial -- [easy|hard] [seed]`.
use slag_sim::Contingency;
use slag_sim::trial::{TrialConfig, run_trial};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let contingency: Contingency = args
        .get(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(Contingency::Easy);
    let seed: u64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(0);
    let mut config = TrialConfig::default();
    if args.iter().any(|a| a == "--no-push") {
        config.planner.model.pushing = false;
    }
    let result = run_trial(&config, contingency, seed)?;
    for p in &result.plans {
        let h = &p.samples[0];
        println!(
            "plan {:2} after update {:3}: hyp s={:+.3} dx={:+.3} dy={:+.3} dθ={:+.3}  J={:.3} {:?} iters={} end={:?} after {} steps",
            p.index,
            p.after_update,
            h[2],
            h[3],
            h[4],
            h[5],
            p.cost,
            p.status,
            p.iterations,
            p.end,
            p.steps_executed
        );
    }
    let s = &result.summary;
    println!(
        "{contingency} seed {seed}: final error {:.2} cm, success {}, updates {}, replans {}, pushes {}, {:?}, Θ {:.2}, time {:.1}s (filter {:.1}, plan {:.1}, physics {:.1})",
        100.0 * s.final_error_m,
        s.success,
        s.filter_updates,
        s.replans,
        s.pushes,
        s.termination,
        s.goal_probability,
        s.wall.total_s,
        s.wall.filtering_s,
        s.wall.planning_s,
        s.wall.physics_s
    );
    let errs: Vec<String> = result
        .trace
        .iter()
        .step_by(5)
        .map(|u| format!("{:.3}", u.map_error_m))
        .collect();
    println!("MAP error every 5 updates: {}", errs.join(" "));
    Ok(())
}
