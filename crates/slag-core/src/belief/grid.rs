//! An N-dimensional regular grid: the support of a [`HistogramBelief`](super::HistogramBelief).
//!
//! Cells are numbered by a flat index in row-major order (the **last**
//! dimension varies fastest): the cell with per-dimension bin indices
//! `(k_0, …, k_{d-1})` has flat index `Σ_j k_j · stride_j` with
//! `stride_{d-1} = 1` and `stride_j = stride_{j+1} · bins_{j+1}`.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_len};

/// The most cells a [`Grid`] may have (2²⁶ ≈ 67 million). A histogram
/// keeps several values per cell (its centre's coordinates, the
/// probability and its log), so a larger grid is refused as a typo rather
/// than left to abort on allocation or exhaust the machine's memory.
pub const MAX_GRID_CELLS: usize = 1 << 26;

/// A regular grid over the box `[lower_j, upper_j]` with `bins_j` equal
/// cells along each dimension `j`.
///
/// # Example
///
/// ```
/// use slag_core::belief::Grid;
///
/// let grid = Grid::new(vec![0.0, -1.0], vec![1.0, 1.0], vec![4, 2]).unwrap();
/// assert_eq!(grid.cell_count(), 8);
/// assert_eq!(grid.strides(), &[2, 1]);
/// let i = grid.index_of(&[0.3, 0.5]).unwrap();
/// assert_eq!(i, 3); // bin 1 along dim 0, bin 1 along dim 1
/// assert_eq!(grid.centre(i).unwrap().as_slice(), &[0.375, 0.5]);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GridSpec", into = "GridSpec")]
pub struct Grid {
    lower: Vec<f64>,
    upper: Vec<f64>,
    bins: Vec<usize>,
    widths: Vec<f64>,
    strides: Vec<usize>,
    cells: usize,
}

/// The serialised form of a [`Grid`] (validated on deserialisation).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct GridSpec {
    lower: Vec<f64>,
    upper: Vec<f64>,
    bins: Vec<usize>,
}

impl TryFrom<GridSpec> for Grid {
    type Error = Error;
    fn try_from(spec: GridSpec) -> Result<Self> {
        Grid::new(spec.lower, spec.upper, spec.bins)
    }
}

impl From<Grid> for GridSpec {
    fn from(grid: Grid) -> Self {
        GridSpec {
            lower: grid.lower,
            upper: grid.upper,
            bins: grid.bins,
        }
    }
}

impl Grid {
    /// A grid with `bins[j]` cells over `[lower[j], upper[j]]` in each
    /// dimension `j`. Errors if the three vectors differ in length, are
    /// empty, a bound is not finite, `lower[j] ≥ upper[j]`, `bins[j] == 0`,
    /// or the cell count exceeds [`MAX_GRID_CELLS`].
    pub fn new(lower: Vec<f64>, upper: Vec<f64>, bins: Vec<usize>) -> Result<Self> {
        let d = lower.len();
        if d == 0 {
            return Err(Error::invalid(
                "grid lower",
                "a grid needs at least one dimension",
            ));
        }
        check_len("grid upper bounds (one per dimension)", d, upper.len())?;
        check_len("grid bin counts (one per dimension)", d, bins.len())?;
        for j in 0..d {
            let (lo, hi, n) = (lower[j], upper[j], bins[j]);
            if !lo.is_finite() || !hi.is_finite() {
                return Err(Error::invalid(
                    format!("grid bounds[{j}]"),
                    format!("bounds must be finite, got [{lo}, {hi}]"),
                ));
            }
            if lo >= hi {
                return Err(Error::invalid(
                    format!("grid bounds[{j}]"),
                    format!("need lower < upper, got [{lo}, {hi}]"),
                ));
            }
            if !(hi - lo).is_finite() {
                return Err(Error::invalid(
                    format!("grid bounds[{j}]"),
                    format!("the width upper − lower of [{lo}, {hi}] is not a finite number"),
                ));
            }
            if n == 0 {
                return Err(Error::invalid(
                    format!("grid bins[{j}]"),
                    "need at least one bin",
                ));
            }
        }
        let mut strides = vec![1usize; d];
        let mut cells = 1usize;
        for j in (0..d).rev() {
            strides[j] = cells;
            cells = cells.checked_mul(bins[j]).ok_or_else(|| {
                Error::invalid("grid bins", "the cell count overflows the address space")
            })?;
        }
        if cells > MAX_GRID_CELLS {
            return Err(Error::invalid(
                "grid bins",
                format!("{cells} cells are more than the {MAX_GRID_CELLS} a grid may have"),
            ));
        }
        // The filter keeps every cell's centre (`cells × d` values), which
        // Rust cannot allocate beyond `isize::MAX` bytes (it would panic).
        let bytes = cells
            .checked_mul(d)
            .and_then(|v| v.checked_mul(std::mem::size_of::<f64>()));
        if bytes.is_none_or(|b| b > isize::MAX as usize) {
            return Err(Error::invalid(
                "grid bins",
                format!("{cells} cells of {d} coordinates are more than memory can address"),
            ));
        }
        let widths = (0..d)
            .map(|j| (upper[j] - lower[j]) / bins[j] as f64)
            .collect();
        Ok(Self {
            lower,
            upper,
            bins,
            widths,
            strides,
            cells,
        })
    }

