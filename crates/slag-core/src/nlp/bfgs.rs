//! A dense, damped BFGS approximation of the Hessian of the Lagrangian.
//!
//! Powell's damping keeps the approximation positive definite whatever the
//! curvature of the Lagrangian along the step: when `sᵀr < 0.2 sᵀBs` the
//! gradient change `r` is replaced by `θ r + (1 − θ) B s` with `θ` chosen so
//! that `sᵀr = 0.2 sᵀBs` (Nocedal & Wright, Procedure 18.2). Before the first
//! update the identity is rescaled by `rᵀr / sᵀr` (their eq. 6.20).

use clarabel::algebra::CscMatrix;
use nalgebra::{DMatrix, DVector};

/// The dense quasi-Newton matrix `B ≈ ∇²L`, symmetric positive definite.
#[derive(Clone, Debug)]
pub(crate) struct DampedBfgs {
    b: DMatrix<f64>,
    updated: bool,
}

impl DampedBfgs {
    /// The identity of size `n`.
    pub fn new(n: usize) -> Self {
        Self {
            b: DMatrix::identity(n, n),
            updated: false,
        }
    }

    /// The current matrix (for tests).
    #[cfg(test)]
    pub fn dense(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// The upper triangle of `B` as a Clarabel matrix (every entry stored).
    pub fn upper_triangle(&self) -> CscMatrix<f64> {
        let n = self.b.ncols();
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::with_capacity(n * (n + 1) / 2);
        let mut nzval = Vec::with_capacity(n * (n + 1) / 2);
        colptr.push(0);
        for j in 0..n {
            for i in 0..=j {
                rowval.push(i);
                nzval.push(self.b[(i, j)]);
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(n, n, colptr, rowval, nzval)
    }

    /// Updates `B` with the step `s` and the change `r` of the gradient of the
    /// Lagrangian along it. Returns `false` (and leaves `B` unchanged) when
    /// the step is too small or the update would not be finite.
    pub fn update(&mut self, s: &[f64], r: &[f64]) -> bool {
        let n = self.b.ncols();
        if s.len() != n || r.len() != n {
            return false;
        }
        let s = DVector::from_column_slice(s);
        let mut r = DVector::from_column_slice(r);
        let s_norm2 = s.norm_squared();
        if !(s_norm2.is_finite() && s_norm2 > 0.0 && r.iter().all(|v| v.is_finite())) {
            return false;
        }
        if !self.updated {
            let sr = s.dot(&r);
            if sr > 1e-12 * s_norm2.sqrt() * r.norm() {
                let scale = r.norm_squared() / sr;
                if scale.is_finite() && scale > 0.0 {
                    self.b = DMatrix::identity(n, n) * scale;
                }
            }
        }
        let bs = &self.b * &s;
        let sbs = s.dot(&bs);
        if !(sbs.is_finite() && sbs > f64::MIN_POSITIVE) {
            return false;
        }
        let mut sr = s.dot(&r);
        if sr < 0.2 * sbs {
            let theta = 0.8 * sbs / (sbs - sr);
            r = &r * theta + &bs * (1.0 - theta);
            sr = s.dot(&r);
        }
        if !(sr.is_finite() && sr > 0.0) {
            return false;
        }
        let next = &self.b + (&r * r.transpose()) / sr - (&bs * bs.transpose()) / sbs;
        if !next.iter().all(|v| v.is_finite()) {
            return false;
        }
        // Symmetrise against rounding drift.
        self.b = (&next + next.transpose()) * 0.5;
        self.updated = true;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn secant_condition_holds_after_undamped_update() {
        let mut bfgs = DampedBfgs::new(2);
        assert!(bfgs.update(&[1.0, 0.0], &[3.0, 1.0]));
        assert!(bfgs.update(&[0.0, 1.0], &[1.0, 2.0]));
        let b = bfgs.dense();
        let bs = b * DVector::from_column_slice(&[0.0, 1.0]);
        assert!((bs[0] - 1.0).abs() < 1e-12 && (bs[1] - 2.0).abs() < 1e-12);
        assert!(b.clone().cholesky().is_some());
    }

    #[test]
    fn negative_curvature_is_damped_to_stay_positive_definite() {
        let mut bfgs = DampedBfgs::new(2);
        assert!(bfgs.update(&[1.0, 1.0], &[-1.0, -2.0]));
        assert!(bfgs.dense().clone().cholesky().is_some());
    }

    #[test]
    fn degenerate_steps_are_skipped() {
        let mut bfgs = DampedBfgs::new(2);
        assert!(!bfgs.update(&[0.0, 0.0], &[1.0, 1.0]));
        assert!(!bfgs.update(&[1.0, 0.0], &[f64::NAN, 1.0]));
        assert!(!bfgs.update(&[1.0], &[1.0]));
        assert_eq!(bfgs.dense(), &DMatrix::identity(2, 2));
    }

    #[test]
    fn upper_triangle_layout() {
        let bfgs = DampedBfgs::new(3);
        let p = bfgs.upper_triangle();
        assert_eq!(p.colptr, vec![0, 1, 3, 6]);
        assert_eq!(p.rowval, vec![0, 0, 1, 0, 1, 2]);
        assert_eq!(p.nzval, vec![1.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    }
}
