//! Diagnostic: replays a trial's scans (from `slag trial --json`) through
//! the box tracking model's every-cell likelihood, with the offset (and
//! width) memory kept, and prints the cumulative log-likelihood of given
//! cells relative to the best cell, every `every` updates, up to the
//! first push.
//!
//! ```sh
//! cargo run --release -p slag-sim --example replay_cells -- TRIAL.json CONFIG.toml|- EVERY 's,dx,dy,dθ' ...
//! ```

use nalgebra::Point2;
use slag_core::belief::TrackingModel;
use slag_sim::robot::{BoxTracking, FrontLine};
use slag_sim::trial::TrialConfig;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: replay_cells TRIAL.json CONFIG.toml|- EVERY 's,dx,dy,dθ' ...";
    let (Some(trial_path), Some(config_path), Some(every)) =
        (args.get(1), args.get(2), args.get(3))
    else {
        return Err(usage.into());
    };
    let trial: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(trial_path)?)?;
    let config = match config_path.as_str() {
        "-" => TrialConfig::default(),
        path => TrialConfig::from_toml_str(&std::fs::read_to_string(path)?)?,
    };
    let every: usize = every.parse()?;
    if every == 0 {
        return Err("EVERY: need at least 1".into());
    }
    let cells: Vec<Vec<f64>> = args[4..]
        .iter()
        .map(|c| c.split(',').map(|v| v.parse::<f64>()).collect())
        .collect::<Result<_, _>>()?;
    let line = &trial["line"];
    let line = FrontLine {
        origin: Point2::new(
            line["origin"][0].as_f64().ok_or("origin")?,
            line["origin"][1].as_f64().ok_or("origin")?,
        ),
        angle_rad: line["angle_rad"].as_f64().ok_or("angle")?,
    };
    let model = BoxTracking::new(&config.scenario, line)?;
    let grid = model.grid().clone();
    let centres = grid.all_centres();
    let index: Vec<usize> = cells
        .iter()
        .map(|c| grid.index_of(c).ok_or("cell outside the grid"))
        .collect::<Result<_, _>>()?;
    let mut total = vec![0.0; grid.cell_count()];
    let mut out = vec![0.0; grid.cell_count()];
    for entry in trial["trace"].as_array().ok_or("trace")? {
        if entry["pushing_occluder"].as_bool() == Some(true) {
            break;
        }
        let (tip, z) = (numbers(entry, "tip")?, numbers(entry, "scan")?);
        model.log_likelihood_batch(&tip, &centres, &z, &mut out)?;
        total.iter_mut().zip(&out).for_each(|(t, o)| *t += o);
        let update = entry["update"].as_u64().ok_or("update")? as usize;
        if update.is_multiple_of(every) {
            let (best, top) =
                total
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |b, (i, &v)| if v > b.1 { (i, v) } else { b },
                    );
            let best_w = &centres[best * 4..][..4];
            let rel: Vec<String> = index
                .iter()
                .map(|&i| format!("{:8.2}", total[i] - top))
                .collect();
            println!(
                "{update:4} tip ({:.3}, {:.3}) best [{:.3} {:.3} {:.3} {:.3}] cells {}",
                tip[0],
                tip[1],
                best_w[0],
                best_w[1],
                best_w[2],
                best_w[3],
                rel.join(" ")
            );
        }
    }
    Ok(())
}

/// The numbers of `entry[key]`, an error naming `key` if it is not a list
/// of numbers.
fn numbers(entry: &serde_json::Value, key: &str) -> Result<Vec<f64>, String> {
    entry[key]
        .as_array()
        .ok_or_else(|| format!("`{key}` is not a list"))?
        .iter()
        .map(|v| {
            v.as_f64()
                .ok_or_else(|| format!("`{key}` holds {v}, not a number"))
        })
        .collect()
}
