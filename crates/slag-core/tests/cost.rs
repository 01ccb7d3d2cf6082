//! The cost of docs/spec/ALGORITHM.md §3 (`φ`, `Γ`, the weights and `J`) against values
//! computed by hand from the formulas, independently of the library's code.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use nalgebra::{DMatrix, DVector, dvector};
use slag_core::domains::step_edge::StepEdge;
use slag_core::model::{Dynamics, Observation, StateLayout};
use slag_core::planner::cost::{ObservationDistance, ObservationPoint, evaluate_plan, phi};

fn logistic(s: f64) -> f64 {
    1.0 / (1.0 + (-s).exp())
}

/// h and the q-derivative of h of the step-edge model, written out by hand.
fn step_h(q: f64, e: f64) -> (f64, f64) {
    let s = logistic((q - e) / 0.01);
    (0.6 - 0.3 * s, -0.3 * s * (1.0 - s) / 0.01)
}

#[test]
fn phi_and_gamma_match_hand_computation_on_step_edge() {
    let x = dvector![0.0, 0.0];
    let y = dvector![0.0, 0.02];
    // By hand: h(x) = 0.6 − 0.3·σ(0) = 0.45; h(y) = 0.6 − 0.3·σ(−2).
    let (hx, dx) = step_h(0.0, 0.0);
    let (hy, dy) = step_h(0.0, 0.02);
    assert!((hx - 0.45).abs() < 1e-15);
    assert!((dx + 7.5).abs() < 1e-12);
    // Γ = 2Q + H(x)H(x)ᵀ + H(y)H(y)ᵀ with H = [h_q, −h_q].
    let gamma = 2.0 * 1e-4 + 2.0 * dx * dx + 2.0 * dy * dy;
    let expected = 0.5 * (hx - hy).powi(2) / gamma;
    // Numbers from a calculator, to catch a wrong formula in both places.
    assert!((gamma - 132.342_775).abs() < 1e-4, "Γ = {gamma}");
    assert!((expected - 4.930_597e-5).abs() < 1e-10, "φ = {expected}");

    let got = phi(&StepEdge, &x, &y).unwrap();
    assert!(
        (got - expected).abs() < 1e-15 * expected.max(1.0),
        "φ = {got}"
    );

    let distance = ObservationDistance::new(&StepEdge).unwrap();
    let px = ObservationPoint::at(&StepEdge, &x, false).unwrap();
    let py = ObservationPoint::at(&StepEdge, &y, false).unwrap();
    assert!((distance.gamma(&px, &py).unwrap()[(0, 0)] - gamma).abs() < 1e-10);
    // Symmetric in its arguments, zero on the diagonal.
    assert!((distance.phi(&py, &px).unwrap() - got).abs() < 1e-18);
    assert_eq!(distance.phi(&px, &px).unwrap(), 0.0);
}

/// A two-dimensional linear observation `h(x) = C x` with correlated noise,
/// so `Γ⁻¹` has off-diagonal terms.
struct Linear2;
impl Observation for Linear2 {
    fn observation_dim(&self) -> usize {
        2
    }
    fn observe(&self, x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
        Ok(dvector![x[0] + 2.0 * x[1], -x[1]])
    }
    fn noise_covariance(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &[0.5, 0.1, 0.1, 0.2])
    }
}

#[test]
fn phi_with_correlated_noise_matches_closed_form() {
    // H = [[1, 2], [0, −1]] everywhere, so Γ = 2Q + 2 H Hᵀ.
    // H Hᵀ = [[5, −2], [−2, 1]]; Γ = [[1 + 10, 0.2 − 4], [−3.8, 0.4 + 2]]
    //      = [[11, −3.8], [−3.8, 2.4]]; det = 26.4 − 14.44 = 11.96.
    let x = dvector![1.0, 0.5];
    let y = dvector![0.0, 0.0];
    let d = [2.0, -0.5];
    let inv = [[2.4 / 11.96, 3.8 / 11.96], [3.8 / 11.96, 11.0 / 11.96]];
    let quad =
        d[0] * (inv[0][0] * d[0] + inv[0][1] * d[1]) + d[1] * (inv[1][0] * d[0] + inv[1][1] * d[1]);
    let expected = 0.5 * quad;
    let got = phi(&Linear2, &x, &y).unwrap();
    assert!(
        (got - expected).abs() < 1e-9,
        "φ = {got}, expected {expected}"
    );
}

