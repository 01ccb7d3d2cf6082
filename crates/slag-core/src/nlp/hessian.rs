//! The quadratic model of the QP subproblems: the problem's sparse objective
//! Hessian or a dense damped BFGS approximation of the Lagrangian's.

use clarabel::algebra::CscMatrix;

use crate::error::{Error, Result};
use crate::nlp::bfgs::DampedBfgs;
use crate::nlp::eval::Derivatives;
use crate::nlp::{HessianApproximation, NonlinearProgram, SparseMatrix};

/// The Hessian model in use for one solve ([`HessianApproximation::Auto`] resolved).
#[derive(Clone, Debug)]
pub(crate) enum HessianModel {
    /// The problem's objective Hessian plus `regularization · I`.
    Problem {
        /// Added to the diagonal.
        regularization: f64,
    },
    /// Dense damped BFGS of the Lagrangian.
    Bfgs(DampedBfgs),
}

impl HessianModel {
    /// Resolves `choice` for `problem` at the starting point `y`.
    pub fn choose<P: NonlinearProgram + ?Sized>(
        choice: HessianApproximation,
        regularization: f64,
        problem: &P,
        y: &[f64],
    ) -> Result<Self> {
        let n = problem.num_variables();
        let choice = match choice {
            HessianApproximation::Auto => match problem.objective_hessian(y)? {
                Some(_) => HessianApproximation::Problem,
                None => HessianApproximation::Bfgs,
            },
            other => other,
        };
        Ok(match choice {
            HessianApproximation::Bfgs => HessianModel::Bfgs(DampedBfgs::new(n)),
            _ => HessianModel::Problem { regularization },
        })
    }

    /// The upper triangle of the model at `y`, as Clarabel's `P` block.
    pub fn matrix<P: NonlinearProgram + ?Sized>(
        &self,
        problem: &P,
        y: &[f64],
    ) -> Result<CscMatrix<f64>> {
        let regularization = match self {
            HessianModel::Bfgs(bfgs) => return Ok(bfgs.upper_triangle()),
            HessianModel::Problem { regularization } => *regularization,
        };
        let n = problem.num_variables();
        let hess = problem.objective_hessian(y)?.ok_or_else(|| {
            Error::invalid(
                "hessian",
                "objective_hessian returned None, but the Problem model (chosen \
                 explicitly, or by Auto from a first Some) needs it at every iterate",
            )
        })?;
        hess.validate("objective Hessian", n, n)?;
        Ok(upper_triangle(&hess, regularization))
    }

    /// Feeds an accepted step `s` from a point with derivatives `old` to one
    /// with `new`, made by a QP with multipliers `(eq_mult, ineq_mult)`, to a
    /// quasi-Newton model (no-op for the problem's Hessian alone).
    pub fn update(
        &mut self,
        s: &[f64],
        old: &Derivatives,
        new: &Derivatives,
        eq_mult: &[f64],
        ineq_mult: &[f64],
    ) -> Result<()> {
        match self {
            HessianModel::Problem { .. } => {}
            HessianModel::Bfgs(bfgs) => {
                let g_old = old.lagrangian_gradient(eq_mult, ineq_mult)?;
                let g_new = new.lagrangian_gradient(eq_mult, ineq_mult)?;
                let r: Vec<f64> = g_new.iter().zip(&g_old).map(|(a, b)| a - b).collect();
                bfgs.update(s, &r);
            }
        }
        Ok(())
    }
}

/// The upper triangle (`row ≤ col`) of a validated square matrix plus
/// `diagonal · I`, sorted and with duplicates summed.
pub(crate) fn upper_triangle(m: &SparseMatrix, diagonal: f64) -> CscMatrix<f64> {
    let n = m.cols();
    let extra = if diagonal > 0.0 { n } else { 0 };
    let cap = m.entries().len() + extra;
    let (mut rows, mut cols, mut vals) = (
        Vec::with_capacity(cap),
        Vec::with_capacity(cap),
        Vec::with_capacity(cap),
    );
    for &(r, c, v) in m.entries().iter().filter(|(r, c, _)| r <= c) {
        rows.push(r);
        cols.push(c);
        vals.push(v);
    }
    if extra > 0 {
        rows.extend(0..n);
        cols.extend(0..n);
        vals.extend(std::iter::repeat_n(diagonal, n));
    }
    CscMatrix::new_from_triplets(n, n, rows, cols, vals)
}

/// `P x` for a symmetric `P` stored as its upper triangle.
pub(crate) fn symmetric_mul(p: &CscMatrix<f64>, x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; p.n];
    for (j, &xj) in x.iter().enumerate().take(p.n) {
        let (start, end) = (p.colptr[j], p.colptr[j + 1]);
        for (&i, &v) in p.rowval[start..end].iter().zip(&p.nzval[start..end]) {
            out[i] += v * xj;
            if i != j {
                out[j] += v * x[i];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upper_triangle_sums_duplicates_and_drops_lower_entries() {
        let mut m = SparseMatrix::new(3, 3);
        m.push(2, 2, 1.0).unwrap();
        m.push(0, 1, 2.0).unwrap();
        m.push(1, 0, 2.0).unwrap(); // lower: ignored
        m.push(0, 0, 1.0).unwrap();
        m.push(0, 0, 3.0).unwrap();
        let p = upper_triangle(&m, 0.5);
        assert_eq!(p.colptr, vec![0, 1, 3, 4]);
        assert_eq!(p.rowval, vec![0, 0, 1, 2]);
        assert_eq!(p.nzval, vec![4.5, 2.0, 0.5, 1.5]);
        assert_eq!(symmetric_mul(&p, &[1.0, 1.0, 1.0]), vec![6.5, 2.5, 1.5]);
    }
}
