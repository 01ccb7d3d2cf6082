//! Box trials and experiments: determinism, resumption, thread-count
//! independence, configuration errors, re-localisation and the motion
//! guard's depth limit.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::sync::Mutex;

use slag_sim::experiment::{ExperimentPlan, Progress, read_traces, run_experiment};
use slag_sim::report::{LiveLog, read_messages_lenient, write_trial_log};
use slag_sim::robot::FrontLine;
use slag_sim::trial::{
    PlanRecord, TrialConfig, TrialSink, TrialSummary, UpdateRecord, WallTime, run_trial,
    run_trial_observed,
};
use slag_sim::{Contingency, SimError, TrueScene};

fn without_wall(mut s: TrialSummary) -> TrialSummary {
    s.wall = WallTime::default();
    s
}

#[test]
fn a_trial_is_a_pure_function_of_config_and_seed() {
    let config = TrialConfig::default();
    let a = run_trial(&config, Contingency::Easy, 1).unwrap();
    let b = run_trial(&config, Contingency::Easy, 1).unwrap();
    // Read back from JSON (as a resumed experiment reads its finished
    // trials), the result is bit for bit the one written: tens of
    // thousands of floats, which serde_json's default parser does not all
    // round correctly.
    let text = serde_json::to_string(&a).unwrap();
    let back: slag_sim::trial::TrialResult = serde_json::from_str(&text).unwrap();
    assert!(back == a, "a trial result changed through JSON");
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
    // How far the target moved: the scene's pose against the truth after
    // the last update, as the trace recorded it.
    let last = a.trace.last().unwrap().true_target.unwrap();
    let moved = (last.corner - a.scene.target.corner).norm();
    let turned = last.angle_rad - a.scene.target.angle_rad;
    assert!((a.summary.target_moved_m - moved).abs() < 1e-12);
    assert!((a.summary.target_turned_rad - turned).abs() < 1e-12);
}

/// Keeps what a trial streams, and passes it on to a live log.
struct Streamed<'a> {
    starts: Vec<(TrueScene, FrontLine)>,
    updates: Vec<UpdateRecord>,
    plans: Vec<PlanRecord>,
    /// Updates streamed before each plan.
    plan_after: Vec<usize>,
    /// Updates streamed before each re-localisation, and its line.
    relocalised: Vec<(usize, FrontLine)>,
    log: LiveLog<'a>,
}

impl<'a> Streamed<'a> {
    fn to(log: LiveLog<'a>) -> Self {
        Self {
            starts: Vec::new(),
            updates: Vec::new(),
            plans: Vec::new(),
            plan_after: Vec::new(),
            relocalised: Vec::new(),
            log,
        }
    }
}

impl TrialSink for Streamed<'_> {
    fn on_start(&mut self, scene: &TrueScene, line: &FrontLine) {
        assert!(self.updates.is_empty() && self.plans.is_empty());
        self.starts.push((*scene, *line));
        self.log.on_start(scene, line);
    }
    fn on_update(&mut self, record: &UpdateRecord) {
        self.updates.push(record.clone());
        self.log.on_update(record);
    }
    fn on_plan(&mut self, record: &PlanRecord) {
        self.plans.push(record.clone());
        self.plan_after.push(self.updates.len());
        self.log.on_plan(record);
    }
    fn on_relocalise(&mut self, line: &FrontLine) {
        self.relocalised.push((self.updates.len(), *line));
        self.log.on_relocalise(line);
    }
}

/// Finishes `sink`'s live log at `path` and checks it reads back whole and
/// holds the messages the post-hoc log of `result` does; returns how many.
fn live_log_is_the_logged_result(
    sink: Streamed<'_>,
    path: &std::path::Path,
    config: &TrialConfig,
    result: &slag_sim::trial::TrialResult,
) -> usize {
    sink.log.finish(&result.summary).unwrap();
    let live = read_messages_lenient(&std::fs::read(path).unwrap());
    let mut after = std::io::Cursor::new(Vec::new());
    write_trial_log(&mut after, "after", config, result).unwrap();
    let after = read_messages_lenient(after.get_ref());
    assert_eq!(live.error, None);
    assert!(
        live.messages == after.messages,
        "live and post-hoc logs differ"
    );
    live.messages.len()
}

