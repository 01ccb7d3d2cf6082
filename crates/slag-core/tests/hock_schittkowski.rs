//! The SQP solver on problems of Hock & Schittkowski ("Test examples for
//! nonlinear programming codes", 1981) from their standard starting points,
//! on problems with known optima, on failure paths, and on a large sparse
//! direct-transcription-like problem.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use slag_core::Error;
use slag_core::nlp::{
    HessianApproximation, NonlinearProgram, SparseMatrix, Sqp, SqpSettings, SqpSolution, SqpStatus,
};

type R<T> = slag_core::Result<T>;

fn solve(problem: &dyn NonlinearProgram, y0: &[f64], settings: SqpSettings) -> SqpSolution {
    Sqp::new(settings)
        .expect("valid settings")
        .solve(problem, y0)
        .expect("solve runs")
}

/// Checks convergence to `x*`, `f*` within `tol` relative (absolute near 0).
fn assert_optimum(name: &str, sol: &SqpSolution, x_star: &[f64], f_star: f64, tol: f64) {
    assert_eq!(sol.status, SqpStatus::Converged, "{name}: {sol:#?}");
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1.0);
    for (i, (x, xs)) in sol.y.iter().zip(x_star).enumerate() {
        assert!(rel(*x, *xs) < tol, "{name}: x[{i}] = {x}, expected {xs}");
    }
    assert!(
        rel(sol.objective, f_star) < tol,
        "{name}: f = {}, expected {f_star}",
        sol.objective
    );
    println!(
        "{name}: {} iterations, {} QP solves",
        sol.iterations, sol.qp_solves
    );
}

/// HS6: min (1 − x₁)² s.t. 10(x₂ − x₁²) = 0.
struct Hs6;
impl NonlinearProgram for Hs6 {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_equalities(&self) -> usize {
        1
    }
    fn objective(&self, y: &[f64]) -> R<f64> {
        Ok((1.0 - y[0]).powi(2))
    }
    fn gradient(&self, y: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = -2.0 * (1.0 - y[0]);
        g[1] = 0.0;
        Ok(())
    }
    fn equalities(&self, y: &[f64], c: &mut [f64]) -> R<()> {
        c[0] = 10.0 * (y[1] - y[0] * y[0]);
        Ok(())
    }
    fn equality_jacobian(&self, y: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(1, 2);
        j.push(0, 0, -20.0 * y[0])?;
        j.push(0, 1, 10.0)?;
        Ok(j)
    }
}

/// HS7: min ln(1 + x₁²) − x₂ s.t. (1 + x₁²)² + x₂² − 4 = 0.
struct Hs7;
impl NonlinearProgram for Hs7 {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_equalities(&self) -> usize {
        1
    }
    fn objective(&self, y: &[f64]) -> R<f64> {
        Ok((1.0 + y[0] * y[0]).ln() - y[1])
    }
    fn gradient(&self, y: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = 2.0 * y[0] / (1.0 + y[0] * y[0]);
        g[1] = -1.0;
        Ok(())
    }
    fn equalities(&self, y: &[f64], c: &mut [f64]) -> R<()> {
        c[0] = (1.0 + y[0] * y[0]).powi(2) + y[1] * y[1] - 4.0;
        Ok(())
    }
    fn equality_jacobian(&self, y: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(1, 2);
        j.push(0, 0, 4.0 * y[0] * (1.0 + y[0] * y[0]))?;
        j.push(0, 1, 2.0 * y[1])?;
        Ok(j)
    }
}

