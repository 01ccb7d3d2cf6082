//! The state of one SQP solve and its bookkeeping: evaluations, QP solves,
//! acceptance of a step, the KKT test and the final report. One iteration
//! itself is in [`iteration`](super::iteration).

use std::ops::ControlFlow;

use crate::error::{Error, Result, check_finite, check_len};
use crate::nlp::eval::{Bounds, Derivatives, Values};
use crate::nlp::hessian::HessianModel;
use crate::nlp::iteration::Flow;
use crate::nlp::qp::{QpOutcome, QpStep, Subproblem};
use crate::nlp::step_box::StepBox;
use crate::nlp::{IterationStats, NonlinearProgram, SqpSettings, SqpSolution, SqpStatus};

/// `‖v‖∞`.
pub(super) fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// The state of one solve.
pub(super) struct Run<'a, P: ?Sized> {
    pub(super) s: &'a SqpSettings,
    pub(super) problem: &'a P,
    pub(super) bounds: Bounds,
    pub(super) hessian: HessianModel,
    pub(super) point: Values,
    pub(super) derivs: Derivatives,
    pub(super) eq_mult: Vec<f64>,
    pub(super) ineq_mult: Vec<f64>,
    pub(super) penalty: f64,
    pub(super) radius: f64,
    /// The QP at `point`, built on first use and dropped when the point moves.
    pub(super) sub: Option<Subproblem>,
    pub(super) history: Vec<IterationStats>,
    pub(super) iterations: usize,
    pub(super) qp_solves: usize,
    pub(super) qp_reduced_accuracy: usize,
}

impl<'a, P: NonlinearProgram + ?Sized> Run<'a, P> {
    /// Checks the input, evaluates the starting point (projected into the
    /// bounds) and resolves the Hessian model.
    pub(super) fn new(s: &'a SqpSettings, problem: &'a P, y0: &[f64]) -> Result<Self> {
        let n = problem.num_variables();
        if n == 0 {
            return Err(Error::invalid(
                "num_variables",
                "the problem has no variables",
            ));
        }
        check_len("y0", n, y0.len())?;
        check_finite("y0", y0)?;
        let bounds = Bounds::of(problem)?;
        let point = Values::evaluate(problem, bounds.project(y0))?;
        point.check_finite()?;
        let derivs = Derivatives::evaluate(problem, &point.y)?;
        let hessian = HessianModel::choose(s.hessian, s.hessian_regularization, problem, &point.y)?;
        Ok(Self {
            s,
            problem,
            bounds,
            hessian,
            eq_mult: vec![0.0; point.eq.len()],
            ineq_mult: vec![0.0; point.ineq.len()],
            point,
            derivs,
            penalty: s.initial_penalty,
            radius: s.initial_trust_radius,
            sub: None,
            history: Vec::new(),
            iterations: 0,
            qp_solves: 0,
            qp_reduced_accuracy: 0,
        })
    }

    /// Iterates until a stop, showing `on_iteration` each iteration's
    /// statistics (a `Break` after an iteration that did not end the solve
    /// stops it with [`SqpStatus::Interrupted`]); the report.
    pub(super) fn run(
        mut self,
        on_iteration: &mut dyn FnMut(&IterationStats) -> ControlFlow<()>,
    ) -> Result<SqpSolution> {
        let status = loop {
            if self.iterations >= self.s.max_iterations {
                break SqpStatus::IterationLimit;
            }
            self.iterations += 1;
            let recorded = self.history.len();
            let status = self.iterate()?;
            let flow = match self.history.get(recorded..) {
                Some([.., stats]) => on_iteration(stats),
                _ => ControlFlow::Continue(()),
            };
            if let Some(status) = status {
                break status;
            }
            if flow.is_break() {
                break SqpStatus::Interrupted;
            }
        };
        Ok(self.finish(status))
    }

    /// Counts a solve; a failure breaks with [`SqpStatus::QpFailure`].
    pub(super) fn tally(&mut self, outcome: QpOutcome) -> Flow<QpStep> {
        self.qp_solves += 1;
        match outcome {
            QpOutcome::Solved(step) => {
                self.qp_reduced_accuracy += usize::from(step.reduced_accuracy);
                Flow::Continue(step)
            }
            QpOutcome::Failed(reason) => Flow::Break(SqpStatus::QpFailure { reason }),
        }
    }

    /// Solves the penalised QP at the current point with constants
    /// `(eq, ineq)`; a Clarabel failure breaks with [`SqpStatus::QpFailure`].
    pub(super) fn solve_qp(
        &mut self,
        eq: &[f64],
        ineq: &[f64],
        bx: &StepBox,
    ) -> Result<Flow<QpStep>> {
        if self.sub.is_none() {
            let hess = self.hessian.matrix(self.problem, &self.point.y)?;
            let d = &self.derivs;
            self.sub = Some(Subproblem::new(
                hess,
                &d.gradient,
                &d.eq_jac,
                &d.ineq_jac,
                &self.bounds.fixed,
                self.s.qp_tolerance,
                self.s.qp_max_iterations,
            ));
        }
        let outcome = match self.sub.as_mut() {
            Some(sub) => sub.solve(self.penalty, eq, ineq, bx)?,
            None => QpOutcome::Failed("internal: no subproblem".into()),
        };
        Ok(self.tally(outcome))
    }