#[test]
fn a_streamed_trial_is_its_result_and_its_live_log_the_logged_result() {
    let config = TrialConfig::default();
    let dir = std::env::temp_dir().join(format!("slag-stream-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("live.mcap");
    let mut sink = Streamed::to(LiveLog::create(&path, &config).unwrap());
    let result = run_trial_observed(&config, Contingency::Hard, 0, &mut sink).unwrap();
    // The sink does not change the trial.
    let plain = run_trial(&config, Contingency::Hard, 0).unwrap();
    assert_eq!(result.trace, plain.trace);
    assert_eq!(result.plans, plain.plans);
    assert_eq!(result.scene, plain.scene);
    assert_eq!(result.line, plain.line);
    assert_eq!(
        without_wall(result.summary.clone()),
        without_wall(plain.summary)
    );

    // Streamed complete, in order: the start, then records equal to the
    // result's, each plan when its execution ended (where the next began).
    assert_eq!(sink.starts, vec![(result.scene, result.line)]);
    assert_eq!(sink.updates, result.trace);
    assert_eq!(sink.plans, result.plans);
    assert!(result.plans.len() > 1, "want a re-plan");
    let ends: Vec<usize> = result.plans[1..]
        .iter()
        .map(|p| p.after_update)
        .chain([result.trace.len()])
        .collect();
    assert_eq!(sink.plan_after, ends);

    // The live log holds the messages the post-hoc log of the result does.
    let messages = live_log_is_the_logged_result(sink, &path, &config, &result);
    assert_eq!(messages, 6 * result.trace.len() + result.plans.len());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Hard seed 324 pushes the target 5.9 cm (without re-localisation the
/// trial ends 10.3 cm off; until 2026-12-23, before execution at the speed
/// limit, the test's trial was seed 92, 7.4 cm off without it). Re-localising (the default), the trial
/// stops, refits the face and still reaches the true corner; the records
/// stay numbered as one trial, each placed on the line it was made on, and
/// the live log equals the post-hoc log of the result.
#[test]
fn a_trial_that_pushed_its_target_relocalises_and_still_reaches_the_corner() {
    let config = TrialConfig::default();
    let dir = std::env::temp_dir().join(format!("slag-reloc-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("live.mcap");
    let mut sink = Streamed::to(LiveLog::create(&path, &config).unwrap());
    let result = run_trial_observed(&config, Contingency::Hard, 324, &mut sink).unwrap();
    let s = &result.summary;
    assert!(s.target_moved_m > 0.02, "the target was not pushed: {s:?}");
    assert!(!result.relocalisations.is_empty(), "no re-localisation");
    assert!(s.success, "final error {} m", s.final_error_m);

    // One trial's numbering across the controller runs.
    assert_eq!(result.trace.len(), s.filter_updates);
    assert!(
        result
            .trace
            .iter()
            .enumerate()
            .all(|(i, u)| u.update == i + 1)
    );
    assert!(result.plans.iter().enumerate().all(|(i, p)| p.index == i));
    // The plan running at each re-localisation was stopped there.
    for r in &result.relocalisations {
        let stopped = result
            .plans
            .iter()
            .rfind(|p| p.after_update < r.after_update)
            .unwrap();
        assert_eq!(stopped.end, Some(slag_core::planner::PlanEnd::Stopped));
        // Each executed step took `⌈repeat ‖u‖∞ / v_max⌉` control steps (at
        // least one; see `planner.execute_at_speed_limit`), each an update.
        let repeat = config.planner.action_repeat as f64;
        let v_max = config.scenario.control.max_speed_mps;
        let expected: usize = stopped.actions[..stopped.steps_executed]
            .iter()
            .map(|u| {
                let f = repeat * u[0].abs().max(u[1].abs()) / v_max;
                (f - 1e-9).ceil().clamp(1.0, repeat) as usize
            })
            .sum();
        assert_eq!(stopped.after_update + expected, r.after_update);
    }
    // Each record's MAP error is its corner on the line it was made on.
    for u in &result.trace[1..] {
        let corner = result.line_of_update(u.update).point_at(u.map[0]);
        let truth = u.true_target.unwrap().corner;
        assert!(
            ((corner - truth).norm() - u.map_error_m).abs() < 1e-12,
            "{}",
            u.update
        );
    }
    let streamed: Vec<_> = result
        .relocalisations
        .iter()
        .map(|r| (r.after_update, r.line))
        .collect();
    assert_eq!(sink.relocalised, streamed);

    live_log_is_the_logged_result(sink, &path, &config, &result);
    let _ = std::fs::remove_dir_all(&dir);

    // The paper's robot, which never re-localises, ends far from the corner.
    let off =
        TrialConfig::from_toml_str("[planner.relocalise]\nmax_relocalisations = 0\n").unwrap();
    let plain = run_trial(&off, Contingency::Hard, 324).unwrap();
    assert!(plain.relocalisations.is_empty());
    assert!(plain.summary.final_error_m > 0.05, "{:?}", plain.summary);
}

/// The deepest the tip went behind the line of each update's record (m),
/// and the most the occluder turned from its start (rad).
fn deepest_and_turn(result: &slag_sim::trial::TrialResult) -> (f64, f64) {
    let start = result.trace[0].true_occluder.unwrap().angle_rad;
    let mut deepest = f64::NEG_INFINITY;
    let mut turn = 0.0f64;
    for u in &result.trace {
        let line = result.line_of_update(u.update);
        let tip = nalgebra::Point2::new(u.tip[0], u.tip[1]);
        deepest = deepest.max((tip - line.origin).dot(&line.normal()));
        turn = turn.max((u.true_occluder.unwrap().angle_rad - start).abs());
    }
    (deepest, turn)
}

/// Hard seed 141: without a depth limit the tip goes 19.9 cm behind the
/// line, the occluder turns 0.31 rad (beyond the filter grid's ±0.2 rad),
/// the target is pushed 19 cm and the trial ends 8.7 cm off. With the
/// default limit (0.04 m) the tip stops at that depth, the occluder turns
/// 0.007 rad, and the trial ends 0.9 cm from the corner. (Until 2026-12-23,
/// before execution at the speed limit, the test's trial was seed 5.)
#[test]
fn the_tip_stays_within_the_depth_limit_and_the_occluder_within_the_grids_turn() {
    let config = TrialConfig::default();
    let limited = run_trial(&config, Contingency::Hard, 141).unwrap();
    let (deepest, turn) = deepest_and_turn(&limited);
    let limit = config.planner.max_tip_depth_m;
    assert!(limit < config.scenario.filter.grid.dy_m.max);
    // One control step of numerical slack (the physics steps the paddle).
    assert!(deepest <= limit + 1e-3, "tip {deepest} m deep");
    let grid_turn = config.scenario.filter.grid.dtheta_rad.max;
    assert!(turn < grid_turn, "the occluder turned {turn} rad");
    assert!(limited.summary.success, "{:?}", limited.summary);

    let off = TrialConfig::from_toml_str("[planner]\nmax_tip_depth_m = inf\n").unwrap();
    let unlimited = run_trial(&off, Contingency::Hard, 141).unwrap();
    let (deepest, turn) = deepest_and_turn(&unlimited);
    assert!(deepest > 0.15, "tip only {deepest} m deep");
    assert!(turn > 0.3, "the occluder turned only {turn} rad");
    assert!(!unlimited.summary.success, "{:?}", unlimited.summary);
}

/// Hard seed 499: a goal-directed solve that does not converge falls back
/// to the information plan, which sweeps the tip 0.38 m left; the goal is
/// then beyond one plan's reach, every later goal-directed solve fails, and
/// the paddle stands there to the update limit, 49.6 cm off. With the
/// default `fallback_goal_distance` (0.3 m) the failed goal-directed
/// iterate, which ends nearer, replaces such a fallback: the tip stays
/// near the boxes and the trial succeeds.
#[test]
fn a_failed_goal_directed_solve_does_not_carry_the_paddle_away() {
    let config = TrialConfig::default();
    let kept = run_trial(&config, Contingency::Hard, 499).unwrap();
    // The tip's distances from the true corner, update by update.
    let distances = |r: &slag_sim::trial::TrialResult| -> Vec<f64> {
        r.trace
            .iter()
            .map(|u| {
                let tip = nalgebra::Point2::new(u.tip[0], u.tip[1]);
                (tip - u.true_target.unwrap().corner).norm()
            })
            .collect()
    };
    let farthest = |d: &[f64]| d.iter().copied().fold(0.0_f64, f64::max);
    let near = distances(&kept);
    assert!(kept.summary.success, "{:?}", kept.summary);
    // Never farther from the corner than where it started (0.39 m).
    assert!(
        farthest(&near) <= near[0],
        "the tip went {} m away",
        farthest(&near)
    );
    let off =
        TrialConfig::from_toml_str("[planner.controller.planner]\nfallback_goal_distance = inf\n")
            .unwrap();
    let away = run_trial(&off, Contingency::Hard, 499).unwrap();
    let far = distances(&away);
    assert!(
        farthest(&far) > near[0] + 0.1,
        "the tip went only {} m away",
        farthest(&far)
    );
    assert!(away.summary.final_error_m > 0.4, "{:?}", away.summary);
}

#[derive(Default)]
struct Count {
    cached: Mutex<usize>,
    ran: Mutex<usize>,
    notes: Mutex<Vec<String>>,
}
impl Progress for Count {
    fn trial_done(&self, _s: &TrialSummary, cached: bool) {
        let slot = if cached { &self.cached } else { &self.ran };
        *slot.lock().unwrap() += 1;
    }
    fn note(&self, message: &str) {
        self.notes.lock().unwrap().push(message.to_owned());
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
        first_seed: 0,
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
    assert!(count.notes.lock().unwrap().is_empty());
    // Resuming runs seed 0 alone again, with one note, naming `file`, and
    // gives the trials of the first run.
    let runs_seed_0_again_naming = |file: &str, what: &str| {
        let count = Count::default();
        let again = run_experiment(&plan(1, "one"), &count).unwrap();
        assert_eq!(strip(again), strip(one.clone()), "{what}");
        assert_eq!(*count.ran.lock().unwrap(), 1, "{what}");
        let notes = count.notes.lock().unwrap();
        assert!(notes.len() == 1 && notes[0].contains(file), "{notes:?}");
    };
    // A record that cannot be its trial's is not taken for it: another
    // seed's, a success its error contradicts, a truncated file. Each is
    // run again, with a note naming the file, and the result is the
    // trial's own.
    let record = base.join("one/trials/easy-0.json");
    let text = std::fs::read_to_string(&record).unwrap();
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut other_seed = value.clone();
    other_seed["seed"] = 5.into();
    let mut contradicted = value.clone();
    contradicted["final_error_m"] = 0.03.into();
    value["final_error_m"] = (-5.0).into();
    for bad in [
        other_seed.to_string(),
        contradicted.to_string(),
        value.to_string(),
        text[..text.len() / 2].to_owned(),
    ] {
        std::fs::write(&record, &bad).unwrap();
        runs_seed_0_again_naming("trials/easy-0.json", &bad);
    }
    // `Θ` above 1 by rounding, as earlier versions wrote it, is a finished
    // trial's.
    let mut rounded: serde_json::Value = serde_json::from_str(&text).unwrap();
    rounded["goal_probability"] = (1.0 + f64::EPSILON).into();
    std::fs::write(&record, rounded.to_string()).unwrap();
    let count = Count::default();
    run_experiment(&plan(1, "one"), &count).unwrap();
    assert_eq!(*count.ran.lock().unwrap(), 0);
    assert!(count.notes.lock().unwrap().is_empty());
    std::fs::write(&record, &text).unwrap();
    // A finished trial whose error trace is lost, or is not its own (
    // another seed's, one update short, truncated), is run again too (the
    // figure would lack it), with a note naming the trace, which is
    // written again as it was.
    let trace = base.join("one/traces/easy-0.json");
    let good = std::fs::read_to_string(&trace).unwrap();
    let mut other_seed: serde_json::Value = serde_json::from_str(&good).unwrap();
    other_seed["seed"] = 1.into();
    let mut short: serde_json::Value = serde_json::from_str(&good).unwrap();
    short["map_error_m"].as_array_mut().unwrap().pop();
    for bad in [
        None,
        Some(other_seed.to_string()),
        Some(short.to_string()),
        Some(good[..good.len() / 2].to_owned()),
    ] {
        match &bad {
            None => std::fs::remove_file(&trace).unwrap(),
            Some(t) => std::fs::write(&trace, t).unwrap(),
        }
        runs_seed_0_again_naming("traces/easy-0.json", &format!("{bad:?}"));
        assert_eq!(std::fs::read_to_string(&trace).unwrap(), good);
    }
    // The figure reads the trials' own traces, and a lost one is an error
    // naming it, not a trial left out.
    let drawn = read_traces(&base.join("one"), &one).unwrap();
    let ids: Vec<_> = drawn.iter().map(|t| (t.contingency, t.seed)).collect();
    assert_eq!(ids, [(Contingency::Easy, 0), (Contingency::Easy, 1)]);
    std::fs::remove_file(&trace).unwrap();
    match read_traces(&base.join("one"), &one) {
        Err(SimError::Io { path, reason }) => {
            assert!(path.ends_with("traces/easy-0.json"), "{path}");
            assert!(reason.contains("missing"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// `first_seed` runs the seeds from it on: seeds 3 and 4, each the trial
/// `run_trial` gives for that seed; a range past the last seed is an error
/// naming `first_seed`.
#[test]
fn an_experiment_runs_the_seeds_from_its_first_seed() {
    let dir = std::env::temp_dir().join(format!("slag-exp-first-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let config = TrialConfig::default();
    let plan = ExperimentPlan {
        config: config.clone(),
        contingencies: vec![Contingency::Easy],
        trials: 2,
        first_seed: 3,
        jobs: 2,
        out: dir.clone(),
    };
    let all = run_experiment(&plan, &Count::default()).unwrap();
    let seeds: Vec<u64> = all.iter().map(|s| s.seed).collect();
    assert_eq!(seeds, vec![3, 4]);
    for summary in all {
        let alone = run_trial(&config, Contingency::Easy, summary.seed).unwrap();
        assert_eq!(without_wall(summary), without_wall(alone.summary));
    }
    assert!(dir.join("trials/easy-3.json").exists());
    let past = ExperimentPlan {
        first_seed: u64::MAX,
        ..plan.clone()
    };
    let err = run_experiment(&past, &Count::default()).unwrap_err();
    assert!(err.to_string().contains("first_seed"), "{err}");
    // No trials is a plan that does nothing: an error, not an empty summary.
    let none = ExperimentPlan {
        trials: 0,
        ..plan.clone()
    };
    let err = run_experiment(&none, &Count::default()).unwrap_err();
    assert!(err.to_string().contains("trials"), "{err}");
    // The seeds may end at the last one, u64::MAX: accepted, the plan
    // fails on the next check instead (no worker), so that no trial runs.
    let last = ExperimentPlan {
        first_seed: u64::MAX - 1,
        trials: 2,
        jobs: 0,
        ..plan
    };
    let err = run_experiment(&last, &Count::default()).unwrap_err();
    assert!(err.to_string().contains("jobs"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Resuming into a directory of another configuration would mix trials of
/// both: it is an error that names `out` and the first differing key, and
/// it leaves the finished trials and their `config.json` as they were.
#[test]
fn resuming_with_another_configuration_is_an_error() {
    let dir = std::env::temp_dir().join(format!("slag-exp-mismatch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut config = TrialConfig::default();
    config.planner.controller.max_updates = 5;
    let plan = |config: &TrialConfig| ExperimentPlan {
        config: config.clone(),
        contingencies: vec![Contingency::Easy],
        trials: 1,
        first_seed: 0,
        jobs: 1,
        out: dir.clone(),
    };
    run_experiment(&plan(&config), &Count::default()).unwrap();
    let written = std::fs::read_to_string(dir.join("config.json")).unwrap();
    let mut other = config.clone();
    other.planner.controller.max_updates = 6;
    let count = Count::default();
    let err = run_experiment(&plan(&other), &count).unwrap_err();
    assert!(
        matches!(&err, SimError::InvalidConfig { field, reason }
            if field == "out" && reason.contains("planner.controller.max_updates")),
        "{err}"
    );
    assert_eq!(
        *count.ran.lock().unwrap() + *count.cached.lock().unwrap(),
        0
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("config.json")).unwrap(),
        written
    );
    assert!(dir.join("trials/easy-0.json").exists());
    // The same configuration still resumes.
    let count = Count::default();
    run_experiment(&plan(&config), &count).unwrap();
    assert_eq!(*count.cached.lock().unwrap(), 1);
    // A file from a version without some setting says so.
    let mut old: serde_json::Value = serde_json::from_str(&written).unwrap();
    old["planner"]
        .as_object_mut()
        .unwrap()
        .remove("action_repeat");
    std::fs::write(dir.join("config.json"), old.to_string()).unwrap();
    let err = run_experiment(&plan(&config), &Count::default()).unwrap_err();
    assert!(
        err.to_string()
            .contains("lacks `planner.action_repeat`: written by an older version"),
        "{err}"
    );
    // No depth limit (`inf`) is another configuration than the default;
    // serde_json alone writes `inf` as `null`, which reads back as unset.
    std::fs::write(dir.join("config.json"), &written).unwrap();
    let mut unlimited = config.clone();
    unlimited.planner.max_tip_depth_m = f64::INFINITY;
    let err = run_experiment(&plan(&unlimited), &Count::default()).unwrap_err();
    assert!(err.to_string().contains("planner.max_tip_depth_m"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
    run_experiment(&plan(&unlimited), &Count::default()).unwrap();
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).unwrap()).unwrap();
    assert_eq!(record["planner"]["max_tip_depth_m"], "inf");
    let count = Count::default();
    run_experiment(&plan(&unlimited), &count).unwrap();
    assert_eq!(
        *count.cached.lock().unwrap(),
        1,
        "the same configuration resumes"
    );
    assert!(run_experiment(&plan(&config), &Count::default()).is_err());
    // Versions before 2026-12-21 left the depth limit unset (then: the
    // grid's deepest `dy`), absent or `null` in their file: their trials
    // are not the default's.
    for unset in [None, Some(serde_json::Value::Null)] {
        let mut before: serde_json::Value = serde_json::from_str(&written).unwrap();
        let planner = before["planner"].as_object_mut().unwrap();
        planner.remove("max_tip_depth_m");
        if let Some(null) = unset {
            planner.insert("max_tip_depth_m".into(), null);
        }
        std::fs::write(dir.join("config.json"), before.to_string()).unwrap();
        let err = run_experiment(&plan(&config), &Count::default()).unwrap_err();
        assert!(
            err.to_string()
                .contains("lacks `planner.max_tip_depth_m`: written by an older version"),
            "{err}"
        );
    }
    // An optional setting's `null` (as those versions wrote it) is unset.
    let mut before: serde_json::Value = serde_json::from_str(&written).unwrap();
    before["scenario"]["filter"]["beam"]["max_range_m"] = serde_json::Value::Null;
    std::fs::write(dir.join("config.json"), before.to_string()).unwrap();
    let count = Count::default();
    run_experiment(&plan(&config), &count).unwrap();
    assert_eq!(
        *count.cached.lock().unwrap(),
        1,
        "accepted as the default's"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_trial_configuration_names_the_field() {
    for bad in ["0", "10001", "100000000"] {
        let err =
            TrialConfig::from_toml_str(&format!("[planner]\naction_repeat = {bad}\n")).unwrap_err();
        assert!(
            matches!(&err, SimError::InvalidConfig { field, .. } if field == "planner.action_repeat"),
            "{bad}: {err}"
        );
    }
    // The sizes and tolerances of the solver, by their whole path.
    let err =
        TrialConfig::from_toml_str("[planner.controller.planner.sqp]\nacceptance_ratio = 0\n")
            .unwrap_err();
    assert!(
        matches!(&err, SimError::InvalidConfig { field, .. }
            if field == "planner.controller.planner.sqp.acceptance_ratio"),
        "{err}"
    );
    let err = TrialConfig::from_toml_str("[planner.controller]\ngoal_radius = -1.0\n").unwrap_err();
    assert!(
        matches!(&err, SimError::InvalidConfig { field, .. } if field == "planner.controller.goal_radius"),
        "{err}"
    );
    // The planner's own settings, by their path in the file.
    for (text, field) in [
        ("action_cost = -1.0", "action_cost"),
        ("fallback_goal_distance = 0.0", "fallback_goal_distance"),
        ("fallback_goal_distance = nan", "fallback_goal_distance"),
    ] {
        let err = TrialConfig::from_toml_str(&format!("[planner.controller.planner]\n{text}\n"))
            .unwrap_err();
        let path = format!("planner.controller.planner.{field}");
        assert!(
            matches!(&err, SimError::InvalidConfig { field, .. } if *field == path),
            "{text}: {err}"
        );
    }
    // A scenario field is named by its path in the file, under `scenario`.
    let err = TrialConfig::from_toml_str("[scenario.laser]\nfov_rad = 3.5\n").unwrap_err();
    assert!(
        matches!(&err, SimError::InvalidConfig { field, .. } if field == "scenario.laser.fov_rad"),
        "{err}"
    );
    for bad in ["0.0", "-0.05", "nan", "-inf"] {
        let err = TrialConfig::from_toml_str(&format!("[planner]\nmax_tip_depth_m = {bad}\n"))
            .unwrap_err();
        assert!(
            matches!(&err, SimError::InvalidConfig { field, .. } if field == "planner.max_tip_depth_m"),
            "{bad}: {err}"
        );
    }
    let c = TrialConfig::from_toml_str("[planner]\nmax_tip_depth_m = 0.05\n").unwrap();
    assert_eq!(c.planner.max_tip_depth_m, 0.05);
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

/// A trial stopped by the update limit ends where its last update was
/// made: the world no longer runs the rest of the last action after it,
/// so the final error is the distance from the last traced tip to the
/// corner at that scan (it was measured up to four control steps of
/// motion later, and with a long planning step far later).
#[test]
fn a_trial_at_the_update_limit_ends_at_its_last_update() {
    let mut config = TrialConfig::default();
    config.planner.controller.max_updates = 7;
    let result = run_trial(&config, Contingency::Easy, 0).unwrap();
    assert_eq!(
        result.summary.termination,
        slag_core::planner::Termination::UpdateLimit
    );
    assert_eq!(result.summary.filter_updates, 8, "the first scan and 7");
    let last = result.trace.last().unwrap();
    let corner = last.true_target.unwrap().corner;
    let traced = ((last.tip[0] - corner.x).powi(2) + (last.tip[1] - corner.y).powi(2)).sqrt();
    assert!(
        (traced - result.summary.final_error_m).abs() < 1e-12,
        "traced {traced} m, final {} m",
        result.summary.final_error_m
    );
}

/// An experiment's failed trial says which trial it was (the error alone,
/// "no front face to fit", names no seed), and is still the error its
/// trial met underneath.
#[test]
fn an_experiments_failed_trial_names_its_seed() {
    let dir = std::env::temp_dir().join(format!("slag-exp-fail-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut config = TrialConfig::default();
    // More inliers than a face gives: no trial can fit its front line.
    config.scenario.filter.ransac.min_inliers = 60;
    let plan = ExperimentPlan {
        config,
        contingencies: vec![Contingency::Hard],
        trials: 1,
        first_seed: 7,
        jobs: 1,
        out: dir.clone(),
    };
    let err = run_experiment(&plan, &Count::default()).unwrap_err();
    assert!(err.to_string().starts_with("hard seed 7: "), "{err}");
    assert!(
        matches!(err.innermost(), SimError::NoFrontFace { .. }),
        "{err:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Asks to stop once `after` questions have been asked, or once `done`
/// trials have finished.
#[derive(Default)]
struct StopAfter {
    asked: Mutex<usize>,
    after: Option<usize>,
    finished: Mutex<usize>,
    done: Option<usize>,
}
impl Progress for StopAfter {
    fn trial_done(&self, _s: &TrialSummary, _cached: bool) {
        *self.finished.lock().unwrap() += 1;
    }
    fn interrupted(&self) -> bool {
        let mut asked = self.asked.lock().unwrap();
        *asked += 1;
        self.after.is_some_and(|a| *asked > a)
            || self
                .done
                .is_some_and(|d| *self.finished.lock().unwrap() >= d)
    }
}

#[test]
fn an_interrupted_trial_stops_after_the_update_that_asked() {
    struct Stop(usize);
    impl TrialSink for Stop {
        fn on_update(&mut self, _record: &UpdateRecord) {
            self.0 += 1;
        }
        fn interrupted(&mut self) -> bool {
            self.0 >= 10
        }
    }
    let config = TrialConfig::default();
    let mut sink = Stop(0);
    let err = run_trial_observed(&config, Contingency::Easy, 1, &mut sink).unwrap_err();
    assert!(matches!(err, SimError::Interrupted { .. }), "{err:?}");
    // The request comes after an update; the action's remaining
    // measurements (at most `action_repeat`) are filtered first.
    let repeat = config.planner.action_repeat;
    assert!(
        (10..10 + repeat).contains(&sink.0),
        "{} updates streamed",
        sink.0
    );
    assert!(
        err.to_string().contains("interrupted after filter update"),
        "{err}"
    );
}

/// Counts the sink's stop questions, the updates and the plans streamed;
/// stops at question `at`.
#[derive(Default)]
struct AskCount {
    at: Option<usize>,
    asked: usize,
    /// The questions asked before each update.
    asked_at_update: Vec<usize>,
    /// The plans streamed before each update.
    plans_at_update: Vec<usize>,
    plans: usize,
}
impl TrialSink for AskCount {
    fn on_update(&mut self, _record: &UpdateRecord) {
        self.asked_at_update.push(self.asked);
        self.plans_at_update.push(self.plans);
    }
    fn on_plan(&mut self, _record: &PlanRecord) {
        self.plans += 1;
    }
    fn interrupted(&mut self) -> bool {
        self.asked += 1;
        self.at == Some(self.asked)
    }
}

/// The stop question is also asked while the robot plans (once per SQP
/// iteration): a stop then abandons the plan being made, and the trial
/// ends with the updates before it.
#[test]
fn an_interrupt_while_planning_stops_before_the_plan_is_made() {
    let config = TrialConfig::default();
    let mut counting = AskCount::default();
    run_trial_observed(&config, Contingency::Hard, 2, &mut counting).unwrap();
    // After update `n` one question (the stop between updates); more
    // before update `n + 1` are the next plan's SQP iterations.
    let asked = &counting.asked_at_update;
    let n = (1..asked.len())
        .find(|&n| asked[n] - asked[n - 1] > 2)
        .expect("a re-plan with SQP iterations");
    let mut inside = AskCount {
        at: Some(asked[n - 1] + 2),
        ..AskCount::default()
    };
    let err = run_trial_observed(&config, Contingency::Hard, 2, &mut inside).unwrap_err();
    assert!(matches!(err, SimError::Interrupted { .. }), "{err}");
    assert_eq!(inside.asked, asked[n - 1] + 2);
    assert_eq!(inside.asked_at_update.len(), n, "updates streamed");
    // The plan that ended before the interrupted one was streamed, and
    // nothing after it.
    assert_eq!(inside.plans, counting.plans_at_update[n]);
}

#[test]
fn an_interrupted_experiment_keeps_its_finished_trials_and_names_them() {
    let base = std::env::temp_dir().join(format!("slag-exp-stop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let plan = |dir: &str| ExperimentPlan {
        config: TrialConfig::default(),
        contingencies: vec![Contingency::Easy],
        trials: 3,
        first_seed: 0,
        jobs: 1,
        out: base.join(dir),
    };
    let files = |dir: &str| {
        std::fs::read_dir(base.join(dir).join("trials"))
            .map(|d| d.count())
            .unwrap_or(0)
    };
    // Stopped after the first trial: the second never starts.
    let stop = StopAfter {
        done: Some(1),
        ..Default::default()
    };
    let err = run_experiment(&plan("after-one"), &stop).unwrap_err();
    assert!(matches!(err, SimError::Interrupted { .. }), "{err:?}");
    assert!(err.to_string().contains("after 1 of 3 trials"), "{err}");
    assert!(err.to_string().contains("after-one"), "{err}");
    assert_eq!(files("after-one"), 1);
    // Stopped inside the first trial (the first question is asked before
    // it starts): nothing finished, nothing written for it.
    let stop = StopAfter {
        after: Some(5),
        ..Default::default()
    };
    let err = run_experiment(&plan("inside"), &stop).unwrap_err();
    assert!(err.to_string().contains("after 0 of 3 trials"), "{err}");
    assert_eq!(files("inside"), 0);
    assert_eq!(*stop.finished.lock().unwrap(), 0);
    let _ = std::fs::remove_dir_all(&base);
}
