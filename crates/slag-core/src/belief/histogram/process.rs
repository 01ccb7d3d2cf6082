//! The histogram's process update: moving mass with the world, then blurring
//! it by the process noise.
//!
//! * **Splatting.** Each cell's mass is carried to its propagated centre and
//!   shared among the `2^d` cells around that point with multilinear
//!   (cloud-in-cell) weights. Mass is conserved and, away from the
//!   boundary, so is the mean: the weights reproduce the point exactly.
//!   A point outside the grid is clamped onto the nearest boundary cell
//!   centres (its mass piles up in the boundary cells rather than being lost).
//! * **Blur.** A separable Gaussian per dimension, with `σ` measured in
//!   bins. The kernel is truncated at `r = max(1, ⌈3σ⌉)` bins and
//!   normalised; its width parameter is tuned (by bisection) so that the
//!   truncated, discrete kernel has variance exactly `σ²` — a plain sampled
//!   Gaussian truncated at 3σ under-spreads by ~3% (more below one bin).
//!   Dimensions with `σ < 0.1` bins are skipped. Kernel mass that falls
//!   past the boundary is kept in the boundary cell, so mass is conserved.

use super::super::grid::Grid;
use crate::error::{Error, Result};

/// Cells whose mass is below this fraction of the most probable cell's are
/// not moved by the process update, and every cell that had mass is held at
/// least at this fraction afterwards (so none is lost to underflow).
pub const PROCESS_RELATIVE_FLOOR: f64 = 1e-200;

/// Dimensions whose noise is below this many bins are not blurred.
pub(crate) const MIN_BLUR_BINS: f64 = 0.1;

/// A symmetric 1-D blur kernel along one grid dimension.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BlurKernel {
    /// The grid dimension it acts along.
    pub dim: usize,
    /// Half-width in bins.
    pub radius: usize,
    /// `2 · radius + 1` weights summing to 1, offset `−radius` first.
    pub weights: Vec<f64>,
}

