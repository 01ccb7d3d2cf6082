//! Unit tests of the histogram belief's queries, against hand-computed values.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;

fn line(p: &[f64]) -> HistogramBelief {
    let grid = Arc::new(Grid::new(vec![0.0], vec![p.len() as f64], vec![p.len()]).unwrap());
    HistogramBelief::from_probabilities(grid, p.to_vec()).unwrap()
}

#[test]
fn constructors_validate_and_normalise() {
    let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![4]).unwrap());
    let b = HistogramBelief::from_probabilities(grid.clone(), vec![1.0, 3.0, 0.0, 4.0]).unwrap();
    for (a, e) in b.probabilities().iter().zip([0.125, 0.375, 0.0, 0.5]) {
        assert!((a - e).abs() < 1e-15);
    }
    assert_eq!(b.log_probabilities()[2], f64::NEG_INFINITY);
    let err =
        HistogramBelief::from_probabilities(grid.clone(), vec![1.0, -1.0, 0.0, 0.0]).unwrap_err();
    assert!(err.to_string().contains("probabilities[1]"), "{err}");
    assert!(HistogramBelief::from_probabilities(grid.clone(), vec![f64::NAN; 4]).is_err());
    assert!(matches!(
        HistogramBelief::from_probabilities(grid.clone(), vec![0.0; 4]),
        Err(Error::DegenerateBelief { .. })
    ));
    assert!(matches!(
        HistogramBelief::from_probabilities(grid.clone(), vec![1.0; 3]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        HistogramBelief::from_log_density(grid.clone(), |_| f64::NAN),
        Err(Error::NonFinite { .. })
    ));
    let u = HistogramBelief::uniform(grid);
    assert!(u.probabilities().iter().all(|p| (p - 0.25).abs() < 1e-15));
    assert!((u.mean()[0] - 0.5).abs() < 1e-15);
}

#[test]
fn kl_divergence_against_hand_values() {
    let p = line(&[0.25, 0.75]);
    let q = line(&[0.5, 0.5]);
    assert_eq!(p.kl_divergence(&p).unwrap(), 0.0);
    let expect = 0.25 * (0.25f64 / 0.5).ln() + 0.75 * (0.75f64 / 0.5).ln();
    assert!((p.kl_divergence(&q).unwrap() - expect).abs() < 1e-15);
    assert!(q.kl_divergence(&p).unwrap() > 0.0);
    // A cell with no mass in q costs p·(ln p − KL_LOG_FLOOR).
    let one = line(&[1.0, 0.0]);
    let expect = 0.5 * (0.5f64).ln() + 0.5 * (0.5f64.ln() - KL_LOG_FLOOR);
    assert!((q.kl_divergence(&one).unwrap() - expect).abs() < 1e-12);
    assert!(one.kl_divergence(&q).unwrap() - 2f64.ln() < 1e-15);
    let other = line(&[0.2, 0.3, 0.5]);
    assert!(matches!(
        p.kl_divergence(&other),
        Err(Error::InvalidArgument { .. })
    ));
}

