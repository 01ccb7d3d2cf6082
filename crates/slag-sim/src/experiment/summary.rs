//! Aggregating an experiment: `summary.json`, `trials.csv`, `summary.md`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::write_json_atomic;
use crate::error::SimError;
use crate::trial::{TrialConfig, TrialSummary};

/// One contingency's trials and aggregates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContingencySummary {
    /// The trials, by seed.
    pub trials: Vec<TrialSummary>,
    /// Fraction of trials with a final error below 2 cm.
    pub success_rate: f64,
    /// Median number of filter updates.
    pub median_filter_updates: f64,
    /// Largest final error (m).
    pub max_final_error_m: f64,
    /// Median final error (m).
    pub median_final_error_m: f64,
    /// Trials that pushed the occluder at least once.
    pub trials_with_pushes: usize,
}

/// The whole experiment (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentSummary {
    /// The configuration every trial ran with (written as
    /// [`config_record`](super::config_record) says).
    #[serde(with = "super::config_record")]
    pub config: TrialConfig,
    /// Per contingency (`"easy"`, `"hard"`).
    pub contingencies: BTreeMap<String, ContingencySummary>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

impl ContingencySummary {
    /// Aggregates `trials`.
    pub fn new(trials: Vec<TrialSummary>) -> Self {
        let n = trials.len().max(1) as f64;
        Self {
            success_rate: trials.iter().filter(|t| t.success).count() as f64 / n,
            median_filter_updates: median(trials.iter().map(|t| t.filter_updates as f64).collect()),
            max_final_error_m: trials.iter().map(|t| t.final_error_m).fold(0.0, f64::max),
            median_final_error_m: median(trials.iter().map(|t| t.final_error_m).collect()),
            trials_with_pushes: trials.iter().filter(|t| t.pushes > 0).count(),
            trials,
        }
    }
}

/// Aggregates `trials` and writes `summary.json`, `trials.csv` and
/// `summary.md` into `dir`.
pub fn summarise(
    config: &TrialConfig,
    trials: &[TrialSummary],
    dir: &Path,
) -> Result<ExperimentSummary, SimError> {
    let mut by: BTreeMap<String, Vec<TrialSummary>> = BTreeMap::new();
    for t in trials {
        by.entry(t.contingency.to_string())
            .or_default()
            .push(t.clone());
    }
    let summary = ExperimentSummary {
        config: config.clone(),
        contingencies: by
            .into_iter()
            .map(|(k, v)| (k, ContingencySummary::new(v)))
            .collect(),
    };
    write_json_atomic(&dir.join("summary.json"), &summary)?;
    let io = |path: &Path, e: std::io::Error| SimError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let mut csv = String::from(
        "contingency,seed,success,final_error_m,filter_updates,replans,pushes,termination,wall_s,filtering_s,planning_s,physics_s,target_moved_m,target_turned_rad,relocalisations\n",
    );
    let mut md = String::from(
        "| contingency | seed | success | final error (cm) | filter updates | pushes | re-plans | time (s) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for t in trials {
        csv.push_str(&format!(
            "{},{},{},{:.5},{},{},{},{:?},{:.3},{:.3},{:.3},{:.3},{:.5},{:.5},{}\n",
            t.contingency,
            t.seed,
            t.success,
            t.final_error_m,
            t.filter_updates,
            t.replans,
            t.pushes,
            t.termination,
            t.wall.total_s,
            t.wall.filtering_s,
            t.wall.planning_s,
            t.wall.physics_s,
            t.target_moved_m,
            t.target_turned_rad,
            t.relocalisations
        ));
        md.push_str(&format!(
            "| {} | {} | {} | {:.2} | {} | {} | {} | {:.1} |\n",
            t.contingency,
            t.seed,
            if t.success { "yes" } else { "no" },
            100.0 * t.final_error_m,
            t.filter_updates,
            t.pushes,
            t.replans,
            t.wall.total_s
        ));
    }
    md.push('\n');
    for (name, c) in &summary.contingencies {
        md.push_str(&format!(
            "**{name}**: success {:.0} %, median filter updates {}, median final error {:.2} cm, max {:.2} cm, {} of {} trials pushed.\n\n",
            100.0 * c.success_rate, c.median_filter_updates, 100.0 * c.median_final_error_m,
            100.0 * c.max_final_error_m, c.trials_with_pushes, c.trials.len()
        ));
    }
    let p = dir.join("trials.csv");
    std::fs::write(&p, csv).map_err(|e| io(&p, e))?;
    let p = dir.join("summary.md");
    std::fs::write(&p, md).map_err(|e| io(&p, e))?;
    Ok(summary)
}
