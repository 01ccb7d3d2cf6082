//! A small coordinate-format sparse matrix for constraint Jacobians and Hessians.

use crate::error::{Error, Result, check_len};

/// A sparse matrix in coordinate (triplet) form. Duplicate entries are summed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SparseMatrix {
    rows: usize,
    cols: usize,
    entries: Vec<(usize, usize, f64)>,
}

impl SparseMatrix {
    /// An empty `rows × cols` matrix.
    pub fn new(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            entries: Vec::new(),
        }
    }

    /// An empty matrix with room for `capacity` entries.
    pub fn with_capacity(rows: usize, cols: usize, capacity: usize) -> Self {
        Self {
            rows,
            cols,
            entries: Vec::with_capacity(capacity),
        }
    }

    /// Adds `value` at `(row, col)`. Errors (an [`Error::InvalidArgument`]
    /// naming `row` or `col`) if the index is outside the matrix; the value's
    /// finiteness is checked by [`SparseMatrix::validate`], which the solver
    /// calls.
    pub fn push(&mut self, row: usize, col: usize, value: f64) -> Result<()> {
        let (rows, cols) = (self.rows, self.cols);
        if row >= rows {
            return Err(Error::invalid(
                "row",
                format!("entry ({row}, {col}) outside a {rows} × {cols} sparse matrix"),
            ));
        }
        if col >= cols {
            return Err(Error::invalid(
                "col",
                format!("entry ({row}, {col}) outside a {rows} × {cols} sparse matrix"),
            ));
        }
        self.entries.push((row, col, value));
        Ok(())
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The stored `(row, col, value)` triplets, duplicates included.
    pub fn entries(&self) -> &[(usize, usize, f64)] {
        &self.entries
    }

    /// Checks the shape against `(rows, cols)`, every index against the
    /// shape, and every value for finiteness; `what` names the matrix.
    pub fn validate(&self, what: &str, rows: usize, cols: usize) -> Result<()> {
        if self.rows != rows {
            return Err(Error::dimension(format!("{what} (rows)"), rows, self.rows));
        }
        if self.cols != cols {
            return Err(Error::dimension(
                format!("{what} (columns)"),
                cols,
                self.cols,
            ));
        }
        for &(r, c, v) in &self.entries {
            if r >= rows || c >= cols {
                return Err(Error::invalid(
                    what,
                    format!("entry ({r}, {c}) outside a {rows} × {cols} matrix"),
                ));
            }
            if !v.is_finite() {
                return Err(Error::non_finite(format!("{what} entry ({r}, {c})")));
            }
        }
        Ok(())
    }

    /// `y += A x`. Errors (an [`Error::DimensionMismatch`]) unless `x` has
    /// one value per column and `y` one per row.
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) -> Result<()> {
        check_len("x (one value per column)", self.cols, x.len())?;
        check_len("y (one value per row)", self.rows, y.len())?;
        for &(r, c, v) in &self.entries {
            y[r] += v * x[c];
        }
        Ok(())
    }

    /// `y += Aᵀ x`. Errors (an [`Error::DimensionMismatch`]) unless `x` has
    /// one value per row and `y` one per column.
    pub fn transpose_mul_add(&self, x: &[f64], y: &mut [f64]) -> Result<()> {
        check_len("x (one value per row)", self.rows, x.len())?;
        check_len("y (one value per column)", self.cols, y.len())?;
        for &(r, c, v) in &self.entries {
            y[c] += v * x[r];
        }
        Ok(())
    }

    /// The dense form (for tests and small problems). Every entry is inside
    /// the shape ([`SparseMatrix::push`] refuses others).
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let mut m = nalgebra::DMatrix::zeros(self.rows, self.cols);
        for &(r, c, v) in &self.entries {
            m[(r, c)] += v;
        }
        m
    }
}
