//! Settings of the SQP solver.

use crate::error::{Error, Result};

/// Which quadratic model of the objective (or Lagrangian) the QP subproblems use.
///
/// Written `"Auto"`, `"Problem"`, `"Bfgs"`; read also in snake case like
/// every other setting (`"auto"`, `"problem"`, `"bfgs"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum HessianApproximation {
    /// [`Problem`](Self::Problem) if the problem's
    /// [`objective_hessian`](crate::nlp::NonlinearProgram::objective_hessian)
    /// returns `Some` at the starting point, [`Bfgs`](Self::Bfgs) otherwise.
    #[default]
    #[serde(alias = "auto")]
    Auto,
    /// The problem's sparse objective Hessian (which the problem guarantees
    /// to be positive semi-definite), plus
    /// [`SqpSettings::hessian_regularization`] on the diagonal. Constraint
    /// curvature is not modelled: convergence on curved constraints is
    /// linear (Gauss–Newton-like), but the QP stays sparse, which suits
    /// large direct-transcription problems.
    #[serde(alias = "problem")]
    Problem,
    /// A dense, damped (Powell) BFGS approximation of the Hessian of the
    /// Lagrangian, built from the QP multipliers. Superlinear convergence,
    /// but `O(n²)` memory and a dense QP: for problems of at most a few
    /// hundred variables.
    #[serde(alias = "bfgs")]
    Bfgs,
}

/// Settings of [`Sqp`](crate::nlp::Sqp). Every field has a default (see
/// [`SqpSettings::default`]); deserialising fills missing fields from it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SqpSettings {
    /// Maximum number of SQP iterations (one QP step and its trial point each,
    /// accepted or not). Default `200`.
    pub max_iterations: usize,
    /// Largest absolute constraint violation (`|c_j|`, `max(0, g_k)`) that
    /// counts as feasible. Default `1e-8`.
    pub constraint_tolerance: f64,
    /// First-order optimality tolerance: the infinity norm of the gradient of
    /// the Lagrangian at a feasible point and the complementarity `|ν_k g_k|`,
    /// both relative to `max(1, ‖∇f‖∞)`. Default `1e-8`.
    pub optimality_tolerance: f64,
    /// A feasible point whose QP step, not limited by the trust region,
    /// satisfies `‖Δ‖∞ ≤ step_tolerance · (1 + ‖y‖∞)` is converged if the
    /// first-order conditions hold to `√optimality_tolerance`. Default `1e-10`.
    pub step_tolerance: f64,
    /// Initial radius of the infinity-norm trust region. Default `1.0`.
    pub initial_trust_radius: f64,
    /// The solve stops with [`SqpStatus::Stalled`](crate::nlp::SqpStatus::Stalled)
    /// when rejected steps shrink the radius below this. Default `1e-10`.
    pub min_trust_radius: f64,
    /// Largest trust radius. Default `1e4`.
    pub max_trust_radius: f64,
    /// Initial weight `μ` of the ℓ1 constraint penalty in the merit
    /// `f + μ (Σ|c_j| + Σ max(0, g_k))`. Default `10.0`.
    pub initial_penalty: f64,
    /// Factor by which `μ` grows when the steps do not reduce the
    /// (linearised) constraint violation enough. Must exceed 1. Default `10.0`.
    pub penalty_growth: f64,
    /// Largest penalty weight. Default `1e9`.
    pub max_penalty: f64,
    /// A step is accepted when the actual merit reduction is at least this
    /// fraction of the reduction the QP model predicts; in `(0, 0.25)`.
    /// Default `0.1`.
    pub acceptance_ratio: f64,
    /// The quadratic model used in the QP subproblems. Default
    /// [`HessianApproximation::Auto`].
    pub hessian: HessianApproximation,
    /// Added to the diagonal of the problem's objective Hessian (with
    /// [`HessianApproximation::Problem`]); `0` keeps the model exact.
    /// Default `0.0`.
    pub hessian_regularization: f64,
    /// Try a second-order correction step (against the Maratos effect) when
    /// a step of a constrained problem is rejected. Default `true`.
    pub second_order_correction: bool,
    /// Feasibility and duality-gap tolerance given to Clarabel for each QP
    /// (its own default is `1e-8`; tighter, so that the linearised
    /// constraints are met well below `constraint_tolerance`). A QP that
    /// fails at this tolerance is retried once at `1e-8`; solves Clarabel
    /// finishes only to reduced accuracy are counted in
    /// [`SqpSolution::qp_reduced_accuracy`](crate::nlp::SqpSolution::qp_reduced_accuracy).
    /// Default `1e-10`.
    pub qp_tolerance: f64,
    /// Maximum interior-point iterations of Clarabel per QP. Default `200`.
    pub qp_max_iterations: u32,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            constraint_tolerance: 1e-8,
            optimality_tolerance: 1e-8,
            step_tolerance: 1e-10,
            initial_trust_radius: 1.0,
            min_trust_radius: 1e-10,
            max_trust_radius: 1e4,
            initial_penalty: 10.0,
            penalty_growth: 10.0,
            max_penalty: 1e9,
            acceptance_ratio: 0.1,
            hessian: HessianApproximation::Auto,
            hessian_regularization: 0.0,
            second_order_correction: true,
            qp_tolerance: 1e-10,
            qp_max_iterations: 200,
        }
    }
}

