//! A weighted-particle belief and its Bayes filter (sequential importance
//! resampling with roughening).
//!
//! The belief carries its own random number generator (ChaCha8, seeded at
//! construction): the filter draws resampling pointers, roughening jitter
//! and process noise from it, so a filter's `update` stays `&self`, the same
//! seed and inputs always give the same beliefs, and a clone of a belief
//! reproduces the original's future exactly.
//!
//! Densities (for the mode, the sample threshold, the divergence and the
//! hypothesis ratio) come from a Gaussian kernel density estimate with
//! Silverman bandwidths (see [`ParticleBelief::bandwidth`]), computed on
//! first use after each update and cached; it costs `O(N²·d)`.

mod filter;
mod kde;
#[cfg(test)]
mod tests;

pub use filter::{ParticleFilter, ParticleFilterSettings};

use std::sync::OnceLock;

use nalgebra::{DMatrix, DVector};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::Belief;
use super::weights::{check_sample_args, draw_weighted, ensure_distinct, normalise_log};
use crate::error::{Error, Result, check_finite};
use kde::Kde;

/// A distribution represented by `N` weighted particles in `d` dimensions.
#[derive(Clone, Debug)]
pub struct ParticleBelief {
    dim: usize,
    /// Row-major, `N × dim`.
    particles: Vec<f64>,
    /// Normalised log-weights.
    log_w: Vec<f64>,
    /// `exp(log_w)`.
    w: Vec<f64>,
    rng: ChaCha8Rng,
    /// The KDE and `ln p̂` at each particle, built on first use.
    kde: OnceLock<(Kde, Vec<f64>)>,
}

impl ParticleBelief {
    /// Equally weighted particles (`particles` row-major, `dim` values per
    /// particle), with the belief's random stream seeded by `seed`. Errors
    /// if `dim == 0`, there are no particles, the length is not a multiple
    /// of `dim`, or a value is not finite.
    pub fn new(dim: usize, particles: Vec<f64>, seed: u64) -> Result<Self> {
        let n = particles.len().checked_div(dim).unwrap_or(0);
        Self::with_log_weights(dim, particles, vec![0.0; n], seed)
    }

    /// Weighted particles: `log_weights` (one per particle, finite or
    /// `−∞`, not all `−∞`) up to a shared constant.
    pub fn with_log_weights(
        dim: usize,
        particles: Vec<f64>,
        mut log_weights: Vec<f64>,
        seed: u64,
    ) -> Result<Self> {
        if dim == 0 {
            return Err(Error::invalid(
                "dim",
                "a particle belief needs at least one dimension",
            ));
        }
        if particles.is_empty() || !particles.len().is_multiple_of(dim) {
            return Err(Error::invalid(
                "particles",
                format!(
                    "need a positive multiple of dim = {dim} values, got {}",
                    particles.len()
                ),
            ));
        }
        check_finite("particles", &particles)?;
        let n = particles.len() / dim;
        crate::error::check_len(
            "particle log-weights (one per particle)",
            n,
            log_weights.len(),
        )?;
        let mut w = vec![0.0; n];
        normalise_log(&mut log_weights, &mut w, "particle log-weights")?;
        Ok(Self {
            dim,
            particles,
            log_w: log_weights,
            w,
            rng: ChaCha8Rng::seed_from_u64(seed),
            kde: OnceLock::new(),
        })
    }

    /// The number of particles `N`.
    pub fn len(&self) -> usize {
        self.w.len()
    }

    /// Always `false`: a belief has at least one particle.
    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    /// The particles, row-major (`N × dim`).
    pub fn particles(&self) -> &[f64] {
        &self.particles
    }

    /// Particle `i`, if it exists.
    pub fn particle(&self, i: usize) -> Option<&[f64]> {
        let start = i.checked_mul(self.dim)?;
        self.particles.get(start..start.checked_add(self.dim)?)
    }

    /// Normalised weights (sum to 1).
    pub fn weights(&self) -> &[f64] {
        &self.w
    }

    /// Normalised log-weights.
    pub fn log_weights(&self) -> &[f64] {
        &self.log_w
    }

    /// The effective sample size `1 / Σ w_i²` (between 1 and `N`).
    pub fn effective_sample_size(&self) -> f64 {
        1.0 / self.w.iter().map(|w| w * w).sum::<f64>()
    }

    /// The weighted mean.
    pub fn mean(&self) -> DVector<f64> {
        let mut mean = DVector::zeros(self.dim);
        for (row, w) in self.particles.chunks_exact(self.dim).zip(&self.w) {
            for (m, x) in mean.iter_mut().zip(row) {
                *m += w * x;
            }
        }
        mean
    }

    /// The weighted covariance `Σ_i w_i (x_i − x̄)(x_i − x̄)ᵀ`.
    pub fn covariance(&self) -> DMatrix<f64> {
        let mean = self.mean();
        let mut cov = DMatrix::zeros(self.dim, self.dim);
        for (row, w) in self.particles.chunks_exact(self.dim).zip(&self.w) {
            let r = DVector::from_column_slice(row) - &mean;
            cov += *w * &r * r.transpose();
        }
        cov
    }

    /// The KDE bandwidth per dimension (Silverman's rule of thumb,
    /// `h_j = σ_j (4 / ((d + 2) n_eff))^{1/(d+4)}` with the weighted
    /// standard deviation `σ_j` and effective sample size `n_eff`).
    pub fn bandwidth(&self) -> &[f64] {
        &self.kde().0.bandwidth
    }

