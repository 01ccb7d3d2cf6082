//! Aggregating an experiment: `summary.json`, `trials.csv`, `summary.md`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::claims::{PaperClaim, paper_claims};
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
    /// The 95 % Wilson score interval of the success probability `[lower,
    /// upper]`: what `success_rate` over this many trials says about the
    /// rate a larger run would give (10 of 12 is `[0.55, 0.95]`, so it
    /// does not tell 10 / 12 from 12 / 12). `[0, 1]` without trials; absent
    /// from an earlier version's `summary.json` (read as `[0, 1]`).
    #[serde(default = "unknown_rate")]
    pub success_interval_95: [f64; 2],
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
    /// The paper's claims, checked against these trials
    /// ([`paper_claims`]); empty in an earlier version's `summary.json`.
    #[serde(default)]
    pub paper_claims: Vec<PaperClaim>,
}

fn unknown_rate() -> [f64; 2] {
    [0.0, 1.0]
}

/// The standard normal quantile of 0.975 (two-sided 95 %).
const Z_95: f64 = 1.959_963_984_540_054;

/// The 95 % Wilson score interval `[lower, upper]` of a binomial
/// proportion, `successes` of `trials` (more successes than trials count
/// as all): `(p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n)` with
/// `z = 1.96`. Unlike the normal approximation it stays within `[0, 1]` and
/// is not empty at `p̂ = 0` or `1`. `[0, 1]` for no trials.
pub fn wilson_interval(successes: usize, trials: usize) -> [f64; 2] {
    if trials == 0 {
        return unknown_rate();
    }
    let z = Z_95;
    let n = trials as f64;
    let p = successes.min(trials) as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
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
        let successes = trials.iter().filter(|t| t.success).count();
        Self {
            success_rate: successes as f64 / n,
            success_interval_95: wilson_interval(successes, trials.len()),
            median_filter_updates: median(trials.iter().map(|t| t.filter_updates as f64).collect()),
            max_final_error_m: trials.iter().map(|t| t.final_error_m).fold(0.0, f64::max),
            median_final_error_m: median(trials.iter().map(|t| t.final_error_m).collect()),
            trials_with_pushes: trials.iter().filter(|t| t.pushes > 0).count(),
            trials,
        }
    }

    /// One line of aggregates for contingency `name`: what `slag
    /// experiment` prints and `summary.md` ends with.
    pub fn line(&self, name: &str) -> String {
        format!(
            "{name}: success {:.0} % (95 % interval {:.0}–{:.0} %), median filter updates {}, median final error {:.2} cm, max {:.2} cm, {} of {} trials pushed",
            100.0 * self.success_rate,
            100.0 * self.success_interval_95[0],
            100.0 * self.success_interval_95[1],
            self.median_filter_updates,
            100.0 * self.median_final_error_m,
            100.0 * self.max_final_error_m,
            self.trials_with_pushes,
            self.trials.len()
        )
    }
}

/// What an experiment's summary says when its planner could not push.
pub const PUSHING_DISABLED: &str = "Pushing disabled (`planner.model.pushing = false`, the ablation): \"pushes\" count the paddle's contacts with the occluder, which the planner did not plan.";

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
    let contingencies: BTreeMap<String, ContingencySummary> = by
        .into_iter()
        .map(|(k, v)| (k, ContingencySummary::new(v)))
        .collect();
    let summary = ExperimentSummary {
        config: config.clone(),
        paper_claims: paper_claims(&contingencies, config.planner.model.pushing),
        contingencies,
    };
    write_json_atomic(&dir.join("summary.json"), &summary)?;
    let io = |path: &Path, e: std::io::Error| SimError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let mut csv = String::from(
        "contingency,seed,success,final_error_m,filter_updates,replans,pushes,termination,wall_s,filtering_s,planning_s,physics_s,target_moved_m,target_turned_rad,relocalisations\n",
    );
    let mut md = String::new();
    if !config.planner.model.pushing {
        md.push_str(PUSHING_DISABLED);
        md.push_str("\n\n");
    }
    md.push_str(
        "| contingency | seed | success | final error (cm) | filter updates | pushes | re-plans | time (s) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for t in trials {
        csv.push_str(&format!(
            "{},{},{},{:.5},{},{},{},{},{:.3},{:.3},{:.3},{:.3},{:.5},{:.5},{}\n",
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
        md.push_str(&format!("{}.\n\n", c.line(name)));
    }
    md.push_str("The paper's claims (docs/spec/SCENARIO.md), against these trials:\n\n");
    for claim in &summary.paper_claims {
        md.push_str(&format!("* {}\n", claim.line()));
    }
    let p = dir.join("trials.csv");
    std::fs::write(&p, csv).map_err(|e| io(&p, e))?;
    let p = dir.join("summary.md");
    std::fs::write(&p, md).map_err(|e| io(&p, e))?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 5e-4 && (a[1] - b[1]).abs() < 5e-4
    }

    /// Against published values: Wilson (1927) / Newcombe (1998, Stat.
    /// Med. 17:857, Table I, method 3): 81 of 263 is [0.2553, 0.3662], 15
    /// of 148 is [0.0624, 0.1605], 0 of 20 is [0, 0.1611], 1 of 29 is
    /// [0.0061, 0.1718]; and at the ends the interval stays inside [0, 1].
    #[test]
    fn wilson_interval_matches_newcombes_table() {
        assert!(close(wilson_interval(81, 263), [0.2553, 0.3662]));
        assert!(close(wilson_interval(15, 148), [0.0624, 0.1605]));
        assert!(close(wilson_interval(0, 20), [0.0, 0.1611]));
        assert!(close(wilson_interval(1, 29), [0.0061, 0.1718]));
        let [lo, hi] = wilson_interval(12, 12);
        assert!(lo > 0.7 && lo < 0.8 && hi == 1.0, "{lo} {hi}");
        assert_eq!(wilson_interval(0, 0), [0.0, 1.0]);
    }
}
