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
    let friction = FrictionParams::coulomb_viscous(0.0043119, 2.0054e-5);
    let pid = PidParams {
        kp: 0.0,
        ki: 0.0,
        kd: 0.0,
        derivative_filter: 0.0,
        integral_limit: f64::INFINITY,
    };
    let motor = MotorParams {
        inertia: 9.1e-5,
        torque_constant: 0.134,
        electrical: Electrical::IdealCurrent,
        friction,
    };
    let controller = ControllerParams {
        mode: ControlMode::None,
        compensation: Compensation::DobRtob,
        velocity_pid: pid,
        position_pid: pid,
        observer: ObserverParams {
            nominal_inertia: 9.1e-5,
            nominal_torque_constant: 0.134,
            cutoff: 200.0,
            method: Method::Zoh,
        },
        reaction_cutoff: 200.0,
        friction_model: friction,
        zero_speed_band: 0.1,
        friction_from_reference: false,
        current_limit: 2.0,
        speed_limit: f64::INFINITY,
    };
    let inertia: Vec<f64> = (0..motors)
        .map(|m| 9.1e-5 * (0.8 + 0.4 * m as f64 / motors.max(1) as f64))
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
