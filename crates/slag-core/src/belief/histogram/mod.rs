//! A histogram belief on a regular [`Grid`] and its Bayes filter.
//!
//! The belief stores normalised **log**-probabilities, one per cell, so a
//! cell whose probability has fallen far below `f64`'s smallest positive
//! number (after many sharp measurements) keeps a finite value and can
//! recover if later measurements favour it. Normalisation is by
//! log-sum-exp and never underflows to all zeros. The linear probabilities
//! are cached alongside.

mod filter;
mod process;
#[cfg(test)]
mod tests;

pub use filter::HistogramFilter;
pub use process::PROCESS_RELATIVE_FLOOR;

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use rand::RngCore;

use super::Belief;
use super::grid::Grid;
use super::weights::{check_sample_args, draw_weighted, ensure_distinct, normalise_log};
use crate::error::{Error, Result, check_finite, check_len};

/// The floor on `ln q` used by [`HistogramBelief::kl_divergence`] for cells
/// to which the other belief gives (almost) no mass: `ln(f64::MIN_POSITIVE)
/// ≈ −708.4`, so a cell with zero mass in `q` costs `p · (ln p + 708.4)`
/// nats instead of `∞`.
pub const KL_LOG_FLOOR: f64 = -708.396_418_532_264_1;

/// A probability distribution over the cells of a [`Grid`].
///
/// Points of the uncertain space are represented by the cell containing
/// them; the mode, samples and region masses use cell centres.
#[derive(Clone, Debug, PartialEq)]
pub struct HistogramBelief {
    grid: Arc<Grid>,
    log_p: Vec<f64>,
    p: Vec<f64>,
}

impl HistogramBelief {
    /// The uniform belief over `grid`.
    pub fn uniform(grid: Arc<Grid>) -> Self {
        let n = grid.cell_count();
        let log_p = vec![-(n as f64).ln(); n];
        let p = vec![1.0 / n as f64; n];
        Self { grid, log_p, p }
    }

    /// The belief with cell probabilities proportional to
    /// `exp(log_density(centre))`. `log_density` may return `−∞` (zero
    /// density); NaN or `+∞` is an [`Error::NonFinite`], and `−∞` everywhere
    /// an [`Error::DegenerateBelief`].
    pub fn from_log_density(
        grid: Arc<Grid>,
        mut log_density: impl FnMut(&[f64]) -> f64,
    ) -> Result<Self> {
        let d = grid.dim();
        let centres = grid.all_centres();
        let log_p: Vec<f64> = centres.chunks_exact(d).map(&mut log_density).collect();
        Self::from_log_probabilities(grid, log_p)
    }

    /// The belief with cell probabilities proportional to `probabilities`
    /// (one per cell, in flat-index order): each must be finite and
    /// non-negative, with a positive sum.
    pub fn from_probabilities(grid: Arc<Grid>, probabilities: Vec<f64>) -> Result<Self> {
        check_len(
            "histogram probabilities (one per grid cell)",
            grid.cell_count(),
            probabilities.len(),
        )?;
        if let Some(i) = probabilities
            .iter()
            .position(|v| !v.is_finite() || *v < 0.0)
        {
            return Err(Error::invalid(
                format!("histogram probabilities[{i}]"),
                format!(
                    "need a finite, non-negative value, got {}",
                    probabilities[i]
                ),
            ));
        }
        let log_p = probabilities.iter().map(|v| v.ln()).collect();
        Self::from_log_probabilities(grid, log_p)
    }

    /// The belief with cell log-probabilities `log_probabilities` up to a
    /// shared constant (one per cell; finite or `−∞`).
    pub fn from_log_probabilities(
        grid: Arc<Grid>,
        mut log_probabilities: Vec<f64>,
    ) -> Result<Self> {
        check_len(
            "histogram log-probabilities (one per grid cell)",
            grid.cell_count(),
            log_probabilities.len(),
        )?;
        let mut p = vec![0.0; log_probabilities.len()];
        normalise_log(
            &mut log_probabilities,
            &mut p,
            "histogram log-probabilities",
        )?;
        Ok(Self {
            grid,
            log_p: log_probabilities,
            p,
        })
    }