#[test]
fn phi_gradient_matches_finite_differences() {
    let distance = ObservationDistance::new(&StepEdge).unwrap();
    let at = |v: &DVector<f64>| ObservationPoint::at(&StepEdge, v, true).unwrap();
    for (x, y) in [
        (dvector![0.003, 0.0], dvector![0.003, 0.012]),
        (dvector![-0.05, -0.1], dvector![-0.05, -0.04]),
        (dvector![0.1, 0.09], dvector![0.1, 0.115]),
    ] {
        let g = distance.phi_gradient(&at(&x), &at(&y)).unwrap();
        let f = |a: &DVector<f64>, b: &DVector<f64>| distance.phi(&at(a), &at(b)).unwrap();
        for j in 0..2 {
            let h = 1e-7;
            let mut xp = x.clone();
            xp[j] += h;
            let mut xm = x.clone();
            xm[j] -= h;
            let fd = (f(&xp, &y) - f(&xm, &y)) / (2.0 * h);
            assert!(
                (g.d_x[j] - fd).abs() < 1e-5 * fd.abs().max(1e-3),
                "∂φ/∂x[{j}] {} vs {fd}",
                g.d_x[j]
            );
            let mut yp = y.clone();
            yp[j] += h;
            let mut ym = y.clone();
            ym[j] -= h;
            let fd = (f(&x, &yp) - f(&x, &ym)) / (2.0 * h);
            assert!(
                (g.d_y[j] - fd).abs() < 1e-5 * fd.abs().max(1e-3),
                "∂φ/∂y[{j}] {} vs {fd}",
                g.d_y[j]
            );
        }
    }
}

#[test]
fn analytic_step_edge_derivatives_match_the_finite_difference_defaults() {
    /// StepEdge's observation with the trait's default derivatives.
    struct Fd;
    impl Observation for Fd {
        fn observation_dim(&self) -> usize {
            1
        }
        fn observe(&self, x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
            StepEdge.observe(x)
        }
        fn noise_covariance(&self) -> DMatrix<f64> {
            StepEdge.noise_covariance()
        }
    }
    let x = dvector![0.004, 0.0];
    let analytic = StepEdge.jacobian(&x).unwrap();
    let fd = Fd.jacobian(&x).unwrap();
    assert!((analytic - fd).amax() < 1e-6 * 7.5);
    let analytic = StepEdge.jacobian_derivatives(&x).unwrap();
    let fd = Fd.jacobian_derivatives(&x).unwrap();
    for (a, f) in analytic.iter().zip(&fd) {
        assert!((a - f).amax() < 1e-3 * a.amax(), "{a} vs {f}");
    }
}

#[test]
fn weights_and_j_match_hand_computation() {
    // Two samples one step apart in e; one action moves the sensor onto the
    // first edge. By hand: w²_2 = exp(−φ(x²_2, x¹_2)),
    // J = (1 + w²_2²)/2 + α u².
    let samples = [dvector![-0.01, 0.0], dvector![-0.01, 0.02]];
    let u = dvector![0.01];
    let alpha = 0.5;
    let eval = evaluate_plan(
        &StepEdge,
        &StepEdge,
        &samples,
        std::slice::from_ref(&u),
        alpha,
    )
    .unwrap();
    let (h1, d1) = step_h(0.0, 0.0);
    let (h2, d2) = step_h(0.0, 0.02);
    let phi = 0.5 * (h1 - h2).powi(2) / (2e-4 + 2.0 * d1 * d1 + 2.0 * d2 * d2);
    let w = (-phi).exp();
    assert_eq!(eval.states[0][1], dvector![0.0, 0.0]);
    assert_eq!(eval.states[1][1], dvector![0.0, 0.02]);
    assert!((eval.log_weights[1][1] + phi).abs() < 1e-15);
    assert_eq!(eval.log_weights[0][1], 0.0);
    let j = 0.5 * (1.0 + w * w) + alpha * 0.01 * 0.01;
    assert!(
        (eval.cost - j).abs() < 1e-15,
        "J = {}, expected {j}",
        eval.cost
    );
    assert!((eval.confusion[0] - 1.0).abs() < 1e-15);
    assert!((eval.action_cost - alpha * 1e-4).abs() < 1e-18);
    // J ≥ 1/k, and no motion with far-away samples costs ≈ 1.
    let still = evaluate_plan(
        &StepEdge,
        &StepEdge,
        &[dvector![-0.3, 0.1], dvector![-0.3, -0.1]],
        &vec![dvector![0.0]; 5],
        alpha,
    )
    .unwrap();
    assert!(still.cost > 1.0 - 1e-9 && still.cost <= 1.0 + 1e-12);
    assert_eq!(StepEdge.layout(), StateLayout::new(1, 1));
}

