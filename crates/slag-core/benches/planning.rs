//! One SQP solve of the step-edge Problem 1 (k = 15, T = 20), goal-directed,
//! from zero motion, in each transcription.
//!
//! ```sh
//! cargo bench -p slag-core --bench planning
//! ```
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, dvector};
use slag_core::domains::step_edge::{self, StepEdge};
use slag_core::nlp::SqpSettings;
use slag_core::planner::{DirTranRequest, Transcription, WeightForm, solve_dirtran};

fn samples() -> Vec<DVector<f64>> {
    let es = [
        0.1, -0.13, -0.1, -0.07, 0.07, 0.13, -0.115, -0.085, 0.085, 0.115, 0.095, -0.095, 0.105,
        -0.105, 0.0,
    ];
    es.iter().map(|&e| dvector![step_edge::START, e]).collect()
}

fn bench(c: &mut Criterion) {
    let samples = samples();
    let sqp = SqpSettings::default();
    let request = |transcription| DirTranRequest {
        dynamics: &StepEdge,
        observation: &StepEdge,
        goal: Some(&StepEdge),
        samples: &samples,
        horizon: 20,
        action_cost: 0.5,
        transcription,
        weight_form: WeightForm::Log,
        sqp: &sqp,
        region_scale: None,
    };
    let zeros = vec![dvector![0.0]; 19];
    let mut group = c.benchmark_group("step_edge_dirtran_k15_t20");
    group.sample_size(20);
    group.bench_function("shooting_from_zero", |b| {
        b.iter(|| {
            solve_dirtran(&request(Transcription::Shooting), &zeros).map(|s| s.evaluation.cost)
        })
    });
    // The direct transcription from zero motion does not converge in the
    // iteration limit (see the README); time it polishing the shooting
    // optimum, where it confirms optimality in one iteration.
    let warm = solve_dirtran(&request(Transcription::Shooting), &zeros).map(|s| s.actions);
    if let Ok(warm) = warm {
        group.bench_function("direct_from_shooting_optimum", |b| {
            b.iter(|| {
                solve_dirtran(&request(Transcription::Direct), &warm).map(|s| s.evaluation.cost)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