/// HS71: min x₁x₄(x₁ + x₂ + x₃) + x₃ s.t. x₁x₂x₃x₄ ≥ 25, Σxᵢ² = 40, 1 ≤ x ≤ 5.
struct Hs71;
impl NonlinearProgram for Hs71 {
    fn num_variables(&self) -> usize {
        4
    }
    fn num_equalities(&self) -> usize {
        1
    }
    fn num_inequalities(&self) -> usize {
        1
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![1.0; 4], vec![5.0; 4])
    }
    fn objective(&self, x: &[f64]) -> R<f64> {
        Ok(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
        Ok(())
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> R<()> {
        c[0] = x.iter().map(|v| v * v).sum::<f64>() - 40.0;
        Ok(())
    }
    fn inequalities(&self, x: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = 25.0 - x[0] * x[1] * x[2] * x[3];
        Ok(())
    }
    fn equality_jacobian(&self, x: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(1, 4);
        for (i, v) in x.iter().enumerate() {
            j.push(0, i, 2.0 * v)?;
        }
        Ok(j)
    }
    fn inequality_jacobian(&self, x: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(1, 4);
        j.push(0, 0, -x[1] * x[2] * x[3])?;
        j.push(0, 1, -x[0] * x[2] * x[3])?;
        j.push(0, 2, -x[0] * x[1] * x[3])?;
        j.push(0, 3, -x[0] * x[1] * x[2])?;
        Ok(j)
    }
}

/// HS1: Rosenbrock's function with the bound x₂ ≥ −1.5.
struct Hs1;
impl NonlinearProgram for Hs1 {
    fn num_variables(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![f64::NEG_INFINITY, -1.5], vec![f64::INFINITY; 2])
    }
    fn objective(&self, y: &[f64]) -> R<f64> {
        Ok(100.0 * (y[1] - y[0] * y[0]).powi(2) + (1.0 - y[0]).powi(2))
    }
    fn gradient(&self, y: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = -400.0 * y[0] * (y[1] - y[0] * y[0]) - 2.0 * (1.0 - y[0]);
        g[1] = 200.0 * (y[1] - y[0] * y[0]);
        Ok(())
    }
}

/// HS35 (Beale): a convex QP with one linear inequality and x ≥ 0. With
/// `exact_hessian` it offers its (constant, positive definite) Hessian.
struct Hs35 {
    exact_hessian: bool,
}
impl NonlinearProgram for Hs35 {
    fn num_variables(&self) -> usize {
        3
    }
    fn num_inequalities(&self) -> usize {
        1
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![0.0; 3], vec![f64::INFINITY; 3])
    }
    fn objective(&self, x: &[f64]) -> R<f64> {
        Ok(9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
            + 2.0 * x[0] * x[0]
            + 2.0 * x[1] * x[1]
            + x[2] * x[2]
            + 2.0 * x[0] * x[1]
            + 2.0 * x[0] * x[2])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = -8.0 + 4.0 * x[0] + 2.0 * x[1] + 2.0 * x[2];
        g[1] = -6.0 + 4.0 * x[1] + 2.0 * x[0];
        g[2] = -4.0 + 2.0 * x[2] + 2.0 * x[0];
        Ok(())
    }
    fn inequalities(&self, x: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = x[0] + x[1] + 2.0 * x[2] - 3.0;
        Ok(())
    }
    fn inequality_jacobian(&self, _x: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(1, 3);
        j.push(0, 0, 1.0)?;
        j.push(0, 1, 1.0)?;
        j.push(0, 2, 2.0)?;
        Ok(j)
    }
    fn objective_hessian(&self, _x: &[f64]) -> R<Option<SparseMatrix>> {
        if !self.exact_hessian {
            return Ok(None);
        }
        // Both triangles given; the solver keeps the upper one.
        let mut h = SparseMatrix::new(3, 3);
        for (r, c, v) in [
            (0, 0, 4.0),
            (1, 1, 4.0),
            (2, 2, 2.0),
            (0, 1, 2.0),
            (1, 0, 2.0),
            (0, 2, 2.0),
            (2, 0, 2.0),
        ] {
            h.push(r, c, v)?;
        }
        Ok(Some(h))
    }
}

/// HS21: min 0.01x₁² + x₂² − 100 s.t. 10x₁ − x₂ ≥ 10, 2 ≤ x₁ ≤ 50, −50 ≤ x₂ ≤ 50.
struct Hs21;
impl NonlinearProgram for Hs21 {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_inequalities(&self) -> usize {
        1
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![2.0, -50.0], vec![50.0, 50.0])
    }
    fn objective(&self, x: &[f64]) -> R<f64> {
        Ok(0.01 * x[0] * x[0] + x[1] * x[1] - 100.0)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = 0.02 * x[0];
        g[1] = 2.0 * x[1];
        Ok(())
    }
    fn inequalities(&self, x: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = 10.0 - 10.0 * x[0] + x[1];
        Ok(())
    }
    fn inequality_jacobian(&self, _x: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(1, 2);
        j.push(0, 0, -10.0)?;
        j.push(0, 1, 1.0)?;
        Ok(j)
    }
}

