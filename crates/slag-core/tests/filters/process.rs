//! The histogram's process update: splatting, boundary clamping, blur and
//! the floor that keeps discounted cells recoverable.

use super::*;

/// A correlated Gaussian bump well inside a 50 × 40 grid on [0, 1]²
/// (≥ 8 standard deviations from every edge, so no mass is clamped).
fn bump() -> HistogramBelief {
    let grid = Arc::new(Grid::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![50, 40]).unwrap());
    HistogramBelief::from_log_density(grid, |x| {
        let (a, b) = ((x[0] - 0.45) / 0.04, (x[1] - 0.45) / 0.05);
        -0.5 * (a * a + b * b - 0.6 * a * b)
    })
    .unwrap()
}

#[test]
fn splatting_moves_the_mean_exactly_and_conserves_mass() {
    let mut belief = bump();
    let filter = HistogramFilter::new(
        Shift {
            dim: 2,
            noise: None,
        },
        belief.grid().clone(),
    )
    .unwrap();
    let (mean0, cov0) = (belief.mean(), belief.covariance());
    // 0.3 of a bin along x (width 0.02), 1.7 bins along y (width 0.025).
    let shift = [0.3 * 0.02, 1.7 * 0.025];
    assert!(filter.predict(&mut belief, &moved_by(&shift)).unwrap());
    let moved = belief.mean() - &mean0;
    assert!(
        (moved[0] - shift[0]).abs() < 1e-12 && (moved[1] - shift[1]).abs() < 1e-12,
        "{moved}"
    );
    assert!((belief.probabilities().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    // Splatting a fractional shift spreads mass: variance grows by f(1 − f) bin².
    let cov = belief.covariance();
    let grow = |f: f64, w: f64| f * (1.0 - f) * w * w;
    assert!((cov[(0, 0)] - cov0[(0, 0)] - grow(0.3, 0.02)).abs() < 1e-12);
    assert!((cov[(1, 1)] - cov0[(1, 1)] - grow(0.7, 0.025)).abs() < 1e-12);
}

#[test]
fn mass_leaving_the_grid_piles_up_in_the_boundary_cells() {
    let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![10]).unwrap());
    let filter = HistogramFilter::new(
        Shift {
            dim: 1,
            noise: None,
        },
        grid.clone(),
    )
    .unwrap();
    let mut belief = HistogramBelief::uniform(grid);
    filter.predict(&mut belief, &moved_by(&[0.05])).unwrap(); // half a bin
    let p = belief.probabilities();
    assert!((p[0] - 0.05).abs() < 1e-15);
    assert!(p[1..9].iter().all(|v| (v - 0.1).abs() < 1e-15));
    assert!((p[9] - 0.15).abs() < 1e-15);
}