    /// The number of dimensions.
    pub fn dim(&self) -> usize {
        self.bins.len()
    }

    /// The total number of cells `Π_j bins_j`.
    pub fn cell_count(&self) -> usize {
        self.cells
    }

    /// Lower bound per dimension.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper bound per dimension.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Bin count per dimension.
    pub fn bins(&self) -> &[usize] {
        &self.bins
    }

    /// Bin width per dimension, `(upper_j − lower_j) / bins_j`.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// Flat-index stride per dimension (row-major, last dimension fastest).
    pub fn strides(&self) -> &[usize] {
        &self.strides
    }

    /// The volume of one cell, `Π_j width_j`.
    pub fn cell_volume(&self) -> f64 {
        self.widths.iter().product()
    }

    /// The centre of bin `k` along dimension `dim` (`dim` must be valid; no
    /// range check on `k`).
    pub(crate) fn axis_centre(&self, dim: usize, k: usize) -> f64 {
        self.lower[dim] + (k as f64 + 0.5) * self.widths[dim]
    }

    /// The bin centres along dimension `dim`, or an error if `dim` is out of range.
    pub fn axis_centres(&self, dim: usize) -> Result<Vec<f64>> {
        self.check_dim(dim)?;
        Ok((0..self.bins[dim])
            .map(|k| self.axis_centre(dim, k))
            .collect())
    }

    /// The bin index of flat cell `index` along dimension `dim` (no range checks).
    pub(crate) fn axis_index(&self, index: usize, dim: usize) -> usize {
        (index / self.strides[dim]) % self.bins[dim]
    }

    /// Calls `f(flat index, bin index per dimension, centre)` for every cell
    /// in flat-index order, keeping the indices and the centre as it goes
    /// (an odometer: no division per cell; the centres are those of
    /// [`Grid::centre_into`], bit for bit).
    pub(crate) fn for_each_cell(&self, mut f: impl FnMut(usize, &[usize], &[f64])) {
        let d = self.dim();
        let mut index = vec![0usize; d];
        let mut centre: Vec<f64> = (0..d).map(|j| self.axis_centre(j, 0)).collect();
        for flat in 0..self.cells {
            f(flat, &index, &centre);
            // Advance the last dimension (stride 1), carrying leftwards.
            for j in (0..d).rev() {
                index[j] += 1;
                if index[j] < self.bins[j] {
                    centre[j] = self.axis_centre(j, index[j]);
                    break;
                }
                index[j] = 0;
                centre[j] = self.axis_centre(j, 0);
            }
        }
    }