/// The LP max x₁ + x₂ s.t. x₁ + 2x₂ ≤ 4, 3x₁ + x₂ ≤ 6, x ≥ 0: optimum (8/5, 6/5).
struct SmallLp;
impl NonlinearProgram for SmallLp {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_inequalities(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![0.0; 2], vec![f64::INFINITY; 2])
    }
    fn objective(&self, x: &[f64]) -> R<f64> {
        Ok(-x[0] - x[1])
    }
    fn gradient(&self, _x: &[f64], g: &mut [f64]) -> R<()> {
        g.fill(-1.0);
        Ok(())
    }
    fn inequalities(&self, x: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = x[0] + 2.0 * x[1] - 4.0;
        g[1] = 3.0 * x[0] + x[1] - 6.0;
        Ok(())
    }
    fn inequality_jacobian(&self, _x: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(2, 2);
        for (r, c, v) in [(0, 0, 1.0), (0, 1, 2.0), (1, 0, 3.0), (1, 1, 1.0)] {
            j.push(r, c, v)?;
        }
        Ok(j)
    }
    fn objective_hessian(&self, _x: &[f64]) -> R<Option<SparseMatrix>> {
        Ok(Some(SparseMatrix::new(2, 2)))
    }
}

#[test]
fn hs6() {
    let sol = solve(&Hs6, &[-1.2, 1.0], SqpSettings::default());
    assert_eq!(sol.status, SqpStatus::Converged, "{sol:#?}");
    assert!(
        (sol.y[0] - 1.0).abs() < 1e-6 && (sol.y[1] - 1.0).abs() < 1e-6,
        "{:?}",
        sol.y
    );
    assert!(sol.objective.abs() < 1e-6);
    println!(
        "HS6: {} iterations, {} QP solves",
        sol.iterations, sol.qp_solves
    );
}

#[test]
fn hs7() {
    let sol = solve(&Hs7, &[2.0, 2.0], SqpSettings::default());
    let r3 = 3.0_f64.sqrt();
    // x₁* = 0: compare absolutely.
    assert_optimum("HS7", &sol, &[0.0, r3], -r3, 1e-6);
}

#[test]
fn hs71() {
    let sol = solve(&Hs71, &[1.0, 5.0, 5.0, 1.0], SqpSettings::default());
    assert_optimum(
        "HS71",
        &sol,
        &[1.0, 4.742_999_4, 3.821_150_3, 1.379_408_2],
        17.014_017_3,
        1e-6,
    );
    assert!(sol.constraint_violation <= 1e-8);
    assert!(
        sol.inequality_multipliers[0] > 0.0,
        "the product constraint is active"
    );
    assert!(
        sol.y.iter().all(|&x| (1.0..=5.0).contains(&x)),
        "bounds hold exactly: {:?}",
        sol.y
    );
}

#[test]
fn hs1_rosenbrock_with_bound() {
    let sol = solve(&Hs1, &[-2.0, 1.0], SqpSettings::default());
    assert_optimum("HS1", &sol, &[1.0, 1.0], 0.0, 1e-6);
}

#[test]
fn hs35_bfgs_and_exact_hessian() {
    let x_star = [4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0];
    let sol = solve(
        &Hs35 {
            exact_hessian: false,
        },
        &[0.5; 3],
        SqpSettings::default(),
    );
    assert_optimum("HS35 (BFGS)", &sol, &x_star, 1.0 / 9.0, 1e-6);
    let exact = SqpSettings {
        hessian: HessianApproximation::Problem,
        ..SqpSettings::default()
    };
    let sol = solve(
        &Hs35 {
            exact_hessian: true,
        },
        &[0.5; 3],
        exact,
    );
    assert_optimum("HS35 (exact)", &sol, &x_star, 1.0 / 9.0, 1e-6);
    assert!(
        sol.iterations <= 4,
        "a convex QP with its exact Hessian: {} iterations",
        sol.iterations
    );
}

#[test]
fn hs21_from_outside_the_bounds() {
    let sol = solve(&Hs21, &[-1.0, -1.0], SqpSettings::default());
    assert_optimum("HS21", &sol, &[2.0, 0.0], -99.96, 1e-6);
}