/// `Ok` if `value` is finite and strictly positive, an error naming `field` otherwise.
fn positive(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("must be finite and positive, got {value}"),
        ))
    }
}

impl SqpSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        if self.max_iterations == 0 {
            return Err(Error::invalid("max_iterations", "must be at least 1"));
        }
        positive("constraint_tolerance", self.constraint_tolerance)?;
        positive("optimality_tolerance", self.optimality_tolerance)?;
        positive("step_tolerance", self.step_tolerance)?;
        positive("initial_trust_radius", self.initial_trust_radius)?;
        positive("min_trust_radius", self.min_trust_radius)?;
        positive("max_trust_radius", self.max_trust_radius)?;
        if self.min_trust_radius > self.initial_trust_radius {
            return Err(Error::invalid(
                "min_trust_radius",
                format!(
                    "must not exceed initial_trust_radius ({} > {})",
                    self.min_trust_radius, self.initial_trust_radius
                ),
            ));
        }
        if self.initial_trust_radius > self.max_trust_radius {
            return Err(Error::invalid(
                "initial_trust_radius",
                format!(
                    "must not exceed max_trust_radius ({} > {})",
                    self.initial_trust_radius, self.max_trust_radius
                ),
            ));
        }
        positive("initial_penalty", self.initial_penalty)?;
        positive("max_penalty", self.max_penalty)?;
        if self.initial_penalty > self.max_penalty {
            return Err(Error::invalid(
                "initial_penalty",
                format!(
                    "must not exceed max_penalty ({} > {})",
                    self.initial_penalty, self.max_penalty
                ),
            ));
        }
        if !(self.penalty_growth.is_finite() && self.penalty_growth > 1.0) {
            return Err(Error::invalid(
                "penalty_growth",
                format!(
                    "must be finite and greater than 1, got {}",
                    self.penalty_growth
                ),
            ));
        }
        if !(self.acceptance_ratio > 0.0 && self.acceptance_ratio < 0.25) {
            return Err(Error::invalid(
                "acceptance_ratio",
                format!("must lie in (0, 0.25), got {}", self.acceptance_ratio),
            ));
        }
        if !(self.hessian_regularization.is_finite() && self.hessian_regularization >= 0.0) {
            return Err(Error::invalid(
                "hessian_regularization",
                format!(
                    "must be finite and non-negative, got {}",
                    self.hessian_regularization
                ),
            ));
        }
        positive("qp_tolerance", self.qp_tolerance)?;
        if self.qp_max_iterations == 0 {
            return Err(Error::invalid("qp_max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert!(SqpSettings::default().validate().is_ok());
    }

    #[test]
    fn bad_values_name_their_field() {
        let cases: Vec<(SqpSettings, &str)> = vec![
            (
                SqpSettings {
                    max_iterations: 0,
                    ..Default::default()
                },
                "max_iterations",
            ),
            (
                SqpSettings {
                    constraint_tolerance: f64::NAN,
                    ..Default::default()
                },
                "constraint_tolerance",
            ),
            (
                SqpSettings {
                    min_trust_radius: 2.0,
                    ..Default::default()
                },
                "min_trust_radius",
            ),
            (
                SqpSettings {
                    initial_trust_radius: 1e5,
                    ..Default::default()
                },
                "initial_trust_radius",
            ),
            (
                SqpSettings {
                    penalty_growth: 1.0,
                    ..Default::default()
                },
                "penalty_growth",
            ),
            (
                SqpSettings {
                    initial_penalty: 1e10,
                    ..Default::default()
                },
                "initial_penalty",
            ),
            (
                SqpSettings {
                    acceptance_ratio: 0.5,
                    ..Default::default()
                },
                "acceptance_ratio",
            ),
            (
                SqpSettings {
                    hessian_regularization: -1.0,
                    ..Default::default()
                },
                "hessian_regularization",
            ),
            (
                SqpSettings {
                    qp_tolerance: 0.0,
                    ..Default::default()
                },
                "qp_tolerance",
            ),
        ];
        for (settings, field) in cases {
            match settings.validate() {
                Err(Error::InvalidArgument { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: expected InvalidArgument, got {other:?}"),
            }
        }
    }

    #[test]
    fn serde_fills_missing_fields() {
        let s: SqpSettings = serde_json::from_str(r#"{"max_iterations": 7, "hessian": "Bfgs"}"#)
            .expect("valid JSON");
        assert_eq!(s.max_iterations, 7);
        assert_eq!(s.hessian, HessianApproximation::Bfgs);
        assert_eq!(
            s.constraint_tolerance,
            SqpSettings::default().constraint_tolerance
        );
    }
}
