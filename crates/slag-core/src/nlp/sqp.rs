//! The ℓ1-penalty trust-region SQP solver (docs/spec/ALGORITHM.md §5).
//!
//! Each iteration, at the point `y` with penalty `μ` and radius `δ`:
//!
//! 1. Build the QP of [`qp`](super::qp): the quadratic model of the
//!    objective ([`HessianApproximation`]), the linearised constraints made
//!    elastic by slacks priced at `μ`, and the box of variable bounds ∩
//!    `‖Δ‖∞ ≤ δ`; solve it with Clarabel.
//! 2. Penalty steering (after Byrd, Nocedal & Waltz 2008): when the step
//!    leaves the linearised constraints violated, solve the feasibility LP
//!    (least linearised ℓ1 violation in the same box). If no reduction is
//!    possible and the LP step is not held back by the trust region, `y` is
//!    a stationary point of the violation: stop with
//!    [`SqpStatus::Infeasible`]. Otherwise raise `μ` until the step achieves
//!    a tenth of the achievable reduction.
//! 3. Converged when `y` is feasible and the first-order (KKT) conditions
//!    hold with the QP's multipliers: stationarity of the Lagrangian (bound
//!    multipliers counted only for active bounds) and complementarity, to
//!    `optimality_tolerance`; or, for a full QP step below `step_tolerance`,
//!    to its square root. The test is evaluated with the problem's own
//!    derivatives, so a loosely solved QP cannot fake convergence.
//! 4. Evaluate `y + Δ` (a component within `10⁻⁶ δ` of a variable bound is
//!    put on it); accept when the actual reduction of the merit
//!    `f + μ (Σ|c| + Σ max(0, g))` is at least `acceptance_ratio` times the
//!    reduction the QP predicts. A rejected step of a constrained problem
//!    gets one second-order correction (the QP re-solved with the
//!    constraints re-linearised around the trial point), against the
//!    Maratos effect.
//! 5. Accepted: `δ ← 2δ` if the model was good (ratio ≥ ¾) and the step hit
//!    the radius, `δ ← δ/2` if it was poor (ratio < ¼); update BFGS; test the
//!    KKT conditions at the new point with the same multipliers. Rejected:
//!    `δ ← ¼ min(δ, ‖Δ‖∞)`; below `min_trust_radius` the solve has
//!    [`SqpStatus::Stalled`], as it has when the model predicts no decrease
//!    measurable in floating point at a feasible point that fails the KKT
//!    test.
//!
//! A trial point where the objective or a constraint is NaN or infinite, or
//! where the model returns [`Error::NonFinite`], is a rejected step (the
//! radius shrinks); any other model error ends the solve with that error.
//! Non-finite values or malformed derivatives at the starting point or at an
//! accepted point are errors.

use std::ops::ControlFlow;

use crate::error::Result;
use crate::nlp::run::Run;
use crate::nlp::{IterationStats, NonlinearProgram, SqpSettings, SqpSolution};
#[cfg(doc)]
use crate::{Error, nlp::HessianApproximation, nlp::SqpStatus};

/// The SQP solver. Holds validated settings; [`Sqp::solve`] does the work.
#[derive(Clone, Debug)]
pub struct Sqp {
    settings: SqpSettings,
}

impl Sqp {
    /// A solver with `settings`, which are validated.
    pub fn new(settings: SqpSettings) -> Result<Self> {
        settings.validate()?;
        Ok(Self { settings })
    }

    /// The settings.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }

    /// Minimises `problem` from `y0` (projected into the variable bounds).
    ///
    /// Returns `Err` for bad input (wrong `y0` length, non-finite `y0`,
    /// inconsistent bounds), for model errors and non-finite or malformed
    /// model outputs at accepted points, and when Clarabel cannot even be set
    /// up; every other outcome, failures included, is an [`SqpSolution`]
    /// whose [`status`](SqpSolution::status) says why the solver stopped.
    pub fn solve<P: NonlinearProgram + ?Sized>(
        &self,
        problem: &P,
        y0: &[f64],
    ) -> Result<SqpSolution> {
        self.solve_observed(problem, y0, &mut |_| ControlFlow::Continue(()))
    }

    /// [`Sqp::solve`], showing `on_iteration` each iteration's statistics
    /// as it ends (the entries of [`SqpSolution::history`], in order): for
    /// progress reports, and to stop a long solve early (Ctrl-C, a
    /// deadline). Returning `ControlFlow::Break(())` ends the solve there
    /// with [`SqpStatus::Interrupted`] and the last accepted point (unless
    /// that iteration ended it anyway, which keeps its own status).
    ///
    /// ```
    /// use std::ops::ControlFlow;
    /// use slag_core::nlp::{NonlinearProgram, Sqp, SqpSettings, SqpStatus};
    ///
    /// /// min (y − 3)², unconstrained.
    /// struct Shift;
    /// impl NonlinearProgram for Shift {
    ///     fn num_variables(&self) -> usize { 1 }
    ///     fn objective(&self, y: &[f64]) -> slag_core::Result<f64> { Ok((y[0] - 3.0).powi(2)) }
    ///     fn gradient(&self, y: &[f64], g: &mut [f64]) -> slag_core::Result<()> {
    ///         g[0] = 2.0 * (y[0] - 3.0);
    ///         Ok(())
    ///     }
    /// }
    /// let sqp = Sqp::new(SqpSettings::default()).unwrap();
    /// let mut seen = 0;
    /// let solution = sqp
    ///     .solve_observed(&Shift, &[0.0], &mut |_stats| {
    ///         seen += 1;
    ///         ControlFlow::Break(()) // stop after the first iteration
    ///     })
    ///     .unwrap();
    /// assert_eq!(solution.status, SqpStatus::Interrupted);
    /// assert_eq!((seen, solution.iterations), (1, 1));
    /// ```
    pub fn solve_observed<P: NonlinearProgram + ?Sized>(
        &self,
        problem: &P,
        y0: &[f64],
        on_iteration: &mut dyn FnMut(&IterationStats) -> ControlFlow<()>,
    ) -> Result<SqpSolution> {
        Run::new(&self.settings, problem, y0)?.run(on_iteration)
    }
}