#[test]
fn linear_program() {
    let sol = solve(&SmallLp, &[0.0, 0.0], SqpSettings::default());
    assert_optimum("LP", &sol, &[1.6, 1.2], -2.8, 1e-6);
    let bfgs = SqpSettings {
        hessian: HessianApproximation::Bfgs,
        ..SqpSettings::default()
    };
    let sol = solve(&SmallLp, &[0.0, 0.0], bfgs);
    assert_optimum("LP (BFGS)", &sol, &[1.6, 1.2], -2.8, 1e-6);
}

#[test]
fn wrong_start_length_is_a_dimension_error() {
    let err = Sqp::new(SqpSettings::default())
        .expect("valid")
        .solve(&Hs6, &[1.0])
        .err();
    assert!(
        matches!(
            err,
            Some(Error::DimensionMismatch {
                expected: 2,
                got: 1,
                ..
            })
        ),
        "{err:?}"
    );
    let err = Sqp::new(SqpSettings::default())
        .expect("valid")
        .solve(&Hs6, &[f64::NAN, 1.0])
        .err();
    assert!(matches!(err, Some(Error::NonFinite { .. })), "{err:?}");
}

#[test]
fn invalid_settings_are_refused() {
    let err = Sqp::new(SqpSettings {
        max_penalty: -1.0,
        ..SqpSettings::default()
    })
    .err();
    assert!(
        matches!(&err, Some(Error::InvalidArgument { field, .. }) if field == "max_penalty"),
        "{err:?}"
    );
}

/// A problem whose objective is NaN everywhere, or whose Jacobian is malformed.
struct Broken {
    nan_objective: bool,
}
impl NonlinearProgram for Broken {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_equalities(&self) -> usize {
        1
    }
    fn objective(&self, _y: &[f64]) -> R<f64> {
        Ok(if self.nan_objective { f64::NAN } else { 0.0 })
    }
    fn gradient(&self, _y: &[f64], g: &mut [f64]) -> R<()> {
        g.fill(0.0);
        Ok(())
    }
    fn equality_jacobian(&self, _y: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(1, 2);
        j.push(0, 5, 1.0)?;
        Ok(j)
    }
}

#[test]
fn bad_model_outputs_are_typed_errors() {
    let sqp = Sqp::new(SqpSettings::default()).expect("valid");
    let err = sqp
        .solve(
            &Broken {
                nan_objective: true,
            },
            &[0.0, 0.0],
        )
        .err();
    assert!(matches!(err, Some(Error::NonFinite { .. })), "{err:?}");
    let err = sqp
        .solve(
            &Broken {
                nan_objective: false,
            },
            &[0.0, 0.0],
        )
        .err();
    assert!(
        matches!(err, Some(Error::InvalidArgument { .. })),
        "{err:?}"
    );
}

/// `y² + 1 = 0` (no real solution) or the contradictory `y₀ + y₁ = 1`, `y₀ + y₁ = 3`.
struct Contradiction {
    quadratic: bool,
}
impl NonlinearProgram for Contradiction {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_equalities(&self) -> usize {
        if self.quadratic { 1 } else { 2 }
    }
    fn objective(&self, y: &[f64]) -> R<f64> {
        Ok(0.5 * (y[0] * y[0] + y[1] * y[1]))
    }
    fn gradient(&self, y: &[f64], g: &mut [f64]) -> R<()> {
        g.copy_from_slice(y);
        Ok(())
    }
    fn equalities(&self, y: &[f64], c: &mut [f64]) -> R<()> {
        if self.quadratic {
            c[0] = y[0] * y[0] + 1.0;
        } else {
            c[0] = y[0] + y[1] - 1.0;
            c[1] = y[0] + y[1] - 3.0;
        }
        Ok(())
    }
    fn equality_jacobian(&self, y: &[f64]) -> R<SparseMatrix> {
        let mut j = SparseMatrix::new(self.num_equalities(), 2);
        if self.quadratic {
            j.push(0, 0, 2.0 * y[0])?;
        } else {
            for r in 0..2 {
                j.push(r, 0, 1.0)?;
                j.push(r, 1, 1.0)?;
            }
        }
        Ok(j)
    }
}

