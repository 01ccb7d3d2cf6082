//! What the SQP solver reports.

/// Why the SQP solver stopped.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SqpStatus {
    /// A first-order (KKT) point: the constraint violation is within
    /// `constraint_tolerance`, and the gradient of the Lagrangian (with the
    /// QP's multipliers, bound multipliers of active bounds only) and the
    /// complementarity `|ν_k g_k|` are within `optimality_tolerance` relative
    /// to `max(1, ‖∇f‖∞)` — or within its square root when the QP step is
    /// below `step_tolerance` or predicts no measurable decrease.
    Converged,
    /// The constraints could not be satisfied: the iterate is (to first
    /// order) a stationary point of the constraint violation — the
    /// linearised constraints cannot be reduced within the bounds — or the
    /// penalty reached `max_penalty` with the model predicting no decrease.
    /// `y` is the least-violating point found.
    Infeasible,
    /// `max_iterations` iterations were used without convergence.
    IterationLimit,
    /// No progress is possible but the point is not certified optimal:
    /// rejected steps shrank the trust radius below `min_trust_radius`, or
    /// at a feasible point the QP predicts no decrease measurable in floating
    /// point while the KKT test fails. Usually a gradient or Jacobian
    /// inconsistent with the function values, noise in the model at this
    /// scale, or constraint curvature the quadratic model misses (see
    /// [`HessianApproximation::Problem`](crate::nlp::HessianApproximation::Problem)).
    /// `y` is the last accepted point (feasible if `constraint_violation` says so).
    Stalled,
    /// Clarabel failed on a QP subproblem (status other than `Solved` or
    /// `AlmostSolved`). `y` is the last accepted point.
    QpFailure {
        /// Clarabel's status and iteration count.
        reason: String,
    },
    /// The caller's iteration callback asked to stop
    /// ([`Sqp::solve_observed`](crate::nlp::Sqp::solve_observed)); `y` is
    /// the last accepted point.
    Interrupted,
}

/// One SQP iteration: the QP step from the current point and its trial.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IterationStats {
    /// The ℓ1 merit `f + μ·violation` at the current point, before the step.
    pub merit: f64,
    /// The objective at the current point.
    pub objective: f64,
    /// Largest absolute constraint violation at the current point.
    pub violation: f64,
    /// Penalty weight `μ` used for the step.
    pub penalty: f64,
    /// Trust radius used for the step.
    pub trust_radius: f64,
    /// `‖Δ‖∞` of the step tried.
    pub step_norm: f64,
    /// Actual over predicted merit reduction (NaN when no trial was made,
    /// −∞ when the trial point could not be evaluated).
    pub ratio: f64,
    /// Whether the step (or its second-order correction) was accepted.
    pub accepted: bool,
    /// Whether the accepted point came from a second-order correction.
    pub second_order_correction: bool,
}

/// The result of [`Sqp::solve`](crate::nlp::Sqp::solve).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SqpSolution {
    /// The final point (within the variable bounds exactly).
    pub y: Vec<f64>,
    /// `f(y)`.
    pub objective: f64,
    /// `max(|c_j(y)|, max(0, g_k(y)))`.
    pub constraint_violation: f64,
    /// Why the solver stopped.
    pub status: SqpStatus,
    /// Iterations used (QP steps tried at an iterate, accepted or not).
    pub iterations: usize,
    /// Clarabel solves, including penalty re-solves, feasibility LPs and
    /// second-order corrections.
    pub qp_solves: usize,
    /// Of those, how many Clarabel solved only to reduced accuracy (`AlmostSolved`).
    pub qp_reduced_accuracy: usize,
    /// Final penalty weight `μ`.
    pub penalty: f64,
    /// Final trust radius.
    pub trust_radius: f64,
    /// Multiplier estimates `λ` of `c(y) = 0` from the last QP (convention
    /// `∇f + Jᵀλ + Gᵀν = 0` at a solution away from the bounds).
    pub equality_multipliers: Vec<f64>,
    /// Multiplier estimates `ν ≥ 0` of `g(y) ≤ 0` from the last QP.
    pub inequality_multipliers: Vec<f64>,
    /// One record per iteration.
    pub history: Vec<IterationStats>,
}

impl SqpSolution {
    /// How many trial points could not be evaluated (the objective or a
    /// constraint NaN or infinite there, or the model returning
    /// [`Error::NonFinite`](crate::Error::NonFinite)): each was a rejected
    /// step. Many of them in a [`SqpStatus::Stalled`] solve say the
    /// problem is not finite near the path the solver took.
    pub fn unevaluated_trials(&self) -> usize {
        self.history
            .iter()
            .filter(|s| s.ratio == f64::NEG_INFINITY)
            .count()
    }
}
