//! The particle filter: propagate, weight, resample (systematic) and roughen.

use nalgebra::DVector;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::ParticleBelief;
use crate::belief::weights::add_and_normalise;
use crate::belief::{BayesFilter, TrackingModel, Transition};
use crate::error::{Error, Result, check_finite, check_len};
use crate::model::StateLayout;

/// Settings of a [`ParticleFilter`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParticleFilterSettings {
    /// Resample when the effective sample size falls below this fraction
    /// of the particle count (dimensionless, in `[0, 1]`; 0 never
    /// resamples). Default 0.5.
    pub resample_threshold: f64,
    /// Roughening constant `K` (dimensionless, ≥ 0; 0 disables): after each
    /// resampling every particle is jittered by `N(0, σ_j²)` with
    /// `σ_j = K · E_j · N^{−1/d}`, `E_j` the particles' range in dimension
    /// `j` (Gordon, Salmond & Smith 1993). Default 0.2.
    pub roughening: f64,
}

impl Default for ParticleFilterSettings {
    fn default() -> Self {
        Self {
            resample_threshold: 0.5,
            roughening: 0.2,
        }
    }
}

impl ParticleFilterSettings {
    /// Checks every field's range, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.resample_threshold) {
            return Err(Error::invalid(
                "resample_threshold",
                format!("need a fraction in [0, 1], got {}", self.resample_threshold),
            ));
        }
        if !(self.roughening.is_finite() && self.roughening >= 0.0) {
            return Err(Error::invalid(
                "roughening",
                format!("need a finite K ≥ 0, got {}", self.roughening),
            ));
        }
        Ok(())
    }
}

/// A sequential-importance-resampling particle filter over a
/// [`ParticleBelief`], driven by a [`TrackingModel`].
///
/// One update: (1) if [`TrackingModel::propagate`] moves any particle, every
/// particle is propagated and, if [`TrackingModel::process_noise_std`] is
/// `Some`, jittered by that noise; (2) `ln w_i += ln p(z | known, x_i)` with
/// one [`TrackingModel::log_likelihood_batch`] call, then normalisation
/// (NaN or `+∞` is an [`Error::NonFinite`]); (3) if the effective sample
/// size is below `resample_threshold · N`, low-variance (systematic)
/// resampling followed by roughening. All randomness comes from the
/// belief's own generator.
///
/// # Example
///
/// ```
/// use nalgebra::{DVector, dvector};
/// use slag_core::belief::{BayesFilter, Belief, ParticleBelief, ParticleFilter, ParticleFilterSettings, TrackingModel, Transition};
/// use slag_core::model::StateLayout;
///
/// /// Range from a sensor at `known[0]` to a wall at `w[0]`, noise σ = 1 cm.
/// struct Wall;
/// impl TrackingModel for Wall {
///     fn layout(&self) -> StateLayout { StateLayout::new(1, 1) }
///     fn expected_observation(&self, known: &[f64], w: &[f64]) -> slag_core::Result<DVector<f64>> {
///         Ok(dvector![w[0] - known[0]])
///     }
///     fn log_likelihood(&self, known: &[f64], w: &[f64], z: &[f64]) -> slag_core::Result<f64> {
///         let r = (z[0] - (w[0] - known[0])) / 0.01;
///         Ok(-0.5 * r * r)
///     }
/// }
///
/// // 500 particles spread evenly over [0, 1).
/// let prior: Vec<f64> = (0..500).map(|i| i as f64 / 500.0).collect();
/// let mut belief = ParticleBelief::new(1, prior, 7).unwrap();
/// let filter = ParticleFilter::new(Wall, ParticleFilterSettings::default()).unwrap();
/// let q = [0.2];
/// let step = Transition { known_before: &q, action: &[0.0], known_after: &q };
/// filter.update(&mut belief, &step, &[0.4]).unwrap(); // the wall is 0.4 ahead
/// assert!((belief.mode()[0] - 0.6).abs() < 0.01);
/// assert!(belief.ball_probability(&[0.6], 0.03).unwrap() > 0.95);
/// ```
#[derive(Clone, Debug)]
pub struct ParticleFilter<M> {
    model: M,
    settings: ParticleFilterSettings,
}

impl<M: TrackingModel> ParticleFilter<M> {
    /// A filter with the given settings (validated). Errors if the model's
    /// layout has no uncertain component.
    pub fn new(model: M, settings: ParticleFilterSettings) -> Result<Self> {
        crate::belief::tracking::check_uncertain(model.layout().uncertain)?;
        settings.validate()?;
        Ok(Self { model, settings })
    }

    /// The tracking model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The settings.
    pub fn settings(&self) -> &ParticleFilterSettings {
        &self.settings
    }