#[test]
fn infeasible_constraints_are_reported() {
    for (quadratic, y0) in [(true, [1.5, 0.3]), (false, [0.0, 0.0])] {
        let sol = solve(&Contradiction { quadratic }, &y0, SqpSettings::default());
        assert_eq!(
            sol.status,
            SqpStatus::Infeasible,
            "quadratic = {quadratic}: {sol:#?}"
        );
        if quadratic {
            assert!(
                sol.y[0].abs() < 1e-3 && (sol.constraint_violation - 1.0).abs() < 1e-6,
                "{:?}",
                sol.y
            );
        } else {
            let s = sol.y[0] + sol.y[1];
            assert!(
                (1.0 - 1e-6..=3.0 + 1e-6).contains(&s),
                "least violation on 1 ≤ y₀+y₁ ≤ 3: {s}"
            );
        }
        println!(
            "infeasible (quadratic = {quadratic}): {} iterations",
            sol.iterations
        );
    }
}

#[test]
fn iteration_limit_is_reported() {
    let settings = SqpSettings {
        max_iterations: 2,
        ..SqpSettings::default()
    };
    let sol = solve(&Hs71, &[1.0, 5.0, 5.0, 1.0], settings);
    assert_eq!(sol.status, SqpStatus::IterationLimit);
    assert_eq!(sol.iterations, 2);
    assert_eq!(sol.history.len(), 2);
}

#[test]
fn qp_failures_are_reported_not_hidden() {
    let settings = SqpSettings {
        qp_max_iterations: 1,
        ..SqpSettings::default()
    };
    let sol = solve(&Hs71, &[1.0, 5.0, 5.0, 1.0], settings);
    match &sol.status {
        SqpStatus::QpFailure { reason } => assert!(reason.contains("MaxIterations"), "{reason}"),
        other => panic!("expected QpFailure, got {other:?}"),
    }
    assert_eq!(sol.y, vec![1.0, 5.0, 5.0, 1.0], "the last accepted point");
}

#[test]
fn problem_hessian_must_exist_when_requested() {
    let settings = SqpSettings {
        hessian: HessianApproximation::Problem,
        ..SqpSettings::default()
    };
    let err = Sqp::new(settings)
        .expect("valid")
        .solve(&Hs6, &[-1.2, 1.0])
        .err();
    assert!(
        matches!(&err, Some(Error::InvalidArgument { field, .. }) if field == "hessian"),
        "{err:?}"
    );
}

/// min 10y − ln y (optimum 0.1), NaN for y ≤ 0: large first steps land there.
struct LogBarrier;
impl NonlinearProgram for LogBarrier {
    fn num_variables(&self) -> usize {
        1
    }
    fn objective(&self, y: &[f64]) -> R<f64> {
        Ok(10.0 * y[0] - y[0].ln())
    }
    fn gradient(&self, y: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = 10.0 - 1.0 / y[0];
        Ok(())
    }
}

#[test]
fn non_finite_trial_points_are_rejected_steps() {
    let settings = SqpSettings {
        initial_trust_radius: 10.0,
        ..SqpSettings::default()
    };
    let sol = solve(&LogBarrier, &[1.0], settings);
    assert_optimum("log barrier", &sol, &[0.1], 1.0 - 0.1_f64.ln(), 1e-6);
    assert!(
        sol.history
            .iter()
            .any(|h| !h.accepted && h.ratio == f64::NEG_INFINITY),
        "{:#?}",
        sol.history
    );
}

/// f = y², with the gradient's sign wrong: every step goes uphill.
struct WrongGradient;
impl NonlinearProgram for WrongGradient {
    fn num_variables(&self) -> usize {
        1
    }
    fn objective(&self, y: &[f64]) -> R<f64> {
        Ok(y[0] * y[0])
    }
    fn gradient(&self, y: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = -2.0 * y[0];
        Ok(())
    }
}

#[test]
fn inconsistent_derivatives_stall() {
    let sol = solve(&WrongGradient, &[1.0], SqpSettings::default());
    assert_eq!(sol.status, SqpStatus::Stalled, "{sol:#?}");
    assert_eq!(sol.y, vec![1.0], "no step was accepted");
}

