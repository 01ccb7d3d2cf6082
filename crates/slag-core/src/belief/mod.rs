//! Beliefs over the uncertain part of the state, and the Bayes filters that update them.
//!
//! The planner needs five things of a belief ([`Belief`]): its mode, samples
//! above a density threshold, a divergence from another belief, the
//! probability mass of a goal region, and the ratio between the
//! hypothesis's probability and the next most probable state's. It needs one
//! thing of a filter ([`BayesFilter`]): the Bayes update `G(b, u, z)`.
//!
//! Two implementations are provided, both driven by a [`TrackingModel`]
//! (a likelihood and an optional world motion):
//! * [`HistogramFilter`] on an N-dimensional regular [`Grid`];
//! * [`ParticleFilter`].

mod grid;
mod histogram;
mod particle;
mod tracking;
mod weights;

pub use grid::{Grid, MAX_GRID_CELLS};
pub use histogram::{HistogramBelief, HistogramFilter, KL_LOG_FLOOR, PROCESS_RELATIVE_FLOOR};
pub use particle::{ParticleBelief, ParticleFilter, ParticleFilterSettings};
pub use tracking::{GaussianTracking, TrackingModel, Transition, UncertainMotion};
pub use weights::MAX_BELIEF_SAMPLES;

use nalgebra::DVector;
use rand::RngCore;

use crate::error::{Error, Result, check_finite, check_len};

/// A probability distribution over the uncertain part of the state.
///
/// All points are in the uncertain coordinates (length [`Belief::dim`]).
pub trait Belief: Clone {
    /// Dimension of the uncertain state.
    fn dim(&self) -> usize;

    /// The most probable state (the paper's hypothesis `x¹`).
    fn mode(&self) -> DVector<f64>;

    /// `count` states drawn from the belief among those whose density is at
    /// least `min_relative_density` times the mode's (`0 < ε ≤ 1`), with at
    /// least one state distinct from the mode whenever the belief has one
    /// above the threshold. Errors if `count == 0`, `count >`
    /// [`MAX_BELIEF_SAMPLES`] or the threshold is out of range.
    fn sample(
        &self,
        count: usize,
        min_relative_density: f64,
        rng: &mut dyn RngCore,
    ) -> Result<Vec<DVector<f64>>>;

    /// `D_KL[self ‖ other]`, in nats. Errors if the two beliefs are not
    /// comparable (different grids, dimensions).
    fn kl_divergence(&self, other: &Self) -> Result<f64>;

    /// The probability mass of the states for which `inside` holds: a sum
    /// of probabilities that add up to 1 up to rounding, so it may exceed 1
    /// by a few ulps ([`Belief::ball_probability`] and
    /// [`goal_probability`](crate::planner::goal_probability) clamp it).
    fn mass_where(&self, inside: &mut dyn FnMut(&[f64]) -> bool) -> f64;

    /// The probability of the state being within Euclidean distance `radius`
    /// of `centre` (the paper's `Θ` when the goal is a point of the
    /// uncertain space), in `[0, 1]`: the [`Belief::mass_where`] of the
    /// ball, clamped to `[0, 1]` so that rounding in the sum never makes it
    /// exceed 1. Errors if `centre` does not have [`Belief::dim`]
    /// coordinates (an [`Error::DimensionMismatch`]) or holds NaN or an
    /// infinity (an [`Error::NonFinite`]), or `radius` is not a finite
    /// number `≥ 0` (an [`Error::InvalidArgument`]).
    fn ball_probability(&self, centre: &[f64], radius: f64) -> Result<f64> {
        check_len(
            "centre (one coordinate per belief dimension)",
            self.dim(),
            centre.len(),
        )?;
        check_finite("centre", centre)?;
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(Error::invalid(
                "radius",
                format!("need a finite radius ≥ 0, got {radius}"),
            ));
        }
        let r2 = radius * radius;
        let mass = self.mass_where(&mut |x| {
            x.iter()
                .zip(centre)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                <= r2
        });
        Ok(mass.clamp(0.0, 1.0))
    }

    /// The ratio between the probability of the state `hypothesis` and that
    /// of the most probable state distinct from it (for a histogram: bins;
    /// `∞` when nothing else has mass). Below 1, the belief has moved its
    /// mode away from the hypothesis. Errors if `hypothesis` does not have
    /// [`Belief::dim`] coordinates (an [`Error::DimensionMismatch`]) or holds
    /// NaN or an infinity (an [`Error::NonFinite`]).
    fn hypothesis_ratio(&self, hypothesis: &[f64]) -> Result<f64>;
}

/// A Bayes filter: the update `b_{t+1} = G(b_t, u_t, z_{t+1})`.
pub trait BayesFilter {
    /// The belief this filter updates.
    type Belief: Belief;

    /// Applies the action's effect on the world (process update) and then
    /// the measurement `z` made after it (measurement update), in place.
    fn update(
        &self,
        belief: &mut Self::Belief,
        transition: &Transition<'_>,
        z: &[f64],
    ) -> Result<()>;

    /// The noise-free observation the filter's tracking model expects when the
    /// robot is at `known` and the world at `uncertain` (used to compute the
    /// nominal beliefs of a plan: the observations the hypothesis would give).
    fn expected_observation(&self, known: &[f64], uncertain: &[f64]) -> Result<DVector<f64>>;

    /// The state layout the filter's tracking model works in, if it has
    /// one: [`Planner::new`](crate::planner::Planner::new) and
    /// [`Controller::new`](crate::planner::Controller::new) check it
    /// against the dynamics' layout, so that a filter built for another
    /// problem is refused before any belief exists. The default, `None`,
    /// skips that check (a mismatch is then found at the first update).
    fn layout(&self) -> Option<crate::model::StateLayout> {
        None
    }
}
