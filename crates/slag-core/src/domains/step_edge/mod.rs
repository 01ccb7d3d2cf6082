//! The step-edge domain: a range sensor that must come to rest over the
//! edge of a box it cannot see well.
//!
//! * State `x = (q, e)`: `q` the sensor's horizontal position (known,
//!   controlled, `q' = q + u`, `|u| ≤ 0.05`); `e` the box edge's position
//!   (uncertain, static).
//! * Observation `h(x) = 0.6 − 0.3 σ((q − e)/0.01)`, `σ` the logistic
//!   function, noise `Q = 0.01²`: the range drops by 0.3 over a ~1 cm wide
//!   step as the sensor passes over the edge.
//! * Prior over `e`: an equal mixture of `N(−0.1, 0.03²)` and
//!   `N(0.1, 0.03²)`; the sensor starts at `q₀ = −0.3`.
//! * Goal: `q = e` (residual `q − e`), within `r = 0.01` with probability
//!   `ω = 0.5`.
//! * Belief: a histogram over `e ∈ [−0.25, 0.25]` with 200 bins, or a
//!   particle filter.
//!
//! Every derivative here is analytic, so the domain doubles as a check of
//! the finite-difference defaults.

use nalgebra::{DMatrix, DVector, dvector};
use rand::{Rng, RngCore};
use rand_distr::{Distribution, Normal};

mod trial;
mod world;

pub use trial::{BeliefKind, TrialOutcome, run_trial, run_trial_observed, trial_settings};
pub use world::StepEdgeWorld;

use crate::error::{Result, check_len};
use crate::model::{ActionBounds, Dynamics, Goal, Observation, StateLayout};

/// Range far from the edge.
pub const BASELINE: f64 = 0.6;
/// Height of the step.
pub const STEP_HEIGHT: f64 = 0.3;
/// Width (logistic length scale) of the step.
pub const STEP_WIDTH: f64 = 0.01;
/// Observation noise standard deviation.
pub const NOISE_STD: f64 = 0.01;
/// Speed limit `|u| ≤ 0.05` per step.
pub const MAX_SPEED: f64 = 0.05;
/// The sensor's start.
pub const START: f64 = -0.3;
/// The prior's two modes.
pub const PRIOR_MODES: [f64; 2] = [-0.1, 0.1];
/// The prior's standard deviation about each mode.
pub const PRIOR_STD: f64 = 0.03;
/// The histogram's range of `e`.
pub const GRID_RANGE: (f64, f64) = (-0.25, 0.25);
/// The histogram's bin count.
pub const GRID_BINS: usize = 200;
/// Goal radius `r`.
pub const GOAL_RADIUS: f64 = 0.01;
/// Goal probability `ω`.
pub const GOAL_PROBABILITY: f64 = 0.5;

pub(crate) fn logistic(s: f64) -> f64 {
    1.0 / (1.0 + (-s).exp())
}

/// The step-edge planning models: dynamics, observation and goal in one
/// (all three are tiny).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepEdge;

impl StepEdge {
    /// `σ((q − e)/w)`, `σ'` and `σ''` with respect to `s = (q − e)/w`.
    fn sigmoid(x: &[f64]) -> (f64, f64, f64) {
        let s = (x[0] - x[1]) / STEP_WIDTH;
        let sig = logistic(s);
        let d1 = sig * (1.0 - sig);
        let d2 = d1 * (1.0 - 2.0 * sig);
        (sig, d1, d2)
    }

    /// The log prior density of the edge position (up to a constant).
    pub fn prior_log_density(e: f64) -> f64 {
        let a = PRIOR_MODES.map(|m| -0.5 * ((e - m) / PRIOR_STD).powi(2));
        let top = a[0].max(a[1]);
        top + ((a[0] - top).exp() + (a[1] - top).exp()).ln()
    }

    /// Draws an edge position from the prior.
    pub fn sample_edge(rng: &mut dyn RngCore) -> f64 {
        let mode = if rng.random::<bool>() {
            PRIOR_MODES[1]
        } else {
            PRIOR_MODES[0]
        };
        match Normal::new(mode, PRIOR_STD) {
            Ok(n) => n.sample(rng),
            Err(_) => mode,
        }
    }
}

impl Dynamics for StepEdge {
    fn layout(&self) -> StateLayout {
        StateLayout::new(1, 1)
    }

