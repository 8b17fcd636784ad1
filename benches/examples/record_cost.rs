//! The loop of `stribeck.simulate` (`guard::run_with` stepping into a
//! `SampleRecorder<1>`, as the binding drives it) for profiling what
//! recording costs per step, under callgrind or `perf`:
//!
//! ```text
//! record_cost none|four|all [steps]
//! ```
//!
//! Scenario: the free inertia in `f64` ([`common::free_inertia`]) under the
//! pulse, `steps` control periods (default 100 000), recording nothing, the
//! four signals of `benches/_recording.py` (omega, i_ref, tau_dis_hat,
//! tau_ext_hat) or all of them into fresh zeroed arrays. The loop runs in
//! the `#[inline(never)]` function `record_cost::simulate`, so the
//! difference of its inclusive cost (`callgrind_annotate --inclusive=yes`)
//! between `four` or `all` and `none`, over `steps`, is what recording adds
//! per step.

#[path = "../benches/common/mod.rs"]
mod common;

use std::process::ExitCode;

use stribeck_batch::record::{Rows, SampleRecorder};
use stribeck_batch::{guard, Cancel, Field};
use stribeck_core::{ClosedLoopConfig, Inputs, Signal};

/// The binding's loop: `steps` steps of `config`, `fields` into `traces`.
#[inline(never)]
fn simulate(
    config: &ClosedLoopConfig<f64>,
    inputs: &Inputs<'_>,
    steps: usize,
    fields: &[Field],
    traces: &mut [&mut [f64]],
) -> bool {
    let mut recorder = SampleRecorder::<1>::new(Rows::new(fields, traces, 1, steps));
    let result = guard::run_with(config, steps, inputs, &Cancel::new(), |k, state| {
        recorder.push_with(|sample| config.step_into(state, &inputs.at(k), sample));
    });
    recorder.flush();
    result.is_ok()
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fields: Vec<Field> = match args.first().map(String::as_str) {
        Some("none") => Vec::new(),
        Some("four") => vec![
            Field::Omega,
            Field::IRef,
            Field::TauDisHat,
            Field::TauExtHat,
        ],
        Some("all") => Field::ALL.to_vec(),
        _ => {
            eprintln!("usage: record_cost none|four|all [steps]");
            return ExitCode::FAILURE;
        }
    };
    let steps = match args.get(1).map(|s| s.parse::<usize>()) {
        None => 100_000,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("steps must be a positive whole number");
            return ExitCode::FAILURE;
        }
    };
    let config = common::free_inertia::<f64>();
    let tau = common::pulse(steps);
    let inputs = Inputs {
        tau_ext: Signal::Series(&tau),
        ..Inputs::default()
    };
    let mut out: Vec<Vec<f64>> = fields.iter().map(|_| vec![0.0; steps]).collect();
    let mut traces: Vec<&mut [f64]> = out.iter_mut().map(|r| r.as_mut_slice()).collect();
    let start = std::time::Instant::now();
    let ok = simulate(&config, &inputs, steps, &fields, &mut traces);
    let seconds = start.elapsed().as_secs_f64();
    let last: f64 = out.iter().filter_map(|r| r.last()).sum();
    println!(
        "{steps} steps, {} signals: {:.2} ns per step (sum of the last values {last:.6})",
        fields.len(),
        seconds * 1e9 / steps as f64
    );
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
