//! The paper's experiment: many seeded trials per contingency, run in
//! parallel, each written to its own file as it finishes, then summarised.
//!
//! Layout of an output directory:
//! * `trials/<contingency>-<seed>.json`: one [`TrialSummary`] per finished
//!   trial, written atomically (temporary file, then rename), so an
//!   interrupted run leaves every finished trial intact and a re-run skips
//!   them;
//! * `traces/<contingency>-<seed>.json`: the per-update localisation error
//!   and `Θ` of each trial (for the figure);
//! * `summary.json`, `trials.csv`, `summary.md`: written by [`summarise`],
//!   with the paper's claims checked against the trials ([`paper_claims`]);
//! * `config.json`: the configuration (see [`config_record`]), which a
//!   re-run must match.
//!
//! Results are independent of the number of worker threads: each trial is
//! a pure function of its configuration and seed, and the summary orders
//! trials by contingency and seed.

mod claims;
pub mod config_record;
mod summary;

pub use claims::{PaperClaim, paper_claims};
pub use summary::{ContingencySummary, ExperimentSummary, summarise, wilson_interval};

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use crate::contingency::Contingency;
use crate::error::SimError;
use crate::trial::{TrialConfig, TrialSummary, run_trial};

/// The localisation error and goal probability per filter update of one
/// trial: what the paper's Figure 3(c, d) plots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorTrace {
    /// The trial.
    pub contingency: Contingency,
    /// Its seed.
    pub seed: u64,
    /// MAP localisation error per filter update (m).
    pub map_error_m: Vec<f64>,
    /// `Θ` per filter update.
    pub goal_probability: Vec<f64>,
    /// The final error (tip to corner, m), the figure's red ×.
    pub final_error_m: f64,
}

/// What to run.
#[derive(Clone, Debug)]
pub struct ExperimentPlan {
    /// The trial configuration (shared by every trial).
    pub config: TrialConfig,
    /// The contingencies, in order.
    pub contingencies: Vec<Contingency>,
    /// Seeds `first_seed..first_seed + trials` for each contingency (at
    /// most [`MAX_TRIALS`]).
    pub trials: u64,
    /// The first seed (0 for the paper's experiment; others run seeds a
    /// choice was not tuned on).
    pub first_seed: u64,
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// The output directory.
    pub out: PathBuf,
}

/// The most trials per contingency one experiment runs: a million box
/// trials are months of CPU time, and the work list is built up front.
pub const MAX_TRIALS: u64 = 1_000_000;

/// Progress reports from [`run_experiment`].
pub trait Progress: Sync {
    /// A trial finished (or was found finished on disk: `cached`).
    fn trial_done(&self, _summary: &TrialSummary, _cached: bool) {}
    /// Something the user should know that does not stop the run (a
    /// finished trial's record that cannot be used, so the trial runs
    /// again).
    fn note(&self, _message: &str) {}
}

/// No progress reporting.
pub struct Quiet;
impl Progress for Quiet {}

fn trial_file(dir: &Path, kind: &str, c: Contingency, seed: u64) -> PathBuf {
    dir.join(kind).join(format!("{c}-{seed}.json"))
}

/// Writes `value` as JSON to `path` atomically (temporary file, then rename).
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), SimError> {
    let io = |e: std::io::Error| SimError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    let text = serde_json::to_string_pretty(value).map_err(|e| SimError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Option<T> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// The summary of `contingency` seed `seed` finished earlier at `path`:
/// `Ok(None)` if there is none, `Err(why)` if the file is there but cannot
/// be that trial's summary (unreadable, not a summary, or another trial's
/// or an inconsistent one: see [`TrialSummary::inconsistency`]).
fn finished(
    path: &Path,
    contingency: Contingency,
    seed: u64,
) -> Result<Option<TrialSummary>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot be read ({e})")),
    };
    let summary: TrialSummary =
        serde_json::from_str(&text).map_err(|e| format!("is not a trial summary ({e})"))?;
    match summary.inconsistency(contingency, seed) {
        Some(why) => Err(why),
        None => Ok(Some(summary)),
    }
}

