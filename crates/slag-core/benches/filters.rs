//! One histogram filter update: step-edge (200 bins, Gaussian likelihood of
//! the planning model) and a 4-D 20 000-bin grid with a cheap synthetic
//! likelihood (the box scenario's grid size).
//!
//! ```sh
//! cargo bench -p slag-core --bench filters
//! ```
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DVector;
use slag_core::belief::{
    BayesFilter, Grid, HistogramBelief, HistogramFilter, TrackingModel, Transition,
};
use slag_core::domains::step_edge;
use slag_core::model::StateLayout;

/// A Gaussian likelihood around a known point, written for batches.
struct Synthetic4;
impl TrackingModel for Synthetic4 {
    fn layout(&self) -> StateLayout {
        StateLayout::new(2, 4)
    }
    fn expected_observation(&self, _known: &[f64], w: &[f64]) -> slag_core::Result<DVector<f64>> {
        Ok(DVector::from_column_slice(w))
    }
    fn log_likelihood(&self, _known: &[f64], w: &[f64], z: &[f64]) -> slag_core::Result<f64> {
        Ok(-0.5
            * w.iter()
                .zip(z)
                .map(|(a, b)| (a - b) * (a - b) / 0.01)
                .sum::<f64>())
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("histogram_update");
    let filter = step_edge::histogram_filter().expect("filter");
    let prior = step_edge::histogram_prior().expect("prior");
    let known = [0.0];
    let transition = Transition {
        known_before: &known,
        action: &[0.0],
        known_after: &known,
    };
    group.bench_function("step_edge_200_bins", |b| {
        b.iter_batched(
            || prior.clone(),
            |mut belief| {
                filter
                    .update(&mut belief, &transition, &[0.45])
                    .map(|_| belief)
            },
            criterion::BatchSize::SmallInput,
        )
    });
    let grid = Arc::new(
        Grid::new(
            vec![0.0, -0.1, -0.1, -0.2],
            vec![0.24, 0.14, 0.14, 0.16],
            vec![20, 10, 10, 10],
        )
        .expect("grid"),
    );
    let filter = HistogramFilter::new(Synthetic4, grid.clone()).expect("filter");
    let prior = HistogramBelief::uniform(grid);
    let known = [0.0, 0.0];
    let transition = Transition {
        known_before: &known,
        action: &[0.0, 0.0],
        known_after: &known,
    };
    group.bench_function("synthetic_4d_20000_bins", |b| {
        b.iter_batched(
            || prior.clone(),
            |mut belief| {
                filter
                    .update(&mut belief, &transition, &[0.1, 0.0, 0.0, 0.0])
                    .map(|_| belief)
            },
            criterion::BatchSize::SmallInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