    /// Writes the centre of flat cell `index` into `out` (length [`Grid::dim`]).
    pub fn centre_into(&self, index: usize, out: &mut [f64]) -> Result<()> {
        check_len("grid centre buffer", self.dim(), out.len())?;
        if index >= self.cells {
            return Err(Error::invalid(
                "grid cell index",
                format!("{index} is out of range for {} cells", self.cells),
            ));
        }
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.axis_centre(j, self.axis_index(index, j));
        }
        Ok(())
    }

    /// The centre of flat cell `index`.
    pub fn centre(&self, index: usize) -> Result<DVector<f64>> {
        let mut out = DVector::zeros(self.dim());
        self.centre_into(index, out.as_mut_slice())?;
        Ok(out)
    }

    /// The flat index of the cell containing `point`, or `None` if the
    /// point has the wrong length, is NaN, or lies outside the grid. Cells
    /// are half-open `[lo, hi)` except the last along each dimension, which
    /// also contains the upper bound.
    pub fn index_of(&self, point: &[f64]) -> Option<usize> {
        if point.len() != self.dim() {
            return None;
        }
        let mut index = 0;
        for (j, &x) in point.iter().enumerate() {
            if !(x >= self.lower[j] && x <= self.upper[j]) {
                return None;
            }
            let k = ((x - self.lower[j]) / self.widths[j]).floor() as usize;
            index += k.min(self.bins[j] - 1) * self.strides[j];
        }
        Some(index)
    }

    /// Every cell centre, row-major (`cell_count() × dim()` values), in flat-index order.
    pub fn all_centres(&self) -> Vec<f64> {
        let d = self.dim();
        let mut out = vec![0.0; self.cells * d];
        for (i, row) in out.chunks_exact_mut(d).enumerate() {
            for (j, o) in row.iter_mut().enumerate() {
                *o = self.axis_centre(j, self.axis_index(i, j));
            }
        }
        out
    }

    /// An iterator over the cell centres in flat-index order.
    pub fn centres(&self) -> impl ExactSizeIterator<Item = DVector<f64>> + '_ {
        (0..self.cells).map(move |i| {
            DVector::from_iterator(
                self.dim(),
                (0..self.dim()).map(|j| self.axis_centre(j, self.axis_index(i, j))),
            )
        })
    }

    fn check_dim(&self, dim: usize) -> Result<()> {
        if dim < self.dim() {
            Ok(())
        } else {
            Err(Error::invalid(
                "dimension",
                format!("{dim} is out of range for a {}-D grid", self.dim()),
            ))
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn walking_the_cells_gives_each_ones_indices_and_centre() {
        let grid = Grid::new(vec![-1.0, 0.0, 2.0], vec![1.0, 0.3, 5.0], vec![3, 1, 4]).unwrap();
        let mut seen = 0;
        let mut want = vec![0.0; 3];
        grid.for_each_cell(|i, index, centre| {
            assert_eq!(i, seen);
            for (j, &k) in index.iter().enumerate() {
                assert_eq!(k, (i / grid.strides()[j]) % grid.bins()[j]);
            }
            grid.centre_into(i, &mut want).unwrap();
            assert_eq!(centre, want.as_slice());
            seen += 1;
        });
        assert_eq!(seen, grid.cell_count());
    }

    #[test]
    fn validates_each_dimension() {
        let bad = Grid::new(vec![0.0, 1.0], vec![1.0, 1.0], vec![2, 2]).unwrap_err();
        assert!(bad.to_string().contains("bounds[1]"), "{bad}");
        let bad = Grid::new(vec![0.0], vec![f64::NAN], vec![2]).unwrap_err();
        assert!(bad.to_string().contains("bounds[0]"), "{bad}");
        let bad = Grid::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![2, 0]).unwrap_err();
        assert!(bad.to_string().contains("bins[1]"), "{bad}");
        assert!(Grid::new(vec![0.0], vec![1.0, 2.0], vec![2]).is_err());
        assert!(Grid::new(vec![], vec![], vec![]).is_err());
        assert!(Grid::new(vec![0.0; 8], vec![1.0; 8], vec![usize::MAX / 4; 8]).is_err());
        // A cell count that fits usize but whose centres no allocation can
        // hold, and a width beyond f64: errors, not panics later.
        let bad = Grid::new(vec![0.0; 2], vec![1.0; 2], vec![1 << 31, 1 << 31]).unwrap_err();
        assert!(bad.to_string().contains("grid bins"), "{bad}");
        // The largest grid allowed is accepted (nothing is allocated per
        // cell here), one bin more is refused: an allocation that fits the
        // address space but not the machine is a typo, not an abort.
        let most = Grid::new(vec![0.0; 2], vec![1.0; 2], vec![MAX_GRID_CELLS / 4, 4]).unwrap();
        assert_eq!(most.cell_count(), MAX_GRID_CELLS);
        let bad =
            Grid::new(vec![0.0; 2], vec![1.0; 2], vec![MAX_GRID_CELLS / 4 + 1, 4]).unwrap_err();
        assert!(bad.to_string().contains("grid bins"), "{bad}");
        let bad = Grid::new(vec![-1e308], vec![1e308], vec![2]).unwrap_err();
        assert!(bad.to_string().contains("bounds[0]"), "{bad}");
    }

    #[test]
    fn index_and_centre_round_trip() {
        let grid = Grid::new(vec![-1.0, 0.0, 2.0], vec![1.0, 3.0, 4.0], vec![4, 3, 5]).unwrap();
        assert_eq!(grid.strides(), &[15, 5, 1]);
        let centres = grid.all_centres();
        assert_eq!(centres.len(), 60 * 3);
        for (i, (c, row)) in grid.centres().zip(centres.chunks_exact(3)).enumerate() {
            assert_eq!(c.as_slice(), row);
            assert_eq!(grid.index_of(row), Some(i));
            assert_eq!(grid.centre(i).unwrap(), c);
        }
        assert_eq!(grid.index_of(&[1.0, 3.0, 4.0]), Some(59));
        assert_eq!(grid.index_of(&[-1.0, 0.0, 2.0]), Some(0));
        assert_eq!(grid.index_of(&[1.0001, 0.0, 2.0]), None);
        assert_eq!(grid.index_of(&[f64::NAN, 0.0, 2.0]), None);
        assert_eq!(grid.index_of(&[0.0, 0.0]), None);
        assert!(grid.centre(60).is_err());
        assert!((grid.cell_volume() - 0.5 * 1.0 * 0.4).abs() < 1e-15);
        assert_eq!(grid.axis_centres(1).unwrap(), vec![0.5, 1.5, 2.5]);
        assert!(grid.axis_centres(3).is_err());
    }

    #[test]
    fn serde_round_trip_validates() {
        let grid = Grid::new(vec![0.0, -1.0], vec![1.0, 1.0], vec![4, 2]).unwrap();
        let json = serde_json::to_string(&grid).unwrap();
        assert_eq!(
            json,
            r#"{"lower":[0.0,-1.0],"upper":[1.0,1.0],"bins":[4,2]}"#
        );
        let back: Grid = serde_json::from_str(&json).unwrap();
        assert_eq!(back, grid);
        let bad = r#"{"lower":[0.0],"upper":[0.0],"bins":[4]}"#;
        assert!(serde_json::from_str::<Grid>(bad).is_err());
    }
}
