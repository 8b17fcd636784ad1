//! `stribeck_batch::simulate` on [`common::BatchScenario`]: 256 free inertias
//! whose inertia spans +-20 %, 5000 control periods each, metrics only, on 1
//! and 2 threads. Throughput: motor-steps. Building each motor's config is
//! part of the measured call, as it is in `simulate_batch`. `per_motor/1`:
//! the same pulse given as one row per motor (`Job::per_motor`), on 1 thread,
//! what the kernel's per-lane feed costs against the shared series.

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
    let rows = scenario.tau_ext.repeat(MOTORS);
    let per_motor = stribeck_batch::Job {
        per_motor: stribeck_batch::MotorInputs {
            tau_ext: Some(&rows),
            ..Default::default()
        },
        ..scenario.job(1)
    };
    let jobs = [
        ("threads", 1, scenario.job(1)),
        ("threads", 2, scenario.job(2)),
        ("per_motor", 1, per_motor),
    ];
    for (name, threads, job) in &jobs {
        group.bench_function(BenchmarkId::new(*name, threads), |b| {
            b.iter(|| {
                let outcome = simulate(black_box(job), build, None);
                black_box(outcome.map(|o| o.metrics.len()).unwrap_or(0))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
