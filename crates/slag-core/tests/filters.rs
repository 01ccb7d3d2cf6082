//! The histogram and particle filters against independent truth: a
//! brute-force Bayes posterior on the step-edge domain, closed-form
//! Gaussian posteriors on a 4-D grid, and exact moments of the process update.
//!
//! This file holds the shared fixtures; the tests live in `filters/`.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::sync::Arc;

use nalgebra::{DVector, dvector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use slag_core::Error;
use slag_core::belief::{
    BayesFilter, Belief, Grid, HistogramBelief, HistogramFilter, ParticleBelief, ParticleFilter,
    ParticleFilterSettings, TrackingModel, Transition,
};
use slag_core::model::StateLayout;

#[path = "filters/errors.rs"]
mod errors;
#[path = "filters/grid_4d.rs"]
mod grid_4d;
#[path = "filters/negligible.rs"]
mod negligible;
#[path = "filters/outliers.rs"]
mod outliers;
#[path = "filters/particle.rs"]
mod particle;
#[path = "filters/process.rs"]
mod process;
#[path = "filters/step_edge.rs"]
mod step_edge;

// ---------------------------------------------------------------- fixtures

const EDGE_NOISE: f64 = 0.01;
const TRUE_EDGE: f64 = 0.07;

fn edge_h(q: f64, e: f64) -> f64 {
    0.6 - 0.3 / (1.0 + (-(q - e) / 0.01).exp())
}

/// The step-edge domain: known sensor position q, uncertain static edge e.
#[derive(Debug)]
struct StepEdge;

impl TrackingModel for StepEdge {
    fn layout(&self) -> StateLayout {
        StateLayout::new(1, 1)
    }
    fn expected_observation(&self, known: &[f64], e: &[f64]) -> slag_core::Result<DVector<f64>> {
        Ok(dvector![edge_h(known[0], e[0])])
    }
    fn log_likelihood(&self, known: &[f64], e: &[f64], z: &[f64]) -> slag_core::Result<f64> {
        let r = (z[0] - edge_h(known[0], e[0])) / EDGE_NOISE;
        Ok(-0.5 * r * r)
    }
}

/// `ln N(x; mean, std²)`.
fn log_normal(x: f64, mean: f64, std: f64) -> f64 {
    let r = (x - mean) / std;
    -0.5 * r * r - std.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln()
}

/// The prior over e: ½ N(−0.1, 0.03²) + ½ N(0.1, 0.03²), in log space.
fn edge_log_prior(e: f64) -> f64 {
    let (a, b) = (log_normal(e, -0.1, 0.03), log_normal(e, 0.1, 0.03));
    let m = a.max(b);
    m + (0.5 * (a - m).exp() + 0.5 * (b - m).exp()).ln()
}

/// 30 (q, z) pairs: q sweeps −0.3 → 0.3, z = h(q, 0.07) + N(0, 0.01²), seeded.
fn edge_observations() -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(20_100_613);
    (0..30)
        .map(|t| {
            let q = -0.3 + 0.6 * t as f64 / 29.0;
            let noise: f64 = StandardNormal.sample(&mut rng);
            (q, edge_h(q, TRUE_EDGE) + EDGE_NOISE * noise)
        })
        .collect()
}

/// Brute-force posterior probabilities at `points` (prior density × Π
/// likelihoods, in log space, normalised over the points).
fn brute_force_posterior(points: &[f64], observations: &[(f64, f64)]) -> Vec<f64> {
    let log_post: Vec<f64> = points
        .iter()
        .map(|&e| {
            let ll: f64 = observations
                .iter()
                .map(|&(q, z)| -0.5 * ((z - edge_h(q, e)) / EDGE_NOISE).powi(2))
                .sum();
            edge_log_prior(e) + ll
        })
        .collect();
    let max = log_post.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = log_post.iter().map(|l| (l - max).exp()).collect();
    let total: f64 = w.iter().sum();
    w.iter().map(|v| v / total).collect()
}

/// Asserts that a histogram on [`edge_grid`] is the brute-force posterior
/// at its cell centres (to 1e-9 per cell); returns that posterior.
fn assert_brute_force_posterior(belief: &HistogramBelief, observations: &[(f64, f64)]) -> Vec<f64> {
    let centres: Vec<f64> = (0..200)
        .map(|i| -0.25 + (i as f64 + 0.5) * 0.0025)
        .collect();
    let truth = brute_force_posterior(&centres, observations);
    let worst = belief
        .probabilities()
        .iter()
        .zip(&truth)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "max |p − p_true| = {worst:e}");
    truth
}

/// Runs `filter` over the observation sequence (the sensor moves between
/// measurements; the world is static).
fn run_edge<F: BayesFilter>(filter: &F, belief: &mut F::Belief, observations: &[(f64, f64)]) {
    let mut previous = observations[0].0;
    for &(q, z) in observations {
        let (before, after, action) = ([previous], [q], [q - previous]);
        let step = Transition {
            known_before: &before,
            action: &action,
            known_after: &after,
        };
        filter.update(belief, &step, &[z]).unwrap();
        previous = q;
    }
}

fn edge_grid() -> Arc<Grid> {
    Arc::new(Grid::new(vec![-0.25], vec![0.25], vec![200]).unwrap())
}

fn moments(points: &[f64], p: &[f64]) -> (f64, f64) {
    let mean: f64 = points.iter().zip(p).map(|(x, p)| x * p).sum();
    let var: f64 = points
        .iter()
        .zip(p)
        .map(|(x, p)| p * (x - mean).powi(2))
        .sum();
    (mean, var.sqrt())
}

/// A world that moves by the action (`x' = x + u`), with optional process noise.
struct Shift {
    dim: usize,
    noise: Option<Vec<f64>>,
}

impl TrackingModel for Shift {
    fn layout(&self) -> StateLayout {
        StateLayout::new(0, self.dim)
    }
    fn expected_observation(&self, _: &[f64], x: &[f64]) -> slag_core::Result<DVector<f64>> {
        Ok(DVector::from_column_slice(x))
    }
    fn log_likelihood(&self, _: &[f64], x: &[f64], z: &[f64]) -> slag_core::Result<f64> {
        Ok(-0.5
            * x.iter()
                .zip(z)
                .map(|(x, z)| (x - z).powi(2) / 1e-4)
                .sum::<f64>())
    }
    fn propagate(&self, t: &Transition<'_>, x: &[f64], out: &mut [f64]) -> slag_core::Result<bool> {
        for ((o, x), u) in out.iter_mut().zip(x).zip(t.action) {
            *o = x + u;
        }
        Ok(true)
    }
    fn process_noise_std(&self) -> Option<Vec<f64>> {
        self.noise.clone()
    }
}

fn moved_by(action: &[f64]) -> Transition<'_> {
    Transition {
        known_before: &[],
        action,
        known_after: &[],
    }
}

/// 500 particles uniform on the step-edge interval, seeded.
fn edge_particles(seed: u64) -> ParticleBelief {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x: Vec<f64> = (0..500)
        .map(|_| -0.25 + 0.5 * rand::Rng::random::<f64>(&mut rng))
        .collect();
    ParticleBelief::new(1, x, seed).unwrap()
}
