//! Bad input to slag-core's public API (a vector of the wrong length, an
//! index outside a matrix, an absurd count, a layout without an uncertain
//! part, a NaN from the world) is a typed error naming the bad argument:
//! never a panic, a NaN that travels on, or a wrong answer.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use nalgebra::{DMatrix, DVector, dvector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slag_core::belief::{
    Belief, GaussianTracking, Grid, HistogramBelief, HistogramFilter, MAX_BELIEF_SAMPLES,
    ParticleFilter, ParticleFilterSettings, TrackingModel,
};
use slag_core::domains::step_edge::{self, StepEdge, trial_settings};
use slag_core::model::{ActionBounds, Dynamics, Observation, StateLayout};
use slag_core::nlp::SparseMatrix;
use slag_core::planner::{Controller, Measurement, NoObserver, World};
use slag_core::{Error, Result};

/// Asserts `err` is a dimension mismatch whose `what` contains `name`.
fn assert_dimension(err: &Error, name: &str, expected: usize, got: usize) {
    match err {
        Error::DimensionMismatch {
            what,
            expected: e,
            got: g,
        } => {
            assert!(what.contains(name), "{err}");
            assert_eq!((*e, *g), (expected, got), "{err}");
        }
        other => panic!("expected a dimension mismatch naming {name}, got {other:?}"),
    }
}

/// Asserts `err` is an invalid argument whose `field` contains `name`.
fn assert_invalid(err: &Error, name: &str) {
    match err {
        Error::InvalidArgument { field, .. } => assert!(field.contains(name), "{err}"),
        other => panic!("expected an invalid argument naming {name}, got {other:?}"),
    }
}

/// Asserts `err` is a non-finite value whose `what` is `name`.
fn assert_non_finite(err: &Error, name: &str) {
    match err {
        Error::NonFinite { what } => assert_eq!(what, name, "{err}"),
        other => panic!("expected a non-finite value in {name}, got {other:?}"),
    }
}

// -- 1. ActionBounds::clip -------------------------------------------------

#[test]
fn clipping_an_action_of_the_wrong_length_is_a_dimension_error() {
    let err = ActionBounds::unbounded(1)
        .clip(&dvector![1.0, 2.0])
        .unwrap_err();
    assert_dimension(&err, "action", 1, 2);
    let ragged = ActionBounds {
        lower: vec![0.0; 2],
        upper: vec![1.0],
    };
    let err = ragged.clip(&dvector![0.5, 0.5]).unwrap_err();
    assert_dimension(&err, "action upper bounds", 2, 1);
    // Bounds that `validate` refuses for their values still clip: lower >
    // upper gives upper, a NaN bound is ignored.
    let bad = ActionBounds {
        lower: vec![1.0, f64::NAN],
        upper: vec![0.0, 2.0],
    };
    assert_eq!(bad.clip(&dvector![0.5, 5.0]).unwrap(), dvector![0.0, 2.0]);
    assert_eq!(
        ActionBounds::symmetric(2, 0.05)
            .clip(&dvector![0.1, -0.01])
            .unwrap(),
        dvector![0.05, -0.01]
    );
}

// -- 2. SparseMatrix -------------------------------------------------------

#[test]
fn a_sparse_matrix_refuses_entries_outside_it_and_vectors_of_the_wrong_length() {
    let mut m = SparseMatrix::new(1, 1);
    assert_invalid(&m.push(3, 3, 1.0).unwrap_err(), "row");
    assert_invalid(&m.push(0, 1, 1.0).unwrap_err(), "col");
    assert!(m.entries().is_empty(), "a refused entry is not stored");
    // The refused entries cannot make the products or the dense form panic.
    let mut y = [0.0];
    m.mul_add(&[1.0], &mut y).unwrap();
    assert_eq!(y, [0.0]);
    assert_eq!(m.to_dense(), DMatrix::zeros(1, 1));

    let mut a = SparseMatrix::new(2, 3);
    a.push(0, 2, 2.0).unwrap();
    a.push(1, 0, -1.0).unwrap();
    assert_dimension(&a.mul_add(&[1.0], &mut [0.0; 2]).unwrap_err(), "x", 3, 1);
    assert_dimension(&a.mul_add(&[1.0; 3], &mut [0.0; 1]).unwrap_err(), "y", 2, 1);
    assert_dimension(
        &a.transpose_mul_add(&[1.0; 3], &mut [0.0; 3]).unwrap_err(),
        "x",
        2,
        3,
    );
    assert_dimension(
        &a.transpose_mul_add(&[1.0; 2], &mut [0.0; 2]).unwrap_err(),
        "y",
        3,
        2,
    );
    let mut y = [1.0, 1.0];
    a.mul_add(&[1.0, 2.0, 3.0], &mut y).unwrap();
    assert_eq!(y, [7.0, 0.0]);
    let mut y = [0.0; 3];
    a.transpose_mul_add(&[1.0, 2.0], &mut y).unwrap();
    assert_eq!(y, [-2.0, 0.0, 2.0]);
}

