//! ns per motor-step of a metrics-only batch, for profiling:
//!
//! ```text
//! cargo run --release -p stribeck-batch --example throughput -- [motors] [steps] [threads]
//! ```
//!
//! Scenario: the paper's free inertia (Table I, ideal current source, 10
//! substeps, torque mode with DOB + RTOB compensation), a 0.01 N*m pulse over
//! [0.1, 0.2) s, inertia spread over +-20 % across motors (f64 controller).

use std::process::ExitCode;

use stribeck_batch::{simulate, Job, MetricOptions, Overrides};
use stribeck_core::*;

const TS: f64 = 1e-4;

fn main() -> ExitCode {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let motors = args.first().copied().unwrap_or(1000);
    let steps = args.get(1).copied().unwrap_or(10_000);
    let threads = args.get(2).copied().unwrap_or(1);
    let off = PidParams::off();
    let motor = presets::table1_motor();
    let controller = ControllerParams {
        velocity_pid: off,
        position_pid: off,
        ..presets::table1_controller(ControlMode::None, Compensation::DobRtob)
    };
    let inertia: Vec<f64> = (0..motors)
        .map(|m| presets::INERTIA * (0.8 + 0.4 * m as f64 / motors.max(1) as f64))
        .collect();
    let mut overrides = Overrides::new();
    if let Err(e) = overrides.push("motor.inertia", &inertia, motors) {
        eprintln!("{e}");
        return ExitCode::FAILURE;
    }
    let tau: Vec<f64> = (0..steps)
        .map(|k| if (1000..2000).contains(&k) { 0.01 } else { 0.0 })
        .collect();
    let job = Job {
        motors,
        steps,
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
    let build = |m: usize| -> Result<ClosedLoopConfig<f64>, ConfigError> {
        let (mut mp, mut cp) = (motor, controller);
        overrides.apply(m, &mut mp, &mut cp);
        Ok(ClosedLoopConfig {
            motor: MotorConfig::new(mp, TS, 10)?,
            sensor: SensorConfig::new(&SensorParams::default(), TS)?,
            controller: ControllerConfig::new(&cp, TS)?,
        })
    };
    let start = std::time::Instant::now();
    match simulate(&job, build, None) {
        Ok(outcome) => {
            let s = start.elapsed().as_secs_f64();
            let mean = outcome.metrics.iter().map(|m| m.final_omega).sum::<f64>() / motors as f64;
            println!(
                "{motors} motors x {steps} steps on {} threads: {:.3} s, {:.2} ns per motor-step (mean final speed {mean:.4} rad/s)",
                outcome.threads,
                s,
                s * 1e9 / (motors * steps) as f64
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e:?}");
            ExitCode::FAILURE
        }
    }
}
