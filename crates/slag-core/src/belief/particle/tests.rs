//! Unit tests of the particle belief's queries and the resampling steps.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::filter::{resample_systematic, roughen};
use super::*;

/// 7 copies of −1 and 3 copies of +1: KDE with merged kernels, σ = 2√0.21,
/// n_eff = 10, h = σ (4/30)^{1/5}.
fn two_clusters() -> (ParticleBelief, f64) {
    let mut x = vec![-1.0; 7];
    x.extend([1.0; 3]);
    let b = ParticleBelief::new(1, x, 0).unwrap();
    let h = 2.0 * 0.21f64.sqrt() * (4.0f64 / 30.0).powf(0.2);
    (b, h)
}

#[test]
fn constructors_validate() {
    assert!(matches!(
        ParticleBelief::new(0, vec![1.0], 0),
        Err(Error::InvalidArgument { .. })
    ));
    assert!(matches!(
        ParticleBelief::new(2, vec![1.0; 3], 0),
        Err(Error::InvalidArgument { .. })
    ));
    assert!(matches!(
        ParticleBelief::new(1, vec![], 0),
        Err(Error::InvalidArgument { .. })
    ));
    assert!(matches!(
        ParticleBelief::new(1, vec![f64::NAN], 0),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        ParticleBelief::with_log_weights(1, vec![0.0, 1.0], vec![0.0], 0),
        Err(Error::DimensionMismatch { .. })
    ));
    let b = ParticleBelief::with_log_weights(2, vec![0.0, 0.0, 1.0, 2.0], vec![0.0, 3f64.ln()], 0)
        .unwrap();
    assert!((b.weights()[1] - 0.75).abs() < 1e-15);
    assert!((b.mean()[1] - 1.5).abs() < 1e-15);
    assert!((b.covariance()[(0, 1)] - 0.25 * 0.75 * 2.0).abs() < 1e-15);
    assert!((b.effective_sample_size() - 1.0 / (0.0625 + 0.5625)).abs() < 1e-12);
    assert_eq!(b.particle(1), Some(&[1.0, 2.0][..]));
    assert_eq!(b.particle(2), None);
    assert_eq!((b.len(), b.is_empty()), (2, false));
}

#[test]
fn mode_ratio_and_density_against_hand_values() {
    let (b, h) = two_clusters();
    assert!((b.bandwidth()[0] - h).abs() < 1e-14);
    assert_eq!(b.mode()[0], -1.0);
    let e = (-2.0 / (h * h)).exp(); // kernel at distance 2, relative to its peak
    let peak = 1.0 / (h * (2.0 * std::f64::consts::PI).sqrt());
    assert!((b.log_density(&[-1.0]) - ((0.7 + 0.3 * e) * peak).ln()).abs() < 1e-12);
    let ratio = (0.7 + 0.3 * e) / (0.3 + 0.7 * e);
    assert!((b.hypothesis_ratio(&[-1.0]).unwrap() - ratio).abs() < 1e-12);
    assert!((b.hypothesis_ratio(&[1.0]).unwrap() - 1.0 / ratio).abs() < 1e-12);
    assert!(matches!(
        b.hypothesis_ratio(&[1.0, 0.0]),
        Err(Error::DimensionMismatch { .. })
    ));
    let single = ParticleBelief::new(1, vec![0.3; 4], 0).unwrap();
    assert_eq!(single.hypothesis_ratio(&[0.3]).unwrap(), f64::INFINITY);
    assert!((b.ball_probability(&[0.9], 0.2).unwrap() - 0.3).abs() < 1e-15);
    assert!((b.mass_where(&mut |x| x[0] < 0.0) - 0.7).abs() < 1e-15);
}

#[test]
fn samples_respect_the_threshold_and_the_distinctness_rule() {
    let (b, h) = two_clusters();
    let e = (-2.0 / (h * h)).exp();
    let relative = (0.3 + 0.7 * e) / (0.7 + 0.3 * e); // density at +1 over the mode's
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    // Above the +1 cluster's relative density: only the mode is eligible.
    let s = b.sample(6, (relative + 1.0) / 2.0, &mut rng).unwrap();
    assert!(s.iter().all(|x| x[0] == -1.0));
    // Below it: both, and never all at the mode.
    for _ in 0..100 {
        let s = b.sample(2, relative / 2.0, &mut rng).unwrap();
        assert!(s.iter().any(|x| x[0] == 1.0));
    }
    assert!(b.sample(0, 0.5, &mut rng).is_err());
    assert!(b.sample(1, -0.5, &mut rng).is_err());
}

#[test]
fn kl_is_zero_for_itself_and_positive_otherwise() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let draw = |rng: &mut ChaCha8Rng, shift: f64| -> Vec<f64> {
        (0..400)
            .map(|_| {
                shift + rand_distr::Distribution::<f64>::sample(&rand_distr::StandardNormal, rng)
            })
            .collect()
    };
    let p = ParticleBelief::new(1, draw(&mut rng, 0.0), 0).unwrap();
    let q = ParticleBelief::new(1, draw(&mut rng, 1.0), 0).unwrap();
    assert_eq!(p.kl_divergence(&p).unwrap(), 0.0);
    // KL[N(0,1) ‖ N(1,1)] = 0.5; the KDE estimate is close to it.
    let kl = p.kl_divergence(&q).unwrap();
    assert!(kl > 0.3 && kl < 0.7, "{kl}");
    let other_dim = ParticleBelief::new(2, vec![0.0; 4], 0).unwrap();
    assert!(matches!(
        p.kl_divergence(&other_dim),
        Err(Error::DimensionMismatch { .. })
    ));
}

#[test]
fn systematic_resampling_keeps_exact_proportions() {
    let w = [0.5f64, 0.25, 0.0, 0.25];
    let lw: Vec<f64> = w.iter().map(|v| v.ln()).collect();
    let mut b = ParticleBelief::with_log_weights(1, vec![0.0, 1.0, 2.0, 3.0], lw, 11).unwrap();
    resample_systematic(&mut b);
    assert_eq!(b.particles(), &[0.0, 0.0, 1.0, 3.0]);
    assert!(b.weights().iter().all(|w| (w - 0.25).abs() < 1e-15));
    // Roughening: K = 0 leaves copies, K > 0 separates them by ~K·range/N.
    let mut c = b.clone();
    roughen(&mut c, 0.0);
    assert_eq!(c.particles(), b.particles());
    roughen(&mut b, 0.2);
    let p = b.particles();
    assert!(p[0] != p[1] && (p[0] - p[1]).abs() < 10.0 * 0.2 * 3.0 / 4.0);
}
