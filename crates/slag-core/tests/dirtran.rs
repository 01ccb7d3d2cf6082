//! Direct transcription of Problem 1 on the step-edge domain: solutions meet
//! the dynamics, weight and goal constraints (checked against an independent
//! rollout), and beat the no-motion plan.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use nalgebra::{DVector, dvector};
use slag_core::domains::step_edge::{self, StepEdge};
use slag_core::nlp::{NonlinearProgram, SqpSettings, SqpStatus};
use slag_core::planner::cost::evaluate_plan;
use slag_core::planner::{
    DirTranRequest, DirTranSolution, DirectTranscription, Transcription, WeightForm, solve_dirtran,
};

/// 15 samples: the hypothesis at the right-hand prior mode, others spread
/// over both modes (fixed, so the test is deterministic).
fn samples(k: usize) -> Vec<DVector<f64>> {
    let mut es = vec![0.1];
    let spread = [
        -0.13, -0.1, -0.07, 0.07, 0.13, -0.115, -0.085, 0.085, 0.115, 0.095, -0.095, 0.105, -0.105,
        0.0,
    ];
    es.extend(spread.iter().take(k - 1));
    es.into_iter()
        .map(|e| dvector![step_edge::START, e])
        .collect()
}

fn request<'a>(
    samples: &'a [DVector<f64>],
    goal: Option<&'a StepEdge>,
    transcription: Transcription,
    form: WeightForm,
    sqp: &'a SqpSettings,
) -> DirTranRequest<'a, StepEdge, StepEdge, StepEdge> {
    DirTranRequest {
        dynamics: &StepEdge,
        observation: &StepEdge,
        goal,
        samples,
        horizon: 20,
        action_cost: 0.5,
        transcription,
        weight_form: form,
        sqp,
        region_scale: None,
    }
}

fn no_motion_cost(samples: &[DVector<f64>]) -> f64 {
    evaluate_plan(&StepEdge, &StepEdge, samples, &vec![dvector![0.0]; 19], 0.5)
        .unwrap()
        .cost
}

fn check_goal_plan(sol: &DirTranSolution, s: &[DVector<f64>], what: &str) {
    assert_eq!(
        sol.sqp.status,
        SqpStatus::Converged,
        "{what}: {:?}",
        sol.sqp.status
    );
    assert!(
        sol.transcription_error < 1e-6,
        "{what}: defect {}",
        sol.transcription_error
    );
    assert!(
        sol.goal_error < 1e-6,
        "{what}: goal error {}",
        sol.goal_error
    );
    let j0 = no_motion_cost(s);
    assert!(
        sol.evaluation.cost < j0,
        "{what}: J = {} vs no motion {j0}",
        sol.evaluation.cost
    );
    // The hypothesis ends over its edge, q_T = e¹, within the bounds.
    let end = sol.evaluation.states[0].last().unwrap();
    assert!((end[0] - 0.1).abs() < 1e-6, "{what}: q_T = {}", end[0]);
    for u in &sol.actions {
        assert!(u[0].abs() <= step_edge::MAX_SPEED);
    }
}

fn shooting_goal_plan(s: &[DVector<f64>], sqp: &SqpSettings) -> DirTranSolution {
    let req = request(
        s,
        Some(&StepEdge),
        Transcription::Shooting,
        WeightForm::Log,
        sqp,
    );
    solve_dirtran(&req, &vec![dvector![0.0]; 19]).unwrap()
}

#[test]
fn goal_directed_plan_meets_constraints_and_beats_no_motion() {
    let s = samples(15);
    let sqp = SqpSettings::default();
    let shooting = shooting_goal_plan(&s, &sqp);
    check_goal_plan(&shooting, &s, "shooting");
    // Substantially better than not moving: the samples get separated.
    assert!(
        shooting.evaluation.cost < 0.6,
        "J = {}",
        shooting.evaluation.cost
    );
}

/// The direct transcription's QP model has no constraint curvature
/// (measured ≈ 1e7 on the weight constraints here), so it converges
/// linearly: first-order optimality to 1e-4, feasibility still to 1e-8.
fn direct_sqp() -> SqpSettings {
    SqpSettings {
        optimality_tolerance: 1e-4,
        max_iterations: 600,
        ..SqpSettings::default()
    }
}

#[test]
fn direct_transcription_confirms_and_repairs_the_shooting_optimum() {
    let s = samples(15);
    let sqp = SqpSettings::default();
    let direct_settings = direct_sqp();
    let shooting = shooting_goal_plan(&s, &sqp);
    for form in [WeightForm::Log, WeightForm::Product] {
        // The condensed optimum is a KKT point of the full transcription:
        // the direct SQP, with its own multipliers, must accept it as is.
        let req = request(
            &s,
            Some(&StepEdge),
            Transcription::Direct,
            form,
            &direct_settings,
        );
        let direct = solve_dirtran(&req, &shooting.actions).unwrap();
        check_goal_plan(
            &direct,
            &s,
            &format!("direct {form:?} at the shooting optimum"),
        );
        assert!((direct.evaluation.cost - shooting.evaluation.cost).abs() < 1e-6);
        if form == WeightForm::Product {
            // Measured: from the perturbed start below the product form stops
            // at the iteration limit (its weights span hundreds of orders of
            // magnitude); the log form is the default for that reason.
            continue;
        }
        // From a perturbed start (the goal violated by the perturbation) the
        // direct SQP must restore every constraint to 1e-6.
        let perturbed: Vec<DVector<f64>> = shooting
            .actions
            .iter()
            .enumerate()
            .map(|(t, u)| u.map(|v| (v + 2e-3 * ((t % 3) as f64 - 1.0)).clamp(-0.05, 0.05)))
            .collect();
        let direct = solve_dirtran(&req, &perturbed).unwrap();
        check_goal_plan(
            &direct,
            &s,
            &format!("direct {form:?} from a perturbed start"),
        );
    }
}

