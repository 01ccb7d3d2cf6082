//! A reference to a model is the same model: every method forwards,
//! the model's own overrides of the default (finite-difference) methods
//! included, so a model built once can be lent to the tracking model and
//! the controller alike.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use nalgebra::{DMatrix, DVector, dvector};
use slag_core::Result;
use slag_core::belief::{GaussianTracking, TrackingModel};
use slag_core::model::{ActionBounds, Dynamics, Goal, Observation, StateLayout};

/// A model whose derivative overrides are deliberately not the finite
/// differences of its functions, so that a forwarding that fell back to
/// the defaults would show.
struct Marked;

impl Dynamics for Marked {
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
        _: &DVector<f64>,
        _: &DVector<f64>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        Ok((
            DMatrix::from_element(2, 2, 42.0),
            DMatrix::from_element(2, 1, 43.0),
        ))
    }
    fn action_bounds(&self) -> ActionBounds {
        ActionBounds::symmetric(1, 0.25)
    }
}

impl Observation for Marked {
    fn observation_dim(&self) -> usize {
        1
    }
    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        Ok(dvector![x[1] - x[0]])
    }
    fn jacobian(&self, _: &DVector<f64>) -> Result<DMatrix<f64>> {
        Ok(DMatrix::from_element(1, 2, 44.0))
    }
    fn jacobian_derivatives(&self, _: &DVector<f64>) -> Result<Vec<DMatrix<f64>>> {
        Ok(vec![DMatrix::from_element(1, 2, 45.0); 2])
    }
    fn noise_covariance(&self) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, 0.01)
    }
}

impl Goal for Marked {
    fn dim(&self) -> usize {
        1
    }
    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        Ok(dvector![x[0] - x[1]])
    }
    fn residual_norm_squared(&self, _: &DVector<f64>) -> Result<f64> {
        Ok(46.0)
    }
    fn jacobian(&self, _: &DVector<f64>) -> Result<DMatrix<f64>> {
        Ok(DMatrix::from_element(1, 2, 47.0))
    }
}

#[test]
fn a_reference_forwards_every_method_overrides_included() {
    let m = &Marked;
    let (x, u) = (dvector![0.1, 0.7], dvector![0.05]);
    assert_eq!(Dynamics::layout(&m), StateLayout::new(1, 1));
    assert_eq!(
        Dynamics::step(&m, &x, &u).unwrap(),
        Marked.step(&x, &u).unwrap()
    );
    let (a, b) = Dynamics::jacobians(&m, &x, &u).unwrap();
    assert_eq!((a[(0, 0)], b[(0, 0)]), (42.0, 43.0));
    assert_eq!(
        Dynamics::action_bounds(&m),
        ActionBounds::symmetric(1, 0.25)
    );
    assert_eq!(Observation::observe(&m, &x).unwrap(), dvector![0.6]);
    assert_eq!(Observation::jacobian(&m, &x).unwrap()[(0, 1)], 44.0);
    assert_eq!(m.jacobian_derivatives(&x).unwrap()[1][(0, 0)], 45.0);
    assert_eq!(Observation::noise_covariance(&m)[(0, 0)], 0.01);
    assert_eq!(Goal::residual_norm_squared(&m, &x).unwrap(), 46.0);
    assert_eq!(Goal::jacobian(&m, &x).unwrap()[(0, 0)], 47.0);
}

/// Built from references, the tracking model is the one built from the
/// models themselves.
#[test]
fn a_tracking_model_of_references_is_the_same_model() {
    let owned =
        GaussianTracking::new(Marked, Marked, slag_core::belief::UncertainMotion::Static).unwrap();
    let lent = GaussianTracking::new(&Marked, &Marked, slag_core::belief::UncertainMotion::Static)
        .unwrap();
    for (w, z) in [(0.7, 0.6), (0.2, 0.35), (1.5, -0.1)] {
        let a = owned.log_likelihood(&[0.1], &[w], &[z]).unwrap();
        let b = lent.log_likelihood(&[0.1], &[w], &[z]).unwrap();
        assert_eq!(a.to_bits(), b.to_bits(), "w = {w}, z = {z}");
    }
}
