//! `stribeck_batch::simulate` on [`common::BatchScenario`]: 256 free inertias
//! whose inertia spans +-20 %, 5000 control periods each, metrics only, on 1
//! and 2 threads. Throughput: motor-steps. Building each motor's config is
//! part of the measured call, as it is in `simulate_batch`.

mod common;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use stribeck_batch::simulate;

const MOTORS: usize = 256;
const STEPS: usize = 5000;

fn batch(c: &mut Criterion) {
    let scenario = common::BatchScenario::new(MOTORS, STEPS);
    let overrides = scenario.overrides();
    let build = |m| scenario.build(&overrides, m);
    let mut group = c.benchmark_group("batch_free_inertia_metrics");
    group.sample_size(10);
    group.throughput(Throughput::Elements((MOTORS * STEPS) as u64));
    for threads in [1, 2] {
        let job = scenario.job(threads);
        group.bench_function(BenchmarkId::new("threads", threads), |b| {
            b.iter(|| {
                let outcome = simulate(black_box(&job), build, None);
                black_box(outcome.map(|o| o.metrics.len()).unwrap_or(0))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
