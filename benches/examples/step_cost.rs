//! Runs `N` steps of one benchmarked workload, for instruction counting:
//!
//! ```text
//! step_cost f32 N      N periods of the velocity controller (dob_rtob) in f32
//! step_cost f64 N      the same in f64
//! step_cost loop N     N periods of the free-inertia closed loop (f64 controller)
//! step_cost loop32 N   the same with an f32 controller
//! ```
//!
//! Everything is built before the steps and costs the same for any `N`, so
//! `(Ir(N = 100001) - Ir(N = 1)) / 100000` is the cost of one step (see
//! `callgrind.sh`).

#[path = "../benches/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::process::ExitCode;

use stribeck_core::{ClosedLoopState, ControllerState, Inputs, Scalar, Signal};

fn controller<T: Scalar>(steps: usize) -> f64 {
    let config = common::velocity_controller::<T>();
    let inputs = common::velocity_inputs::<T>();
    let config = black_box(&config);
    let mut state = ControllerState::<T>::default();
    let mut last = T::ZERO;
    for k in 0..steps {
        let out = black_box(config.step(&mut state, black_box(&inputs[k % common::BLOCK])));
        last = out.current;
    }
    last.to_f64()
}

fn closed_loop<T: Scalar>(steps: usize) -> f64 {
    let config = common::free_inertia::<T>();
    let tau_ext = common::pulse(steps);
    let inputs = Inputs {
        tau_ext: Signal::Series(&tau_ext),
        ..Inputs::default()
    };
    let mut recording = common::Recording::new(steps);
    let config = black_box(&config);
    let mut state = ClosedLoopState::<T>::default();
    if let Err(name) = config.run(&mut state, steps, black_box(&inputs), |k, s| {
        recording.store(k, s)
    }) {
        eprintln!("input series {name} does not have {steps} samples");
    }
    black_box(&mut recording);
    recording.omega.last().copied().unwrap_or_default()
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (which, steps) = match args.as_slice() {
        [which, steps] => match steps.parse::<usize>() {
            Ok(n) => (which.as_str(), n),
            Err(e) => {
                eprintln!("step count {steps:?}: {e}");
                return ExitCode::FAILURE;
            }
        },
        _ => {
            eprintln!("usage: step_cost f32|f64|loop|loop32 STEPS");
            return ExitCode::FAILURE;
        }
    };
    let last = match which {
        "f32" => controller::<f32>(steps),
        "f64" => controller::<f64>(steps),
        "loop" => closed_loop::<f64>(steps),
        "loop32" => closed_loop::<f32>(steps),
        _ => {
            eprintln!("unknown workload {which:?}: f32, f64, loop or loop32");
            return ExitCode::FAILURE;
        }
    };
    println!("{which} {steps} steps: last value {last}");
    ExitCode::SUCCESS
}
