//! One control period of the velocity controller (DOB + RTOB compensation,
//! Coulomb + viscous friction model) in `f32`, `f64` and Q7.24, alone and as
//! a block of 1024 periods.

mod common;

use std::hint::black_box;

use common::Precision;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use stribeck_core::{ControllerOutput, ControllerState, Q24};

fn step<T: Precision>(c: &mut Criterion) {
    let config = common::velocity_controller::<T>();
    let inputs = common::velocity_inputs(&config);
    let mut group = c.benchmark_group("controller_step");
    group.throughput(Throughput::Elements(1));
    group.bench_function(BenchmarkId::from_parameter(T::NAME), |b| {
        // The config is opaque to the optimiser, like one read from flash.
        let config = black_box(&config);
        let mut state = ControllerState::<T>::default();
        let mut k = 0;
        b.iter(|| {
            let input = &inputs[k % common::BLOCK];
            k += 1;
            config.step(&mut state, black_box(input))
        });
    });
    group.finish();
}

fn block<T: Precision>(c: &mut Criterion) {
    let config = common::velocity_controller::<T>();
    let inputs = common::velocity_inputs(&config);
    let mut outputs = vec![ControllerOutput::<T>::default(); common::BLOCK];
    let mut group = c.benchmark_group("controller_block1024");
    group.throughput(Throughput::Elements(common::BLOCK as u64));
    group.bench_function(BenchmarkId::from_parameter(T::NAME), |b| {
        let config = black_box(&config);
        let mut state = ControllerState::<T>::default();
        b.iter(|| {
            config.block(&mut state, black_box(&inputs), &mut outputs);
            black_box(&mut outputs);
        });
    });
    group.finish();
}

fn controller(c: &mut Criterion) {
    step::<f32>(c);
    step::<f64>(c);
    step::<Q24>(c);
    block::<f32>(c);
    block::<f64>(c);
    block::<Q24>(c);
}

criterion_group!(benches, controller);
criterion_main!(benches);