/// A discretised, damped pendulum driven to θ = 1: states `(θ_k, ω_k)` for
/// `k = 0..=T` and torques `u_k` for `k < T`, ordered in time (block-banded
/// Jacobian), `x₀` fixed through its bounds, `|u| ≤ 3`, cost
/// `h Σu² + 100((θ_T − 1)² + ω_T²)`.
struct Pendulum {
    steps: usize,
}
const H: f64 = 0.01;
impl Pendulum {
    fn theta(k: usize) -> usize {
        3 * k
    }
    fn omega(k: usize) -> usize {
        3 * k + 1
    }
    fn torque(k: usize) -> usize {
        3 * k + 2
    }
}
impl NonlinearProgram for Pendulum {
    fn num_variables(&self) -> usize {
        3 * self.steps + 2
    }
    fn num_equalities(&self) -> usize {
        2 * self.steps
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.num_variables();
        let (mut lo, mut hi) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
        for i in [Self::theta(0), Self::omega(0)] {
            lo[i] = 0.0;
            hi[i] = 0.0;
        }
        for k in 0..self.steps {
            lo[Self::torque(k)] = -3.0;
            hi[Self::torque(k)] = 3.0;
        }
        (lo, hi)
    }
    fn objective(&self, y: &[f64]) -> R<f64> {
        let t = self.steps;
        let effort: f64 = (0..t).map(|k| y[Self::torque(k)].powi(2)).sum();
        Ok(H * effort + 100.0 * ((y[Self::theta(t)] - 1.0).powi(2) + y[Self::omega(t)].powi(2)))
    }
    fn gradient(&self, y: &[f64], g: &mut [f64]) -> R<()> {
        let t = self.steps;
        g.fill(0.0);
        for k in 0..t {
            g[Self::torque(k)] = 2.0 * H * y[Self::torque(k)];
        }
        g[Self::theta(t)] = 200.0 * (y[Self::theta(t)] - 1.0);
        g[Self::omega(t)] = 200.0 * y[Self::omega(t)];
        Ok(())
    }
    fn equalities(&self, y: &[f64], c: &mut [f64]) -> R<()> {
        for k in 0..self.steps {
            let (th, om, u) = (y[Self::theta(k)], y[Self::omega(k)], y[Self::torque(k)]);
            c[2 * k] = y[Self::theta(k + 1)] - th - H * om;
            c[2 * k + 1] = y[Self::omega(k + 1)] - om - H * (-2.0 * th.sin() - 0.5 * om + u);
        }
        Ok(())
    }
    fn equality_jacobian(&self, y: &[f64]) -> R<SparseMatrix> {
        let mut j =
            SparseMatrix::with_capacity(2 * self.steps, self.num_variables(), 7 * self.steps);
        for k in 0..self.steps {
            let th = y[Self::theta(k)];
            j.push(2 * k, Self::theta(k + 1), 1.0)?;
            j.push(2 * k, Self::theta(k), -1.0)?;
            j.push(2 * k, Self::omega(k), -H)?;
            j.push(2 * k + 1, Self::omega(k + 1), 1.0)?;
            j.push(2 * k + 1, Self::theta(k), 2.0 * H * th.cos())?;
            j.push(2 * k + 1, Self::omega(k), -1.0 + 0.5 * H)?;
            j.push(2 * k + 1, Self::torque(k), -H)?;
        }
        Ok(j)
    }
    fn objective_hessian(&self, _y: &[f64]) -> R<Option<SparseMatrix>> {
        let t = self.steps;
        let mut h = SparseMatrix::with_capacity(self.num_variables(), self.num_variables(), t + 2);
        for k in 0..t {
            h.push(Self::torque(k), Self::torque(k), 2.0 * H)?;
        }
        h.push(Self::theta(t), Self::theta(t), 200.0)?;
        h.push(Self::omega(t), Self::omega(t), 200.0)?;
        Ok(Some(h))
    }
}

#[test]
fn large_sparse_problem_with_problem_hessian() {
    let problem = Pendulum { steps: 1000 };
    let n = problem.num_variables();
    let start = std::time::Instant::now();
    let sol = solve(&problem, &vec![0.0; n], SqpSettings::default());
    let elapsed = start.elapsed();
    println!(
        "pendulum ({n} variables): {:?}, {} iterations, {} QP solves, f = {}, violation = {:e}, {:?}",
        sol.status, sol.iterations, sol.qp_solves, sol.objective, sol.constraint_violation, elapsed
    );
    assert_eq!(sol.status, SqpStatus::Converged, "{:#?}", sol.history);
    assert!(sol.constraint_violation <= 1e-8);
    assert_eq!(
        (sol.y[0], sol.y[1]),
        (0.0, 0.0),
        "fixed variables stay fixed"
    );
    assert!(
        (sol.y[Pendulum::theta(1000)] - 1.0).abs() < 0.05,
        "reaches near θ = 1: {}",
        sol.y[Pendulum::theta(1000)]
    );
    assert!(elapsed.as_secs_f64() < 60.0, "took {elapsed:?}");
}