    /// The grid the belief lives on.
    pub fn grid(&self) -> &Arc<Grid> {
        &self.grid
    }

    /// Cell probabilities in flat-index order (sum to 1).
    pub fn probabilities(&self) -> &[f64] {
        &self.p
    }

    /// Normalised cell log-probabilities in flat-index order.
    pub fn log_probabilities(&self) -> &[f64] {
        &self.log_p
    }

    /// The flat index of the most probable cell (the first one on ties).
    pub fn map_index(&self) -> usize {
        let mut best = 0;
        for (i, &l) in self.log_p.iter().enumerate() {
            if l > self.log_p[best] {
                best = i;
            }
        }
        best
    }

    /// The probability of the cell containing `point` (0 outside the grid).
    pub fn probability_at(&self, point: &[f64]) -> f64 {
        self.grid
            .index_of(point)
            .and_then(|i| self.p.get(i).copied())
            .unwrap_or(0.0)
    }

    /// The marginal over dimension `dim`: one probability per bin of that axis.
    pub fn marginal(&self, dim: usize) -> Result<Vec<f64>> {
        if dim >= self.grid.dim() {
            return Err(Error::invalid(
                "dim",
                format!("{dim} is out of range for a {}-D grid", self.grid.dim()),
            ));
        }
        let mut out = vec![0.0; self.grid.bins()[dim]];
        let p = &self.p;
        self.grid.for_each_cell(|i, index, _| {
            if let (Some(o), Some(&p)) = (out.get_mut(index[dim]), p.get(i)) {
                *o += p;
            }
        });
        Ok(out)
    }

    /// Every dimension's marginal, in one pass over the cells (each equal
    /// to [`HistogramBelief::marginal`] of its dimension, bit for bit).
    pub fn marginals(&self) -> Vec<Vec<f64>> {
        let mut out: Vec<Vec<f64>> = self.grid.bins().iter().map(|&n| vec![0.0; n]).collect();
        let p = &self.p;
        self.grid.for_each_cell(|i, index, _| {
            if let Some(&p) = p.get(i) {
                for (o, &k) in out.iter_mut().zip(index) {
                    if let Some(o) = o.get_mut(k) {
                        *o += p;
                    }
                }
            }
        });
        out
    }

    /// The probability in the cells on the grid's boundary (first or last
    /// bin along some axis): a diagnostic of a grid that does not hold the
    /// truth. Where the measurements point outside the grid the belief
    /// piles up on its edge, and this rises towards 1 (a uniform belief
    /// has the boundary cells' share, e.g. `2 / n` on `n` bins in 1-D).
    /// An axis of one or two bins is all boundary.
    pub fn edge_mass(&self) -> f64 {
        let bins = self.grid.bins();
        let p = &self.p;
        let mut mass = 0.0;
        self.grid.for_each_cell(|i, index, _| {
            let on_edge = index.iter().zip(bins).any(|(&k, &n)| k == 0 || k + 1 == n);
            if on_edge && let Some(&p) = p.get(i) {
                mass += p;
            }
        });
        mass
    }

    /// The mean over cell centres.
    pub fn mean(&self) -> DVector<f64> {
        let d = self.grid.dim();
        let mut mean = DVector::zeros(d);
        for (j, marginal) in self.marginals().iter().enumerate() {
            mean[j] = marginal
                .iter()
                .enumerate()
                .map(|(k, p)| p * self.grid.axis_centre(j, k))
                .sum();
        }
        mean
    }

    /// The covariance over cell centres (the within-cell spread, `width²/12`
    /// per dimension, is not included).
    pub fn covariance(&self) -> DMatrix<f64> {
        let d = self.grid.dim();
        let mean = self.mean();
        let mut cov = DMatrix::zeros(d, d);
        let mut x = vec![0.0; d];
        for (i, &p) in self.p.iter().enumerate() {
            if p == 0.0 {
                continue;
            }
            for (j, xj) in x.iter_mut().enumerate() {
                *xj = self.grid.axis_centre(j, self.grid.axis_index(i, j)) - mean[j];
            }
            for a in 0..d {
                for b in 0..d {
                    cov[(a, b)] += p * x[a] * x[b];
                }
            }
        }
        cov
    }

