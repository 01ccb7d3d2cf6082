//! The step-edge domain: the histogram against brute-force Bayes, the
//! particle filter against the same posterior.

use super::*;

#[test]
fn histogram_matches_brute_force_bayes_on_the_step_edge() {
    let grid = edge_grid();
    let filter = HistogramFilter::new(StepEdge, grid.clone()).unwrap();
    let mut belief = HistogramBelief::from_log_density(grid, |x| edge_log_prior(x[0])).unwrap();
    let observations = edge_observations();
    run_edge(&filter, &mut belief, &observations);

    assert_brute_force_posterior(&belief, &observations);
    // The posterior found the edge.
    assert!(
        (belief.mode()[0] - TRUE_EDGE).abs() < 0.005,
        "mode {}",
        belief.mode()[0]
    );
}

#[test]
fn particle_filter_approximates_the_step_edge_posterior() {
    const N: usize = 4000;
    let observations = edge_observations();
    // Continuous truth on a fine grid (25 µm spacing; the posterior spans millimetres).
    let fine: Vec<f64> = (0..=20_000)
        .map(|i| -0.25 + 0.5 * i as f64 / 20_000.0)
        .collect();
    let truth = brute_force_posterior(&fine, &observations);
    let (true_mean, true_std) = moments(&fine, &truth);
    let true_mass: f64 = fine
        .iter()
        .zip(&truth)
        .filter(|(e, _)| (*e - TRUE_EDGE).abs() <= 0.002)
        .map(|(_, p)| p)
        .sum();

    // Importance-sampling effective size of the prior → posterior weights,
    // N / ∫ post² / prior (evaluated on the fine grid, spacing de).
    let de = 0.5 / 20_000.0;
    let chi: f64 = fine
        .iter()
        .zip(&truth)
        .map(|(e, p)| (p / de).powi(2) / edge_log_prior(*e).exp() * de)
        .sum();
    let ess = N as f64 / chi;

    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let prior: Vec<f64> = (0..N)
        .map(|i| {
            let z: f64 = StandardNormal.sample(&mut rng);
            if i % 2 == 0 {
                -0.1 + 0.03 * z
            } else {
                0.1 + 0.03 * z
            }
        })
        .collect();
    let mut belief = ParticleBelief::new(1, prior, 5).unwrap();
    let filter = ParticleFilter::new(StepEdge, ParticleFilterSettings::default()).unwrap();
    run_edge(&filter, &mut belief, &observations);

    let mean = belief.mean()[0];
    let std = belief.covariance()[(0, 0)].sqrt();
    let mass = belief.ball_probability(&[TRUE_EDGE], 0.002).unwrap();
    eprintln!(
        "truth: mean {true_mean:.6} std {true_std:.6} mass {true_mass:.4}; ESS {ess:.1}\n\
         pf:    mean {mean:.6} std {std:.6} mass {mass:.4}; final ESS {:.1}",
        belief.effective_sample_size()
    );
    // Monte Carlo standard errors with the importance-sampling ESS:
    // se(mean) = σ/√ESS, se(std) ≈ σ/√(2 ESS); allow 4 of them.
    assert!(
        (mean - true_mean).abs() < 4.0 * true_std / ess.sqrt(),
        "mean"
    );
    assert!(
        (std - true_std).abs() < 4.0 * true_std / (2.0 * ess).sqrt(),
        "std"
    );
    // Binomial standard error of a mass, √(m(1−m)/ESS), and 4 of them.
    let se_mass = (true_mass * (1.0 - true_mass) / ess).sqrt().max(1.0 / ess);
    assert!((mass - true_mass).abs() < 4.0 * se_mass, "mass within 2 mm");
    assert!(
        (belief.mode()[0] - true_mean).abs() < 3.0 * true_std,
        "mode"
    );
}
