//! `stribeck_batch::simulate` on the paper's free inertia (Table I, ideal
//! current source, 10 substeps, torque mode with DOB + RTOB compensation, a
//! 0.01 N*m pulse over [0.1, 0.2) s), 256 motors whose inertia (and the
//! observers' nominal inertia) spans +-20 %, 5000 control periods each,
//! metrics only, on 1 and 2 threads. Throughput: motor-steps. Building each
//! motor's config is part of the measured call, as it is in `simulate_batch`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use stribeck_batch::{simulate, Job, MetricOptions, Overrides};
use stribeck_core::{
    presets, ClosedLoopConfig, Compensation, ConfigError, ControlMode, ControllerConfig,
    ControllerParams, Inputs, MotorConfig, MotorParams, PidParams, SensorConfig, SensorParams,
    Signal,
};

const TS: f64 = 1e-4;
const MOTORS: usize = 256;
const STEPS: usize = 5000;

fn params() -> (MotorParams, ControllerParams) {
    let off = PidParams::off();
    let controller = ControllerParams {
        velocity_pid: off,
        position_pid: off,
        ..presets::table1_controller(ControlMode::None, Compensation::DobRtob)
    };
    (presets::table1_motor(), controller)
}

fn batch(c: &mut Criterion) {
    let (motor, controller) = params();
    let inertia: Vec<f64> = (0..MOTORS)
        .map(|m| presets::INERTIA * (0.8 + 0.4 * m as f64 / MOTORS as f64))
        .collect();
    let mut overrides = Overrides::new();
    for name in ["motor.inertia", "observer.nominal_inertia"] {
        overrides
            .push(name, &inertia, MOTORS)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let build = |m: usize| -> Result<ClosedLoopConfig<f64>, ConfigError> {
        let (mut mp, mut cp) = (motor, controller);
        overrides.apply(m, &mut mp, &mut cp);
        Ok(ClosedLoopConfig {
            motor: MotorConfig::new(mp, TS, 10)?,
            sensor: SensorConfig::new(&SensorParams::default(), TS)?,
            controller: ControllerConfig::new(&cp, TS)?,
        })
    };
    let tau: Vec<f64> = (0..STEPS)
        .map(|k| if (1000..2000).contains(&k) { 0.01 } else { 0.0 })
        .collect();
    let mut group = c.benchmark_group("batch_free_inertia_metrics");
    group.sample_size(10);
    group.throughput(Throughput::Elements((MOTORS * STEPS) as u64));
    for threads in [1, 2] {
        let job = Job {
            motors: MOTORS,
            steps: STEPS,
            inputs: Inputs {
                tau_ext: Signal::Series(&tau),
                ..Inputs::default()
            },
            metrics: MetricOptions {
                ts: TS,
                ..MetricOptions::default()
            },
            threads,
        };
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
