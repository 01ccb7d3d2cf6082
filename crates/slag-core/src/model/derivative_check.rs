//! Checks a model's analytic derivatives against central finite differences.
//!
//! A wrong Jacobian does not fail loudly: the SQP takes poor steps, stalls
//! or reports an infeasible subproblem, and the plan is simply bad. These
//! functions compare each derivative a model supplies with a finite
//! difference of the function it differentiates, at a point the caller
//! chooses, and report the worst entry, so a sign or index slip is found
//! before any planning. (A derivative the model leaves to the trait's
//! default is itself that finite difference and reports an error of 0.)
//!
//! The differences are central ones with Richardson extrapolation, `(4
//! D(h/2) − D(h)) / 3` with `D(h)` the central difference of step `h =
//! 10⁻⁴ · max(1, |x_j|)` ([`CHECK_STEP`]): truncation error of order `h⁴`
//! instead of the planner's `h²` (see [`finite_difference_jacobian`]), so a
//! model whose features are narrow (the step-edge domain's 1 cm sigmoid)
//! is checked as sharply as a smooth one. (A derivative the model leaves
//! to the trait's default is itself a finite difference, and reports that
//! difference's own error, ~1e-10 for smooth models.)
//!
//! The error of an entry is the mixed measure `|a − d| / (1 + |d|)` (`a`
//! the analytic value, `d` the difference): relative for large entries,
//! absolute for small ones. For a model with features of 1 % of the
//! state's scale or wider the differences are accurate to ~1e-8 or
//! better, so a tolerance of 1e-6 ([`DEFAULT_TOLERANCE`]) separates
//! rounding from mistakes; a wrong entry is usually off by its own size.
//! A narrower feature needs the state rescaled (or the point moved off
//! it), not the tolerance raised.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result, check_finite, check_len};
use crate::model::{
    Dynamics, Goal, Observation, checked_jacobians, checked_observation_jacobian, checked_observe,
    checked_step,
};

/// The tolerance [`DerivativeCheck::passes`] is usually given.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// The checks' difference step, relative to `max(1, |x_j|)`.
pub const CHECK_STEP: f64 = 1e-4;

/// `∂F/∂x_j` for every `j` of a matrix function `f` (a vector function as
/// one column), by Richardson-extrapolated central differences (see the
/// module). `what` names `f` in errors.
fn richardson(
    what: &str,
    x: &DVector<f64>,
    mut f: impl FnMut(&DVector<f64>) -> Result<DMatrix<f64>>,
) -> Result<Vec<DMatrix<f64>>> {
    let mut xp = x.clone();
    let mut shape = None;
    let mut central = |xp: &mut DVector<f64>, j: usize, h: f64| -> Result<DMatrix<f64>> {
        xp[j] = x[j] + h;
        let fp = f(xp)?;
        xp[j] = x[j] - h;
        let fm = f(xp)?;
        xp[j] = x[j];
        let expected = *shape.get_or_insert(fp.shape());
        for got in [fp.shape(), fm.shape()] {
            if got != expected {
                return Err(Error::dimension(
                    format!("{what}: output entries"),
                    expected.0 * expected.1,
                    got.0 * got.1,
                ));
            }
        }
        check_finite(what, fp.as_slice())?;
        check_finite(what, fm.as_slice())?;
        Ok((fp - fm) / (2.0 * h))
    };
    (0..x.len())
        .map(|j| {
            let h = CHECK_STEP * x[j].abs().max(1.0);
            let coarse = central(&mut xp, j, h)?;
            let fine = central(&mut xp, j, 0.5 * h)?;
            Ok((fine * 4.0 - coarse) / 3.0)
        })
        .collect()
}

