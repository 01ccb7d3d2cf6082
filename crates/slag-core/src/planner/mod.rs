//! Planning: the cost, direct transcription, `CreatePlan` and the
//! re-planning controller.

mod controller;
pub mod cost;
mod create;
mod dirtran;
mod settings;
mod shooting;
mod solve;
mod world;

pub use controller::{Controller, RunSummary, Termination};
pub use create::{Plan, PlanSeeds, Planner, goal_probability};
pub use dirtran::{DirectTranscription, WeightForm};
pub use settings::{
    ControllerSettings, DivergenceTest, GoalTest, MAX_HORIZON, MAX_SAMPLE_KNOTS, MAX_SAMPLES,
    PlannerSettings, ReplanHorizon, check_plan_size,
};
pub use shooting::ShootingTranscription;
pub use solve::{
    DirTranRequest, DirTranSolution, Transcription, solve_dirtran, solve_dirtran_observed,
};
pub use world::{Measurement, NoObserver, Observer, PlanEnd, UpdateEvent, World};
