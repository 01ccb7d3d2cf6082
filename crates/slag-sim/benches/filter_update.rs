//! The box scenario's histogram filter with the full 60-ray scan, on the
//! paper's 20 000-bin grid and on the default 44 000-bin grid: the batch
//! log-likelihood alone (the grid's fast path) and one whole
//! `HistogramFilter::update` (no push: the process update is skipped), for
//! an easy and a hard scene; and that update skipping negligible cells
//! (`filter.skip_below`) on the belief after 20 scans from the start pose,
//! as a trial's filter meets it between pushes. Each iteration is a scan
//! as the first after a push (the offset memory is forgotten before it).
//!
//! ```sh
//! cargo bench -p slag-sim --bench filter_update
//! ```
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use slag_core::belief::{BayesFilter, HistogramBelief, HistogramFilter, TrackingModel, Transition};
use slag_sim::robot::{BoxTracking, fit_front_line};
use slag_sim::{Contingency, PhysicsWorld, ScenarioConfig, sample_scene};

struct Setup {
    filter: HistogramFilter<BoxTracking>,
    tip: [f64; 2],
    z: Vec<f64>,
}

fn setup(config: &ScenarioConfig, contingency: Contingency, seed: u64) -> Setup {
    let config = config.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scene = sample_scene(&config, contingency, &mut rng).expect("scene");
    let world = PhysicsWorld::new(&config, &scene).expect("world");
    let scan = world.scan(&mut rng);
    let line = fit_front_line(&scan, &world.laser_origin(), &config).expect("front line");
    let model = BoxTracking::new(&config, line).expect("model");
    let grid = model.grid().clone();
    let filter = HistogramFilter::new(model, grid).expect("filter");
    let tip = world.paddle_tip();
    Setup {
        filter,
        tip: [tip.x, tip.y],
        z: world.scan(&mut rng).ranges,
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("box_filter");
    let paper = ScenarioConfig {
        filter: slag_sim::config::FilterConfig {
            grid: slag_sim::config::FilterGridConfig::paper(),
            ..ScenarioConfig::default().filter
        },
        ..ScenarioConfig::default()
    };
    let cases = [
        ("easy", Contingency::Easy, &paper),
        ("hard", Contingency::Hard, &paper),
        ("easy", Contingency::Easy, &ScenarioConfig::default()),
        ("hard", Contingency::Hard, &ScenarioConfig::default()),
    ];
    for (name, contingency, config) in cases {
        let s = setup(config, contingency, 3);
        let cells = s.filter.grid().cell_count();
        let mut out = vec![0.0; cells];
        // Every iteration sees the scan as the first since a push: the
        // offset memory would otherwise sum the same scan ever more often.
        group.bench_function(format!("log_likelihood_batch_{name}_{cells}_cells"), |b| {
            b.iter_batched(
                || s.filter.model().forget_offsets(),
                |()| {
                    s.filter
                        .model()
                        .log_likelihood_batch(&s.tip, s.filter.centres(), &s.z, &mut out)
                        .expect("batch")
                },
                BatchSize::SmallInput,
            )
        });
        let prior = HistogramBelief::uniform(s.filter.grid().clone());
        let transition = Transition {
            known_before: &s.tip,
            action: &[0.0, 0.0],
            known_after: &s.tip,
        };
        group.bench_function(format!("update_{name}_{cells}_cells"), |b| {
            b.iter_batched(
                || {
                    s.filter.model().forget_offsets();
                    prior.clone()
                },
                |mut belief| {
                    s.filter
                        .update(&mut belief, &transition, &s.z)
                        .map(|_| belief)
                        .expect("update")
                },
                BatchSize::SmallInput,
            )
        });
        // The same update skipping negligible cells (`filter.skip_below`,
        // default 1e-250) on the belief after 20 scans from the start
        // pose, as a trial's filter meets it between pushes.
        let skipping = s
            .filter
            .clone()
            .skip_negligible(config.filter.skip_below)
            .expect("skip_below");
        let mut concentrated = prior.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let noise = Normal::new(0.0, 0.01).expect("σ");
        for _ in 0..20 {
            let z: Vec<f64> = s.z.iter().map(|r| r + noise.sample(&mut rng)).collect();
            skipping
                .update(&mut concentrated, &transition, &z)
                .expect("update");
        }
        let log_p = concentrated.log_probabilities();
        let floor =
            log_p.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + config.filter.skip_below.ln();
        let skipped = log_p.iter().filter(|&&l| l < floor).count();
        println!("{name} {cells} cells after 20 scans: {skipped} negligible");
        group.bench_function(format!("update_{name}_{cells}_cells_after_20_scans"), |b| {
            b.iter_batched(
                || {
                    skipping.model().forget_offsets();
                    concentrated.clone()
                },
                |mut belief| {
                    skipping
                        .update(&mut belief, &transition, &s.z)
                        .map(|_| belief)
                        .expect("update")
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