// -- 3. Belief::sample's count ---------------------------------------------

#[test]
fn sampling_more_states_than_the_limit_is_an_invalid_count() {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let histogram = step_edge::histogram_prior().unwrap();
    let particles = step_edge::particle_prior(50, 1).unwrap();
    for count in [usize::MAX, MAX_BELIEF_SAMPLES + 1] {
        assert_invalid(
            &histogram.sample(count, 0.5, &mut rng).unwrap_err(),
            "count",
        );
        assert_invalid(
            &particles.sample(count, 0.5, &mut rng).unwrap_err(),
            "count",
        );
    }
    assert_eq!(histogram.sample(3, 0.5, &mut rng).unwrap().len(), 3);
    assert_eq!(particles.sample(3, 0.5, &mut rng).unwrap().len(), 3);
}

// -- 4. A layout without an uncertain part ---------------------------------

/// A robot at a known position and nothing uncertain: `StateLayout::new(1, 0)`.
#[derive(Debug)]
struct NothingUncertain;

impl Dynamics for NothingUncertain {
    fn layout(&self) -> StateLayout {
        StateLayout::new(1, 0)
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
        Ok(dvector![x[0] + u[0]])
    }
}

impl Observation for NothingUncertain {
    fn observation_dim(&self) -> usize {
        1
    }
    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        Ok(dvector![x[0]])
    }
    fn noise_covariance(&self) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, 1.0)
    }
}

/// A tracking model of the user's own over that layout, relying on the
/// trait's default `log_likelihood_batch`.
#[derive(Debug)]
struct NothingToTrack;

impl TrackingModel for NothingToTrack {
    fn layout(&self) -> StateLayout {
        StateLayout::new(1, 0)
    }
    fn expected_observation(&self, known: &[f64], _uncertain: &[f64]) -> Result<DVector<f64>> {
        Ok(DVector::from_column_slice(known))
    }
    fn log_likelihood(&self, _known: &[f64], _uncertain: &[f64], _z: &[f64]) -> Result<f64> {
        Ok(0.0)
    }
}

/// A tracking model over a known position and `n` uncertain coordinates
/// (reading the first), on the trait's default batch.
struct Uncertain(usize);

/// The one-dimensional one.
const ONE_DIMENSION: Uncertain = Uncertain(1);

impl TrackingModel for Uncertain {
    fn layout(&self) -> StateLayout {
        StateLayout::new(1, self.0)
    }
    fn expected_observation(&self, known: &[f64], uncertain: &[f64]) -> Result<DVector<f64>> {
        Ok(dvector![uncertain[0] - known[0]])
    }
    fn log_likelihood(&self, known: &[f64], uncertain: &[f64], z: &[f64]) -> Result<f64> {
        let r = z[0] - (uncertain[0] - known[0]);
        Ok(-0.5 * r * r)
    }
}

#[test]
fn a_layout_without_an_uncertain_part_is_refused_where_the_model_is_built() {
    let err = GaussianTracking::new(
        NothingUncertain,
        NothingUncertain,
        slag_core::belief::UncertainMotion::Static,
    )
    .unwrap_err();
    assert_invalid(&err, "uncertain");
    let err = ParticleFilter::new(NothingToTrack, ParticleFilterSettings::default()).unwrap_err();
    assert_invalid(&err, "uncertain");
    let grid = std::sync::Arc::new(Grid::new(vec![0.0], vec![1.0], vec![4]).unwrap());
    let err = HistogramFilter::new(NothingToTrack, grid).unwrap_err();
    assert_invalid(&err, "uncertain");
    // The trait's default batch does not divide the states into rows of 0.
    let err = NothingToTrack
        .log_likelihood_batch(&[0.0], &[], &[1.0], &mut [0.0])
        .unwrap_err();
    assert_invalid(&err, "uncertain");
}

