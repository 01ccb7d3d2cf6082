//! A box trial: the paper's experiment, one seed at a time.
//!
//! [`run_trial`] draws the scene, lets the robot take a first scan, fit
//! the target's front face (RANSAC) and set up its 4-D histogram filter,
//! then runs slag-core's re-planning controller with the smooth planning
//! models until the belief is confident the paddle tip is on the corner.
//! With `planner.relocalise`, a run whose scans show the target off its
//! line (it was pushed: see `target_motion`) is stopped, the face refitted
//! and the filter and planning models set up again on the new line, from
//! the filter's prior; the trial's records continue as one.
//! The result is a pure function of the configuration and the seed (the
//! wall times aside). [`run_trial_observed`] also streams each record to a
//! [`TrialSink`] as it is made (a live log).

mod config;
mod guard;
mod record;
mod result;
mod sink;
mod tap;
mod target_motion;
mod world;

pub use config::BoxPlannerConfig;
pub(crate) use result::is_recorded_probability;
pub use result::{
    PlanRecord, Relocalisation, SUCCESS_RADIUS_M, TrialResult, TrialSummary, UpdateRecord, WallTime,
};
pub use sink::{NoSink, TrialSink};
pub use target_motion::{RelocaliseConfig, TurnFit};
pub use world::{BoxWorld, StepTruth};

use std::cell::RefCell;
use std::time::Instant;

use nalgebra::Point2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use slag_core::belief::HistogramFilter;
use slag_core::planner::{Controller, World};

use crate::config::ScenarioConfig;
use crate::contingency::{Contingency, sample_scene};
use crate::error::SimError;
use crate::robot::{
    BeliefGeometry, BoxSeeds, BoxTracking, FrontLine, PlanningModel, fit_front_line, initial_belief,
};
use crate::world::PhysicsWorld;
use record::{Recorder, TimedFilter};
use tap::TappedWorld;

/// A whole trial's configuration: the scenario and the planner.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrialConfig {
    /// The world, the sensor, the filter (`[scenario.*]` in TOML).
    pub scenario: ScenarioConfig,
    /// The planner.
    pub planner: BoxPlannerConfig,
}

impl TrialConfig {
    /// Parses a TOML text and validates it. The text is a patch over
    /// [`TrialConfig::default`]: a key it leaves out keeps *this*
    /// configuration's default, even inside a table it partly sets (plain
    /// `#[serde(default)]` would fill such a table from its own type's
    /// default instead, e.g. the generic controller's rather than the box
    /// planner's). An unknown key is an error naming it.
    pub fn from_toml_str(text: &str) -> Result<Self, SimError> {
        let parse = |e: &dyn std::fmt::Display| SimError::Parse {
            reason: e.to_string(),
        };
        let patch: toml::Table = toml::from_str(text).map_err(|e| parse(&e))?;
        Self::default().patched(patch)
    }

    /// This configuration with `patch` deep-merged in (tables key by key,
    /// anything else replaced), validated. An unknown key is an error
    /// naming it.
    pub fn patched(&self, patch: toml::Table) -> Result<Self, SimError> {
        let parse = |e: &dyn std::fmt::Display| SimError::Parse {
            reason: e.to_string(),
        };
        let mut base = toml::Table::try_from(self).map_err(|e| parse(&e))?;
        crate::config::check_groups(&base, &patch, "")?;
        merge(&mut base, patch);
        let config: Self = toml::Value::Table(base).try_into().map_err(|e| parse(&e))?;
        config.validate()?;
        Ok(config)
    }

    /// The configuration as TOML.
    pub fn to_toml_string(&self) -> Result<String, SimError> {
        crate::config::toml_text(self)
    }

    /// Checks every field, naming the first bad one by its path in the
    /// TOML text (`scenario.laser.fov_rad`, `planner.action_repeat`).
    pub fn validate(&self) -> Result<(), SimError> {
        self.scenario.validate().map_err(|e| e.within("scenario"))?;
        self.planner.validate()
    }
}

/// The keys that name the variant of a tagged table (`divergence.test`,
/// `replan_horizon.policy`): the other keys belong to the variant.
const VARIANT_TAGS: [&str; 2] = ["test", "policy"];

