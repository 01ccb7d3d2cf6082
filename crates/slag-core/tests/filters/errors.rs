//! Bad input to either filter gives a typed error and leaves the belief as it was.

use super::*;

/// A model whose likelihood is NaN for e > 0.
struct Broken;

impl TrackingModel for Broken {
    fn layout(&self) -> StateLayout {
        StateLayout::new(1, 1)
    }
    fn expected_observation(&self, known: &[f64], e: &[f64]) -> slag_core::Result<DVector<f64>> {
        StepEdge.expected_observation(known, e)
    }
    fn log_likelihood(&self, _: &[f64], e: &[f64], _: &[f64]) -> slag_core::Result<f64> {
        Ok(if e[0] > 0.0 { f64::NAN } else { 0.0 })
    }
}

fn still(q: &[f64]) -> Transition<'_> {
    Transition {
        known_before: q,
        action: &[0.0],
        known_after: q,
    }
}

#[test]
fn histogram_filter_reports_bad_input() {
    let grid = edge_grid();
    let filter = HistogramFilter::new(StepEdge, grid.clone()).unwrap();
    let mut belief = HistogramBelief::uniform(grid.clone());
    let before = belief.clone();
    let err = filter
        .update(&mut belief, &still(&[0.0]), &[0.4, 0.1])
        .unwrap_err();
    assert!(
        matches!(&err, Error::DimensionMismatch { what, expected: 1, got: 2 } if what.contains("measurement z")),
        "{err}"
    );
    let err = filter
        .update(&mut belief, &still(&[0.0, 1.0]), &[0.4])
        .unwrap_err();
    assert!(matches!(err, Error::DimensionMismatch { .. }), "{err}");
    let err = filter
        .update(&mut belief, &still(&[0.0]), &[f64::NAN])
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    let broken = HistogramFilter::new(Broken, grid.clone()).unwrap();
    let err = broken
        .update(&mut belief, &still(&[0.0]), &[0.4])
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    assert_eq!(
        belief, before,
        "a failed update leaves the belief unchanged"
    );
    // A belief from another grid.
    let other = Arc::new(Grid::new(vec![-0.25], vec![0.25], vec![100]).unwrap());
    let mut foreign = HistogramBelief::uniform(other.clone());
    let err = filter
        .update(&mut foreign, &still(&[0.0]), &[0.4])
        .unwrap_err();
    assert!(matches!(err, Error::InvalidArgument { .. }), "{err}");
    // An equal grid behind another Arc is the same grid.
    let mut twin = HistogramBelief::uniform(edge_grid());
    assert!(filter.update(&mut twin, &still(&[0.0]), &[0.4]).is_ok());
    // A grid of the wrong dimension for the model.
    let flat = Arc::new(Grid::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![2, 2]).unwrap());
    assert!(matches!(
        HistogramFilter::new(StepEdge, flat),
        Err(Error::DimensionMismatch { .. })
    ));
}

#[test]
fn particle_filter_reports_bad_input() {
    let filter = ParticleFilter::new(StepEdge, ParticleFilterSettings::default()).unwrap();
    let mut belief = edge_particles(1);
    let before = belief.clone();
    let err = filter.update(&mut belief, &still(&[0.0]), &[]).unwrap_err();
    assert!(
        matches!(&err, Error::DimensionMismatch { what, .. } if what.contains("measurement z")),
        "{err}"
    );
    let broken = ParticleFilter::new(Broken, ParticleFilterSettings::default()).unwrap();
    let err = broken
        .update(&mut belief, &still(&[0.0]), &[0.4])
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    assert_eq!(belief.particles(), before.particles());
    assert_eq!(belief.log_weights(), before.log_weights());
    let mut wrong_dim = ParticleBelief::new(2, vec![0.0; 4], 0).unwrap();
    assert!(matches!(
        filter.update(&mut wrong_dim, &still(&[0.0]), &[0.4]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(filter.expected_observation(&[0.0], &[0.0, 1.0]).is_err());
    assert!((filter.expected_observation(&[0.0], &[0.0]).unwrap()[0] - 0.45).abs() < 1e-12);
}
