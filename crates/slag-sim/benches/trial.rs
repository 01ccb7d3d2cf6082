//! The box planner's two big costs: one plan creation (`CreatePlan` with
//! the box seeds, k = 15, T = 20) at a hard trial's first belief, and one
//! whole hard trial (seed 0: physics, filtering and every re-plan).
//!
//! ```sh
//! cargo bench -p slag-sim --bench trial
//! ```
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::{HistogramBelief, HistogramFilter};
use slag_core::planner::Planner;
use slag_sim::robot::{BeliefGeometry, BoxSeeds, BoxTracking, PlanningModel, fit_front_line};
use slag_sim::trial::{TrialConfig, run_trial};
use slag_sim::{Contingency, PhysicsWorld, sample_scene};

fn bench(c: &mut Criterion) {
    let config = TrialConfig::default();
    let scenario = &config.scenario;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let scene = sample_scene(scenario, Contingency::Hard, &mut rng).expect("scene");
    let world = PhysicsWorld::new(scenario, &scene).expect("world");
    let scan = world.scan(&mut rng);
    let line = fit_front_line(&scan, &world.laser_origin(), scenario).expect("front line");
    let tracking = BoxTracking::new(scenario, line).expect("tracking");
    let grid = tracking.grid().clone();
    let filter = HistogramFilter::new(tracking, grid.clone()).expect("filter");
    let tip = world.paddle_tip();
    let mut belief = HistogramBelief::uniform(grid);
    filter
        .correct(&mut belief, &[tip.x, tip.y], &scan.ranges)
        .expect("first update");
    let model = PlanningModel::new(
        scenario,
        BeliefGeometry::new(line),
        config.planner.action_repeat,
        config.planner.model.clone(),
    );
    let seeds = BoxSeeds::new(&model);
    let controller = &config.planner.controller;
    let planner = Planner::new(&model, &model, &model, &filter, controller.planner.clone())
        .expect("planner")
        .with_seeds(&seeds);
    let samples = planner
        .draw_samples(&belief, &[tip.x, tip.y], &mut ChaCha8Rng::seed_from_u64(2))
        .expect("samples");

    let mut group = c.benchmark_group("box_trial");
    group.sample_size(10);
    group.bench_function("create_plan_hard_seed0_first_belief", |b| {
        b.iter(|| {
            planner
                .create_plan(
                    &belief,
                    samples.clone(),
                    None,
                    controller.goal_radius,
                    controller.goal_probability,
                    false,
                )
                .expect("plan")
        })
    });
    group.bench_function("run_trial_hard_seed0", |b| {
        b.iter(|| run_trial(&config, Contingency::Hard, 0).expect("trial"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