    /// Raises the penalty; `false` if it is already at its maximum.
    pub(super) fn raise_penalty(&mut self) -> bool {
        if self.penalty >= self.s.max_penalty {
            return false;
        }
        self.penalty = (self.penalty * self.s.penalty_growth).min(self.s.max_penalty);
        true
    }

    /// Evaluates a trial point; `None` if a value is not finite.
    pub(super) fn trial(&self, y: Vec<f64>) -> Result<Option<Values>> {
        match Values::evaluate(self.problem, y) {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            Ok(_) | Err(Error::NonFinite { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// `y + Δ` within the bounds, and the step actually taken. A component
    /// within `1e-6·δ` of a variable bound's side of the box is put on the
    /// bound exactly: Clarabel, an interior-point solver, stops just short
    /// of active bounds, and a bound is active (for the KKT test) only when
    /// met.
    pub(super) fn take(&self, delta: &[f64], bx: &StepBox) -> (Vec<f64>, Vec<f64>) {
        let snap = 1e-6 * bx.radius;
        let b = &self.bounds;
        let sides = bx.lower.iter().zip(&bx.upper);
        let y: Vec<f64> = (self.point.y.iter().zip(delta))
            .zip(sides.zip(b.lower.iter().zip(&b.upper)))
            .map(|((&y, &d), ((&lo, &hi), (&lb, &ub)))| {
                if lo > -bx.radius && d <= lo + snap {
                    lb
                } else if hi < bx.radius && d >= hi - snap {
                    ub
                } else {
                    (y + d).clamp(lb, ub)
                }
            })
            .collect();
        let step = y.iter().zip(&self.point.y).map(|(a, b)| a - b).collect();
        (y, step)
    }

    /// Moves to the accepted point `next` reached by `delta` from QP `step`.
    pub(super) fn accept(&mut self, next: Values, delta: &[f64], step: &QpStep) -> Result<()> {
        let derivs = Derivatives::evaluate(self.problem, &next.y)?;
        self.hessian
            .update(delta, &self.derivs, &derivs, &step.eq_mult, &step.ineq_mult)?;
        self.point = next;
        self.derivs = derivs;
        self.sub = None;
        self.keep_multipliers(step);
        Ok(())
    }

    pub(super) fn keep_multipliers(&mut self, step: &QpStep) {
        self.eq_mult.clone_from(&step.eq_mult);
        self.ineq_mult.clone_from(&step.ineq_mult);
    }

    /// The first-order (KKT) conditions at the current point, to relative
    /// tolerance `tol`, with the multipliers of the QP `step` (solved here or
    /// at the previous point): feasibility, stationarity of the Lagrangian,
    /// and complementarity. A bound multiplier counts only if its bound is
    /// active, so trust-region multipliers, or any a loosely solved QP
    /// made up, cannot fake stationarity: a pass certifies the point
    /// whatever the QP's accuracy.
    pub(super) fn kkt_satisfied(&self, step: &QpStep, tol: f64) -> Result<bool> {
        let ctol = self.s.constraint_tolerance;
        if self.point.violation_max() > ctol {
            return Ok(false);
        }
        let mut grad = self
            .derivs
            .lagrangian_gradient(&step.eq_mult, &step.ineq_mult)?;
        let b = &self.bounds;
        let bounds = b.lower.iter().zip(&b.upper).zip(&b.fixed);
        for (((g, &z), &y), ((&lo, &hi), &fixed)) in grad
            .iter_mut()
            .zip(&step.bound_mult)
            .zip(&self.point.y)
            .zip(bounds)
        {
            let active =
                |bound: f64, gap: f64| bound.is_finite() && gap <= ctol * (1.0 + bound.abs());
            if fixed || (z > 0.0 && active(hi, hi - y)) || (z < 0.0 && active(lo, y - lo)) {
                *g += z;
            }
        }
        let scale = inf_norm(&self.derivs.gradient).max(1.0);
        let complementarity = self
            .point
            .ineq
            .iter()
            .zip(&step.ineq_mult)
            .fold(0.0_f64, |m, (g, v)| m.max((g * v).abs()));
        Ok(inf_norm(&grad) <= tol * scale && complementarity <= tol * scale)
    }

    pub(super) fn record(
        &mut self,
        violation: f64,
        radius: f64,
        step_norm: f64,
        ratio: f64,
        accepted: bool,
        soc: bool,
    ) {
        self.history.push(IterationStats {
            merit: self.point.merit(self.penalty),
            objective: self.point.objective,
            violation,
            penalty: self.penalty,
            trust_radius: radius,
            step_norm,
            ratio,
            accepted,
            second_order_correction: soc,
        });
    }

    fn finish(self, status: SqpStatus) -> SqpSolution {
        SqpSolution {
            objective: self.point.objective,
            constraint_violation: self.point.violation_max(),
            y: self.point.y,
            status,
            iterations: self.iterations,
            qp_solves: self.qp_solves,
            qp_reduced_accuracy: self.qp_reduced_accuracy,
            penalty: self.penalty,
            trust_radius: self.radius,
            equality_multipliers: self.eq_mult,
            inequality_multipliers: self.ineq_mult,
            history: self.history,
        }
    }
}