#[test]
fn hypothesis_ratio_against_hand_values() {
    let b = line(&[0.1, 0.2, 0.4, 0.3]); // cell centres 0.5, 1.5, 2.5, 3.5
    assert!((b.hypothesis_ratio(&[2.5]).unwrap() - 0.4 / 0.3).abs() < 1e-12);
    assert!((b.hypothesis_ratio(&[2.1]).unwrap() - 0.4 / 0.3).abs() < 1e-12); // same cell
    assert!((b.hypothesis_ratio(&[1.5]).unwrap() - 0.2 / 0.4).abs() < 1e-12);
    assert_eq!(b.hypothesis_ratio(&[4.5]).unwrap(), 0.0);
    assert!(matches!(
        b.hypothesis_ratio(&[1.0, 1.0]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert_eq!(
        line(&[0.0, 1.0, 0.0]).hypothesis_ratio(&[1.5]).unwrap(),
        f64::INFINITY
    );
    assert_eq!(
        line(&[0.0, 1.0, 0.0]).hypothesis_ratio(&[0.5]).unwrap(),
        0.0
    );
}

#[test]
fn ball_probability_and_moments_against_hand_values() {
    let grid = Arc::new(Grid::new(vec![0.0, 0.0], vec![4.0, 4.0], vec![4, 4]).unwrap());
    let p: Vec<f64> = (1..=16).map(|k| k as f64).collect();
    let b = HistogramBelief::from_probabilities(grid, p).unwrap();
    // Radius 0.8 around (1, 1) holds the centres (0.5|1.5, 0.5|1.5): cells 0, 1, 4, 5.
    let expect = (1.0 + 2.0 + 5.0 + 6.0) / 136.0;
    assert!((b.ball_probability(&[1.0, 1.0], 0.8).unwrap() - expect).abs() < 1e-15);
    assert!((b.ball_probability(&[1.0, 1.0], 0.7).unwrap() - 0.0).abs() < 1e-15);
    assert!(
        (b.mass_where(&mut |x| x[0] > 3.0) - (13.0 + 14.0 + 15.0 + 16.0) / 136.0).abs() < 1e-15
    );
    // Marginal over rows (dim 0): row r holds 4r+1..4r+4.
    let m0 = b.marginal(0).unwrap();
    for (r, m) in m0.iter().enumerate() {
        assert!((m - (16.0 * r as f64 + 10.0) / 136.0).abs() < 1e-15);
    }
    assert!(b.marginal(2).is_err());
    assert_eq!(b.map_index(), 15);
    assert_eq!(b.mode().as_slice(), &[3.5, 3.5]);
    assert!((b.probability_at(&[0.2, 1.9]) - 2.0 / 136.0).abs() < 1e-15);
}

#[test]
fn samples_respect_the_threshold_and_the_distinctness_rule() {
    let b = line(&[0.9, 0.05, 0.04, 0.01]);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    // ε = 0.05: threshold 0.045 admits cells 0 and 1 only.
    for _ in 0..200 {
        let s = b.sample(3, 0.05, &mut rng).unwrap();
        assert!(s.iter().all(|x| x[0] == 0.5 || x[0] == 1.5));
        assert!(
            s.iter().any(|x| x[0] == 1.5),
            "a draw distinct from the mode"
        );
    }
    // A single sample is never the mode while another cell is eligible.
    assert_eq!(b.sample(1, 0.05, &mut rng).unwrap()[0][0], 1.5);
    // ε = 0.5: only the mode is eligible.
    assert!(
        b.sample(5, 0.5, &mut rng)
            .unwrap()
            .iter()
            .all(|x| x[0] == 0.5)
    );
    // Draws follow p among eligible cells: cell 1 ≈ 0.05/0.95 of draws.
    let draws = b.sample(20_000, 0.05, &mut rng).unwrap();
    let share = draws.iter().filter(|x| x[0] == 1.5).count() as f64 / 20_000.0;
    assert!((share - 0.05 / 0.95).abs() < 0.01, "{share}"); // 6 binomial s.e.
    assert!(matches!(
        b.sample(0, 0.5, &mut rng),
        Err(Error::InvalidArgument { .. })
    ));
    assert!(matches!(
        b.sample(1, 0.0, &mut rng),
        Err(Error::InvalidArgument { .. })
    ));
    assert!(matches!(
        b.sample(1, 1.01, &mut rng),
        Err(Error::InvalidArgument { .. })
    ));
}

#[test]
fn marginals_against_hand_values_and_each_marginal() {
    // 2 × 3 cells with p ∝ 1..6 in flat (row-major) order.
    let grid = Arc::new(Grid::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![2, 3]).unwrap());
    let log_p: Vec<f64> = (1..=6).map(|k| (k as f64).ln()).collect();
    let belief = HistogramBelief::from_log_probabilities(grid, log_p).unwrap();
    let all = belief.marginals();
    let near = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15);
    assert!(near(&all[0], &[6.0 / 21.0, 15.0 / 21.0]), "{:?}", all[0]);
    assert!(
        near(&all[1], &[5.0 / 21.0, 7.0 / 21.0, 9.0 / 21.0]),
        "{:?}",
        all[1]
    );
    for (d, m) in all.iter().enumerate() {
        assert_eq!(m, &belief.marginal(d).unwrap());
    }
}

#[test]
fn edge_mass_is_the_boundary_cells_probability() {
    // 1-D: the first and last of five bins.
    let b = line(&[0.1, 0.2, 0.3, 0.15, 0.25]);
    assert!((b.edge_mass() - 0.35).abs() < 1e-15);
    // 2-D, 4 × 3 uniform: all but the 2 × 1 interior cells (12 − 2 = 10).
    let grid = Arc::new(Grid::new(vec![0.0, 0.0], vec![4.0, 3.0], vec![4, 3]).unwrap());
    let uniform = HistogramBelief::uniform(grid.clone());
    assert!((uniform.edge_mass() - 10.0 / 12.0).abs() < 1e-15);
    // All mass on an interior cell (row 1, column 1 and row 2, column 1).
    let mut p = vec![0.0; 12];
    p[3 + 1] = 0.5;
    p[2 * 3 + 1] = 0.5;
    let inside = HistogramBelief::from_probabilities(grid, p).unwrap();
    assert_eq!(inside.edge_mass(), 0.0);
}