/// The Jacobian of a vector function `f` (rows its outputs), by
/// [`richardson`].
fn jacobian_of(
    what: &str,
    x: &DVector<f64>,
    mut f: impl FnMut(&DVector<f64>) -> Result<DVector<f64>>,
) -> Result<DMatrix<f64>> {
    let columns = richardson(what, x, |xp| {
        let v = f(xp)?;
        Ok(DMatrix::from_column_slice(v.len(), 1, v.as_slice()))
    })?;
    let rows = match columns.first() {
        Some(c) => c.nrows(),
        None => f(x)?.len(),
    };
    Ok(DMatrix::from_fn(rows, x.len(), |r, c| columns[c][(r, 0)]))
}

/// One derivative compared with its finite difference.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeCheck {
    /// Which derivative: `"dynamics ∂f/∂x"`, `"dynamics ∂f/∂u"`,
    /// `"observation H = ∂h/∂x"`, `"observation ∂H/∂x"` or `"goal ∂g/∂x"`.
    pub what: &'static str,
    /// The largest error `|a − d| / (1 + |d|)` over the entries (0 for a
    /// derivative without entries).
    pub max_error: f64,
    /// The worst entry's index: `[row, column]`, or `[j, row, column]` for
    /// `∂H/∂x_j`.
    pub entry: Vec<usize>,
    /// The worst entry's analytic value.
    pub analytic: f64,
    /// The worst entry's finite difference.
    pub finite_difference: f64,
}

impl DerivativeCheck {
    /// Whether every entry is within `tolerance` (see the module's error
    /// measure).
    pub fn passes(&self, tolerance: f64) -> bool {
        self.max_error <= tolerance
    }

    /// The comparison of `analytic` with `numeric` (the same shape).
    fn compare(what: &'static str, analytic: &[&DMatrix<f64>], numeric: &[DMatrix<f64>]) -> Self {
        let mut worst = Self {
            what,
            max_error: 0.0,
            entry: Vec::new(),
            analytic: 0.0,
            finite_difference: 0.0,
        };
        let several = analytic.len() > 1;
        for (j, (a, d)) in analytic.iter().zip(numeric).enumerate() {
            for c in 0..a.ncols() {
                for r in 0..a.nrows() {
                    let (av, dv) = (a[(r, c)], d[(r, c)]);
                    let error = (av - dv).abs() / (1.0 + dv.abs());
                    if worst.entry.is_empty() || error > worst.max_error {
                        worst.max_error = error;
                        worst.entry = if several { vec![j, r, c] } else { vec![r, c] };
                        worst.analytic = av;
                        worst.finite_difference = dv;
                    }
                }
            }
        }
        worst
    }
}

impl std::fmt::Display for DerivativeCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.entry.is_empty() {
            return write!(f, "{}: no entries", self.what);
        }
        write!(
            f,
            "{}: max error {:.2e} at {:?} (analytic {:.9e}, finite difference {:.9e})",
            self.what, self.max_error, self.entry, self.analytic, self.finite_difference
        )
    }
}

/// Checks `x`'s length against the model's state dimension.
fn check_state(what: &str, expected: usize, x: &DVector<f64>) -> Result<()> {
    check_len(what, expected, x.len())?;
    check_finite(what, x.as_slice())
}

/// The dynamics Jacobians `∂f/∂x` and `∂f/∂u` at `(x, u)` against central
/// differences of [`Dynamics::step`].
///
/// ```
/// use slag_core::domains::step_edge::StepEdge;
/// use slag_core::model::{DEFAULT_TOLERANCE, check_dynamics};
/// use slag_core::nalgebra::dvector;
///
/// let [a, b] = check_dynamics(&StepEdge, &dvector![0.03, -0.01], &dvector![0.02]).unwrap();
/// assert!(a.passes(DEFAULT_TOLERANCE) && b.passes(DEFAULT_TOLERANCE));
/// ```
pub fn check_dynamics<D: Dynamics + ?Sized>(
    dynamics: &D,
    x: &DVector<f64>,
    u: &DVector<f64>,
) -> Result<[DerivativeCheck; 2]> {
    check_state("derivative check: state x", dynamics.layout().dim(), x)?;
    check_state("derivative check: action u", dynamics.action_dim(), u)?;
    // The function first: a wrong output length is its fault, not the
    // Jacobian's.
    checked_step(dynamics, x, u)?;
    let (a, b) = checked_jacobians(dynamics, x, u)?;
    let da = jacobian_of("dynamics f(x, u)", x, |xp| dynamics.step(xp, u))?;
    let db = jacobian_of("dynamics f(x, u)", u, |up| dynamics.step(x, up))?;
    Ok([
        DerivativeCheck::compare("dynamics ∂f/∂x", &[&a], &[da]),
        DerivativeCheck::compare("dynamics ∂f/∂u", &[&b], &[db]),
    ])
}