    fn action_dim(&self) -> usize {
        1
    }

    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
        check_len("step-edge state", 2, x.len())?;
        check_len("step-edge action", 1, u.len())?;
        Ok(dvector![x[0] + u[0], x[1]])
    }

    fn jacobians(
        &self,
        _x: &DVector<f64>,
        _u: &DVector<f64>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        Ok((
            DMatrix::identity(2, 2),
            DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
        ))
    }

    fn action_bounds(&self) -> ActionBounds {
        ActionBounds::symmetric(1, MAX_SPEED)
    }
}

impl Observation for StepEdge {
    fn observation_dim(&self) -> usize {
        1
    }

    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        check_len("step-edge state", 2, x.len())?;
        Ok(dvector![
            BASELINE - STEP_HEIGHT * Self::sigmoid(x.as_slice()).0
        ])
    }

    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        check_len("step-edge state", 2, x.len())?;
        let (_, d1, _) = Self::sigmoid(x.as_slice());
        let dq = -STEP_HEIGHT * d1 / STEP_WIDTH;
        Ok(DMatrix::from_row_slice(1, 2, &[dq, -dq]))
    }

    fn jacobian_derivatives(&self, x: &DVector<f64>) -> Result<Vec<DMatrix<f64>>> {
        check_len("step-edge state", 2, x.len())?;
        let (_, _, d2) = Self::sigmoid(x.as_slice());
        // ∂²h/∂q² = −0.3 σ''/w², and ∂/∂e = −∂/∂q.
        let hqq = -STEP_HEIGHT * d2 / (STEP_WIDTH * STEP_WIDTH);
        Ok(vec![
            DMatrix::from_row_slice(1, 2, &[hqq, -hqq]),
            DMatrix::from_row_slice(1, 2, &[-hqq, hqq]),
        ])
    }

    fn noise_covariance(&self) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, NOISE_STD * NOISE_STD)
    }
}

impl Goal for StepEdge {
    fn dim(&self) -> usize {
        1
    }

    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        check_len("step-edge state", 2, x.len())?;
        Ok(dvector![x[0] - x[1]])
    }

    fn jacobian(&self, _x: &DVector<f64>) -> Result<DMatrix<f64>> {
        Ok(DMatrix::from_row_slice(1, 2, &[1.0, -1.0]))
    }
}

/// The step-edge tracking model: the Gaussian likelihood of the planning
/// observation over a static edge.
pub type StepEdgeTracking = crate::belief::GaussianTracking<StepEdge, StepEdge>;

/// The tracking model (static world, Gaussian likelihood of `h`).
pub fn tracking() -> Result<StepEdgeTracking> {
    crate::belief::GaussianTracking::new(StepEdge, StepEdge, crate::belief::UncertainMotion::Static)
}

/// The 200-bin grid over `e ∈ [−0.25, 0.25]`.
pub fn grid() -> Result<std::sync::Arc<crate::belief::Grid>> {
    Ok(std::sync::Arc::new(crate::belief::Grid::new(
        vec![GRID_RANGE.0],
        vec![GRID_RANGE.1],
        vec![GRID_BINS],
    )?))
}

/// The prior as a histogram over [`grid`].
pub fn histogram_prior() -> Result<crate::belief::HistogramBelief> {
    crate::belief::HistogramBelief::from_log_density(grid()?, |e| StepEdge::prior_log_density(e[0]))
}

/// The histogram filter over [`grid`].
pub fn histogram_filter() -> Result<crate::belief::HistogramFilter<StepEdgeTracking>> {
    crate::belief::HistogramFilter::new(tracking()?, grid()?)
}

/// The prior as `count` equally weighted particles drawn from it, the
/// belief's random stream seeded by `seed`.
pub fn particle_prior(count: usize, seed: u64) -> Result<crate::belief::ParticleBelief> {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let particles = (0..count)
        .map(|_| StepEdge::sample_edge(&mut rng))
        .collect();
    crate::belief::ParticleBelief::new(1, particles, seed.wrapping_add(1))
}

/// The particle filter with `settings`.
pub fn particle_filter(
    settings: crate::belief::ParticleFilterSettings,
) -> Result<crate::belief::ParticleFilter<StepEdgeTracking>> {
    crate::belief::ParticleFilter::new(tracking()?, settings)
}