    /// `ln p̂(x)` of the kernel density estimate (`−∞` if `x` has the wrong length).
    pub fn log_density(&self, x: &[f64]) -> f64 {
        if x.len() == self.dim {
            self.kde().0.log_density(x)
        } else {
            f64::NEG_INFINITY
        }
    }

    /// Restarts the belief's random stream from `seed`.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }

    fn kde(&self) -> &(Kde, Vec<f64>) {
        self.kde.get_or_init(|| {
            let kde = Kde::new(self.dim, &self.particles, &self.w, &self.log_w);
            let at = kde.log_density_at_all(&self.particles);
            (kde, at)
        })
    }

    /// The index of the positive-weight particle of highest KDE density.
    fn mode_index(&self) -> usize {
        let at = &self.kde().1;
        let mut best: Option<usize> = None;
        for (i, (&d, &w)) in at.iter().zip(&self.w).enumerate() {
            if w > 0.0 && best.is_none_or(|b| d > at[b]) {
                best = Some(i);
            }
        }
        best.unwrap_or(0)
    }

    fn row(&self, i: usize) -> &[f64] {
        self.particle(i).unwrap_or_default()
    }

    /// Drops the cached density estimate (after particles or weights changed).
    fn invalidate(&mut self) {
        self.kde = OnceLock::new();
    }
}

impl Belief for ParticleBelief {
    fn dim(&self) -> usize {
        self.dim
    }

    /// The particle with the highest kernel density estimate.
    fn mode(&self) -> DVector<f64> {
        DVector::from_column_slice(self.row(self.mode_index()))
    }

    /// Draws particles in proportion to their weight among those whose KDE
    /// density is at least `ε` times the mode's. **Distinctness rule:** if
    /// every draw sits at the mode while an eligible particle elsewhere
    /// exists, the last draw is replaced by the eligible particle of
    /// highest density that differs from the mode.
    fn sample(
        &self,
        count: usize,
        min_relative_density: f64,
        rng: &mut dyn RngCore,
    ) -> Result<Vec<DVector<f64>>> {
        check_sample_args(count, min_relative_density)?;
        let at = &self.kde().1;
        let mode = self.mode_index();
        let mode_row = self.row(mode);
        let threshold = min_relative_density.ln() + at.get(mode).copied().unwrap_or(0.0);
        let eligible: Vec<usize> = (0..self.len())
            .filter(|&i| self.w[i] > 0.0 && at[i] >= threshold)
            .collect();
        let alternative = eligible
            .iter()
            .copied()
            .filter(|&i| self.row(i) != mode_row)
            .reduce(|a, b| if at[b] > at[a] { b } else { a });
        let mut draws = draw_weighted(&self.w, &eligible, count, rng);
        ensure_distinct(&mut draws, |i| self.row(i) == mode_row, alternative);
        Ok(draws
            .into_iter()
            .map(|i| DVector::from_column_slice(self.row(i)))
            .collect())
    }

    /// The plug-in (resubstitution) estimate
    /// `Σ_i w_i (ln p̂(x_i) − ln q̂(x_i))` over this belief's particles,
    /// with `p̂`, `q̂` the two beliefs' KDEs (each with its own bandwidth).
    /// It is biased (the KDEs smooth both beliefs) and clamped at 0; it is
    /// exactly 0 for identical beliefs. Errors if the dimensions differ.
    fn kl_divergence(&self, other: &Self) -> Result<f64> {
        crate::error::check_len("kl_divergence other (dimension)", self.dim, other.dim)?;
        let at = &self.kde().1;
        let other_kde = &other.kde().0;
        let mut buffer = Vec::new();
        let mut kl = 0.0;
        for ((row, &w), &lp) in self.particles.chunks_exact(self.dim).zip(&self.w).zip(at) {
            if w > 0.0 {
                kl += w * (lp - other_kde.log_density_with(row, &mut buffer));
            }
        }
        Ok(kl.max(0.0))
    }

    /// The total weight of the particles for which `inside` holds.
    fn mass_where(&self, inside: &mut dyn FnMut(&[f64]) -> bool) -> f64 {
        self.particles
            .chunks_exact(self.dim)
            .zip(&self.w)
            .filter(|(row, w)| **w > 0.0 && inside(row))
            .map(|(_, w)| w)
            .sum()
    }

    /// `p̂(h) / max p̂(x_i)` over the positive-weight particles more than one
    /// bandwidth from `h` (`Σ_j ((x_ij − h_j)/h_j)² > 1`); `∞` if there are
    /// none. Errors if `h` has the wrong length or is not finite.
    fn hypothesis_ratio(&self, hypothesis: &[f64]) -> Result<f64> {
        crate::error::check_len(
            "hypothesis (one coordinate per belief dimension)",
            self.dim,
            hypothesis.len(),
        )?;
        check_finite("hypothesis", hypothesis)?;
        let (kde, at) = self.kde();
        let other = self
            .particles
            .chunks_exact(self.dim)
            .zip(&self.w)
            .zip(at)
            .filter(|((row, w), _)| **w > 0.0 && kde.bandwidth_distance2(row, hypothesis) > 1.0)
            .fold(f64::NEG_INFINITY, |m, (_, &d)| m.max(d));
        if other == f64::NEG_INFINITY {
            return Ok(f64::INFINITY);
        }
        Ok((kde.log_density(hypothesis) - other).exp())
    }
}
