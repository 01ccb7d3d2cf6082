//! `GaussianTracking::with_outliers`: the mixture likelihood against its
//! formula, and one wild reading that no longer moves the belief.

use super::*;
use nalgebra::DMatrix;
use slag_core::belief::GaussianTracking;
use slag_core::model::{Dynamics, Observation};

/// A range to a wall at `w` (uncertain) from `q` (known): `z = w − q`.
#[derive(Debug)]
struct Range;
impl Dynamics for Range {
    fn layout(&self) -> StateLayout {
        StateLayout::new(1, 1)
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
        Ok(dvector![x[0] + u[0], x[1]])
    }
}
impl Observation for Range {
    fn observation_dim(&self) -> usize {
        1
    }
    fn observe(&self, x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
        Ok(dvector![x[1] - x[0]])
    }
    fn noise_covariance(&self) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, SIGMA * SIGMA)
    }
}

const SIGMA: f64 = 0.02;
const WEIGHT: f64 = 0.05;
/// A reading uniform over a 5 m range.
const DENSITY: f64 = 0.2;

#[test]
fn the_mixture_likelihood_is_its_formula() {
    let robust = GaussianTracking::new(Range, Range, slag_core::belief::UncertainMotion::Static)
        .unwrap()
        .with_outliers(WEIGHT, DENSITY)
        .unwrap();
    for (w, z) in [(1.0, 0.98), (1.0, 1.3), (0.6, 4.0), (1.2, 1.2)] {
        let r: f64 = z - w;
        let gaussian = (-0.5 * (r / SIGMA).powi(2)).exp() / (SIGMA * std::f64::consts::TAU.sqrt());
        let expected = ((1.0 - WEIGHT) * gaussian + WEIGHT * DENSITY).ln();
        let got = robust.log_likelihood(&[0.0], &[w], &[z]).unwrap();
        assert!(
            (got - expected).abs() < 1e-12 * expected.abs().max(1.0),
            "w {w} z {z}: {got} vs {expected}"
        );
    }
}

#[test]
fn one_wild_reading_moves_the_robust_belief_little_and_the_plain_one_to_the_edge() {
    let grid = Arc::new(Grid::new(vec![0.5], vec![1.5], vec![200]).unwrap());
    let plain = HistogramFilter::new(
        GaussianTracking::new(Range, Range, slag_core::belief::UncertainMotion::Static).unwrap(),
        grid.clone(),
    )
    .unwrap();
    let robust = HistogramFilter::new(
        GaussianTracking::new(Range, Range, slag_core::belief::UncertainMotion::Static)
            .unwrap()
            .with_outliers(WEIGHT, DENSITY)
            .unwrap(),
        grid.clone(),
    )
    .unwrap();
    let still = Transition {
        known_before: &[0.0],
        action: &[0.0],
        known_after: &[0.0],
    };
    // The wall at 1.0: five good readings, then one 3 m off.
    let readings = [1.01, 0.99, 1.0, 1.02, 0.98, 4.0];
    let mut b_plain = HistogramBelief::uniform(grid.clone());
    let mut b_robust = HistogramBelief::uniform(grid);
    for z in readings {
        plain.update(&mut b_plain, &still, &[z]).unwrap();
        robust.update(&mut b_robust, &still, &[z]).unwrap();
    }
    assert!(
        (b_robust.mode()[0] - 1.0).abs() < 0.01,
        "robust mode {}",
        b_robust.mode()[0]
    );
    // The plain Gaussian's posterior ∝ exp(−Σ r²/2σ²) is dominated by the
    // wild reading: its mode is the grid's last cell, nearest 4.0.
    assert!(b_plain.mode()[0] > 1.49, "plain mode {}", b_plain.mode()[0]);
}

#[test]
fn bad_outlier_settings_name_the_setting() {
    for (w, d, name) in [
        (0.0, 1.0, "outlier weight"),
        (1.0, 1.0, "outlier weight"),
        (f64::NAN, 1.0, "outlier weight"),
        (0.1, 0.0, "outlier density"),
        (0.1, f64::INFINITY, "outlier density"),
    ] {
        let err = GaussianTracking::new(Range, Range, slag_core::belief::UncertainMotion::Static)
            .unwrap()
            .with_outliers(w, d)
            .unwrap_err();
        assert!(
            matches!(&err, Error::InvalidArgument { field, .. } if field == name),
            "{err}"
        );
    }
}