    /// The centre of cell `index` (which must be valid).
    fn centre_of(&self, index: usize) -> DVector<f64> {
        self.grid
            .centre(index)
            .unwrap_or_else(|_| DVector::zeros(self.grid.dim()))
    }

    /// Whether `other` is this belief's grid (the same `Arc`, or an equal grid).
    fn same_grid(&self, other: &Arc<Grid>) -> bool {
        Arc::ptr_eq(&self.grid, other) || *self.grid == **other
    }
}

impl Belief for HistogramBelief {
    fn dim(&self) -> usize {
        self.grid.dim()
    }

    /// The centre of the most probable cell.
    fn mode(&self) -> DVector<f64> {
        self.centre_of(self.map_index())
    }

    /// Draws cells with `p ≥ ε · p_max` in proportion to `p` and returns
    /// their centres. **Distinctness rule:** if every draw is the mode cell
    /// while another cell is above the threshold, the last draw is replaced
    /// by the most probable other eligible cell.
    fn sample(
        &self,
        count: usize,
        min_relative_density: f64,
        rng: &mut dyn RngCore,
    ) -> Result<Vec<DVector<f64>>> {
        check_sample_args(count, min_relative_density)?;
        let mode = self.map_index();
        let threshold = min_relative_density.ln() + self.log_p[mode];
        let eligible: Vec<usize> = (0..self.log_p.len())
            .filter(|&i| self.log_p[i] >= threshold)
            .collect();
        let alternative = eligible
            .iter()
            .copied()
            .filter(|&i| i != mode)
            .reduce(|a, b| if self.log_p[b] > self.log_p[a] { b } else { a });
        let mut draws = draw_weighted(&self.p, &eligible, count, rng);
        ensure_distinct(&mut draws, |i| i == mode, alternative);
        Ok(draws.into_iter().map(|i| self.centre_of(i)).collect())
    }

    /// `Σ_i p_i (ln p_i − max(ln q_i, KL_LOG_FLOOR))` over the cells with
    /// `p_i > 0`, clamped at 0 (the floor can only lower the sum, by at most
    /// `cells · e^{−708}`). Errors if the grids differ.
    fn kl_divergence(&self, other: &Self) -> Result<f64> {
        if !self.same_grid(&other.grid) {
            return Err(Error::invalid(
                "kl_divergence other",
                "the two histogram beliefs live on different grids",
            ));
        }
        let kl: f64 = self
            .p
            .iter()
            .zip(self.log_p.iter().zip(&other.log_p))
            .filter(|(p, _)| **p > 0.0)
            .map(|(p, (lp, lq))| p * (lp - lq.max(KL_LOG_FLOOR)))
            .sum();
        Ok(kl.max(0.0))
    }

    /// The mass of the cells whose centre satisfies `inside`.
    fn mass_where(&self, inside: &mut dyn FnMut(&[f64]) -> bool) -> f64 {
        let mut mass = 0.0;
        let p = &self.p;
        self.grid.for_each_cell(|i, _, centre| {
            if let Some(&p) = p.get(i)
                && p > 0.0
                && inside(centre)
            {
                mass += p;
            }
        });
        mass
    }

    /// `p(cell containing h) / max over the other cells`: 0 if `h` is
    /// outside the grid, `∞` if no other cell has mass. Errors if `h` has
    /// the wrong length or is not finite.
    fn hypothesis_ratio(&self, hypothesis: &[f64]) -> Result<f64> {
        check_len(
            "hypothesis (one coordinate per belief dimension)",
            self.grid.dim(),
            hypothesis.len(),
        )?;
        check_finite("hypothesis", hypothesis)?;
        let Some(h) = self.grid.index_of(hypothesis) else {
            return Ok(0.0);
        };
        let other = self
            .log_p
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != h)
            .fold(f64::NEG_INFINITY, |m, (_, &l)| m.max(l));
        Ok(match self.log_p.get(h) {
            Some(&lh) if other == f64::NEG_INFINITY => {
                if lh == f64::NEG_INFINITY {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
            Some(&lh) => (lh - other).exp(),
            None => 0.0,
        })
    }
}