#[test]
fn blur_preserves_mass_and_adds_the_process_variance() {
    let mut belief = bump();
    let noise = vec![0.03, 0.01]; // 1.5 bins and 0.4 bin
    let filter = HistogramFilter::new(
        Shift {
            dim: 2,
            noise: Some(noise.clone()),
        },
        belief.grid().clone(),
    )
    .unwrap();
    let (mean0, cov0) = (belief.mean(), belief.covariance());
    filter.predict(&mut belief, &moved_by(&[0.0, 0.0])).unwrap();
    assert!((belief.probabilities().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!((belief.mean() - mean0).amax() < 1e-12);
    let added = belief.covariance() - cov0;
    assert!(
        (added[(0, 0)] - noise[0] * noise[0]).abs() < 1e-12,
        "{added}"
    );
    assert!(
        (added[(1, 1)] - noise[1] * noise[1]).abs() < 1e-12,
        "{added}"
    );
    assert!(added[(0, 1)].abs() < 1e-12);

    // A noise under 0.1 bin is skipped.
    let mut belief = bump();
    let before = belief.probabilities().to_vec();
    let tiny = HistogramFilter::new(
        Shift {
            dim: 2,
            noise: Some(vec![0.001, 0.001]),
        },
        belief.grid().clone(),
    )
    .unwrap();
    tiny.predict(&mut belief, &moved_by(&[0.0, 0.0])).unwrap();
    assert!(
        belief
            .probabilities()
            .iter()
            .zip(&before)
            .all(|(a, b)| (a - b).abs() < 1e-15)
    );
}

#[test]
fn a_bin_far_below_the_mode_survives_motion_and_recovers() {
    let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![10]).unwrap());
    let mut log_p = vec![0.0; 10];
    log_p[7] = -2000.0; // e^-2000: zero as a float, finite in log space
    let mut belief = HistogramBelief::from_log_probabilities(grid.clone(), log_p).unwrap();
    assert_eq!(belief.probabilities()[7], 0.0);
    let filter = HistogramFilter::new(
        Shift {
            dim: 1,
            noise: None,
        },
        grid,
    )
    .unwrap();
    filter.predict(&mut belief, &moved_by(&[0.0])).unwrap();
    assert!(belief.log_probabilities()[7].is_finite());
    // Strong evidence for cell 7 (z at its centre, σ = 1 cm) brings it back.
    for _ in 0..30 {
        filter.correct(&mut belief, &[], &[0.75]).unwrap();
    }
    assert_eq!(belief.map_index(), 7);
}

#[test]
fn a_model_is_told_how_much_of_each_cells_mass_moved_in() {
    // Ten bins of 0.1 on [0, 1], mass k + 1 in bin k: bins 0–4 move one
    // bin right, bins 5–9 stay.
    let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![10]).unwrap());
    let mut belief = HistogramBelief::from_log_density(grid.clone(), |x| {
        ((x[0] * 10.0 - 0.5).round() + 1.0).ln()
    })
    .unwrap();
    let p = belief.probabilities().to_vec();
    let filter = HistogramFilter::new(MovesOnly::new(0.0, 0.5), grid).unwrap();
    assert!(filter.predict(&mut belief, &moved_by(&[0.0])).unwrap());
    let (moved_in, mass) = filter.model().told.lock().unwrap().clone().unwrap();
    for k in 0..10 {
        // Bin k receives bin k − 1's mass if that moved, and keeps its own
        // if it stayed.
        let from_left = if (1..=5).contains(&k) { p[k - 1] } else { 0.0 };
        let stayed = if k >= 5 { p[k] } else { 0.0 };
        assert!(
            (moved_in[k] - from_left).abs() < 1e-12,
            "bin {k}: {moved_in:?}"
        );
        assert!(
            (mass[k] - from_left - stayed).abs() < 1e-12,
            "bin {k}: {mass:?}"
        );
    }
}

/// A 1-D world in which the states in `[lo, hi)` move by `by` (one bin
/// right unless set), and which records every state it is asked to
/// propagate and what the filter tells it of the move.
struct MovesOnly {
    lo: f64,
    hi: f64,
    by: f64,
    asked: std::sync::Mutex<Vec<f64>>,
    told: std::sync::Mutex<Option<(Vec<f64>, Vec<f64>)>>,
}

impl MovesOnly {
    fn new(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            by: 0.1,
            asked: std::sync::Mutex::new(Vec::new()),
            told: std::sync::Mutex::new(None),
        }
    }
}

impl TrackingModel for MovesOnly {
    fn layout(&self) -> StateLayout {
        StateLayout::new(0, 1)
    }
    fn expected_observation(&self, _: &[f64], x: &[f64]) -> slag_core::Result<DVector<f64>> {
        Ok(DVector::from_column_slice(x))
    }
    fn log_likelihood(&self, _: &[f64], _: &[f64], _: &[f64]) -> slag_core::Result<f64> {
        Ok(0.0)
    }
    fn propagate(&self, _: &Transition<'_>, x: &[f64], out: &mut [f64]) -> slag_core::Result<bool> {
        self.asked.lock().unwrap().push(x[0]);
        if (self.lo..self.hi).contains(&x[0]) {
            out[0] = x[0] + self.by;
            Ok(true)
        } else {
            Ok(false)
        }
    }
    fn cells_moved(&self, moved_in: &[f64], mass: &[f64]) -> slag_core::Result<()> {
        *self.told.lock().unwrap() = Some((moved_in.to_vec(), mass.to_vec()));
        Ok(())
    }
}