/// Runs every trial of `plan` not already finished in `plan.out`, on
/// `plan.jobs` threads, and returns the summaries of all trials (finished
/// before or now), ordered by contingency then seed. The first trial error
/// stops the run (finished trials stay on disk) and is returned. A
/// `plan.out` whose `config.json` holds another configuration is an
/// [`SimError::InvalidConfig`] naming `out` (and the first differing key),
/// before anything runs or is written.
pub fn run_experiment(
    plan: &ExperimentPlan,
    progress: &dyn Progress,
) -> Result<Vec<TrialSummary>, SimError> {
    plan.config.validate()?;
    if plan.trials > MAX_TRIALS {
        return Err(SimError::invalid_config(
            "trials",
            format!("at most {MAX_TRIALS} per contingency, got {}", plan.trials),
        ));
    }
    // The last seed run, `first_seed + trials − 1`, must be a seed (u64::MAX
    // is one).
    let Some(last) = plan.first_seed.checked_add(plan.trials.saturating_sub(1)) else {
        return Err(SimError::invalid_config(
            "first_seed",
            format!(
                "{} trials from seed {} run past the last seed, {}",
                plan.trials,
                plan.first_seed,
                u64::MAX
            ),
        ));
    };
    let seeds = (plan.first_seed..=last).take(usize::try_from(plan.trials).unwrap_or(usize::MAX));
    if plan.jobs == 0 {
        return Err(SimError::invalid_config("jobs", "need at least one worker"));
    }
    let config_path = plan.out.join("config.json");
    let record = config_record::to_record(&plan.config).map_err(|e| SimError::Io {
        path: config_path.display().to_string(),
        reason: format!("cannot write the configuration: {e}"),
    })?;
    check_same_config(&config_path, &record)?;
    write_json_atomic(&config_path, &record)?;
    let work: Vec<(Contingency, u64)> = plan
        .contingencies
        .iter()
        .flat_map(|&c| seeds.clone().map(move |s| (c, s)))
        .collect();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<TrialSummary>> = Mutex::new(Vec::with_capacity(work.len()));
    let failure: Mutex<Option<SimError>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..plan.jobs.min(work.len().max(1)) {
            scope.spawn(|| {
                loop {
                    if failure.lock().map(|f| f.is_some()).unwrap_or(true) {
                        return;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&(c, seed)) = work.get(i) else {
                        return;
                    };
                    let path = trial_file(&plan.out, "trials", c, seed);
                    let outcome = match finished(&path, c, seed) {
                        Ok(Some(done)) => Ok((done, true)),
                        Ok(None) => run_one(plan, c, seed, &path),
                        Err(why) => {
                            progress.note(&format!(
                                "{}: {why}; running {c} seed {seed} again",
                                path.display()
                            ));
                            run_one(plan, c, seed, &path)
                        }
                    };
                    match outcome {
                        Ok((summary, cached)) => {
                            progress.trial_done(&summary, cached);
                            if let Ok(mut r) = results.lock() {
                                r.push(summary);
                            }
                        }
                        Err(e) => {
                            if let Ok(mut f) = failure.lock() {
                                f.get_or_insert(e);
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut all = results.into_inner().map_err(|_| SimError::Io {
        path: plan.out.display().to_string(),
        reason: "a worker thread panicked".into(),
    })?;
    all.sort_by_key(|s| (s.contingency, s.seed));
    Ok(all)
}

/// Errors (naming `out`) if `path` holds another configuration than
/// `config`: the finished trials beside it were run with that one, and
/// resuming would mix the two. Both are compared as read back from the
/// JSON `write_json_atomic` writes, so equal configurations compare equal
/// whatever the float parser.
fn check_same_config(path: &Path, record: &serde_json::Value) -> Result<(), SimError> {
    let old = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => {
            return Err(SimError::Io {
                path: path.display().to_string(),
                reason: e.to_string(),
            });
        }
    };
    let io = |e: serde_json::Error| SimError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let old: serde_json::Value = serde_json::from_str(&old).map_err(io)?;
    // (An earlier version's `null` for an unset setting is no setting.)
    let old = config_record::without_nulls(old);
    let new = serde_json::to_string_pretty(record).map_err(io)?;
    let new: serde_json::Value = serde_json::from_str(&new).map_err(io)?;
    match first_difference(&old, &new, String::new()) {
        None => Ok(()),
        Some(difference) => Err(SimError::invalid_config(
            "out",
            format!(
                "`{}` holds the trials of another configuration ({difference}); \
                 use another output directory, or remove that one to start again",
                path.parent().unwrap_or(path).display()
            ),
        )),
    }
}

/// Where `a` (the file's) and `b` (this run's) first differ: a dotted key
/// and how.
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: String) -> Option<String> {
    use serde_json::Value;
    let join = |key: &str| {
        if at.is_empty() {
            key.to_owned()
        } else {
            format!("{at}.{key}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => x
            .iter()
            .find_map(|(k, v)| match y.get(k) {
                Some(w) => first_difference(v, w, join(k)),
                None => Some(format!("it has `{}`, which this version does not", join(k))),
            })
            .or_else(|| {
                y.keys().find(|k| !x.contains_key(*k)).map(|k| {
                    format!(
                        "it lacks `{}`: written by an older version of slag",
                        join(k)
                    )
                })
            }),
        _ if a == b => None,
        _ if at.is_empty() => Some("its config.json is not a configuration".into()),
        _ => Some(format!("they differ at `{at}`")),
    }
}

fn run_one(
    plan: &ExperimentPlan,
    c: Contingency,
    seed: u64,
    path: &Path,
) -> Result<(TrialSummary, bool), SimError> {
    let result = run_trial(&plan.config, c, seed).map_err(|e| SimError::Trial {
        contingency: c.to_string(),
        seed,
        error: Box::new(e),
    })?;
    let trace = ErrorTrace {
        contingency: c,
        seed,
        map_error_m: result.trace.iter().map(|u| u.map_error_m).collect(),
        goal_probability: result.trace.iter().map(|u| u.goal_probability).collect(),
        final_error_m: result.summary.final_error_m,
    };
    // The trace first: a trial counts as finished once its summary exists.
    write_json_atomic(&trial_file(&plan.out, "traces", c, seed), &trace)?;
    write_json_atomic(path, &result.summary)?;
    Ok((result.summary, false))
}

/// Reads the error traces of finished trials from `dir` (for the figure),
/// ordered by contingency and seed.
pub fn read_traces(dir: &Path) -> Vec<ErrorTrace> {
    let mut out: Vec<ErrorTrace> = std::fs::read_dir(dir.join("traces"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| read_json(&e.path()))
        .collect();
    out.sort_by_key(|t| (t.contingency, t.seed));
    out
}
