//! `Θ`, the belief's probability of the goal region, is a probability:
//! a mass summed over cells whose probabilities sum to 1 only up to
//! rounding never reads above 1.

use std::sync::Arc;

use nalgebra::{DVector, dvector};
use slag_core::belief::{Grid, HistogramBelief};
use slag_core::model::{Goal, StateLayout};
use slag_core::planner::goal_probability;

/// `g(x) = x₁` (the known part `x₀` ignored).
struct AtZero;

impl Goal for AtZero {
    fn dim(&self) -> usize {
        1
    }
    fn residual(&self, x: &DVector<f64>) -> slag_core::Result<DVector<f64>> {
        Ok(dvector![x[1]])
    }
}

#[test]
fn goal_probability_of_every_cell_is_one_when_the_cells_sum_above_it() {
    let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![3]).expect("grid"));
    // A three-cell belief whose normalised probabilities, summed in cell
    // order as the mass is, exceed 1 by rounding (found by search: most
    // such beliefs sum to 1 or just below).
    let belief = (1..2000)
        .map(|k| {
            let a = -(k as f64) * 1e-3;
            HistogramBelief::from_log_probabilities(grid.clone(), vec![0.0, a, 0.7 * a])
                .expect("belief")
        })
        .find(|b| b.probabilities().iter().fold(0.0, |s, p| s + p) > 1.0)
        .expect("some belief sums above 1 by rounding");
    // Every cell centre is within 10 of the goal.
    let theta =
        goal_probability(&belief, &AtZero, StateLayout::new(1, 1), &[0.0], 10.0).expect("theta");
    assert_eq!(theta, 1.0);
}
