//! Diagnostic: SQP history on the step-edge DirTran.
use nalgebra::{DVector, dvector};
use slag_core::domains::step_edge::{self, StepEdge};
use slag_core::nlp::SqpSettings;
use slag_core::planner::{DirTranRequest, Transcription, WeightForm, solve_dirtran};

fn main() {
    let mut es = vec![0.1];
    es.extend([
        -0.13, -0.1, -0.07, 0.07, 0.13, -0.115, -0.085, 0.085, 0.115, 0.095, -0.095, 0.105, -0.105,
        0.0,
    ]);
    let samples: Vec<DVector<f64>> = es
        .into_iter()
        .map(|e| dvector![step_edge::START, e])
        .collect();
    let args: Vec<String> = std::env::args().collect();
    let opt: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1e-8);
    let sqp = SqpSettings {
        optimality_tolerance: opt,
        max_iterations: 300,
        ..SqpSettings::default()
    };
    {
        let req = |tr, goal: bool| DirTranRequest {
            dynamics: &StepEdge,
            observation: &StepEdge,
            goal: if goal { Some(&StepEdge) } else { None },
            samples: &samples,
            horizon: 20,
            action_cost: 0.5,
            transcription: tr,
            weight_form: WeightForm::Log,
            sqp: &sqp,
        };
        let shoot = solve_dirtran(
            &req(Transcription::Shooting, true),
            &vec![dvector![0.0]; 19],
        )
        .unwrap();
        let t0 = std::time::Instant::now();
        let info = solve_dirtran(&req(Transcription::Shooting, false), &shoot.actions).unwrap();
        println!(
            "shooting info from goal: {:?} iters={} J={:.6} time={:.2}s",
            info.sqp.status,
            info.sqp.iterations,
            info.evaluation.cost,
            t0.elapsed().as_secs_f64()
        );
        let t0 = std::time::Instant::now();
        let direct = solve_dirtran(&req(Transcription::Direct, true), &shoot.actions).unwrap();
        println!(
            "direct from shooting: {:?} iters={} J={:.6} defect={:.2e} goal_err={:.2e} time={:.2}s",
            direct.sqp.status,
            direct.sqp.iterations,
            direct.evaluation.cost,
            direct.transcription_error,
            direct.goal_error,
            t0.elapsed().as_secs_f64()
        );
        for h in direct.sqp.history.iter().take(10) {
            println!(
                "  merit={:.6e} f={:.6} viol={:.2e} r={:.2e} step={:.2e} ratio={:.3} acc={}",
                h.merit, h.objective, h.violation, h.trust_radius, h.step_norm, h.ratio, h.accepted
            );
        }
        let direct = solve_dirtran(&req(Transcription::Direct, false), &info.actions).unwrap();
        println!(
            "direct info from shooting info: {:?} iters={} J={:.6} defect={:.2e}",
            direct.sqp.status,
            direct.sqp.iterations,
            direct.evaluation.cost,
            direct.transcription_error
        );
        if args.len() > 2 {
            return;
        }
    }
    for (tr, form) in [
        (Transcription::Shooting, WeightForm::Log),
        (Transcription::Direct, WeightForm::Log),
    ] {
        for goal in [true, false] {
            let t0 = std::time::Instant::now();
            let req = DirTranRequest {
                dynamics: &StepEdge,
                observation: &StepEdge,
                goal: if goal { Some(&StepEdge) } else { None },
                samples: &samples,
                horizon: 20,
                action_cost: 0.5,
                transcription: tr,
                weight_form: form,
                sqp: &sqp,
            };
            let sol = solve_dirtran(&req, &vec![dvector![0.0]; 19]).unwrap();
            println!(
                "{tr:?} {form:?} goal={goal}: {:?} iters={} J={:.6} defect={:.2e} goal_err={:.2e} time={:.2}s",
                sol.sqp.status,
                sol.sqp.iterations,
                sol.evaluation.cost,
                sol.transcription_error,
                sol.goal_error,
                t0.elapsed().as_secs_f64()
            );
            for (i, h) in sol.sqp.history.iter().enumerate() {
                if i % 10 == 0 || i + 3 > sol.sqp.history.len() {
                    println!(
                        "  {i:3} merit={:.6e} f={:.6} viol={:.2e} mu={:.1e} r={:.2e} step={:.2e} ratio={:.3} acc={}",
                        h.merit,
                        h.objective,
                        h.violation,
                        h.penalty,
                        h.trust_radius,
                        h.step_norm,
                        h.ratio,
                        h.accepted
                    );
                }
            }
        }
    }
}