impl BlurKernel {
    /// The kernel for a noise of `sigma_bins` bins along a dimension of
    /// `bins` cells (`None` below [`MIN_BLUR_BINS`], or with a single bin).
    /// The radius is capped at `bins − 1` (an offset that long already
    /// reaches the boundary from every cell); a noise too wide for the grid
    /// to hold its variance gets the widest kernel, close to uniform.
    pub fn new(dim: usize, sigma_bins: f64, bins: usize) -> Option<Self> {
        if sigma_bins.is_nan() || sigma_bins < MIN_BLUR_BINS || !sigma_bins.is_finite() || bins < 2
        {
            return None;
        }
        let radius = ((3.0 * sigma_bins).ceil().min(bins as f64) as usize).clamp(1, bins - 1);
        let target = sigma_bins * sigma_bins;
        // Variance of the truncated discrete kernel grows monotonically with
        // its width parameter, from 0 to radius(radius+1)/3 > target.
        let (mut lo, mut hi) = (1e-3_f64, 100.0 * sigma_bins.max(1.0));
        for _ in 0..200 {
            let mid = (lo * hi).sqrt();
            if kernel_variance(radius, mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi / lo < 1.0 + 1e-15 {
                break;
            }
        }
        let weights = kernel_weights(radius, (lo * hi).sqrt());
        Some(Self {
            dim,
            radius,
            weights,
        })
    }

    /// The kernel's variance in bins².
    #[cfg(test)]
    pub fn variance(&self) -> f64 {
        let r = self.radius as f64;
        self.weights
            .iter()
            .enumerate()
            .map(|(k, w)| w * (k as f64 - r).powi(2))
            .sum()
    }
}

fn kernel_weights(radius: usize, width: f64) -> Vec<f64> {
    let r = radius as f64;
    let mut w: Vec<f64> = (0..=2 * radius)
        .map(|k| (-(k as f64 - r).powi(2) / (2.0 * width * width)).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter_mut().for_each(|v| *v /= sum);
    w
}

fn kernel_variance(radius: usize, width: f64) -> f64 {
    let r = radius as f64;
    kernel_weights(radius, width)
        .iter()
        .enumerate()
        .map(|(k, w)| w * (k as f64 - r).powi(2))
        .sum()
}

/// The blur kernels for process noise `std` (one standard deviation per
/// grid dimension, in the grid's units). Errors on a wrong length or a
/// negative or non-finite value.
pub(crate) fn blur_kernels(grid: &Grid, std: &[f64]) -> Result<Vec<BlurKernel>> {
    crate::error::check_len(
        "process_noise_std (one per uncertain component)",
        grid.dim(),
        std.len(),
    )?;
    let mut kernels = Vec::new();
    for (j, ((&s, &w), &n)) in std.iter().zip(grid.widths()).zip(grid.bins()).enumerate() {
        if !(s.is_finite() && s >= 0.0) {
            return Err(Error::invalid(
                format!("process_noise_std[{j}]"),
                format!("need a finite, non-negative standard deviation, got {s}"),
            ));
        }
        kernels.extend(BlurKernel::new(j, s / w, n));
    }
    Ok(kernels)
}

/// Scratch space for [`splat`].
#[derive(Clone, Debug, Default)]
pub(crate) struct SplatScratch {
    /// Corner weights and flat indices of the cell being splatted.
    corners: Vec<(f64, usize)>,
    inv_widths: Vec<f64>,
}

/// Adds the mass `mass_in[i]` of every cell, moved to the point
/// `moved[i·d .. (i+1)·d]`, into `mass_out` by multilinear splatting.
/// Cells with mass at or below `cutoff` are skipped.
pub(crate) fn splat(
    grid: &Grid,
    moved: &[f64],
    mass_in: &[f64],
    cutoff: f64,
    mass_out: &mut [f64],
    scratch: &mut SplatScratch,
) {
    let d = grid.dim();
    let (lower, bins, strides) = (grid.lower(), grid.bins(), grid.strides());
    scratch.inv_widths.clear();
    scratch
        .inv_widths
        .extend(grid.widths().iter().map(|w| 1.0 / w));
    let corners = &mut scratch.corners;
    mass_out.iter_mut().for_each(|m| *m = 0.0);
    for (y, &m) in moved.chunks_exact(d).zip(mass_in) {
        if m <= cutoff {
            continue;
        }
        corners.clear();
        corners.push((m, 0));
        for j in 0..d {
            let top = bins[j] - 1;
            // Continuous bin coordinate: cell k's centre is at k.
            let c = ((y[j] - lower[j]) * scratch.inv_widths[j] - 0.5).clamp(0.0, top as f64);
            // `c ≥ 0`, so truncation is the floor (and cheaper than `f64::floor`).
            let k0 = (c as usize).min(top.saturating_sub(1));
            let frac = c - k0 as f64;
            let base = k0 * strides[j];
            if frac > 0.0 {
                // Each corner so far splits into a lower and an upper one.
                let half = corners.len();
                for k in 0..half {
                    let (w, index) = corners[k];
                    corners[k] = (w * (1.0 - frac), index + base);
                    corners.push((w * frac, index + base + strides[j]));
                }
            } else {
                corners.iter_mut().for_each(|(_, index)| *index += base);
            }
        }
        for &(w, index) in corners.iter() {
            if let Some(o) = mass_out.get_mut(index) {
                *o += w;
            }
        }
    }
}

/// Convolves `input` with `kernel` along its dimension into `output`
/// (boundary mass kept in the boundary cells).
pub(crate) fn blur_axis(grid: &Grid, kernel: &BlurKernel, input: &[f64], output: &mut [f64]) {
    let stride = grid.strides()[kernel.dim];
    let top = grid.bins()[kernel.dim] as isize - 1;
    let radius = kernel.radius as isize;
    output.iter_mut().for_each(|m| *m = 0.0);
    for (i, &v) in input.iter().enumerate() {
        if v == 0.0 {
            continue;
        }
        let k = grid.axis_index(i, kernel.dim) as isize;
        let base = i - k as usize * stride;
        for (o, &w) in kernel.weights.iter().enumerate() {
            let t = (k + o as isize - radius).clamp(0, top) as usize;
            if let Some(out) = output.get_mut(base + t * stride) {
                *out += v * w;
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn kernel_variance_is_matched() {
        for sigma in [0.1, 0.3, 0.7, 1.0, 2.5, 6.0] {
            let k = BlurKernel::new(0, sigma, 100).unwrap();
            assert!((k.weights.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            assert!(
                (k.variance() - sigma * sigma).abs() < 1e-12 * sigma.max(1.0),
                "σ = {sigma}"
            );
            assert!(k.radius as f64 >= 3.0 * sigma);
        }
        assert!(BlurKernel::new(0, 0.05, 100).is_none());
        assert!(BlurKernel::new(0, f64::NAN, 100).is_none());
        assert!(BlurKernel::new(0, 1.0, 1).is_none());
        // Far wider than the grid: capped, still normalised.
        let wide = BlurKernel::new(0, 1e12, 5).unwrap();
        assert_eq!(wide.radius, 4);
        assert!((wide.weights.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn splat_of_an_interior_point_is_exact() {
        let grid = Grid::new(vec![0.0, 0.0], vec![4.0, 3.0], vec![4, 3]).unwrap();
        let mut out = vec![0.0; 12];
        // Point (1.75, 1.0): bin coordinates (1.25, 0.5).
        splat(
            &grid,
            &[1.75, 1.0],
            &[2.0],
            0.0,
            &mut out,
            &mut SplatScratch::default(),
        );
        assert!((out[3] - 2.0 * 0.75 * 0.5).abs() < 1e-15); // cell (1, 0)
        assert!((out[7] - 2.0 * 0.25 * 0.5).abs() < 1e-15); // cell (2, 1)
        assert!((out.iter().sum::<f64>() - 2.0).abs() < 1e-15);
        // Outside: clamped to the corner cell.
        splat(
            &grid,
            &[-5.0, 9.0],
            &[1.0],
            0.0,
            &mut out,
            &mut SplatScratch::default(),
        );
        assert_eq!(out[2], 1.0); // cell (0, 2)
    }

    #[test]
    fn blur_keeps_boundary_mass() {
        let grid = Grid::new(vec![0.0], vec![5.0], vec![5]).unwrap();
        let kernel = BlurKernel::new(0, 1.0, 5).unwrap();
        let mut out = vec![0.0; 5];
        blur_axis(&grid, &kernel, &[1.0, 0.0, 0.0, 0.0, 0.0], &mut out);
        assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(blur_kernels(&grid, &[-1.0]).is_err());
        assert!(blur_kernels(&grid, &[1.0, 1.0]).is_err());
    }
}
