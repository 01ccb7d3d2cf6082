//! Particle-filter specifics: determinism, a moving world, settings.

use super::*;

#[test]
fn particle_filter_is_deterministic_given_the_seed() {
    let filter = ParticleFilter::new(StepEdge, ParticleFilterSettings::default()).unwrap();
    let observations = edge_observations();
    let (mut a, mut b) = (edge_particles(3), edge_particles(3));
    run_edge(&filter, &mut a, &observations[..15]);
    let mut fork = a.clone();
    run_edge(&filter, &mut a, &observations[15..]);
    run_edge(&filter, &mut fork, &observations[15..]);
    run_edge(&filter, &mut b, &observations);
    assert_eq!(
        a.particles(),
        fork.particles(),
        "a clone reproduces the future"
    );
    assert_eq!(a.log_weights(), fork.log_weights());
    assert_eq!(a.particles(), b.particles(), "same seed, same beliefs");
    let mut c = edge_particles(3);
    c.reseed(4);
    run_edge(&filter, &mut c, &observations);
    assert_ne!(a.particles(), c.particles(), "another seed, another belief");
}

#[test]
fn particle_filter_follows_a_moving_world() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let x: Vec<f64> = (0..20_000)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let model = Shift {
        dim: 2,
        noise: Some(vec![0.5, 0.0]),
    };
    let filter = ParticleFilter::new(model, ParticleFilterSettings::default()).unwrap();
    let mut belief = ParticleBelief::new(2, x, 1).unwrap();
    let (mean0, cov0) = (belief.mean(), belief.covariance());
    assert!(
        filter
            .predict(&mut belief, &moved_by(&[0.3, -1.0]))
            .unwrap()
    );
    let (mean, cov) = (belief.mean(), belief.covariance());
    // Exact shift of every particle; noise N(0, 0.5²) on x only. With 10 000
    // particles per dimension the sample-mean s.e. is ~0.011 and the
    // sample-variance s.e. ~0.018: allow 5 of them.
    assert!((mean[1] - mean0[1] + 1.0).abs() < 1e-12);
    assert!((mean[0] - mean0[0] - 0.3).abs() < 0.06);
    assert!((cov[(1, 1)] - cov0[(1, 1)]).abs() < 1e-12);
    assert!((cov[(0, 0)] - cov0[(0, 0)] - 0.25).abs() < 0.09);
}

#[test]
fn particle_filter_settings_validate_and_deserialise() {
    let s = ParticleFilterSettings::default();
    assert_eq!((s.resample_threshold, s.roughening), (0.5, 0.2));
    assert!(s.validate().is_ok());
    let bad = ParticleFilterSettings {
        resample_threshold: 1.5,
        ..s.clone()
    };
    let err = ParticleFilter::new(StepEdge, bad).unwrap_err();
    assert!(err.to_string().contains("resample_threshold"), "{err}");
    let bad = ParticleFilterSettings {
        roughening: f64::NAN,
        ..s
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("roughening")
    );
    let partial: ParticleFilterSettings = serde_json::from_str(r#"{"roughening": 0.1}"#).unwrap();
    assert_eq!((partial.resample_threshold, partial.roughening), (0.5, 0.1));
}
