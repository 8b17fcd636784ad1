//! ns per motor-step of a batch, outside criterion (for profiling, e.g.
//! under `perf` or callgrind):
//!
//! ```text
//! cargo run --release -p stribeck-benches --example batch_throughput -- [motors] [steps] [threads] [signals] [stribeck] [scalar|avx2|avx512]
//! ```
//!
//! A level name limits the kernel to it (`Job::simd`; default: the widest
//! this CPU has).
//!
//! Scenario: [`common::BatchScenario`] (defaults: 1000 motors, 10 000 steps,
//! 1 thread, metrics only); `stribeck` 1 gives the controller's friction
//! model a Stribeck bump ([`common::BatchScenario::with_stribeck_model`]),
//! 2 the plant LuGre friction ([`common::BatchScenario::with_lugre_plant`]),
//! 3 the plant and the model a Stribeck bump
//! ([`common::BatchScenario::with_stribeck_plant`]), 4 a velocity loop with
//! the `"demand"` rule ([`common::BatchScenario::with_demand_rule`]), 5 an
//! encoder and the angle's difference as the speed
//! ([`common::BatchScenario::with_encoder`]).
//! With `signals` > 0 the first `signals` of
//! `Field::ALL` are also recorded, into fresh zeroed `motors x steps` arrays
//! (their pages are first touched by the loop, as numpy.empty's are).

#[path = "../benches/common/mod.rs"]
mod common;

use std::process::ExitCode;

use stribeck_batch::{simulate, Field, Job, Recording, SimdLevel};

fn main() -> ExitCode {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let motors = args.first().copied().unwrap_or(1000);
    let steps = args.get(1).copied().unwrap_or(10_000);
    let threads = args.get(2).copied().unwrap_or(1);
    let signals = args.get(3).copied().unwrap_or(0).min(Field::COUNT);
    let scenario = common::BatchScenario::new(motors, steps);
    let scenario = match args.get(4) {
        Some(1) => scenario.with_stribeck_model(),
        Some(2) => scenario.with_lugre_plant(),
        Some(3) => scenario.with_stribeck_plant(),
        Some(4) => scenario.with_demand_rule(),
        Some(5) => scenario.with_encoder(),
        _ => scenario,
    };
    let simd = std::env::args()
        .find_map(|a| SimdLevel::parse(&a))
        .unwrap_or_default();
    let overrides = scenario.overrides();
    let mut out: Vec<Vec<f64>> = (0..signals).map(|_| vec![0.0; motors * steps]).collect();
    let recording = (signals > 0).then(|| Recording {
        fields: Field::ALL.iter().take(signals).copied().collect(),
        rows: out.iter_mut().map(|r| r.as_mut_slice()).collect(),
    });
    let start = std::time::Instant::now();
    let job = Job {
        simd,
        ..scenario.job(threads)
    };
    match simulate(&job, |m| scenario.build(&overrides, m), recording) {
        Ok(outcome) => {
            let seconds = start.elapsed().as_secs_f64();
            let mean = outcome.metrics.iter().map(|m| m.final_omega).sum::<f64>() / motors as f64;
            println!(
                "{motors} motors x {steps} steps on {} threads ({}), {signals} signals recorded: \
                 {seconds:.3} s, {:.2} ns per motor-step (mean final speed {mean:.4} rad/s)",
                outcome.threads,
                outcome.simd.name(),
                seconds * 1e9 / (motors * steps) as f64
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e:?}");
            ExitCode::FAILURE
        }
    }
}
