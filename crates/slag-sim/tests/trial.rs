//! Box trials and experiments: determinism, resumption, thread-count
//! independence, configuration errors.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::sync::Mutex;

use slag_sim::experiment::{ExperimentPlan, Progress, run_experiment};
use slag_sim::trial::{TrialConfig, TrialSummary, WallTime, run_trial};
use slag_sim::{Contingency, SimError};

fn without_wall(mut s: TrialSummary) -> TrialSummary {
    s.wall = WallTime::default();
    s
}

#[test]
fn a_trial_is_a_pure_function_of_config_and_seed() {
    let config = TrialConfig::default();
    let a = run_trial(&config, Contingency::Easy, 1).unwrap();
    let b = run_trial(&config, Contingency::Easy, 1).unwrap();
    assert_eq!(a.trace, b.trace);
    assert_eq!(a.plans, b.plans);
    assert_eq!(without_wall(a.summary.clone()), without_wall(b.summary));
    // The trace is complete: one record per filter update, errors finite.
    assert_eq!(a.trace.len(), a.summary.filter_updates);
    assert!(
        a.trace
            .iter()
            .all(|u| u.map_error_m.is_finite() && u.scan.len() == 60)
    );
    assert!(a.summary.final_error_m.is_finite());
}

#[derive(Default)]
struct Count {
    cached: Mutex<usize>,
    ran: Mutex<usize>,
}
impl Progress for Count {
    fn trial_done(&self, _s: &TrialSummary, cached: bool) {
        let slot = if cached { &self.cached } else { &self.ran };
        *slot.lock().unwrap() += 1;
    }
}

#[test]
fn experiments_resume_and_do_not_depend_on_the_thread_count() {
    let base = std::env::temp_dir().join(format!("slag-exp-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let plan = |jobs: usize, dir: &str| ExperimentPlan {
        config: TrialConfig::default(),
        contingencies: vec![Contingency::Easy],
        trials: 2,
        jobs,
        out: base.join(dir),
    };
    let one = run_experiment(&plan(1, "one"), &Count::default()).unwrap();
    let two = run_experiment(&plan(2, "two"), &Count::default()).unwrap();
    let strip = |v: Vec<TrialSummary>| v.into_iter().map(without_wall).collect::<Vec<_>>();
    assert_eq!(strip(one.clone()), strip(two));
    // A re-run finds both trials finished and runs nothing.
    let count = Count::default();
    let again = run_experiment(&plan(2, "one"), &count).unwrap();
    assert_eq!(*count.cached.lock().unwrap(), 2);
    assert_eq!(*count.ran.lock().unwrap(), 0);
    assert_eq!(again, one);
    // A lost summary file (an interrupted trial) is re-run, nothing else.
    std::fs::remove_file(base.join("one/trials/easy-1.json")).unwrap();
    let count = Count::default();
    run_experiment(&plan(1, "one"), &count).unwrap();
    assert_eq!(
        (*count.cached.lock().unwrap(), *count.ran.lock().unwrap()),
        (1, 1)
    );
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn bad_trial_configuration_names_the_field() {
    let err = TrialConfig::from_toml_str("[planner]\naction_repeat = 0\n").unwrap_err();
    assert!(
        matches!(&err, SimError::InvalidConfig { field, .. } if field == "planner.action_repeat"),
        "{err}"
    );
    let err = TrialConfig::from_toml_str("[planner.controller]\ngoal_radius = -1.0\n").unwrap_err();
    assert!(
        matches!(&err, SimError::InvalidConfig { field, .. } if field == "planner.controller.goal_radius"),
        "{err}"
    );
    let err = TrialConfig::from_toml_str("[planner]\nactoin_repeat = 3\n").unwrap_err();
    assert!(err.to_string().contains("actoin_repeat"), "{err}");
    // A partial table keeps the box planner's defaults for what it omits.
    let c = TrialConfig::from_toml_str("[planner.controller.planner]\nsamples = 9\n").unwrap();
    assert_eq!(c.planner.controller.planner.samples, 9);
    assert_eq!(
        c.planner.controller.divergence,
        TrialConfig::default().planner.controller.divergence
    );
    assert_eq!(
        c.planner.controller.planner.region_scale,
        TrialConfig::default()
            .planner
            .controller
            .planner
            .region_scale
    );
    // The default round-trips.
    let text = TrialConfig::default().to_toml_string().unwrap();
    assert_eq!(
        TrialConfig::from_toml_str(&text).unwrap(),
        TrialConfig::default()
    );
}
