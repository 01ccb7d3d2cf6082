//! Solving one direct transcription and checking what came back.

use std::ops::ControlFlow;

use nalgebra::DVector;

use crate::error::Result;
use crate::model::{ActionBounds, Dynamics, Goal, Observation};
use crate::nlp::{IterationStats, Sqp, SqpSettings, SqpSolution, SqpStatus};
use crate::planner::cost::{ObservationDistance, PlanEvaluation, evaluate_plan_with};
use crate::planner::dirtran::{DirectTranscription, WeightForm};
use crate::planner::shooting::ShootingTranscription;

/// How Problem 1 is transcribed into a nonlinear program.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Transcription {
    /// States and weights condensed out: the actions are the only variables
    /// ([`ShootingTranscription`]); the SQP uses a dense quasi-Newton model.
    #[default]
    Shooting,
    /// The full direct transcription with states and weights as variables
    /// ([`DirectTranscription`]): sparse, block-banded, and a QP model
    /// without constraint curvature.
    Direct,
}

/// One solved direct transcription: the actions, their exact rollout, and
/// the solver's report.
#[derive(Clone, Debug)]
pub struct DirTranSolution {
    /// Whether the goal constraint was imposed.
    pub goal_directed: bool,
    /// The actions `u_0 .. u_{T−2}`, clipped into the action bounds (the QP
    /// solver meets bounds only to its tolerance).
    pub actions: Vec<DVector<f64>>,
    /// The actions rolled out through the dynamics from every sample: the
    /// plan as it would really unfold under the planning models.
    pub evaluation: PlanEvaluation,
    /// Largest difference between the transcription's states and weights
    /// and the rollout's (log-weights compared where both are above
    /// `e^{−30}`): how well the solver met the dynamics and weight
    /// constraints.
    pub transcription_error: f64,
    /// `‖g(x¹_T)‖∞` of the rollout, when goal-directed (else 0).
    pub goal_error: f64,
    /// The SQP solver's report.
    pub sqp: SqpSolution,
}

impl DirTranSolution {
    /// Whether the SQP converged.
    pub fn converged(&self) -> bool {
        self.sqp.status == SqpStatus::Converged
    }
}

/// The inputs of one direct-transcription solve.
pub struct DirTranRequest<'a, D: ?Sized, O: ?Sized, G: ?Sized> {
    /// Planning dynamics.
    pub dynamics: &'a D,
    /// Planning observation.
    pub observation: &'a O,
    /// The goal constraint, or `None` for an information-gathering plan.
    pub goal: Option<&'a G>,
    /// Whole-state samples, `[0]` the hypothesis.
    pub samples: &'a [DVector<f64>],
    /// Horizon `T` in knots.
    pub horizon: usize,
    /// Action-cost weight `α`.
    pub action_cost: f64,
    /// How the problem is transcribed.
    pub transcription: Transcription,
    /// Weight transcription (direct transcription only).
    pub weight_form: WeightForm,
    /// SQP settings.
    pub sqp: &'a SqpSettings,
    /// Per-component lengths `S` of the region about each sample in `Γ`
    /// (`None`: the paper's `S = I`); see
    /// [`ObservationDistance::with_region_scale`](crate::planner::cost::ObservationDistance::with_region_scale).
    pub region_scale: Option<&'a [f64]>,
}

/// Solves `DirTran(x¹..x^k, [x_g,] T)` from `initial_actions` (`T − 1` of
/// them; the start is their rollout, so only the goal can be violated
/// there). Errors only for bad input, model failures and QP-solver
/// breakdowns the SQP cannot report as a status; an unconverged solve comes
/// back with its status.
pub fn solve_dirtran<D, O, G>(
    request: &DirTranRequest<'_, D, O, G>,
    initial_actions: &[DVector<f64>],
) -> Result<DirTranSolution>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
    G: Goal + ?Sized,
{
    solve_dirtran_observed(request, initial_actions, &mut |_| ControlFlow::Continue(()))
}

/// [`solve_dirtran`], showing `on_iteration` each SQP iteration (see
/// [`Sqp::solve_observed`]): a `Break` ends the solve with
/// [`SqpStatus::Interrupted`], its actions those of the last accepted
/// point (rolled out and evaluated as any other's).
pub fn solve_dirtran_observed<D, O, G>(
    request: &DirTranRequest<'_, D, O, G>,
    initial_actions: &[DVector<f64>],
    on_iteration: &mut dyn FnMut(&IterationStats) -> ControlFlow<()>,
) -> Result<DirTranSolution>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
    G: Goal + ?Sized,
{
    let bounds: ActionBounds = request.dynamics.action_bounds();
    let (sqp, raw_actions, transcribed) = match request.transcription {
        Transcription::Direct => {
            let problem = DirectTranscription::new(
                request.dynamics,
                request.observation,
                request.goal,
                request.samples.to_vec(),
                request.horizon,
                request.action_cost,
                request.weight_form,
            )?
            .with_region_scale(request.region_scale)?;
            let y0 = problem.initial_point(initial_actions)?;
            let sqp = Sqp::new(request.sqp.clone())?.solve_observed(&problem, &y0, on_iteration)?;
            let actions = problem.actions(&sqp.y);
            let k = request.samples.len();
            let transcribed: Vec<Vec<(DVector<f64>, f64)>> = (0..k)
                .map(|i| {
                    (0..request.horizon)
                        .map(|t| {
                            (
                                problem.state(&sqp.y, i, t),
                                problem.log_weight(&sqp.y, i, t),
                            )
                        })
                        .collect()
                })
                .collect();
            (sqp, actions, Some(transcribed))
        }
        Transcription::Shooting => {
            let problem = ShootingTranscription::new(
                request.dynamics,
                request.observation,
                request.goal,
                request.samples.to_vec(),
                request.horizon,
                request.action_cost,
            )?
            .with_region_scale(request.region_scale)?;
            let y0 = problem.initial_point(initial_actions)?;
            let sqp = Sqp::new(request.sqp.clone())?.solve_observed(&problem, &y0, on_iteration)?;
            let actions = problem.actions(&sqp.y);
            (sqp, actions, None)
        }
    };
    let actions: Vec<DVector<f64>> = raw_actions
        .iter()
        .map(|u| bounds.clip(u))
        .collect::<Result<_>>()?;
    let distance =
        ObservationDistance::new(request.observation)?.with_region_scale(request.region_scale)?;
    let evaluation = evaluate_plan_with(
        request.dynamics,
        request.observation,
        &distance,
        request.samples,
        &actions,
        request.action_cost,
    )?;
    // The shooting transcription meets dynamics and weights by construction.
    let mut transcription_error: f64 = 0.0;
    for (i, traj) in transcribed.iter().flatten().enumerate() {
        for (t, (x, lt)) in traj.iter().enumerate().skip(1) {
            let diff = (x - &evaluation.states[i][t]).amax();
            transcription_error = transcription_error.max(diff);
            let lr = evaluation.log_weights[i][t];
            if lt.max(lr) > -30.0 {
                transcription_error = transcription_error.max((lt.exp() - lr.exp()).abs());
            }
        }
    }
    let goal_error = match request.goal {
        Some(goal) => {
            let end = evaluation.states[0].last().unwrap_or(&request.samples[0]);
            goal.residual(end)?.amax()
        }
        None => 0.0,
    };
    Ok(DirTranSolution {
        goal_directed: request.goal.is_some(),
        actions,
        evaluation,
        transcription_error,
        goal_error,
        sqp,
    })
}