/// Ten bins of 0.1 with bin 3 at `e^-1000` and bin 7 at `e^-2000` of the
/// others (both far below the process floor, 1e-200).
fn with_negligible_bins() -> HistogramBelief {
    let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![10]).unwrap());
    let mut log_p = vec![0.0; 10];
    log_p[3] = -1000.0;
    log_p[7] = -2000.0;
    HistogramBelief::from_log_probabilities(grid, log_p).unwrap()
}

#[test]
fn cells_without_mass_are_not_propagated_when_others_move() {
    let mut belief = with_negligible_bins();
    let filter = HistogramFilter::new(MovesOnly::new(0.0, 1.0), belief.grid().clone()).unwrap();
    assert!(filter.predict(&mut belief, &moved_by(&[0.0])).unwrap());
    let mut asked = filter.model().asked.lock().unwrap().clone();
    asked.sort_by(f64::total_cmp);
    let expected: Vec<f64> = [0, 1, 2, 4, 5, 6, 8, 9]
        .iter()
        .map(|k| 0.05 + 0.1 * *k as f64)
        .collect();
    assert_eq!(asked.len(), expected.len(), "{asked:?}");
    assert!(
        asked
            .iter()
            .zip(&expected)
            .all(|(a, e)| (a - e).abs() < 1e-12)
    );
    // They keep their place at the floor: held, not lost.
    assert!(belief.log_probabilities()[3].is_finite());
    assert!(belief.log_probabilities()[7].is_finite());
}

#[test]
fn a_move_of_a_cell_without_mass_still_runs_the_process_update() {
    // Only bin 7's state moves: the update runs (and lifts bin 3, which
    // does not move, to the floor), as when every cell is propagated.
    let mut belief = with_negligible_bins();
    let before = belief.log_probabilities()[3];
    let filter = HistogramFilter::new(MovesOnly::new(0.7, 0.8), belief.grid().clone()).unwrap();
    assert!(filter.predict(&mut belief, &moved_by(&[0.0])).unwrap());
    let after = belief.log_probabilities()[3];
    assert!(after > before + 100.0, "{before} → {after}");
    // No cell moves: nothing happens, and every cell was asked.
    let mut belief = with_negligible_bins();
    let filter = HistogramFilter::new(MovesOnly::new(2.0, 3.0), belief.grid().clone()).unwrap();
    assert!(!filter.predict(&mut belief, &moved_by(&[0.0])).unwrap());
    assert_eq!(filter.model().asked.lock().unwrap().len(), 10);
    assert_eq!(
        belief.log_probabilities(),
        with_negligible_bins().log_probabilities()
    );
}

#[test]
fn a_non_finite_propagated_state_is_an_error_and_leaves_the_belief() {
    // Only the last cell with mass moves, to NaN: named, nothing changed.
    let mut belief = with_negligible_bins();
    let to_nan = MovesOnly {
        by: f64::NAN,
        ..MovesOnly::new(0.9, 1.0)
    };
    let filter = HistogramFilter::new(to_nan, belief.grid().clone()).unwrap();
    match filter.predict(&mut belief, &moved_by(&[0.0])) {
        Err(Error::NonFinite { what }) => assert!(what.contains("propagate"), "{what}"),
        other => panic!("expected a non-finite error, got {other:?}"),
    }
    assert_eq!(
        belief.log_probabilities(),
        with_negligible_bins().log_probabilities()
    );
}
