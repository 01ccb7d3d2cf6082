//! How the controller reaches the world, and how it reports progress.

use nalgebra::DVector;

use crate::error::Result;
use crate::planner::create::Plan;

/// One measurement and the known (robot) state it was taken at.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// The robot's known state when the measurement was taken.
    pub known: DVector<f64>,
    /// The measurement `z`.
    pub z: DVector<f64>,
}

/// The world the controller acts in: the real robot, or a simulation.
///
/// The controller sees only what a robot would: its own known state and
/// measurements. A world may take several measurements while executing one
/// planned action (a planning step spanning several control steps); each
/// gives one filter update.
///
/// # Example
///
/// ```
/// use nalgebra::{DVector, dvector};
/// use slag_core::planner::{Measurement, World};
///
/// /// A sensor sliding over a wall at 0.1 that reads 1 past it, noise free.
/// struct Wall { q: f64 }
/// impl World for Wall {
///     fn known_state(&self) -> DVector<f64> { dvector![self.q] }
///     fn execute(&mut self, u: &DVector<f64>) -> slag_core::Result<Vec<Measurement>> {
///         self.q += u[0];
///         let z = if self.q > 0.1 { 1.0 } else { 0.0 };
///         Ok(vec![Measurement { known: dvector![self.q], z: dvector![z] }])
///     }
/// }
/// let mut w = Wall { q: 0.0 };
/// assert_eq!(w.execute(&dvector![0.2]).unwrap()[0].z[0], 1.0);
/// ```
pub trait World {
    /// The robot's known state now.
    fn known_state(&self) -> DVector<f64>;

    /// Executes action `u` and returns the measurements taken during it (at
    /// least one).
    fn execute(&mut self, u: &DVector<f64>) -> Result<Vec<Measurement>>;
}

/// Why a plan's execution ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanEnd {
    /// Every action of the plan ran.
    Completed,
    /// The belief diverged from the plan's (after its information term
    /// dropped below `1 − ρ`).
    Diverged,
    /// The filter-update limit was reached.
    UpdateLimit,
    /// The observer asked the run to stop ([`Observer::stop_requested`]).
    Stopped,
    /// `Θ ≥ ω` after one of its updates, with
    /// [`GoalTest::EveryUpdate`](crate::planner::GoalTest::EveryUpdate).
    GoalReached,
}

impl PlanEnd {
    /// The name used in serialised results (`completed`, ...), which
    /// [`std::fmt::Display`] also prints.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::Diverged => "diverged",
            Self::UpdateLimit => "update_limit",
            Self::Stopped => "stopped",
            Self::GoalReached => "goal_reached",
        }
    }
}

impl std::fmt::Display for PlanEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One filter update, as reported to an [`Observer`].
#[derive(Debug)]
pub struct UpdateEvent<'a, B> {
    /// Filter updates so far, this one included (1-based).
    pub update: usize,
    /// Index of the plan being executed (0-based).
    pub plan: usize,
    /// Index of the plan's action being executed (0-based).
    pub step: usize,
    /// The action being executed.
    pub action: &'a DVector<f64>,
    /// The measurement just incorporated.
    pub measurement: &'a Measurement,
    /// The belief after the update.
    pub belief: &'a B,
    /// `Θ(b, r, x_g)` after the update.
    pub goal_probability: f64,
}

/// Hooks the controller calls as it runs; every method defaults to doing
/// nothing, so an observer implements only what it needs (a logger, a
/// progress bar, a Python callback).
pub trait Observer<B> {
    /// A plan was made (`index` is 0-based).
    fn on_plan(&mut self, _index: usize, _plan: &Plan<B>) {}

    /// The belief was updated with a measurement.
    fn on_update(&mut self, _event: &UpdateEvent<'_, B>) {}

    /// The execution of plan `index` ended, after `steps` of its actions.
    fn on_plan_end(&mut self, _index: usize, _end: PlanEnd, _steps: usize) {}

    /// Asked after every update (after [`Observer::on_update`]): `true`
    /// ends the run once the action's remaining measurements are filtered
    /// (the world has moved through them), with [`PlanEnd::Stopped`] and
    /// [`Termination::Stopped`](super::Termination::Stopped); the caller
    /// may then change its models and run again from the summary's belief
    /// (e.g. re-localise when the world no longer fits them). Default:
    /// never.
    fn stop_requested(&mut self) -> bool {
        false
    }

    /// Asked while a plan is being made, after each SQP iteration of its
    /// solves: `true` abandons that plan at once and ends the run with
    /// [`Termination::Stopped`](super::Termination::Stopped) (no action of
    /// it executed, no [`Observer::on_plan`] for it); the summary's belief
    /// is the current one. For Ctrl-C and deadlines: planning a large
    /// problem can take minutes, and [`Observer::stop_requested`] is asked
    /// only between updates. Default: never.
    fn interrupt_requested(&mut self) -> bool {
        false
    }
}

/// An observer that does nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl<B> Observer<B> for NoObserver {}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::PlanEnd;
    use crate::planner::Termination;

    /// The printed names are the serialised ones, so that a CSV, a log line
    /// and a JSON result spell a termination the same way.
    #[test]
    fn display_names_are_the_serialised_names() {
        for end in [
            PlanEnd::Completed,
            PlanEnd::Diverged,
            PlanEnd::UpdateLimit,
            PlanEnd::Stopped,
            PlanEnd::GoalReached,
        ] {
            assert_eq!(serde_json::to_string(&end).unwrap(), format!("\"{end}\""));
        }
        for t in [
            Termination::GoalReached,
            Termination::UpdateLimit,
            Termination::PlanLimit,
            Termination::Stopped,
        ] {
            assert_eq!(serde_json::to_string(&t).unwrap(), format!("\"{t}\""));
        }
    }
}
