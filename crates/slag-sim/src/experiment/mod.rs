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
//!   re-run must match; `config.toml`: the same as a TOML configuration,
//!   to re-run one trial (`slag trial --config DIR/config.toml
//!   --contingency C --seed S`).
//!
//! Results are independent of the number of worker threads: each trial is
//! a pure function of its configuration and seed, and the summary orders
//! trials by contingency and seed.

mod claims;
pub mod config_record;
mod summary;

pub use claims::{PaperClaim, paper_claims};
pub use summary::{
    ContingencySummary, ExperimentSummary, PUSHING_DISABLED, summarise, wilson_interval,
};

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use crate::contingency::Contingency;
use crate::error::SimError;
use crate::trial::{
    TrialConfig, TrialSink, TrialSummary, is_recorded_probability, run_trial_observed,
};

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

impl ErrorTrace {
    /// Why this record cannot be the error trace of the trial `summary`
    /// describes (a file on disk, say): another trial's, another final
    /// error, not one entry per filter update, or an error that is not a
    /// distance or a `Θ` that is not a probability. `None` if it can.
    pub fn inconsistency(&self, summary: &TrialSummary) -> Option<String> {
        if (self.contingency, self.seed) != (summary.contingency, summary.seed) {
            return Some(format!(
                "it holds {} seed {}, not {} seed {}",
                self.contingency, self.seed, summary.contingency, summary.seed
            ));
        }
        if self.final_error_m.to_bits() != summary.final_error_m.to_bits() {
            return Some(format!(
                "its final error {} m is not the summary's {} m",
                self.final_error_m, summary.final_error_m
            ));
        }
        let updates = summary.filter_updates;
        if self.map_error_m.len() != updates || self.goal_probability.len() != updates {
            return Some(format!(
                "it has {} errors and {} goal probabilities for {updates} filter updates",
                self.map_error_m.len(),
                self.goal_probability.len()
            ));
        }
        if let Some(e) = self
            .map_error_m
            .iter()
            .find(|e| !(e.is_finite() && **e >= 0.0))
        {
            return Some(format!("its error {e} m is not a distance"));
        }
        if let Some(p) = self
            .goal_probability
            .iter()
            .find(|p| !is_recorded_probability(**p))
        {
            return Some(format!("its goal probability {p} is not a probability"));
        }
        None
    }
}

/// What to run.
#[derive(Clone, Debug)]
pub struct ExperimentPlan {
    /// The trial configuration (shared by every trial).
    pub config: TrialConfig,
    /// The contingencies, in order.
    pub contingencies: Vec<Contingency>,
    /// Seeds `first_seed..first_seed + trials` for each contingency (at
    /// least 1, at most [`MAX_TRIALS`]).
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
    /// Asked before each trial, and after each filter update and each SQP
    /// iteration of a running one: `true` stops the run (the running trials end where they are,
    /// no new one starts) and [`run_experiment`] returns
    /// [`SimError::Interrupted`], the finished trials kept on disk for a
    /// re-run to skip. Default: never.
    fn interrupted(&self) -> bool {
        false
    }
}

/// A running trial's sink that asks `Progress` whether to stop.
struct AskProgress<'a>(&'a dyn Progress);

impl TrialSink for AskProgress<'_> {
    fn interrupted(&mut self) -> bool {
        self.0.interrupted()
    }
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

/// The summary of `contingency` seed `seed` finished earlier in `out`:
/// `Ok(None)` if there is none, `Err((file, why))` if a file is there but
/// cannot be that trial's: its summary unreadable, not a summary, or
/// another trial's or an inconsistent one (see
/// [`TrialSummary::inconsistency`]); or its trace missing, unreadable or
/// not the summary's (see [`ErrorTrace::inconsistency`]). A trial whose
/// trace is lost is run again rather than left out of the figure.
fn finished(
    out: &Path,
    contingency: Contingency,
    seed: u64,
) -> Result<Option<TrialSummary>, (PathBuf, String)> {
    let path = trial_file(out, "trials", contingency, seed);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err((path, format!("cannot be read ({e})"))),
    };
    let summary: TrialSummary = match serde_json::from_str(&text) {
        Ok(summary) => summary,
        Err(e) => return Err((path, format!("is not a trial summary ({e})"))),
    };
    if let Some(why) = summary.inconsistency(contingency, seed) {
        return Err((path, why));
    }
    read_trace(out, &summary).map(|_| Some(summary))
}

