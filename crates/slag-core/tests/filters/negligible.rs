//! Skipping negligible cells in the histogram's measurement update: the
//! posterior is still brute-force Bayes, cells are really skipped, and a
//! cell lifted to the process floor by motion is evaluated again.

use super::*;

/// A tracking model that evaluates only the selected states of a batch
/// and counts how many it skipped.
struct Counting<M> {
    inner: M,
    skipped: std::sync::Mutex<usize>,
    evaluated: std::sync::Mutex<usize>,
}

impl<M> Counting<M> {
    fn new(inner: M) -> Self {
        Self {
            inner,
            skipped: std::sync::Mutex::new(0),
            evaluated: std::sync::Mutex::new(0),
        }
    }
    fn counts(&self) -> (usize, usize) {
        (
            *self.evaluated.lock().unwrap(),
            *self.skipped.lock().unwrap(),
        )
    }
}

impl<M: TrackingModel> TrackingModel for Counting<M> {
    fn layout(&self) -> StateLayout {
        self.inner.layout()
    }
    fn expected_observation(&self, known: &[f64], x: &[f64]) -> slag_core::Result<DVector<f64>> {
        self.inner.expected_observation(known, x)
    }
    fn log_likelihood(&self, known: &[f64], x: &[f64], z: &[f64]) -> slag_core::Result<f64> {
        *self.evaluated.lock().unwrap() += 1;
        self.inner.log_likelihood(known, x, z)
    }
    fn log_likelihood_batch_selected(
        &self,
        known: &[f64],
        states: &[f64],
        z: &[f64],
        selected: &[bool],
        out: &mut [f64],
    ) -> slag_core::Result<()> {
        let d = self.layout().uncertain;
        for ((row, o), &keep) in states.chunks_exact(d).zip(out.iter_mut()).zip(selected) {
            if keep {
                *o = self.log_likelihood(known, row, z)?;
            } else {
                *o = f64::NAN; // the filter must overwrite it
                *self.skipped.lock().unwrap() += 1;
            }
        }
        Ok(())
    }
    fn propagate(&self, t: &Transition<'_>, x: &[f64], out: &mut [f64]) -> slag_core::Result<bool> {
        self.inner.propagate(t, x, out)
    }
    fn process_noise_std(&self) -> Option<Vec<f64>> {
        self.inner.process_noise_std()
    }
}

#[test]
fn skipping_negligible_cells_still_gives_the_brute_force_posterior() {
    let grid = edge_grid();
    let filter = HistogramFilter::new(Counting::new(StepEdge), grid.clone())
        .unwrap()
        .skip_negligible(1e-250)
        .unwrap();
    assert_eq!(filter.negligible(), 1e-250);
    let mut belief = HistogramBelief::from_log_density(grid, |x| edge_log_prior(x[0])).unwrap();
    let observations = edge_observations();
    run_edge(&filter, &mut belief, &observations);

    let (evaluated, skipped) = filter.model().counts();
    assert_eq!(evaluated + skipped, 200 * observations.len());
    // The observations soon refute most of the interval: over a third of
    // the cell evaluations were skipped.
    assert!(
        3 * skipped > evaluated + skipped,
        "{skipped} skipped, {evaluated} evaluated"
    );

    let truth = assert_brute_force_posterior(&belief, &observations);
    // The skipped cells stay negligible: every cell the truth puts below
    // 1e-250 of its mode is below 1e-200 of the filter's.
    let (log_p, t_max) = (
        belief.log_probabilities(),
        truth.iter().cloned().fold(0.0, f64::max),
    );
    let l_max = log_p.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    for (i, (&l, &t)) in log_p.iter().zip(&truth).enumerate() {
        if t < 1e-250 * t_max {
            assert!(
                l - l_max < (1e-200_f64).ln(),
                "cell {i}: {l} against {l_max}"
            );
        }
    }
}

