//! The "free inertia" run: Table I motor (ideal current source, 10 substeps
//! per 0.1 ms period), controller mode `none` with DOB + RTOB compensation
//! in `f64`, `f32` and Q7.24, a 0.01 N*m external-torque pulse for the first
//! 0.1 s, 100 000 control periods recorded into preallocated vectors.
//! Throughput: control periods.

mod common;

use std::hint::black_box;

use common::Precision;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use stribeck_core::{ClosedLoopState, Inputs, Signal, Q24};

fn free_inertia<T: Precision>(c: &mut Criterion) {
    let steps = common::FREE_INERTIA_STEPS;
    let config = common::free_inertia::<T>();
    let tau_ext = common::pulse(steps);
    let inputs = Inputs {
        tau_ext: Signal::Series(&tau_ext),
        ..Inputs::default()
    };
    let mut recording = common::Recording::new(steps);
    let mut group = c.benchmark_group("closed_loop_free_inertia");
    // One iteration is 100 000 periods (a few ms): 10 samples are plenty.
    group.sample_size(10);
    group.throughput(Throughput::Elements(steps as u64));
    group.bench_function(BenchmarkId::from_parameter(T::NAME), |b| {
        let config = black_box(&config);
        b.iter(|| {
            let mut state = ClosedLoopState::<T>::default();
            let result = config.run(&mut state, steps, black_box(&inputs), |k, s| {
                recording.store(k, s)
            });
            black_box(&mut recording);
            (result, state.motor.omega)
        });
    });
    group.finish();
}

fn closed_loop(c: &mut Criterion) {
    free_inertia::<f64>(c);
    free_inertia::<f32>(c);
    free_inertia::<Q24>(c);
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