/// `(y − 2)²`, undefined (NaN) beyond `y = 1.5`: the unconstrained optimum
/// lies where the objective is not finite.
struct NanBeyond;
impl NonlinearProgram for NanBeyond {
    fn num_variables(&self) -> usize {
        1
    }
    fn objective(&self, y: &[f64]) -> R<f64> {
        Ok(if y[0] > 1.5 {
            f64::NAN
        } else {
            (y[0] - 2.0).powi(2)
        })
    }
    fn gradient(&self, y: &[f64], g: &mut [f64]) -> R<()> {
        g[0] = 2.0 * (y[0] - 2.0);
        Ok(())
    }
}

#[test]
fn trial_points_that_cannot_be_evaluated_are_counted() {
    let sqp = Sqp::new(SqpSettings::default()).expect("valid");
    let s = sqp.solve(&NanBeyond, &[0.0]).unwrap();
    // Every step into y > 1.5 was rejected and counted, and the solve
    // ends no further than the last point where f is finite.
    assert!(s.unevaluated_trials() > 0, "{s:?}");
    assert!(s.y[0] <= 1.5, "{:?}", s.y);
    let rejected = s
        .history
        .iter()
        .filter(|h| h.ratio == f64::NEG_INFINITY)
        .count();
    assert_eq!(s.unevaluated_trials(), rejected);
    // A problem finite everywhere has none.
    assert_eq!(
        sqp.solve(&Hs6, &[-1.2, 1.0]).unwrap().unevaluated_trials(),
        0
    );
}

/// The iteration callback sees every iteration's statistics as the solve
/// reports them, changes nothing when it lets the solve go on, and a
/// `Break` ends the solve at the last accepted point of that iteration.
#[test]
fn an_iteration_callback_sees_each_iteration_and_can_stop_the_solve() {
    use std::ops::ControlFlow;
    let sqp = Sqp::new(SqpSettings::default()).unwrap();
    let y0 = [1.0, 5.0, 5.0, 1.0];
    let plain = sqp.solve(&Hs71, &y0).unwrap();
    let mut seen = Vec::new();
    let watched = sqp
        .solve_observed(&Hs71, &y0, &mut |stats| {
            seen.push(stats.clone());
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(watched, plain, "watching a solve changes it");
    assert_eq!(seen, plain.history);
    assert!(plain.iterations > 3, "{} iterations", plain.iterations);
    // Stopped after the third iteration: the point is where the third
    // left it, as a solve limited to three iterations leaves it.
    let mut asked = 0;
    let stopped = sqp
        .solve_observed(&Hs71, &y0, &mut |_| {
            asked += 1;
            if asked == 3 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(stopped.status, SqpStatus::Interrupted);
    assert_eq!((asked, stopped.iterations), (3, 3));
    let limited = solve(
        &Hs71,
        &y0,
        SqpSettings {
            max_iterations: 3,
            ..SqpSettings::default()
        },
    );
    assert_eq!(limited.status, SqpStatus::IterationLimit);
    assert_eq!(stopped.y, limited.y);
    assert_eq!(stopped.history, limited.history);
    // A `Break` on the first iteration stops there; on the iteration that
    // converges, it keeps `Converged`.
    let last = sqp
        .solve_observed(&Hs71, &y0, &mut |_| ControlFlow::Break(()))
        .unwrap();
    assert_eq!(last.status, SqpStatus::Interrupted);
    assert_eq!(last.iterations, 1);
    let mut count = 0;
    let n = plain.history.len();
    let at_end = sqp
        .solve_observed(&Hs71, &y0, &mut |_| {
            count += 1;
            if count == n {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(at_end.status, SqpStatus::Converged);
    assert_eq!(at_end.y, plain.y);
}
