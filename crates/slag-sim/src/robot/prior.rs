//! The robot's belief before its first scan: uniform over the grid, with
//! `filter.pressed_prior` of it on the pressed pair.
//!
//! Under a prior uniform over the occluder's offsets a scan of one flat
//! face is best explained by an occluder out of view: every occluder
//! configuration the scan does not see stays possible there, while a
//! corner in view needs the occluder flush with the target, one cell of
//! the 1 100 offsets per `s`. The belief over `s` then leaves every corner
//! the scan shows for the few that put the seam out of view, although the
//! scan cannot tell them apart (measured on a static flush scene, and the
//! hard trials that failed by pushing the target: their belief was sure of
//! a corner several cm from the true one before any push). Pressed boxes
//! are a configuration the robot should expect (the hard contingency is
//! made of them), so the prior gives the pressed pose (`dx = dy = dθ = 0`,
//! the occluder's front-right corner on the target's front-left one,
//! aligned) the probability `p`, spread evenly over `s`: the cells holding
//! it get `p / N_s` on top of `(1 − p) / N` each.

use std::sync::Arc;

use slag_core::belief::{Grid, HistogramBelief};

use crate::SimError;
use crate::config::ScenarioConfig;

/// The initial belief of `config` over `grid` (see the module
/// documentation). Errors if the grid does not hold the pressed pose
/// (`dx`, `dy`, `dθ` ranges without 0) while `filter.pressed_prior > 0`.
pub fn initial_belief(
    config: &ScenarioConfig,
    grid: Arc<Grid>,
) -> Result<HistogramBelief, SimError> {
    let p = config.filter.pressed_prior;
    if p == 0.0 {
        return Ok(HistogramBelief::uniform(grid));
    }
    let n = grid.cell_count() as f64;
    let s_centres = grid.axis_centres(0)?;
    let mut probabilities = vec![(1.0 - p) / n; grid.cell_count()];
    for s in &s_centres {
        let cell = grid.index_of(&[*s, 0.0, 0.0, 0.0]).ok_or_else(|| {
            SimError::invalid_config(
                "filter.pressed_prior",
                "needs a grid whose dx, dy and dtheta ranges hold 0 (the pressed pose)",
            )
        })?;
        probabilities[cell] += p / s_centres.len() as f64;
    }
    Ok(HistogramBelief::from_probabilities(grid, probabilities)?)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_pressed_cells_hold_the_prior_share_evenly_over_s() {
        let mut config = ScenarioConfig::default();
        config.filter.pressed_prior = 0.4;
        let grid = Arc::new(config.filter.grid.to_grid().unwrap());
        let belief = initial_belief(&config, grid.clone()).unwrap();
        let n = grid.cell_count() as f64;
        let ns = grid.bins()[0];
        let (mut pressed, mut count) = (0.0, 0);
        for (c, p) in belief.probabilities().iter().enumerate() {
            let centre = grid.centre(c).unwrap();
            let holds = (1..4).all(|d| centre[d].abs() < 0.5 * grid.widths()[d]);
            if holds {
                // Exactly one cell per s bin, each with its share.
                let want = 0.6 / n + 0.4 / ns as f64;
                assert!((p - want).abs() < 1e-12 * want, "{p} vs {want}");
                pressed += p - 0.6 / n;
                count += 1;
            } else {
                assert!((p - 0.6 / n).abs() < 1e-12 * (0.6 / n), "{p}");
            }
        }
        assert_eq!(count, ns);
        assert!((pressed - 0.4).abs() < 1e-12);
        // Zero gives the uniform belief.
        config.filter.pressed_prior = 0.0;
        let uniform = initial_belief(&config, grid.clone()).unwrap();
        assert_eq!(
            uniform.probabilities(),
            HistogramBelief::uniform(grid).probabilities()
        );
    }
}