#[test]
fn the_default_likelihood_batch_checks_the_states_against_its_output() {
    let mut out = [0.0; 2];
    let err = ONE_DIMENSION
        .log_likelihood_batch(&[0.0], &[1.0], &[1.0], &mut out)
        .unwrap_err();
    assert_dimension(&err, "states", 2, 1);
    ONE_DIMENSION
        .log_likelihood_batch(&[0.0], &[1.0, 3.0], &[1.0], &mut out)
        .unwrap();
    assert_eq!(out, [0.0, -2.0]);
}

// -- 5. Belief::ball_probability and Belief::hypothesis_ratio ---------------

#[test]
fn ball_probability_checks_centre_and_radius_and_never_exceeds_one() {
    let histogram = step_edge::histogram_prior().unwrap();
    let particles = step_edge::particle_prior(50, 1).unwrap();
    fn check<B: Belief>(belief: &B) {
        let err = belief.ball_probability(&[], 0.1).unwrap_err();
        assert_dimension(&err, "centre", 1, 0);
        let err = belief.ball_probability(&[0.0, 0.0], 0.1).unwrap_err();
        assert_dimension(&err, "centre", 1, 2);
        assert_non_finite(
            &belief.ball_probability(&[f64::NAN], 0.1).unwrap_err(),
            "centre",
        );
        for radius in [-0.1, f64::NAN, f64::INFINITY] {
            assert_invalid(
                &belief.ball_probability(&[0.0], radius).unwrap_err(),
                "radius",
            );
        }
        assert_eq!(belief.ball_probability(&[0.0], 0.0).unwrap(), 0.0);
        let all = belief.ball_probability(&[0.0], 1e3).unwrap();
        assert!(all <= 1.0 && all > 1.0 - 1e-12, "{all}");
    }
    check(&histogram);
    check(&particles);
    // Beliefs whose whole mass, summed, exceeds 1 by rounding (these 50
    // particles by 4 ulps, 1.0000000000000004; 9 equal cells by 2): the
    // ball holding every state has probability 1, not more.
    let grid = std::sync::Arc::new(Grid::new(vec![0.0], vec![1.0], vec![9]).unwrap());
    let cells = HistogramBelief::from_probabilities(grid, vec![1.0; 9]).unwrap();
    for (over, centre) in [(&particles as &dyn Whole, 0.0), (&cells, 0.5)] {
        assert!(over.whole() > 1.0, "premise: {}", over.whole());
        assert_eq!(over.ball(centre), 1.0);
    }
}

/// The whole mass and the probability of a ball holding it all, of
/// either belief type.
trait Whole {
    fn whole(&self) -> f64;
    fn ball(&self, centre: f64) -> f64;
}

impl<B: Belief> Whole for B {
    fn whole(&self) -> f64 {
        self.mass_where(&mut |_| true)
    }
    fn ball(&self, centre: f64) -> f64 {
        self.ball_probability(&[centre], 10.0).unwrap()
    }
}

#[test]
fn hypothesis_ratio_checks_the_hypothesis() {
    let histogram = step_edge::histogram_prior().unwrap();
    let particles = step_edge::particle_prior(50, 1).unwrap();
    fn check<B: Belief>(belief: &B) {
        let err = belief.hypothesis_ratio(&[]).unwrap_err();
        assert_dimension(&err, "hypothesis", 1, 0);
        assert_non_finite(
            &belief.hypothesis_ratio(&[f64::NAN]).unwrap_err(),
            "hypothesis",
        );
        let mode = belief.mode();
        assert!(belief.hypothesis_ratio(mode.as_slice()).unwrap() > 0.0);
    }
    check(&histogram);
    check(&particles);
}

// -- 6. NaN from the world -------------------------------------------------

/// A step-edge world whose known state, or whose measurements' known part,
/// is NaN.
struct NanWorld {
    q: f64,
    nan_in_measurement: bool,
}

impl World for NanWorld {
    fn known_state(&self) -> DVector<f64> {
        if self.nan_in_measurement {
            dvector![self.q]
        } else {
            dvector![f64::NAN]
        }
    }
    fn execute(&mut self, u: &DVector<f64>) -> Result<Vec<Measurement>> {
        self.q += u[0];
        Ok(vec![Measurement {
            known: dvector![f64::NAN],
            z: dvector![0.6],
        }])
    }
}