/// Deep-merges `patch` into `base`: tables merge key by key, anything else
/// replaces; so does a table that switches its variant (another `test` or
/// `policy`), whose old keys would belong to the old variant (a switch to
/// `hypothesis_ratio` must then give its own `threshold`).
fn merge(base: &mut toml::Table, patch: toml::Table) {
    for (key, value) in patch {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(p)) if switches_variant(b, &p) => {
                *b = p;
            }
            (Some(toml::Value::Table(b)), toml::Value::Table(p)) => merge(b, p),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// Whether `patch` names another variant than `base` (see [`VARIANT_TAGS`]).
fn switches_variant(base: &toml::Table, patch: &toml::Table) -> bool {
    VARIANT_TAGS
        .iter()
        .any(|tag| matches!((base.get(*tag), patch.get(*tag)), (Some(b), Some(p)) if b != p))
}

/// Random stream `s` of trial `seed`: a trial draws its scene from stream
/// 0, its world's noise from stream 1 and its planner's samples from
/// stream 2, so that each is the same whatever the others draw.
pub fn trial_stream(seed: u64, s: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(s);
    rng
}

/// A trial's initial perception (see [`initial_fit`]).
#[derive(Debug, Clone, PartialEq)]
pub struct InitialFit {
    /// The first scan's ranges (also the filter's first update).
    pub first: Vec<f64>,
    /// The scans averaged for the fit (the first alone when
    /// `filter.ransac.initial_scans` is 1).
    pub averaged: crate::laser::Scan,
    /// The target's front line RANSAC fits on them, the frame the belief
    /// is expressed in.
    pub line: FrontLine,
}

/// The initial perception [`run_trial`] does: `filter.ransac.initial_scans`
/// scans from the start pose (the robot stands still), averaged, and the
/// front line fitted on them.
pub fn initial_fit(
    world: &mut BoxWorld,
    scenario: &ScenarioConfig,
) -> Result<InitialFit, SimError> {
    let first = world.scan();
    let laser_origin = world.physics().laser_origin();
    let scan = crate::laser::Scan {
        ranges: first.clone(),
        angles: world.physics().laser().angles().to_vec(),
    };
    let averaged = if scenario.filter.ransac.initial_scans > 1 {
        let mut scans = vec![scan];
        for _ in 1..scenario.filter.ransac.initial_scans {
            scans.push(crate::laser::Scan {
                ranges: world.scan(),
                angles: scans[0].angles.clone(),
            });
        }
        crate::robot::average_scans(&scans, scenario)?
    } else {
        scan
    };
    let line = fit_front_line(&averaged, &laser_origin, scenario)?;
    Ok(InitialFit {
        first,
        averaged,
        line,
    })
}

/// Runs trial `seed` of `contingency`: scene, physics parameters, laser
/// noise and the planner's sampling each from their own stream of
/// `ChaCha8(seed)`, so the trace depends on nothing else.
pub fn run_trial(
    config: &TrialConfig,
    contingency: Contingency,
    seed: u64,
) -> Result<TrialResult, SimError> {
    run_trial_observed(config, contingency, seed, &mut NoSink)
}

/// [`run_trial`], streaming each update's and each plan's record to `sink`
/// as the trial makes it (see [`TrialSink`] for the order). The records
/// streamed are the result's `trace` and `plans`, complete and equal; the
/// result does not depend on the sink (the time spent in it counts in
/// `wall.total_s` only).
pub fn run_trial_observed(
    config: &TrialConfig,
    contingency: Contingency,
    seed: u64,
    sink: &mut dyn TrialSink,
) -> Result<TrialResult, SimError> {
    config.validate()?;
    let started = Instant::now();
    let stream = |s: u64| trial_stream(seed, s);
    let scenario = &config.scenario;
    let scene = sample_scene(scenario, contingency, &mut stream(0))?;
    let physics = PhysicsWorld::new(scenario, &scene)?;
    // (No motion past the last update the controller may make.)
    let mut world = BoxWorld::new(physics, stream(1), config.planner.action_repeat)
        .with_scan_budget(config.planner.controller.max_updates);
    if config.planner.execute_at_speed_limit {
        world = world.at_speed_limit(scenario.control.max_speed_mps)?;
    }

    // Initial perception: RANSAC on the first scans fixes the frame.
    let InitialFit {
        first,
        averaged: scan,
        line: first_line,
    } = initial_fit(&mut world, scenario)?;
    // The scan each run's target-motion check places the face's right end
    // on: the averaged initial scan, then each run's first.
    let mut motion_scan = scan.ranges.clone();
    let mut line = first_line;
    let grid = std::sync::Arc::new(scenario.filter.grid.to_grid()?);
    let steps = RefCell::new(Vec::new());
    let mut recorder = Recorder::new(
        config.planner.controller.goal_radius,
        BeliefGeometry::new(line),
        scene,
        &steps,
        sink,
    );
    let p_max = config.planner.target_guard_probability;
    let shared_s = std::rc::Rc::new(RefCell::new(Vec::new()));
    if p_max > 0.0 {
        recorder.share_s_marginal(shared_s.clone());
    }
    recorder.start();
    let mut planner_rng = stream(2);
    let relocalise = &config.planner.relocalise;
    let angles = world.physics().laser().angles().to_vec();
    // The scan the next run's belief starts from.
    let mut scan_now = first;
    let (mut updates, mut plans_made, mut stops) = (0usize, 0usize, 0usize);
    let mut filtering = std::time::Duration::ZERO;
    let summary = loop {
        let geometry = BeliefGeometry::new(line);
        let tracking = BoxTracking::new(scenario, line)?;
        let filter = TimedFilter::new(
            HistogramFilter::new(tracking, grid.clone())
                .and_then(|f| f.skip_negligible(scenario.filter.skip_below))
                .map_err(SimError::from)?,
        );
        let mut belief = initial_belief(scenario, grid.clone())?;
        let known = world.known_state();
        filter
            .inner()
            .correct(&mut belief, known.as_slice(), &scan_now)
            .map_err(SimError::from)?;
        let model = PlanningModel::new(
            scenario,
            geometry,
            config.planner.action_repeat,
            config.planner.model.clone(),
        );
        let seeds = BoxSeeds::new(&model);
        let mut settings = config.planner.controller.clone();
        settings.max_updates = settings.max_updates.saturating_sub(updates).max(1);
        settings.max_plans = settings.max_plans.saturating_sub(plans_made).max(1);
        let mut controller =
            Controller::new(&model, &model, &model, &filter, settings).map_err(SimError::from)?;
        if config.planner.seeds {
            controller = controller.with_seeds(&seeds);
        }
        let max_depth_m = config.planner.max_tip_depth_m;
        if p_max > 0.0 || max_depth_m < f64::INFINITY {
            let axis = scenario.filter.grid.s_m;
            world.set_guard(guard::TargetGuard::new(
                geometry.line(),
                scenario.geometry.paddle_width_m,
                (axis.min, axis.bin_width()),
                p_max,
                scenario.control.dt_s,
                shared_s.clone(),
                max_depth_m,
            ));
        }
        let motion = (stops < relocalise.max_relocalisations).then(|| {
            target_motion::TargetMotion::new(
                line,
                &angles,
                scenario,
                relocalise.clone(),
                (&motion_scan, [known[0], known[1]]),
            )
        });
        recorder.begin_run(geometry, motion);
        if updates == 0 {
            recorder.record_initial(&belief, &model, known.as_slice(), &scan_now)?;
        }
        let run = controller
            .run(
                belief,
                &mut TappedWorld::new(&mut world, &steps),
                &mut recorder,
                &mut planner_rng,
            )
            .map_err(SimError::from)?;
        updates += run.updates;
        plans_made += run.plans;
        if recorder.interrupted() {
            return Err(SimError::Interrupted {
                what: format!("after filter update {} of the trial", updates + 1),
            });
        }
        filtering += filter.elapsed();
        if run.termination != slag_core::planner::Termination::Stopped {
            break run;
        }
        // The target moved: start again on its refitted face.
        stops += 1;
        scan_now = recorder
            .trace
            .last()
            .map(|r| r.scan.clone())
            .unwrap_or_default();
        motion_scan.clone_from(&scan_now);
        if let Some(moved_to) = recorder.moved_to() {
            line = moved_to;
            recorder.relocalised(line);
        }
        if updates >= config.planner.controller.max_updates {
            break slag_core::planner::RunSummary {
                termination: slag_core::planner::Termination::UpdateLimit,
                ..run
            };
        }
    };

    let truth = world.physics().truth();
    let tip: Point2<f64> = truth.paddle_tip;
    let final_error_m = (tip - truth.target.corner).norm();
    let target_moved_m = (truth.target.corner - scene.target.corner).norm();
    let turned = truth.target.angle_rad - scene.target.angle_rad;
    let target_turned_rad = turned.sin().atan2(turned.cos());
    let sink_s = recorder.sink_time().as_secs_f64();
    let (trace, plans, relocalisations) =
        (recorder.trace, recorder.plans, recorder.relocalisations);
    let total_s = started.elapsed().as_secs_f64();
    let filtering_s = filtering.as_secs_f64();
    let physics_s = world.physics_time.as_secs_f64();
    let replans = plans_made.saturating_sub(1);
    let pushes = world.pushes();
    Ok(TrialResult {
        trace,
        plans,
        summary: TrialSummary {
            contingency,
            seed,
            final_error_m,
            success: final_error_m < SUCCESS_RADIUS_M,
            filter_updates: updates + 1,
            replans,
            pushes,
            target_moved_m,
            target_turned_rad,
            relocalisations: relocalisations.len(),
            termination: summary.termination,
            goal_probability: summary.goal_probability,
            wall: WallTime {
                filtering_s,
                planning_s: (total_s - filtering_s - physics_s - sink_s).max(0.0),
                physics_s,
                total_s,
            },
        },
        scene,
        line: first_line,
        relocalisations,
    })
}
