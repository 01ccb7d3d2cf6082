//! One seeded step-edge trial: draw the edge from the prior, run the
//! re-planning controller with a histogram or particle belief, and measure
//! how close the sensor ends to the edge.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{GOAL_PROBABILITY, GOAL_RADIUS, START, StepEdge, StepEdgeWorld};
use crate::belief::ParticleFilterSettings;
use crate::error::Result;
use crate::planner::{Controller, ControllerSettings, NoObserver, Observer, Termination};

/// Which belief a trial tracks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeliefKind {
    /// The 200-bin histogram over `e ∈ [−0.25, 0.25]`.
    Histogram,
    /// A particle filter with this many particles.
    Particle {
        /// Number of particles.
        count: usize,
    },
}

/// What one trial did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialOutcome {
    /// The trial's seed.
    pub seed: u64,
    /// The true edge position.
    pub edge: f64,
    /// The sensor's final position.
    pub sensor: f64,
    /// `|q − e|` at the end.
    pub final_error: f64,
    /// `|q − e| < r`.
    pub success: bool,
    /// Filter updates (one per action).
    pub updates: usize,
    /// Plans made.
    pub plans: usize,
    /// Why the controller stopped.
    pub termination: Termination,
}

/// The controller settings the step-edge trials use: the defaults with the
/// domain's `r = 0.01` and `ω = 0.5`.
pub fn trial_settings() -> ControllerSettings {
    ControllerSettings {
        goal_radius: GOAL_RADIUS,
        goal_probability: GOAL_PROBABILITY,
        ..ControllerSettings::default()
    }
}

/// Runs trial `seed`: the edge drawn from the prior, observation noise and
/// the planner's sampling from independent streams of `ChaCha8(seed)`.
pub fn run_trial(
    kind: BeliefKind,
    seed: u64,
    settings: &ControllerSettings,
) -> Result<TrialOutcome> {
    run_trial_observed(kind, seed, settings, &mut NoObserver)
}

/// [`run_trial`] reporting progress to observers of either belief type.
pub fn run_trial_observed<O>(
    kind: BeliefKind,
    seed: u64,
    settings: &ControllerSettings,
    observer: &mut O,
) -> Result<TrialOutcome>
where
    O: Observer<crate::belief::HistogramBelief> + Observer<crate::belief::ParticleBelief>,
{
    let stream = |s: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(s);
        rng
    };
    let edge = StepEdge::sample_edge(&mut stream(0));
    let mut world = StepEdgeWorld::new(START, edge, stream(1))?;
    let mut planner_rng = stream(2);
    let summary = match kind {
        BeliefKind::Histogram => {
            let filter = super::histogram_filter()?;
            let controller =
                Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, settings.clone())?;
            let s = controller.run(
                super::histogram_prior()?,
                &mut world,
                observer,
                &mut planner_rng,
            )?;
            (s.termination, s.updates, s.plans)
        }
        BeliefKind::Particle { count } => {
            let filter = super::particle_filter(ParticleFilterSettings::default())?;
            let controller =
                Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, settings.clone())?;
            let prior = super::particle_prior(count, seed ^ 0x5eed)?;
            let s = controller.run(prior, &mut world, observer, &mut planner_rng)?;
            (s.termination, s.updates, s.plans)
        }
    };
    let final_error = (world.sensor() - edge).abs();
    Ok(TrialOutcome {
        seed,
        edge,
        sensor: world.sensor(),
        final_error,
        success: final_error < settings.goal_radius,
        updates: summary.1,
        plans: summary.2,
        termination: summary.0,
    })
}
