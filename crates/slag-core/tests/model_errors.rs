//! A user's model that breaks its own contract (an output whose length
//! changes with the input, a belief of the wrong dimension) is a typed
//! error naming what is wrong, never a panic.

use std::sync::Arc;

use nalgebra::{DVector, dvector};
use slag_core::Error;
use slag_core::belief::{Grid, HistogramBelief};
use slag_core::model::{Goal, StateLayout, finite_difference_jacobian};
use slag_core::planner::goal_probability;

/// Output length 2 for `x₀ ≥ 0`, 3 below: no Jacobian at `x₀ = 0`.
fn ragged(x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
    Ok(if x[0] >= 0.0 {
        dvector![x[0], 1.0]
    } else {
        dvector![x[0], 1.0, 2.0]
    })
}

#[test]
fn an_output_whose_length_changes_within_a_difference_is_named() {
    let err = finite_difference_jacobian("observation Jacobian", &dvector![0.0], ragged)
        .expect_err("the two sides of the difference have different lengths");
    match &err {
        Error::DimensionMismatch {
            what,
            expected,
            got,
        } => {
            assert!(what.contains("observation Jacobian"), "{err}");
            assert_eq!((*expected, *got), (2, 3));
        }
        other => panic!("expected a dimension mismatch, got {other:?}"),
    }
    // Away from the jump the same function has its Jacobian.
    let jac = finite_difference_jacobian("observation Jacobian", &dvector![1.0], ragged)
        .expect("smooth there");
    assert_eq!(jac.shape(), (2, 1));
    assert!((jac[(0, 0)] - 1.0).abs() < 1e-9 && jac[(1, 0)].abs() < 1e-9);
}

#[test]
fn an_output_whose_length_changes_between_columns_is_named() {
    // Two evaluations per column: the first column sees length 2, the
    // second length 3.
    let mut calls = 0;
    let err = finite_difference_jacobian("dynamics Jacobian", &dvector![0.5, 0.5], |x| {
        calls += 1;
        let n = if calls <= 2 { 2 } else { 3 };
        Ok(DVector::from_element(n, x[0]))
    })
    .expect_err("the columns have different lengths");
    assert!(
        matches!(
            err,
            Error::DimensionMismatch {
                expected: 2,
                got: 3,
                ..
            }
        ),
        "{err:?}"
    );
}

/// `g(x) = x₁ − 0.5` (the known part `x₀` ignored).
struct AtHalf;

impl Goal for AtHalf {
    fn dim(&self) -> usize {
        1
    }
    fn residual(&self, x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
        Ok(dvector![x[1] - 0.5])
    }
}

fn belief(dims: usize) -> HistogramBelief {
    let grid = Grid::new(vec![0.0; dims], vec![1.0; dims], vec![10; dims]).expect("grid");
    HistogramBelief::uniform(Arc::new(grid))
}

#[test]
fn goal_probability_checks_the_known_state_and_the_belief_dimension() {
    let layout = StateLayout::new(1, 1);
    // The right shapes: 2 of the 10 uniform bins have centres within 0.1
    // of 0.5 (0.45 and 0.55).
    let theta = goal_probability(&belief(1), &AtHalf, layout, &[0.0], 0.1).expect("theta");
    assert!((theta - 0.2).abs() < 1e-12, "{theta}");

    let err = goal_probability(&belief(1), &AtHalf, layout, &[0.0, 0.0], 0.1)
        .expect_err("two known values for a layout of one");
    assert!(
        matches!(&err, Error::DimensionMismatch { what, expected: 1, got: 2 } if what.contains("known")),
        "{err:?}"
    );

    let err = goal_probability(&belief(2), &AtHalf, layout, &[0.0], 0.1)
        .expect_err("a 2-D belief for a layout with one uncertain value");
    assert!(
        matches!(&err, Error::DimensionMismatch { what, expected: 1, got: 2 } if what.contains("belief")),
        "{err:?}"
    );
}
