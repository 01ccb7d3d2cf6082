//! A 4-D 20 000-cell grid against a closed-form Gaussian posterior.

use super::*;

/// `z = x + N(0, diag(s²))` in four dimensions (no known part).
struct Gauss4 {
    std: [f64; 4],
}

impl TrackingModel for Gauss4 {
    fn layout(&self) -> StateLayout {
        StateLayout::new(0, 4)
    }
    fn expected_observation(&self, _: &[f64], x: &[f64]) -> slag_core::Result<DVector<f64>> {
        Ok(DVector::from_column_slice(x))
    }
    fn log_likelihood(&self, _: &[f64], x: &[f64], z: &[f64]) -> slag_core::Result<f64> {
        Ok(-0.5
            * (0..4)
                .map(|j| ((z[j] - x[j]) / self.std[j]).powi(2))
                .sum::<f64>())
    }
}

#[test]
fn four_dimensional_posterior_matches_the_closed_form() {
    let grid = Arc::new(
        Grid::new(
            vec![-1.0, 0.0, -0.5, 2.0],
            vec![1.0, 1.0, 0.5, 3.0],
            vec![20, 10, 10, 10],
        )
        .unwrap(),
    );
    assert_eq!(grid.cell_count(), 20_000);
    let model = Gauss4 {
        std: [0.3, 0.2, 0.25, 0.15],
    };
    let filter = HistogramFilter::new(model, grid.clone()).unwrap();
    let mut belief = HistogramBelief::uniform(grid.clone());
    let z1 = [0.12, 0.43, -0.1, 2.61];
    let z2 = [0.2, 0.38, 0.02, 2.55];
    for z in [z1, z2] {
        filter.correct(&mut belief, &[], &z).unwrap();
    }
    // Two measurements under a uniform prior: per dimension, a Gaussian at
    // the average measurement with variance s²/2, restricted to the bins.
    let std = [0.3, 0.2, 0.25, 0.15];
    let mut mode = Vec::new();
    for j in 0..4 {
        let centre = (z1[j] + z2[j]) / 2.0;
        let s2 = std[j] * std[j] / 2.0;
        let centres = grid.axis_centres(j).unwrap();
        let w: Vec<f64> = centres
            .iter()
            .map(|c| (-0.5 * (c - centre).powi(2) / s2).exp())
            .collect();
        let total: f64 = w.iter().sum();
        let marginal = belief.marginal(j).unwrap();
        for (a, b) in marginal.iter().zip(&w) {
            assert!((a - b / total).abs() < 1e-12, "dim {j}");
        }
        let nearest = centres
            .iter()
            .cloned()
            .min_by(|a, b| (a - centre).abs().total_cmp(&(b - centre).abs()))
            .unwrap();
        mode.push(nearest);
    }
    assert!((belief.mode() - DVector::from_vec(mode)).amax() < 1e-12);
}
