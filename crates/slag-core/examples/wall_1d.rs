//! slag-core on a problem of your own, start to finish: a 1-D robot that
//! must stop 10 cm short of a wall it can only range, and does not know
//! where the wall is.
//!
//! State `x = (q, w)`: `q` the robot's position (known, first), `w` the
//! wall's (uncertain, static). Action: `q' = q + u`, `|u| ≤ 0.1` m.
//! Observation: `z = w − q + v`, `v ~ N(0, 0.02²)`. Goal: `q = w − 0.1`
//! (residual `q − w + 0.1`). The belief is a histogram over `w`, filtered
//! with [`GaussianTracking`] (the likelihood and motion built from the
//! models above); [`Controller::run`] plans, executes, filters and
//! re-plans until the belief is sure the goal is reached.
//!
//! ```sh
//! cargo run --release -p slag-core --example wall_1d
//! ```
//!
//! `cargo test -p slag-core --example wall_1d` runs its test: the robot
//! ends within the goal radius of the true stopping point.

use std::sync::Arc;

// Only slag-core is needed: the prelude brings the traits, beliefs,
// controller and nalgebra's types (and `nalgebra` itself, for `dvector!`),
// and the crate re-exports the random-number crates its API uses.
use slag_core::planner::{Plan, UpdateEvent};
use slag_core::prelude::*;
use slag_core::rand::SeedableRng;
use slag_core::rand_chacha::ChaCha8Rng;
use slag_core::rand_distr::{Distribution, Normal};

/// The range sensor's noise (m).
const NOISE: f64 = 0.02;
/// How far short of the wall the robot must stop (m).
const STANDOFF: f64 = 0.1;
/// The largest move per step (m).
const MAX_STEP: f64 = 0.1;

/// The robot's models of the problem (all three traits on one type).
#[derive(Clone, Copy, Debug)]
struct Wall1D;

impl Dynamics for Wall1D {
    fn layout(&self) -> StateLayout {
        // One known component (q), then one uncertain (w).
        StateLayout::new(1, 1)
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
        Ok(dvector![x[0] + u[0], x[1]])
    }
    fn action_bounds(&self) -> ActionBounds {
        ActionBounds::symmetric(1, MAX_STEP)
    }
    // The Jacobians default to finite differences; override `jacobians`
    // when an analytic form is cheap.
}

impl Observation for Wall1D {
    fn observation_dim(&self) -> usize {
        1
    }
    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        Ok(dvector![x[1] - x[0]])
    }
    fn noise_covariance(&self) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, NOISE * NOISE)
    }
}

impl Goal for Wall1D {
    fn dim(&self) -> usize {
        1
    }
    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        Ok(dvector![x[0] - (x[1] - STANDOFF)])
    }
}

/// The robot itself (here simulated): the true wall and a noisy range.
struct Robot {
    q: f64,
    wall: f64,
    noise: Normal<f64>,
    rng: ChaCha8Rng,
}

impl World for Robot {
    fn known_state(&self) -> DVector<f64> {
        dvector![self.q]
    }
    fn execute(&mut self, u: &DVector<f64>) -> Result<Vec<Measurement>> {
        self.q += u[0].clamp(-MAX_STEP, MAX_STEP);
        let z = self.wall - self.q + self.noise.sample(&mut self.rng);
        Ok(vec![Measurement {
            known: dvector![self.q],
            z: dvector![z],
        }])
    }
}

/// Prints each plan and filter update (an [`Observer`] may also stop the
/// run, see `Observer::stop_requested`).
struct Print;

impl Observer<HistogramBelief> for Print {
    fn on_plan(&mut self, index: usize, plan: &Plan<HistogramBelief>) {
        println!(
            "plan {index}: hypothesis w = {:.3} m, {} actions, J = {:.3}",
            plan.hypothesis[0],
            plan.actions().len(),
            plan.cost()
        );
    }
    fn on_update(&mut self, e: &UpdateEvent<'_, HistogramBelief>) {
        println!(
            "  update {:2}: u = {:+.3}, q = {:.3}, z = {:.3}, belief's mode w = {:.3}, Θ = {:.2}",
            e.update,
            e.action[0],
            e.measurement.known[0],
            e.measurement.z[0],
            e.belief.mode()[0],
            e.goal_probability
        );
    }
}

/// Runs the controller from a uniform belief over `w ∈ [0.5, 1.5]` m
/// against a wall at `wall`; returns the summary and the robot's final
/// position.
fn run(
    wall: f64,
    seed: u64,
    observer: &mut dyn Observer<HistogramBelief>,
) -> Result<(RunSummary<HistogramBelief>, f64)> {
    let grid = Arc::new(Grid::new(vec![0.5], vec![1.5], vec![200])?);
    // The wall never moves: no process update to run.
    let tracking = GaussianTracking::new(Wall1D, Wall1D, UncertainMotion::Static)?;
    let filter = HistogramFilter::new(tracking, grid.clone())?;
    let mut settings = ControllerSettings {
        // `r` of the goal test `Θ(b, r) ≥ ω`, in the goal residual's units.
        goal_radius: 0.02,
        ..ControllerSettings::default()
    };
    // The cost's region scale `S` defaults to the paper's identity, far too
    // wide for a state in metres: the information term would be flat. The
    // belief's resolution, per state component (0 for the known one):
    settings.planner.region_scale = Some(vec![0.0, grid.widths()[0]]);
    let controller = Controller::new(&Wall1D, &Wall1D, &Wall1D, &filter, settings)?;
    let mut robot = Robot {
        q: 0.0,
        wall,
        noise: Normal::new(0.0, NOISE)
            .map_err(|e| slag_core::Error::invalid("noise", e.to_string()))?,
        rng: ChaCha8Rng::seed_from_u64(seed),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let summary = controller.run(
        HistogramBelief::uniform(grid),
        &mut robot,
        observer,
        &mut rng,
    )?;
    Ok((summary, robot.q))
}

fn main() -> Result<()> {
    let wall = 1.03;
    let (summary, q) = run(wall, 1, &mut Print)?;
    println!(
        "{} after {} filter updates and {} plans (Θ = {:.2}): the robot at {:.3} m, to stop at {:.3} m",
        summary.termination,
        summary.updates,
        summary.plans,
        summary.goal_probability,
        q,
        wall - STANDOFF
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use slag_core::planner::{NoObserver, Termination};

    /// The robot, not told where the wall is, stops within the goal
    /// radius (plus the sensor's noise) of where it should, on walls
    /// across the prior.
    #[test]
    fn the_robot_stops_short_of_the_wall() -> Result<()> {
        for (seed, wall) in [(1, 1.03), (2, 0.71), (3, 1.38)] {
            let (summary, q) = run(wall, seed, &mut NoObserver)?;
            assert_eq!(summary.termination, Termination::GoalReached, "wall {wall}");
            let off = (q - (wall - STANDOFF)).abs();
            assert!(off < 0.02 + 2.0 * NOISE, "wall {wall}: {off} m off");
        }
        Ok(())
    }
}