#[test]
fn a_skipped_cell_is_evaluated_again_after_motion_and_recovers() {
    let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![10]).unwrap());
    let mut log_p = vec![0.0; 10];
    log_p[7] = -2000.0;
    let mut belief = HistogramBelief::from_log_probabilities(grid.clone(), log_p).unwrap();
    let filter = HistogramFilter::new(
        Counting::new(Shift {
            dim: 1,
            noise: None,
        }),
        grid,
    )
    .unwrap()
    .skip_negligible(1e-250)
    .unwrap();
    // Evidence for cell 7 while it is negligible: it is not evaluated, and
    // stays where it was.
    filter.correct(&mut belief, &[], &[0.75]).unwrap();
    assert_eq!(filter.model().counts(), (9, 1));
    assert!(belief.log_probabilities()[7] < -1500.0);
    // Motion lifts it to the process floor (1e-200 of the mode, above the
    // skip level), so the next scan evaluates it, and evidence brings it
    // back as it does without skipping.
    filter.predict(&mut belief, &moved_by(&[0.0])).unwrap();
    filter.correct(&mut belief, &[], &[0.75]).unwrap();
    assert_eq!(filter.model().counts(), (19, 1));
    for _ in 0..30 {
        filter.correct(&mut belief, &[], &[0.75]).unwrap();
    }
    assert_eq!(belief.map_index(), 7);
}

#[test]
fn the_negligible_fraction_must_lie_in_zero_to_one() {
    let grid = edge_grid();
    for bad in [-1e-3, 1.0, 2.0, f64::NAN, f64::INFINITY] {
        let err = HistogramFilter::new(StepEdge, grid.clone())
            .unwrap()
            .skip_negligible(bad)
            .unwrap_err();
        assert!(
            matches!(err, Error::InvalidArgument { .. }),
            "{bad}: {err:?}"
        );
        assert!(err.to_string().contains("negligible"), "{err}");
    }
    // 0 evaluates every cell: the default.
    let filter = HistogramFilter::new(StepEdge, grid).unwrap();
    assert_eq!(filter.negligible(), 0.0);
    assert_eq!(filter.skip_negligible(0.0).unwrap().negligible(), 0.0);
}

/// Impossible (`−∞`) wherever `x < 0.5`, flat elsewhere.
struct ImpossibleLeft;

impl TrackingModel for ImpossibleLeft {
    fn layout(&self) -> StateLayout {
        StateLayout::new(0, 1)
    }
    fn expected_observation(&self, _: &[f64], x: &[f64]) -> slag_core::Result<DVector<f64>> {
        Ok(DVector::from_column_slice(x))
    }
    fn log_likelihood(&self, _: &[f64], x: &[f64], _: &[f64]) -> slag_core::Result<f64> {
        Ok(if x[0] < 0.5 { f64::NEG_INFINITY } else { 0.0 })
    }
}

#[test]
fn when_every_evaluated_cell_is_impossible_the_skipped_are_evaluated_once() {
    let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![10]).unwrap());
    let mut log_p = vec![0.0; 10];
    log_p[5..].fill(-2000.0);
    let mut belief = HistogramBelief::from_log_probabilities(grid.clone(), log_p).unwrap();
    let filter = HistogramFilter::new(Counting::new(ImpossibleLeft), grid)
        .unwrap()
        .skip_negligible(1e-250)
        .unwrap();
    filter.correct(&mut belief, &[], &[0.0]).unwrap();
    // Bayes: the prior on the right half, renormalised (uniform there).
    let p = belief.probabilities();
    assert!(p[..5].iter().all(|&v| v == 0.0), "{p:?}");
    assert!(p[5..].iter().all(|&v| (v - 0.2).abs() < 1e-12), "{p:?}");
    assert_eq!(filter.model().counts().0, 10, "each cell evaluated once");
}

/// `GaussianTracking` (built from planning models) evaluates the selected
/// states alone, to the whole batch's values.
#[test]
fn gaussian_tracking_evaluates_only_the_selected_states() {
    let tracking = slag_core::domains::step_edge::tracking().unwrap();
    let states: Vec<f64> = (0..50).map(|i| -0.25 + 0.01 * i as f64).collect();
    let selected: Vec<bool> = (0..50).map(|i| i % 3 == 1).collect();
    let (known, z) = ([-0.05], [0.45]);
    let mut whole = vec![0.0; 50];
    tracking
        .log_likelihood_batch(&known, &states, &z, &mut whole)
        .unwrap();
    let mut some = vec![f64::NAN; 50];
    tracking
        .log_likelihood_batch_selected(&known, &states, &z, &selected, &mut some)
        .unwrap();
    for i in 0..50 {
        if selected[i] {
            assert_eq!(some[i], whole[i], "state {i}");
        } else {
            assert!(some[i].is_nan(), "state {i} was evaluated");
        }
    }
    let err = tracking
        .log_likelihood_batch_selected(&known, &states, &z, &selected[..10], &mut some)
        .unwrap_err();
    assert!(err.to_string().contains("selected"), "{err}");
}