#[test]
fn nan_from_the_world_is_blamed_on_the_world() {
    let filter = step_edge::histogram_filter().unwrap();
    let controller =
        Controller::new(&StepEdge, &StepEdge, &StepEdge, &filter, trial_settings()).unwrap();
    for (nan_in_measurement, what) in [
        (false, "world known state"),
        (true, "world measurement known part"),
    ] {
        let mut world = NanWorld {
            q: step_edge::START,
            nan_in_measurement,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let err = controller
            .run(
                step_edge::histogram_prior().unwrap(),
                &mut world,
                &mut NoObserver,
                &mut rng,
            )
            .unwrap_err();
        assert_non_finite(&err, what);
    }
}

// -- 7. A filter built for another problem ---------------------------------

#[test]
fn a_filter_over_another_layout_is_refused_when_the_controller_is_built() {
    // Step-edge is (1 known, 1 uncertain): a 2-D filter cannot track it.
    let grid = std::sync::Arc::new(Grid::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![4, 4]).unwrap());
    let histogram = HistogramFilter::new(Uncertain(2), grid).unwrap();
    let err = Controller::new(
        &StepEdge,
        &StepEdge,
        &StepEdge,
        &histogram,
        trial_settings(),
    )
    .err()
    .unwrap();
    assert_dimension(&err, "filter's uncertain dimension", 1, 2);
    let particles = ParticleFilter::new(Uncertain(2), ParticleFilterSettings::default()).unwrap();
    let err = Controller::new(
        &StepEdge,
        &StepEdge,
        &StepEdge,
        &particles,
        trial_settings(),
    )
    .err()
    .unwrap();
    assert_dimension(&err, "filter's uncertain dimension", 1, 2);
    // A filter over step-edge's own layout is accepted.
    let own = HistogramFilter::new(
        ONE_DIMENSION,
        std::sync::Arc::new(Grid::new(vec![0.0], vec![1.0], vec![4]).unwrap()),
    )
    .unwrap();
    Controller::new(&StepEdge, &StepEdge, &StepEdge, &own, trial_settings()).unwrap();
}

// -- 8. Samples of different robots -------------------------------------------

#[test]
fn samples_whose_known_parts_differ_are_refused_naming_the_sample() {
    use slag_core::planner::{DirectTranscription, ShootingTranscription, WeightForm};
    let same = vec![dvector![0.0, 0.1], dvector![0.0, -0.1]];
    let moved = vec![dvector![0.0, 0.1], dvector![0.0, -0.1], dvector![0.5, 0.0]];
    DirectTranscription::new(
        &StepEdge,
        &StepEdge,
        Some(&StepEdge),
        same.clone(),
        5,
        0.5,
        WeightForm::Log,
    )
    .unwrap();
    let err = DirectTranscription::new(
        &StepEdge,
        &StepEdge,
        Some(&StepEdge),
        moved.clone(),
        5,
        0.5,
        WeightForm::Log,
    )
    .err()
    .unwrap();
    assert_invalid(&err, "samples[2]");
    assert!(err.to_string().contains("known part"), "{err}");
    let err = ShootingTranscription::new(&StepEdge, &StepEdge, Some(&StepEdge), moved, 5, 0.5)
        .err()
        .unwrap();
    assert_invalid(&err, "samples[2]");
    ShootingTranscription::new(&StepEdge, &StepEdge, Some(&StepEdge), same, 5, 0.5).unwrap();
}

// -- 9. A region scale of the wrong length ----------------------------------

#[test]
fn a_region_scale_of_the_wrong_length_is_refused_when_the_planner_is_built() {
    let own = HistogramFilter::new(
        ONE_DIMENSION,
        std::sync::Arc::new(Grid::new(vec![0.0], vec![1.0], vec![4]).unwrap()),
    )
    .unwrap();
    let mut settings = trial_settings();
    settings.planner.region_scale = Some(vec![0.0, 0.01, 0.01]);
    let err = Controller::new(&StepEdge, &StepEdge, &StepEdge, &own, settings.clone())
        .err()
        .unwrap();
    assert_invalid(&err, "planner.region_scale");
    assert!(
        err.to_string()
            .contains("one length per state component (2), got 3"),
        "{err}"
    );
    let err =
        slag_core::planner::Planner::new(&StepEdge, &StepEdge, &StepEdge, &own, settings.planner)
            .err()
            .unwrap();
    match &err {
        Error::InvalidArgument { field, .. } => assert_eq!(field, "region_scale"),
        other => panic!("expected region_scale named, got {other:?}"),
    }
}
