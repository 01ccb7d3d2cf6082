//! The kernel density estimate a particle belief uses for its mode, its
//! density threshold, its divergence and its hypothesis ratio.
//!
//! `p̂(x) = Σ_i w_i Π_j N(x_j; x_ij, h_j²)`: a Gaussian product kernel with
//! one bandwidth per dimension by Silverman's rule of thumb for a
//! `d`-dimensional Gaussian,
//! `h_j = σ_j · (4 / ((d + 2) · n_eff))^{1/(d+4)}`,
//! where `σ_j` is the weighted standard deviation of dimension `j` and
//! `n_eff` the effective sample size. A dimension in which every particle
//! agrees gets `h_j = 1e-9 · max(1, |mean_j|)` so the estimate stays finite.
//!
//! Kernel centres are the particles with positive weight, with identical
//! neighbours (as left by resampling) merged, so the cost of evaluating
//! `p̂` at every particle is `O(U · N · d)` for `U` distinct particles.

use super::super::weights::log_sum_exp;

/// A kernel density estimate over weighted points.
#[derive(Clone, Debug)]
pub(crate) struct Kde {
    dim: usize,
    /// Bandwidth per dimension.
    pub bandwidth: Vec<f64>,
    inv_bandwidth: Vec<f64>,
    /// `−Σ_j ln h_j − (d/2) ln 2π`.
    log_norm: f64,
    /// Distinct kernel centres, row-major.
    centres: Vec<f64>,
    /// Their merged log-weights.
    log_w: Vec<f64>,
}

impl Kde {
    /// The estimate for `particles` (row-major, `dim` wide) with normalised
    /// weights `w` / log-weights `log_w`.
    pub fn new(dim: usize, particles: &[f64], w: &[f64], log_w: &[f64]) -> Self {
        let ess = 1.0 / w.iter().map(|v| v * v).sum::<f64>();
        let factor = (4.0 / ((dim as f64 + 2.0) * ess)).powf(1.0 / (dim as f64 + 4.0));
        let mut bandwidth = Vec::with_capacity(dim);
        for j in 0..dim {
            let column = particles.iter().skip(j).step_by(dim);
            let mean: f64 = column.clone().zip(w).map(|(x, w)| w * x).sum();
            let var: f64 = column
                .zip(w)
                .map(|(x, w)| w * (x - mean) * (x - mean))
                .sum();
            let h = var.max(0.0).sqrt() * factor;
            bandwidth.push(h.max(1e-9 * mean.abs().max(1.0)));
        }
        let inv_bandwidth: Vec<f64> = bandwidth.iter().map(|h| 1.0 / h).collect();
        let log_norm = -bandwidth.iter().map(|h| h.ln()).sum::<f64>()
            - 0.5 * dim as f64 * (2.0 * std::f64::consts::PI).ln();
        let mut centres: Vec<f64> = Vec::with_capacity(particles.len());
        let mut merged: Vec<f64> = Vec::with_capacity(w.len());
        for (row, &lw) in particles.chunks_exact(dim).zip(log_w) {
            if lw == f64::NEG_INFINITY {
                continue;
            }
            let start = centres.len().saturating_sub(dim);
            match merged.last_mut() {
                Some(last) if centres.get(start..) == Some(row) => {
                    *last = log_sum_exp(&[*last, lw]);
                }
                _ => {
                    centres.extend_from_slice(row);
                    merged.push(lw);
                }
            }
        }
        Self {
            dim,
            bandwidth,
            inv_bandwidth,
            log_norm,
            centres,
            log_w: merged,
        }
    }

    /// `ln p̂(x)`, using `buffer` as scratch space.
    pub fn log_density_with(&self, x: &[f64], buffer: &mut Vec<f64>) -> f64 {
        buffer.clear();
        for (c, &lw) in self.centres.chunks_exact(self.dim).zip(&self.log_w) {
            let m2: f64 = c
                .iter()
                .zip(x)
                .zip(&self.inv_bandwidth)
                .map(|((c, x), ih)| {
                    let r = (x - c) * ih;
                    r * r
                })
                .sum();
            buffer.push(lw - 0.5 * m2);
        }
        log_sum_exp(buffer) + self.log_norm
    }

    /// `ln p̂(x)`.
    pub fn log_density(&self, x: &[f64]) -> f64 {
        self.log_density_with(x, &mut Vec::with_capacity(self.log_w.len()))
    }

    /// `ln p̂` at every row of `points`.
    pub fn log_density_at_all(&self, points: &[f64]) -> Vec<f64> {
        let mut buffer = Vec::with_capacity(self.log_w.len());
        points
            .chunks_exact(self.dim)
            .map(|x| self.log_density_with(x, &mut buffer))
            .collect()
    }

    /// The squared Mahalanobis distance `Σ_j ((a_j − b_j) / h_j)²` in bandwidths.
    pub fn bandwidth_distance2(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.inv_bandwidth)
            .map(|((a, b), ih)| {
                let r = (a - b) * ih;
                r * r
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_gaussian_kernel_and_merging() {
        // Two identical particles merge into one kernel of weight 1.
        let lw = [0.5f64.ln(), 0.5f64.ln()];
        let kde = Kde::new(1, &[0.0, 0.0], &[0.5, 0.5], &lw);
        assert_eq!(kde.log_w.len(), 1);
        assert!(kde.log_w[0].abs() < 1e-15);
        // Zero spread: the bandwidth floor.
        assert_eq!(kde.bandwidth, vec![1e-9]);

        let w = [0.25; 4];
        let lw = [0.25f64.ln(); 4];
        let pts = [-1.0, 1.0, -1.0, 1.0];
        let kde = Kde::new(1, &pts, &w, &lw);
        // σ = 1, n_eff = 4, d = 1: h = (4 / 12)^(1/5).
        let h = (1.0f64 / 3.0).powf(0.2);
        assert!((kde.bandwidth[0] - h).abs() < 1e-14);
        // p̂(0) = ½ N(0; −1, h²) + ½ N(0; 1, h²) (non-adjacent duplicates are not merged).
        let expect = (-0.5 / (h * h)).exp() / (h * (2.0 * std::f64::consts::PI).sqrt());
        assert!((kde.log_density(&[0.0]) - expect.ln()).abs() < 1e-12);
        assert!((kde.bandwidth_distance2(&[0.0], &[h]) - 1.0).abs() < 1e-12);
    }
}