/// The observation Jacobian `H = ∂h/∂x` against central differences of
/// [`Observation::observe`], and its derivatives `∂H/∂x_j` (those of
/// [`Observation::jacobian_derivatives`]) against central differences of
/// [`Observation::jacobian`], at the state `x` (`n` components).
pub fn check_observation<O: Observation + ?Sized>(
    observation: &O,
    x: &DVector<f64>,
    n: usize,
) -> Result<[DerivativeCheck; 2]> {
    check_state("derivative check: state x", n, x)?;
    let p = observation.observation_dim();
    checked_observe(observation, x)?;
    let h = checked_observation_jacobian(observation, x)?;
    let dh = jacobian_of("observation h(x)", x, |xp| observation.observe(xp))?;
    let second = observation.jacobian_derivatives(x)?;
    check_len(
        "observation ∂H/∂x (one p × n matrix per state component)",
        n,
        second.len(),
    )?;
    for d in &second {
        if d.shape() != (p, n) {
            return Err(Error::dimension(
                "observation ∂H/∂x_j (p × n entries)",
                p * n,
                d.len(),
            ));
        }
        check_finite("observation ∂H/∂x", d.as_slice())?;
    }
    let numeric = richardson("observation Jacobian H(x)", x, |xp| {
        checked_observation_jacobian(observation, xp)
    })?;
    let second: Vec<&DMatrix<f64>> = second.iter().collect();
    Ok([
        DerivativeCheck::compare("observation H = ∂h/∂x", &[&h], &[dh]),
        DerivativeCheck::compare("observation ∂H/∂x", &second, &numeric),
    ])
}

/// The goal Jacobian `∂g/∂x` against central differences of
/// [`Goal::residual`], at the state `x` (`n` components).
pub fn check_goal<G: Goal + ?Sized>(
    goal: &G,
    x: &DVector<f64>,
    n: usize,
) -> Result<DerivativeCheck> {
    check_state("derivative check: state x", n, x)?;
    let g = goal.residual(x)?;
    check_len("goal residual g(x)", goal.dim(), g.len())?;
    crate::error::check_finite_at("goal residual g(x)", g.as_slice(), || {
        format!("x = {}", crate::error::show_vector(x.as_slice()))
    })?;
    let jac = goal.jacobian(x)?;
    if jac.shape() != (goal.dim(), n) {
        return Err(Error::dimension(
            "goal Jacobian ∂g/∂x (d × n entries)",
            goal.dim() * n,
            jac.len(),
        ));
    }
    check_finite("goal Jacobian ∂g/∂x", jac.as_slice())?;
    let numeric = jacobian_of("goal g(x)", x, |xp| goal.residual(xp))?;
    Ok(DerivativeCheck::compare("goal ∂g/∂x", &[&jac], &[numeric]))
}

