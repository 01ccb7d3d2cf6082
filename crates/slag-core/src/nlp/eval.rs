//! Evaluating a [`NonlinearProgram`] at a point and checking what it returns.
//!
//! Every model output is validated here (lengths, finiteness, Jacobian
//! shapes and indices), so the solver proper can index freely.

use crate::error::{Error, Result, check_finite, check_len};
use crate::nlp::{NonlinearProgram, SparseMatrix};

/// The variable bounds of a problem, checked.
#[derive(Clone, Debug)]
pub(crate) struct Bounds {
    /// Lower bounds (may be `−∞`).
    pub lower: Vec<f64>,
    /// Upper bounds (may be `+∞`).
    pub upper: Vec<f64>,
    /// `lower[i] == upper[i]`.
    pub fixed: Vec<bool>,
}

impl Bounds {
    /// The problem's bounds, checked for length, NaN and consistency.
    pub fn of<P: NonlinearProgram + ?Sized>(problem: &P) -> Result<Self> {
        let n = problem.num_variables();
        let (lower, upper) = problem.bounds();
        check_len("lower bounds", n, lower.len())?;
        check_len("upper bounds", n, upper.len())?;
        for (i, (&lo, &hi)) in lower.iter().zip(&upper).enumerate() {
            if lo.is_nan() || hi.is_nan() {
                return Err(Error::non_finite(format!("bounds of variable {i} (NaN)")));
            }
            if lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                return Err(Error::invalid(
                    "bounds",
                    format!("variable {i} has empty range [{lo}, {hi}]"),
                ));
            }
        }
        let fixed = lower.iter().zip(&upper).map(|(lo, hi)| lo == hi).collect();
        Ok(Self {
            lower,
            upper,
            fixed,
        })
    }

    /// `y` clamped into the bounds.
    pub fn project(&self, y: &[f64]) -> Vec<f64> {
        y.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(&v, (&lo, &hi))| v.clamp(lo, hi))
            .collect()
    }
}

/// The values of the objective and the constraints at a point.
#[derive(Clone, Debug)]
pub(crate) struct Values {
    /// The point.
    pub y: Vec<f64>,
    /// `f(y)`.
    pub objective: f64,
    /// `c(y)`.
    pub eq: Vec<f64>,
    /// `g(y)`.
    pub ineq: Vec<f64>,
}

impl Values {
    /// Evaluates `f`, `c` and `g` at `y`; values are not checked for finiteness.
    pub fn evaluate<P: NonlinearProgram + ?Sized>(problem: &P, y: Vec<f64>) -> Result<Self> {
        let objective = problem.objective(&y)?;
        let mut eq = vec![0.0; problem.num_equalities()];
        problem.equalities(&y, &mut eq)?;
        let mut ineq = vec![0.0; problem.num_inequalities()];
        problem.inequalities(&y, &mut ineq)?;
        Ok(Self {
            y,
            objective,
            eq,
            ineq,
        })
    }

    /// Whether the objective and every constraint value are finite.
    pub fn is_finite(&self) -> bool {
        self.objective.is_finite()
            && self.eq.iter().all(|v| v.is_finite())
            && self.ineq.iter().all(|v| v.is_finite())
    }

    /// An [`Error::NonFinite`] naming the first non-finite output, if any.
    pub fn check_finite(&self) -> Result<()> {
        if !self.objective.is_finite() {
            return Err(Error::non_finite("objective f(y)"));
        }
        check_finite("equality constraints c(y)", &self.eq)?;
        check_finite("inequality constraints g(y)", &self.ineq)
    }

    /// `Σ|c_j| + Σ max(0, g_k)`.
    pub fn violation_l1(&self) -> f64 {
        violation_l1(&self.eq, &self.ineq)
    }

    /// `max(|c_j|, max(0, g_k))`.
    pub fn violation_max(&self) -> f64 {
        violation_max(&self.eq, &self.ineq)
    }

    /// The ℓ1 merit `f + μ · violation_l1`.
    pub fn merit(&self, penalty: f64) -> f64 {
        self.objective + penalty * self.violation_l1()
    }
}

/// `Σ|eq_j| + Σ max(0, ineq_k)`.
pub(crate) fn violation_l1(eq: &[f64], ineq: &[f64]) -> f64 {
    eq.iter().map(|v| v.abs()).sum::<f64>() + ineq.iter().map(|v| v.max(0.0)).sum::<f64>()
}

/// `max(|eq_j|, max(0, ineq_k))`, 0 without constraints.
pub(crate) fn violation_max(eq: &[f64], ineq: &[f64]) -> f64 {
    let e = eq.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    ineq.iter().fold(e, |m, v| m.max(*v))
}

/// The gradient and constraint Jacobians at a point, validated.
#[derive(Clone, Debug)]
pub(crate) struct Derivatives {
    /// `∇f(y)`.
    pub gradient: Vec<f64>,
    /// `∂c/∂y`.
    pub eq_jac: SparseMatrix,
    /// `∂g/∂y`.
    pub ineq_jac: SparseMatrix,
}

impl Derivatives {
    /// Evaluates and validates `∇f`, `∂c/∂y` and `∂g/∂y` at `y`.
    pub fn evaluate<P: NonlinearProgram + ?Sized>(problem: &P, y: &[f64]) -> Result<Self> {
        let n = problem.num_variables();
        let mut gradient = vec![0.0; n];
        problem.gradient(y, &mut gradient)?;
        check_finite("objective gradient", &gradient)?;
        let eq_jac = problem.equality_jacobian(y)?;
        eq_jac.validate("equality Jacobian", problem.num_equalities(), n)?;
        let ineq_jac = problem.inequality_jacobian(y)?;
        ineq_jac.validate("inequality Jacobian", problem.num_inequalities(), n)?;
        Ok(Self {
            gradient,
            eq_jac,
            ineq_jac,
        })
    }

    /// The linearised constraints `(c + JΔ, g + GΔ)` for constant terms
    /// `(eq, ineq)`.
    pub fn linearise(
        &self,
        eq: &[f64],
        ineq: &[f64],
        delta: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let mut e = eq.to_vec();
        self.eq_jac.mul_add(delta, &mut e)?;
        let mut i = ineq.to_vec();
        self.ineq_jac.mul_add(delta, &mut i)?;
        Ok((e, i))
    }

    /// `∇f + Jᵀλ + Gᵀν`.
    pub fn lagrangian_gradient(&self, eq_mult: &[f64], ineq_mult: &[f64]) -> Result<Vec<f64>> {
        let mut g = self.gradient.clone();
        self.eq_jac.transpose_mul_add(eq_mult, &mut g)?;
        self.ineq_jac.transpose_mul_add(ineq_mult, &mut g)?;
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn violations() {
        assert_eq!(violation_l1(&[1.0, -2.0], &[-3.0, 0.5]), 3.5);
        assert_eq!(violation_max(&[1.0, -2.0], &[-3.0, 0.5]), 2.0);
        assert_eq!(violation_max(&[], &[-1.0]), 0.0);
    }
}