    /// The process update alone: returns whether the world moved. On error
    /// the belief is unchanged.
    pub fn predict(
        &self,
        belief: &mut ParticleBelief,
        transition: &Transition<'_>,
    ) -> Result<bool> {
        self.check_belief(belief)?;
        let layout = self.model.layout();
        check_len(
            "transition known_before",
            layout.known,
            transition.known_before.len(),
        )?;
        check_len(
            "transition known_after",
            layout.known,
            transition.known_after.len(),
        )?;
        if !self.model.may_move(transition, &belief.particles)? {
            return Ok(false);
        }
        let d = belief.dim;
        let mut moved = belief.particles.clone();
        let mut any_moved = false;
        for (row, out) in belief
            .particles
            .chunks_exact(d)
            .zip(moved.chunks_exact_mut(d))
        {
            if self.model.propagate(transition, row, out)? {
                any_moved = true;
            }
        }
        if !any_moved {
            return Ok(false);
        }
        check_finite(
            "uncertain state returned by the tracking model's propagate",
            &moved,
        )?;
        if let Some(std) = self.model.process_noise_std() {
            check_len(
                "process_noise_std (one per uncertain component)",
                d,
                std.len(),
            )?;
            if let Some(j) = std.iter().position(|s| !(s.is_finite() && *s >= 0.0)) {
                return Err(Error::invalid(
                    format!("process_noise_std[{j}]"),
                    "need a finite, non-negative standard deviation",
                ));
            }
            jitter(&mut moved, &std, &mut belief.rng);
        }
        belief.particles = moved;
        belief.invalidate();
        Ok(true)
    }

    /// The measurement update alone (with resampling and roughening when
    /// the effective sample size is low). On a model error the belief is
    /// unchanged.
    pub fn correct(&self, belief: &mut ParticleBelief, known: &[f64], z: &[f64]) -> Result<()> {
        self.check_belief(belief)?;
        self.check_measurement(belief, known, z)?;
        let mut ll = vec![0.0; belief.len()];
        self.model
            .log_likelihood_batch(known, &belief.particles, z, &mut ll)?;
        add_and_normalise(
            &mut belief.log_w,
            &ll,
            &mut belief.w,
            "particle measurement update",
        )?;
        belief.invalidate();
        let n = belief.len() as f64;
        if belief.effective_sample_size() < self.settings.resample_threshold * n {
            resample_systematic(belief);
            roughen(belief, self.settings.roughening);
        }
        Ok(())
    }

    fn check_belief(&self, belief: &ParticleBelief) -> Result<()> {
        check_len(
            "particle dimension (the tracking model's uncertain dimension)",
            self.model.layout().uncertain,
            belief.dim,
        )
    }

    fn check_measurement(&self, belief: &ParticleBelief, known: &[f64], z: &[f64]) -> Result<()> {
        check_len("known state", self.model.layout().known, known.len())?;
        let expected = self.model.expected_observation(known, belief.row(0))?;
        check_len("measurement z", expected.len(), z.len())?;
        check_finite("measurement z", z)
    }
}

/// Adds `N(0, std_j²)` to component `j` of every row of `particles`.
fn jitter(particles: &mut [f64], std: &[f64], rng: &mut impl Rng) {
    for row in particles.chunks_exact_mut(std.len()) {
        for (x, s) in row.iter_mut().zip(std) {
            if *s > 0.0 {
                *x += s * rng.sample::<f64, _>(StandardNormal);
            }
        }
    }
}

/// Low-variance (systematic) resampling: `N` evenly spaced pointers with
/// one uniform offset; leaves equal weights. Preserves particle order, so
/// copies of a particle are adjacent.
pub(super) fn resample_systematic(belief: &mut ParticleBelief) {
    let n = belief.len();
    let step = 1.0 / n as f64;
    let mut pointer = belief.rng.random::<f64>() * step;
    let mut out = Vec::with_capacity(belief.particles.len());
    let mut cumulative = 0.0;
    let mut source = 0;
    for _ in 0..n {
        while source + 1 < n && cumulative + belief.w[source] <= pointer {
            cumulative += belief.w[source];
            source += 1;
        }
        out.extend_from_slice(belief.row(source));
        pointer += step;
    }
    belief.particles = out;
    belief.log_w = vec![-(n as f64).ln(); n];
    belief.w = vec![step; n];
    belief.invalidate();
}

/// Roughening (Gordon, Salmond & Smith 1993): jitter by
/// `σ_j = K · E_j · N^{−1/d}`, `E_j` the range of dimension `j`.
pub(super) fn roughen(belief: &mut ParticleBelief, k: f64) {
    if k <= 0.0 {
        return;
    }
    let d = belief.dim;
    let n = belief.len() as f64;
    let std: Vec<f64> = (0..d)
        .map(|j| {
            let column = belief.particles.iter().skip(j).step_by(d);
            let (lo, hi) = column.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            });
            k * (hi - lo) * n.powf(-1.0 / d as f64)
        })
        .collect();
    jitter(&mut belief.particles, &std, &mut belief.rng);
    belief.invalidate();
}

impl<M: TrackingModel> BayesFilter for ParticleFilter<M> {
    type Belief = ParticleBelief;

    /// [`ParticleFilter::predict`] then [`ParticleFilter::correct`] at
    /// `transition.known_after`. The measurement's shape is checked first.
    fn update(
        &self,
        belief: &mut ParticleBelief,
        transition: &Transition<'_>,
        z: &[f64],
    ) -> Result<()> {
        self.check_belief(belief)?;
        self.check_measurement(belief, transition.known_after, z)?;
        self.predict(belief, transition)?;
        self.correct(belief, transition.known_after, z)
    }

    fn layout(&self) -> Option<StateLayout> {
        Some(self.model.layout())
    }

    fn expected_observation(&self, known: &[f64], uncertain: &[f64]) -> Result<DVector<f64>> {
        let layout = self.model.layout();
        check_len("known state", layout.known, known.len())?;
        check_len("uncertain state", layout.uncertain, uncertain.len())?;
        self.model.expected_observation(known, uncertain)
    }
}