/// Every derivative of a model that is its own dynamics, observation and
/// goal (as the step-edge domain), at `(x, u)`: [`check_dynamics`],
/// [`check_observation`] and [`check_goal`] in that order.
pub fn check_model<M: Dynamics + Observation + Goal + ?Sized>(
    model: &M,
    x: &DVector<f64>,
    u: &DVector<f64>,
) -> Result<Vec<DerivativeCheck>> {
    let n = model.layout().dim();
    let mut checks: Vec<DerivativeCheck> = check_dynamics(model, x, u)?.into();
    checks.extend(check_observation(model, x, n)?);
    checks.push(check_goal(model, x, n)?);
    Ok(checks)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::domains::step_edge::StepEdge;
    use crate::model::StateLayout;
    use nalgebra::dvector;

    /// A pendulum-like model with analytic derivatives, one of which can be
    /// made wrong (`slip`: the sign of `∂h₁/∂x₀` flipped).
    struct Swing {
        slip: bool,
    }

    impl Dynamics for Swing {
        fn layout(&self) -> StateLayout {
            StateLayout::new(1, 1)
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
            Ok(dvector![x[0] + 0.1 * x[1].sin() * u[0], x[1]])
        }
        fn jacobians(
            &self,
            x: &DVector<f64>,
            u: &DVector<f64>,
        ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
            Ok((
                DMatrix::from_row_slice(2, 2, &[1.0, 0.1 * x[1].cos() * u[0], 0.0, 1.0]),
                DMatrix::from_row_slice(2, 1, &[0.1 * x[1].sin(), 0.0]),
            ))
        }
    }

    impl Observation for Swing {
        fn observation_dim(&self) -> usize {
            2
        }
        fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
            Ok(dvector![x[0] * x[1], (x[0] - x[1]).exp()])
        }
        fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
            let e = (x[0] - x[1]).exp();
            let sign = if self.slip { -1.0 } else { 1.0 };
            Ok(DMatrix::from_row_slice(2, 2, &[x[1], x[0], sign * e, -e]))
        }
        fn jacobian_derivatives(&self, x: &DVector<f64>) -> Result<Vec<DMatrix<f64>>> {
            let e = (x[0] - x[1]).exp();
            Ok(vec![
                DMatrix::from_row_slice(2, 2, &[0.0, 1.0, e, -e]),
                DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -e, e]),
            ])
        }
        fn noise_covariance(&self) -> DMatrix<f64> {
            DMatrix::identity(2, 2)
        }
    }

    impl Goal for Swing {
        fn dim(&self) -> usize {
            1
        }
        fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
            Ok(dvector![x[0].powi(3)])
        }
        fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
            Ok(DMatrix::from_row_slice(1, 2, &[3.0 * x[0] * x[0], 0.0]))
        }
    }

    #[test]
    fn correct_derivatives_pass_at_rounding_level() {
        let (x, u) = (dvector![0.7, -1.3], dvector![0.4]);
        let checks = check_model(&Swing { slip: false }, &x, &u).unwrap();
        assert_eq!(checks.len(), 5);
        for c in &checks {
            assert!(c.max_error < 1e-9, "{c}");
        }
        // The step edge's 1 cm sigmoid, on its steep flank and at its
        // centre (where the second derivative changes sign).
        for x in [dvector![0.02, 0.005], dvector![0.0, 0.0]] {
            let checks = check_model(&StepEdge, &x, &dvector![0.01]).unwrap();
            for c in &checks {
                assert!(c.max_error < 1e-8, "{c}");
            }
        }
    }

    #[test]
    fn a_wrong_entry_is_named_with_both_values() {
        let (x, u) = (dvector![0.7, -1.3], dvector![0.4]);
        let checks = check_model(&Swing { slip: true }, &x, &u).unwrap();
        let e = (2.0_f64).exp();
        let h = &checks[2];
        assert_eq!(h.what, "observation H = ∂h/∂x");
        assert_eq!(h.entry, vec![1, 0]);
        assert!((h.analytic + e).abs() < 1e-12, "{h}");
        assert!((h.finite_difference - e).abs() < 1e-7, "{h}");
        assert!((h.max_error - 2.0 * e / (1.0 + e)).abs() < 1e-7, "{h}");
        assert!(!h.passes(DEFAULT_TOLERANCE));
        // ∂H/∂x is now checked against differences of the wrong H:
        // correct second derivatives disagree with it too, at ∂H₁₀/∂x₀
        // (the slipped entry's derivative).
        let second = &checks[3];
        assert!(!second.passes(DEFAULT_TOLERANCE), "{second}");
        assert_eq!(second.entry[1..], [1, 0]);
        // The others are unaffected.
        for c in [&checks[0], &checks[1], &checks[4]] {
            assert!(c.passes(DEFAULT_TOLERANCE), "{c}");
        }
    }

    #[test]
    fn bad_points_are_typed_errors() {
        let model = Swing { slip: false };
        let err = check_dynamics(&model, &dvector![0.0], &dvector![0.0]).unwrap_err();
        assert!(matches!(err, Error::DimensionMismatch { .. }), "{err}");
        let err = check_dynamics(&model, &dvector![0.0, 0.0], &dvector![f64::NAN]).unwrap_err();
        assert!(matches!(err, Error::NonFinite { .. }), "{err}");
        assert!(err.to_string().contains("action u"), "{err}");
        let err = check_goal(&model, &dvector![0.0, 0.0, 0.0], 2).unwrap_err();
        assert!(err.to_string().contains("state x"), "{err}");
    }

    #[test]
    fn a_non_finite_jacobian_is_named_with_where_it_was_evaluated() {
        struct NanJacobian;
        impl Dynamics for NanJacobian {
            fn layout(&self) -> StateLayout {
                StateLayout::new(1, 1)
            }
            fn action_dim(&self) -> usize {
                1
            }
            fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
                Ok(dvector![x[0] + u[0], x[1]])
            }
            fn jacobians(
                &self,
                _x: &DVector<f64>,
                _u: &DVector<f64>,
            ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
                Ok((DMatrix::from_element(2, 2, f64::NAN), DMatrix::zeros(2, 1)))
            }
        }
        let err = check_dynamics(&NanJacobian, &dvector![0.1, 0.2], &dvector![0.5]).unwrap_err();
        assert!(
            matches!(&err, Error::NonFinite { what }
                if what == "dynamics Jacobian ∂f/∂x at x = [0.1, 0.2], u = [0.5]"),
            "{err}"
        );
    }

    #[test]
    fn a_function_of_the_wrong_length_is_blamed_not_its_jacobian() {
        /// A model whose `f`, `h` and `g` are each one component short.
        struct Short;
        impl Dynamics for Short {
            fn layout(&self) -> StateLayout {
                StateLayout::new(1, 1)
            }
            fn action_dim(&self) -> usize {
                1
            }
            fn step(&self, x: &DVector<f64>, _u: &DVector<f64>) -> Result<DVector<f64>> {
                Ok(dvector![x[0]])
            }
        }
        impl Observation for Short {
            fn observation_dim(&self) -> usize {
                2
            }
            fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
                Ok(dvector![x[0]])
            }
            fn noise_covariance(&self) -> DMatrix<f64> {
                DMatrix::identity(2, 2)
            }
        }
        impl Goal for Short {
            fn dim(&self) -> usize {
                2
            }
            fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
                Ok(dvector![x[0]])
            }
        }
        let (x, u) = (dvector![0.1, 0.2], dvector![0.0]);
        let named = |err: Error, what: &str| {
            assert!(
                matches!(&err, Error::DimensionMismatch { what: w, expected: 2, got: 1 } if w == what),
                "{err}"
            );
        };
        named(
            check_dynamics(&Short, &x, &u).unwrap_err(),
            "dynamics output f(x, u)",
        );
        named(
            check_observation(&Short, &x, 2).unwrap_err(),
            "observation output h(x)",
        );
        named(check_goal(&Short, &x, 2).unwrap_err(), "goal residual g(x)");
    }
}