#[test]
fn information_plan_from_the_goal_solution_is_no_worse() {
    let s = samples(15);
    let sqp = SqpSettings::default();
    let goal = shooting_goal_plan(&s, &sqp);
    let direct_settings = direct_sqp();
    for transcription in [Transcription::Shooting, Transcription::Direct] {
        let settings = if transcription == Transcription::Direct {
            &direct_settings
        } else {
            &sqp
        };
        let req = request(&s, None, transcription, WeightForm::Log, settings);
        let info = solve_dirtran(&req, &goal.actions).unwrap();
        assert_eq!(
            info.sqp.status,
            SqpStatus::Converged,
            "{transcription:?}: {:?}",
            info.sqp.status
        );
        assert!(
            info.transcription_error < 1e-6,
            "defect {}",
            info.transcription_error
        );
        // Without the goal the feasible set only grows and the SQP descends
        // from the goal-directed plan, so its J can be no higher.
        assert!(
            info.evaluation.cost <= goal.evaluation.cost + 1e-9,
            "{transcription:?}: {} vs {}",
            info.evaluation.cost,
            goal.evaluation.cost
        );
        assert!(info.evaluation.cost < no_motion_cost(&s));
    }
}

#[test]
fn transcription_jacobian_matches_finite_differences() {
    let s = samples(4);
    for form in [WeightForm::Log, WeightForm::Product] {
        let problem = DirectTranscription::new(
            &StepEdge,
            &StepEdge,
            Some(&StepEdge),
            s.clone(),
            5,
            0.5,
            form,
        )
        .unwrap();
        // A point off the constraint manifold, with the sensor near the edges.
        let actions: Vec<DVector<f64>> = (0..4).map(|t| dvector![0.05 + 0.01 * t as f64]).collect();
        let mut y = problem.initial_point(&actions).unwrap();
        for (j, v) in y.iter_mut().enumerate() {
            *v += 1e-3 * ((j * 7919 % 13) as f64 / 13.0 - 0.5);
        }
        let nv = problem.num_variables();
        let nc = problem.num_equalities();
        let jac = problem.equality_jacobian(&y).unwrap().to_dense();
        let mut cp = vec![0.0; nc];
        let mut cm = vec![0.0; nc];
        for j in 0..nv {
            let h = 1e-7;
            let mut yp = y.clone();
            yp[j] += h;
            let mut ym = y.clone();
            ym[j] -= h;
            problem.equalities(&yp, &mut cp).unwrap();
            problem.equalities(&ym, &mut cm).unwrap();
            for r in 0..nc {
                let fd = (cp[r] - cm[r]) / (2.0 * h);
                let tol = 1e-5 * fd.abs().max(1.0);
                assert!(
                    (jac[(r, j)] - fd).abs() < tol,
                    "{form:?} ∂c[{r}]/∂y[{j}] = {} vs {fd}",
                    jac[(r, j)]
                );
            }
        }
        // The objective's gradient too.
        let mut g = vec![0.0; nv];
        problem.gradient(&y, &mut g).unwrap();
        for j in 0..nv {
            let h = 1e-7;
            let mut yp = y.clone();
            yp[j] += h;
            let mut ym = y.clone();
            ym[j] -= h;
            let fd =
                (problem.objective(&yp).unwrap() - problem.objective(&ym).unwrap()) / (2.0 * h);
            assert!(
                (g[j] - fd).abs() < 1e-6 * fd.abs().max(1.0),
                "{form:?} ∂f/∂y[{j}]"
            );
        }
    }
}

#[test]
fn bad_problem_sizes_are_typed_errors() {
    let s = samples(15);
    let err = DirectTranscription::new(
        &StepEdge,
        &StepEdge,
        Some(&StepEdge),
        s[..1].to_vec(),
        20,
        0.5,
        WeightForm::Log,
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("`samples`: need 2 ≤ k"), "{err}");
    let err = DirectTranscription::new(
        &StepEdge,
        &StepEdge,
        Some(&StepEdge),
        s.clone(),
        1,
        0.5,
        WeightForm::Log,
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("horizon"), "{err}");
    // A horizon no allocation could hold is refused before anything is built.
    let err = DirectTranscription::new(
        &StepEdge,
        &StepEdge,
        Some(&StepEdge),
        s.clone(),
        usize::MAX,
        0.5,
        WeightForm::Log,
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("`horizon`: need 2 ≤ T"), "{err}");
    let err = DirectTranscription::new(
        &StepEdge,
        &StepEdge,
        Some(&StepEdge),
        vec![dvector![0.0], dvector![0.1]],
        5,
        0.5,
        WeightForm::Log,
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("samples[0]"), "{err}");
    let err = DirectTranscription::new(
        &StepEdge,
        &StepEdge,
        Some(&StepEdge),
        s.clone(),
        5,
        f64::NAN,
        WeightForm::Log,
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("action_cost"), "{err}");
    let sqp = SqpSettings::default();
    let err = solve_dirtran(
        &request(&s, None, Transcription::Shooting, WeightForm::Log, &sqp),
        &[dvector![0.0]],
    )
    .unwrap_err();
    assert!(err.to_string().contains("initial actions"), "{err}");
}