#[test]
fn bad_inputs_are_typed_errors() {
    let err = evaluate_plan(
        &StepEdge,
        &StepEdge,
        &[dvector![0.0]],
        &[dvector![0.0]],
        0.5,
    )
    .unwrap_err();
    assert!(err.to_string().contains("samples[0]"), "{err}");
    let err = evaluate_plan(
        &StepEdge,
        &StepEdge,
        &[dvector![0.0, 0.0]],
        &[dvector![0.0, 1.0]],
        0.5,
    )
    .unwrap_err();
    assert!(err.to_string().contains("actions[0]"), "{err}");
    /// Q not positive definite.
    struct BadQ;
    impl Observation for BadQ {
        fn observation_dim(&self) -> usize {
            1
        }
        fn observe(&self, x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
            Ok(dvector![x[0]])
        }
        fn noise_covariance(&self) -> DMatrix<f64> {
            DMatrix::from_element(1, 1, -1.0)
        }
    }
    let err = phi(&BadQ, &dvector![0.0, 0.0], &dvector![1.0, 0.0]).unwrap_err();
    assert!(
        matches!(err, slag_core::Error::NotPositiveDefinite { .. }),
        "{err}"
    );
    /// An observation that returns NaN.
    struct NanObs;
    impl Observation for NanObs {
        fn observation_dim(&self) -> usize {
            1
        }
        fn observe(&self, _x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
            Ok(dvector![f64::NAN])
        }
        fn noise_covariance(&self) -> DMatrix<f64> {
            DMatrix::from_element(1, 1, 1.0)
        }
    }
    let err = phi(&NanObs, &dvector![0.0, 0.0], &dvector![1.0, 0.0]).unwrap_err();
    assert!(matches!(err, slag_core::Error::NonFinite { .. }), "{err}");
    let _ = StepEdge.step(&dvector![0.0, 0.0], &dvector![0.0]).unwrap();
}

#[test]
fn region_scale_weights_the_jacobian_terms_of_gamma() {
    // S = (0, 0.02): only the uncertain edge position has a region.
    let scale = [0.0, 0.02];
    let distance = ObservationDistance::new(&StepEdge)
        .unwrap()
        .with_region_scale(Some(&scale))
        .unwrap();
    let at = |v: &DVector<f64>| ObservationPoint::at(&StepEdge, v, true).unwrap();
    let (x, y) = (dvector![0.0, 0.0], dvector![0.0, 0.02]);
    let (hx, dx) = step_h(0.0, 0.0);
    let (hy, dy) = step_h(0.0, 0.02);
    // ∂h/∂e = −∂h/∂q, so H S² Hᵀ = (0.02·h_q)².
    let gamma = 2e-4 + (0.02 * dx).powi(2) + (0.02 * dy).powi(2);
    assert!((distance.gamma(&at(&x), &at(&y)).unwrap()[(0, 0)] - gamma).abs() < 1e-15);
    let phi = distance.phi(&at(&x), &at(&y)).unwrap();
    assert!((phi - 0.5 * (hx - hy).powi(2) / gamma).abs() < 1e-12 * phi);
    // The gradient stays exact with the scale.
    let g = distance
        .phi_gradient(&at(&dvector![0.003, 0.0]), &at(&dvector![0.003, 0.012]))
        .unwrap();
    let f = |a: &DVector<f64>, b: &DVector<f64>| distance.phi(&at(a), &at(b)).unwrap();
    let h = 1e-7;
    let fd = (f(&dvector![0.003 + h, 0.0], &dvector![0.003, 0.012])
        - f(&dvector![0.003 - h, 0.0], &dvector![0.003, 0.012]))
        / (2.0 * h);
    assert!(
        (g.d_x[0] - fd).abs() < 1e-5 * fd.abs().max(1e-3),
        "{} vs {fd}",
        g.d_x[0]
    );
    let fd = (f(&dvector![0.003, 0.0], &dvector![0.003, 0.012 + h])
        - f(&dvector![0.003, 0.0], &dvector![0.003, 0.012 - h]))
        / (2.0 * h);
    assert!(
        (g.d_y[1] - fd).abs() < 1e-5 * fd.abs().max(1e-3),
        "{} vs {fd}",
        g.d_y[1]
    );
    // A negative or NaN length is a typed error naming the component.
    let err = ObservationDistance::new(&StepEdge)
        .unwrap()
        .with_region_scale(Some(&[0.0, -1.0]))
        .unwrap_err();
    assert!(err.to_string().contains("region_scale[1]"), "{err}");
}
