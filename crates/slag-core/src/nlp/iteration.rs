//! One iteration of the SQP: the steered QP step, the convergence tests
//! on it, the trial point with its second-order correction, and the
//! trust-region update (see [`Sqp`](super::Sqp) for the scheme).

use std::ops::ControlFlow;

use crate::error::Result;
use crate::nlp::eval::Values;
use crate::nlp::qp::{QpOutcome, QpStep};
use crate::nlp::run::{Run, inf_norm};
use crate::nlp::step_box::StepBox;
use crate::nlp::{NonlinearProgram, SqpStatus};

/// Go on with a value, or stop the solve with a status.
pub(super) type Flow<T> = ControlFlow<SqpStatus, T>;

/// A trial point that passed the acceptance test (or not), and how it was reached.
struct Trial {
    values: Option<Values>,
    delta: Vec<f64>,
    step: QpStep,
    ratio: f64,
    limited: bool,
    corrected: bool,
}

impl<P: NonlinearProgram + ?Sized> Run<'_, P> {
    /// One iteration; `Some(status)` to stop.
    pub(super) fn iterate(&mut self) -> Result<Option<SqpStatus>> {
        let s = self.s;
        let bx = StepBox::new(&self.point.y, &self.bounds, self.radius);
        let (v0, v0_max) = (self.point.violation_l1(), self.point.violation_max());
        let feasible = v0_max <= s.constraint_tolerance;
        let step = match self.steered_step(&bx, v0, feasible)? {
            Flow::Continue(step) => step,
            Flow::Break(status) => return Ok(Some(status)),
        };
        let (trial_y, delta) = self.take(&step.delta, &bx);
        let step_norm = inf_norm(&delta);
        let limited = bx.limits(&step.delta);
        let merit0 = self.point.merit(self.penalty);
        let model = self.sub.as_ref().map_or(0.0, |sub| sub.model_value(&delta));
        let pred = -model + self.penalty * (v0 - step.slack_l1);

        // Converged: first-order conditions with this QP's multipliers, or a
        // tiny full step backed by approximate ones.
        let tiny_step = step_norm <= s.step_tolerance * (1.0 + inf_norm(&self.point.y));
        let loose = s.optimality_tolerance.sqrt();
        if feasible
            && (self.kkt_satisfied(&step, s.optimality_tolerance)?
                || (tiny_step && !limited && self.kkt_satisfied(&step, loose)?))
        {
            self.record(v0_max, bx.radius, step_norm, f64::NAN, false, false);
            self.keep_multipliers(&step);
            return Ok(Some(SqpStatus::Converged));
        }
        if pred <= 10.0 * f64::EPSILON * (1.0 + merit0.abs()) {
            // No decrease the merit could show in floating point.
            self.record(v0_max, bx.radius, step_norm, f64::NAN, false, false);
            if !feasible {
                return Ok((!self.raise_penalty()).then_some(SqpStatus::Infeasible));
            }
            if self.kkt_satisfied(&step, loose)? {
                self.keep_multipliers(&step);
                return Ok(Some(SqpStatus::Converged));
            }
            return Ok(Some(SqpStatus::Stalled));
        }

        let values = self.trial(trial_y)?;
        let ratio = self.ratio(merit0, pred, values.as_ref());
        let mut trial = Trial {
            values,
            delta,
            step,
            ratio,
            limited,
            corrected: false,
        };
        if ratio < s.acceptance_ratio && s.second_order_correction {
            match self.second_order_correction(&trial, &bx, merit0, pred)? {
                Flow::Continue(Some(better)) => trial = better,
                Flow::Continue(None) => {}
                Flow::Break(status) => return Ok(Some(status)),
            }
        }
        let Trial {
            values,
            delta,
            step,
            ratio,
            limited,
            corrected,
        } = trial;
        let step_norm = inf_norm(&delta);
        let accepted = ratio >= s.acceptance_ratio;
        self.record(
            v0_max,
            bx.radius,
            step_norm,
            ratio,
            accepted,
            accepted && corrected,
        );

        let Some(next) = values.filter(|_| accepted) else {
            let base = if step_norm > 0.0 {
                self.radius.min(step_norm)
            } else {
                self.radius
            };
            self.radius = 0.25 * base;
            return Ok((self.radius < s.min_trust_radius).then_some(SqpStatus::Stalled));
        };
        self.accept(next, &delta, &step)?;
        let mut radius = self.radius;
        if ratio >= 0.75 && limited {
            radius *= 2.0;
        } else if ratio < 0.25 {
            radius *= 0.5;
        }
        self.radius = radius.clamp(s.min_trust_radius, s.max_trust_radius);
        let tol = s.optimality_tolerance;
        Ok(self
            .kkt_satisfied(&step, tol)?
            .then_some(SqpStatus::Converged))
    }

    /// The QP step with the penalty steered: when the step leaves the
    /// linearised constraints violated, the feasibility LP tells how much
    /// reduction is achievable; none (with the LP step inside the trust
    /// region) at an infeasible point means a stationary point of the
    /// violation, otherwise `μ` grows until the step achieves a tenth of it
    /// (or meets the linearised constraints to tolerance).
    fn steered_step(&mut self, bx: &StepBox, v0: f64, feasible: bool) -> Result<Flow<QpStep>> {
        let (eq, ineq) = (self.point.eq.clone(), self.point.ineq.clone());
        let mut step = match self.solve_qp(&eq, &ineq, bx)? {
            Flow::Continue(step) => step,
            stop => return Ok(stop),
        };
        let constrained = !(eq.is_empty() && ineq.is_empty());
        let lin_tol = 0.1 * self.s.constraint_tolerance;
        if !constrained || step.slack_max <= lin_tol {
            return Ok(Flow::Continue(step));
        }
        let lp = match self.sub.as_ref() {
            Some(sub) => sub.solve_feasibility(&eq, &ineq, bx)?,
            None => QpOutcome::Failed("internal: no subproblem".into()),
        };
        let lp = match self.tally(lp) {
            Flow::Continue(lp) => lp,
            stop => return Ok(stop),
        };
        let achievable = (v0 - lp.slack_l1).max(0.0);
        if !feasible && achievable <= 1e-9 * v0 && !bx.limits(&lp.delta) {
            self.record(
                self.point.violation_max(),
                bx.radius,
                0.0,
                f64::NAN,
                false,
                false,
            );
            return Ok(Flow::Break(SqpStatus::Infeasible));
        }
        loop {
            let enough = step.slack_max <= lin_tol || v0 - step.slack_l1 >= 0.1 * achievable;
            if enough || !self.raise_penalty() {
                break;
            }
            step = match self.solve_qp(&eq, &ineq, bx)? {
                Flow::Continue(step) => step,
                stop => return Ok(stop),
            };
        }
        Ok(Flow::Continue(step))
    }

    /// After a rejected step of a constrained problem: the QP re-solved with
    /// the constraints re-linearised around the trial point,
    /// `c(y+Δ) + J(Δ' − Δ)`, judged against the original prediction.
    fn second_order_correction(
        &mut self,
        rejected: &Trial,
        bx: &StepBox,
        merit0: f64,
        pred: f64,
    ) -> Result<Flow<Option<Trial>>> {
        let Some(t) = rejected.values.as_ref() else {
            return Ok(Flow::Continue(None));
        };
        if t.eq.is_empty() && t.ineq.is_empty() {
            return Ok(Flow::Continue(None));
        }
        let minus: Vec<f64> = rejected.delta.iter().map(|d| -d).collect();
        let (ce, ci) = self.derivs.linearise(&t.eq, &t.ineq, &minus)?;
        let step = match self.solve_qp(&ce, &ci, bx)? {
            Flow::Continue(step) => step,
            Flow::Break(status) => return Ok(Flow::Break(status)),
        };
        let (y, delta) = self.take(&step.delta, bx);
        let values = self.trial(y)?;
        let ratio = self.ratio(merit0, pred, values.as_ref());
        if ratio < self.s.acceptance_ratio {
            return Ok(Flow::Continue(None));
        }
        let limited = bx.limits(&step.delta);
        Ok(Flow::Continue(Some(Trial {
            values,
            delta,
            step,
            ratio,
            limited,
            corrected: true,
        })))
    }

    /// Actual over predicted merit reduction; −∞ for an unevaluable trial.
    fn ratio(&self, merit0: f64, pred: f64, trial: Option<&Values>) -> f64 {
        trial.map_or(f64::NEG_INFINITY, |t| {
            (merit0 - t.merit(self.penalty)) / pred
        })
    }
}