/// The error trace of the trial `summary` describes, from `out/traces`:
/// `Err((file, why))` if it is missing, unreadable or not that trial's.
fn read_trace(out: &Path, summary: &TrialSummary) -> Result<ErrorTrace, (PathBuf, String)> {
    let path = trial_file(out, "traces", summary.contingency, summary.seed);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err((path, "is missing (the trial's error trace)".into()));
        }
        Err(e) => return Err((path, format!("cannot be read ({e})"))),
    };
    let trace: ErrorTrace = match serde_json::from_str(&text) {
        Ok(trace) => trace,
        Err(e) => return Err((path, format!("is not an error trace ({e})"))),
    };
    match trace.inconsistency(summary) {
        Some(why) => Err((path, why)),
        None => Ok(trace),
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
    if plan.trials == 0 {
        return Err(SimError::invalid_config(
            "trials",
            "need at least 1 per contingency, got 0",
        ));
    }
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
    // The same configuration as `--config` (and `Config.from_toml`) read
    // it, to re-run one of the trials: `slag trial --config DIR/config.toml
    // --contingency C --seed S`.
    let toml_path = plan.out.join("config.toml");
    let toml = plan.config.to_toml_string()?;
    std::fs::write(&toml_path, toml).map_err(|e| SimError::Io {
        path: toml_path.display().to_string(),
        reason: e.to_string(),
    })?;
    let work: Vec<(Contingency, u64)> = plan
        .contingencies
        .iter()
        .flat_map(|&c| seeds.clone().map(move |s| (c, s)))
        .collect();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<TrialSummary>> = Mutex::new(Vec::with_capacity(work.len()));
    let failure: Mutex<Option<SimError>> = Mutex::new(None);
    let interrupted = AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..plan.jobs.min(work.len().max(1)) {
            scope.spawn(|| {
                loop {
                    if failure.lock().map(|f| f.is_some()).unwrap_or(true) {
                        return;
                    }
                    if interrupted.load(Ordering::SeqCst) || progress.interrupted() {
                        interrupted.store(true, Ordering::SeqCst);
                        return;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&(c, seed)) = work.get(i) else {
                        return;
                    };
                    let path = trial_file(&plan.out, "trials", c, seed);
                    let outcome = match finished(&plan.out, c, seed) {
                        Ok(Some(done)) => Ok((done, true)),
                        Ok(None) => run_one(plan, c, seed, &path, progress),
                        Err((file, why)) => {
                            progress.note(&format!(
                                "{}: {why}; running {c} seed {seed} again",
                                file.display()
                            ));
                            run_one(plan, c, seed, &path, progress)
                        }
                    };
                    match outcome {
                        Ok((summary, cached)) => {
                            progress.trial_done(&summary, cached);
                            if let Ok(mut r) = results.lock() {
                                r.push(summary);
                            }
                        }
                        Err(SimError::Interrupted { .. }) => {
                            interrupted.store(true, Ordering::SeqCst);
                            return;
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
    if interrupted.into_inner() {
        return Err(SimError::Interrupted {
            what: format!(
                "after {} of {} trials: the finished ones are in `{}`, and a re-run with the \
                 same configuration skips them",
                all.len(),
                work.len(),
                plan.out.display()
            ),
        });
    }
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
    progress: &dyn Progress,
) -> Result<(TrialSummary, bool), SimError> {
    let result = run_trial_observed(&plan.config, c, seed, &mut AskProgress(progress)).map_err(
        |e| match e {
            SimError::Interrupted { .. } => e,
            e => SimError::Trial {
                contingency: c.to_string(),
                seed,
                error: Box::new(e),
            },
        },
    )?;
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

/// Reads the error traces of the trials `trials` (summaries
/// [`run_experiment`] returned) from `dir` (for the figure), in their
/// order. A trace that is missing, unreadable or not its summary's is an
/// [`SimError::Io`] naming the file: the figure draws every trial of the
/// summary or none.
pub fn read_traces(dir: &Path, trials: &[TrialSummary]) -> Result<Vec<ErrorTrace>, SimError> {
    trials
        .iter()
        .map(|summary| {
            read_trace(dir, summary).map_err(|(path, reason)| SimError::Io {
                path: path.display().to_string(),
                reason,
            })
        })
        .collect()
}
