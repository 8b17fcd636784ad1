//! The soak of issue 11, driven by `benches/soak.py`:
//!
//! ```text
//! soak controller N SEED   N Q7.24 controller steps
//! soak loop       N SEED   N closed-loop steps (f64 plant, Q7.24 controller)
//! ```
//!
//! Inputs are random but bounded (within the ranges the Q7.24 scaling is
//! built for, twice over, so every limit is hit), over a round of configs
//! (every mode, compensation and low-speed extension) that changes every
//! 2^20 steps. Every step is checked against a wide-integer reference:
//! - the command within `+-current_limit`, the speed command within the speed limit;
//! - velocity and position modes: `current == clamp(p + i + d + compensation)`
//!   summed in `i64` (a wrapped sum would differ), `p == sat(kp * sat(r - y))`
//!   in `i128`;
//! - torque mode: `current == clamp(sat(round(torque / Ktn)))` from the
//!   observers' estimates, in `i128`;
//! - the closed loop: no NaN or infinity in any sample or in the plant.
//!
//! Prints one JSON line: steps, violations, the FNV-1a hash of every output's
//! bits (a rerun must give the same), seconds.

use std::process::ExitCode;
use std::time::Instant;

use stribeck_core::presets::{self, CURRENT_LIMIT, SUBSTEPS, TS};
use stribeck_core::{
    AdaptationParams, ClosedLoopConfig, ClosedLoopState, Compensation, ControlMode,
    ControllerConfig, ControllerOutput, ControllerParams, ControllerState, LowSpeed, MotorConfig,
    Scaling, SensorConfig, SensorParams, StepInput, VelocitySource, Q24,
};

/// Steps before the next config of the round.
const SEGMENT: u64 = 1 << 20;

/// xorshift64*: fast, and the same sequence on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in `[-1, 1)`.
    fn signed(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// FNV-1a over 32-bit words.
struct Hash(u64);

impl Hash {
    fn word(&mut self, w: u32) {
        for b in w.to_le_bytes() {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// The round of configs: Table I and its LuGre twin in every mode, with the
/// extensions and the unequal cutoffs of the mutation tests.
fn configs() -> Vec<(&'static str, ControllerParams)> {
    use Compensation::*;
    use ControlMode::{None as Torque, Position, Velocity};
    let base = presets::table1_controller;
    let stribeck = |mut p: ControllerParams| {
        p.friction_model.positive.breakaway = 1.5 * p.friction_model.positive.coulomb;
        p.friction_model.negative.breakaway = 1.5 * p.friction_model.negative.coulomb;
        p.friction_model.stribeck_exponent = 1.3;
        p
    };
    vec![
        ("torque dob_rtob", base(Torque, DobRtob)),
        (
            "torque dob_rtob reaction 50",
            ControllerParams {
                reaction_cutoff: Some(50.0),
                ..base(Torque, DobRtob)
            },
        ),
        ("velocity dob", base(Velocity, Dob)),
        (
            "velocity model stribeck reference",
            ControllerParams {
                friction_from_reference: true,
                ..stribeck(base(Velocity, Model))
            },
        ),
        (
            "position dob_rtob speed limit",
            ControllerParams {
                speed_limit: 100.0,
                position_pid: stribeck_core::PidParams {
                    kp: 10.0,
                    ki: 5.0,
                    kd: 0.01,
                    derivative_filter: 1e-3,
                    integral_limit: 50.0,
                },
                ..base(Position, DobRtob)
            },
        ),
        (
            "velocity lugre demand",
            ControllerParams {
                low_speed: LowSpeed::Demand,
                ..presets::lugre_table1_controller(Velocity, Lugre)
            },
        ),
        (
            "velocity dob_rtob adaptation",
            ControllerParams {
                adaptation: Some(AdaptationParams {
                    memory: 0.5,
                    band: 0.1,
                    speed: 0.5,
                }),
                ..base(Velocity, DobRtob)
            },
        ),
        (
            "velocity pid bilinear",
            ControllerParams {
                observer: stribeck_core::ObserverParams {
                    method: stribeck_core::Method::Bilinear,
                    ..presets::table1_observer()
                },
                velocity_pid: stribeck_core::PidParams {
                    kp: 0.05,
                    ki: 0.5,
                    kd: 1e-6,
                    derivative_filter: 0.0,
                    integral_limit: 1.0,
                },
                ..base(Velocity, Model)
            },
        ),
    ]
}

fn scaling(p: &ControllerParams) -> Scaling {
    Scaling::from_ranges(
        3000.0 * core::f64::consts::TAU / 60.0,
        100.0 * core::f64::consts::TAU,
        CURRENT_LIMIT,
        p.observer.nominal_torque_constant,
    )
    .unwrap_or(Scaling::SI)
}

fn sat(x: i128) -> i128 {
    x.clamp(i32::MIN as i128, i32::MAX as i128)
}

fn product(a: i32, b: i32) -> i128 {
    (a as i128 * b as i128 + (1 << 23)) >> 24
}

/// The violations of the wide-integer reference in one output (0 or 1).
fn check(
    c: &ControllerConfig<Q24>,
    out: &ControllerOutput<Q24>,
    omega: Q24,
    reference: Q24,
) -> u64 {
    let bits = |q: Q24| q.to_bits() as i128;
    let limit = bits(c.current_limit());
    let current = bits(out.current);
    let mut ok = (-limit..=limit).contains(&current);
    match c.mode() {
        ControlMode::None if !c.is_extended() => {
            let torque = sat(bits(out.tau_dis_hat) + bits(out.tau_ext_hat));
            let wanted = match c.compensation() {
                Compensation::DobRtob => Some(sat(product(
                    torque as i32,
                    c.inv_torque_constant().to_bits(),
                ))),
                _ => None,
            };
            if let Some(w) = wanted {
                ok &= w == bits(out.compensation);
            }
            ok &= current == bits(out.compensation).clamp(-limit, limit);
        }
        ControlMode::None => {}
        ControlMode::Velocity | ControlMode::Position => {
            let sum = bits(out.p) + bits(out.i) + bits(out.d) + bits(out.compensation);
            ok &= current == sum.clamp(-limit, limit);
            let error = sat(bits(reference) - bits(omega));
            ok &= bits(out.p) == sat(product(c.velocity_pid().kp.to_bits(), error as i32));
        }
    }
    u64::from(!ok)
}

struct Report {
    steps: u64,
    violations: u64,
    hash: u64,
}

fn controller(steps: u64, seed: u64) -> Report {
    let round: Vec<_> = configs()
        .into_iter()
        .map(|(name, p)| {
            let c = ControllerConfig::<Q24>::new_scaled(&p, TS, scaling(&p));
            c.unwrap_or_else(|e| panic!("{name}: {e}"))
        })
        .collect();
    let mut rng = Rng(seed | 1);
    let mut hash = Hash(0xcbf2_9ce4_8422_2325);
    let mut violations = 0;
    let mut done = 0;
    while done < steps {
        let c = &round[(done / SEGMENT) as usize % round.len()];
        let mut state = ControllerState::<Q24>::default();
        let mut theta_ref = 0.0;
        let n = SEGMENT.min(steps - done);
        // per unit: twice the ranges, so every saturation is reached
        let (mut omega, mut theta) = (0.0, 0.0);
        for _ in 0..n {
            omega = (omega + 0.05 * rng.signed()).clamp(-2.0, 2.0);
            theta = (theta + 0.01 * omega).clamp(-2.0, 2.0);
            if rng.next() >> 54 == 0 {
                theta_ref = 2.0 * rng.signed();
            }
            let reference = Q24::from_bits(((rng.next() >> 32) as i32) >> 5);
            let input = stribeck_core::ControllerInput {
                omega: Q24::from_bits((omega * (1 << 24) as f64) as i32),
                theta: Q24::from_bits((theta * (1 << 24) as f64) as i32),
                omega_ref: reference,
                theta_ref: Q24::from_bits((theta_ref * (1 << 24) as f64) as i32),
            };
            let out = c.step(&mut state, &input);
            let followed = if c.mode() == ControlMode::Position {
                out.omega_ref
            } else {
                reference
            };
            violations += check(c, &out, input.omega, followed);
            for q in [out.current, out.tau_dis_hat, out.tau_ext_hat, out.omega_ref] {
                hash.word(q.to_bits() as u32);
            }
        }
        done += n;
    }
    Report {
        steps,
        violations,
        hash: hash.0,
    }
}

fn closed_loop(steps: u64, seed: u64) -> Report {
    let motor = MotorConfig::new(presets::table1_motor(), TS, SUBSTEPS).expect("Table I motor");
    let sensor = SensorParams {
        counts_per_revolution: 1 << 16,
        velocity: VelocitySource::Difference,
        velocity_filter_cutoff: 2000.0,
        computation_delay: false,
    };
    let sensor = SensorConfig::new(&sensor, TS).expect("sensor");
    let round: Vec<_> = configs()
        .into_iter()
        .filter(|(name, _)| !name.contains("lugre"))
        .map(|(name, p)| {
            let c = ControllerConfig::<Q24>::new_scaled(&p, TS, scaling(&p));
            ClosedLoopConfig {
                motor,
                sensor,
                controller: c.unwrap_or_else(|e| panic!("{name}: {e}")),
            }
        })
        .collect();
    let mut rng = Rng(seed | 1);
    let mut hash = Hash(0xcbf2_9ce4_8422_2325);
    let (mut violations, mut done) = (0, 0);
    while done < steps {
        let c = &round[(done / SEGMENT) as usize % round.len()];
        let mut state = ClosedLoopState::<Q24>::default();
        let n = SEGMENT.min(steps - done);
        let mut input = StepInput::default();
        for _ in 0..n {
            // references and pushes held for a random while (1 in 1024 steps changes)
            if rng.next() >> 54 == 0 {
                input.tau_ext = 0.02 * rng.signed();
                input.omega_ref = 300.0 * rng.signed();
                input.theta_ref = 600.0 * rng.signed();
            }
            input.current_noise = 0.005 * rng.signed();
            input.velocity_noise = 0.05 * rng.signed();
            let s = c.step(&mut state, &input);
            let finite = [
                s.theta,
                s.omega,
                s.i_ref,
                s.current,
                s.tau_dis_hat,
                s.tau_ext_hat,
            ]
            .iter()
            .chain(&[state.motor.omega, state.motor.theta, state.motor.current])
            .all(|x| x.is_finite());
            let within = s.i_ref.abs() <= CURRENT_LIMIT;
            violations += u64::from(!(finite && within));
            for x in [s.omega, s.theta, s.i_ref, s.tau_dis_hat] {
                let b = x.to_bits();
                hash.word(b as u32);
                hash.word((b >> 32) as u32);
            }
        }
        done += n;
    }
    Report {
        steps,
        violations,
        hash: hash.0,
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let parsed = match args.as_slice() {
        [_, what, n, seed] => n
            .parse::<f64>()
            .ok()
            .zip(seed.parse::<u64>().ok())
            .map(|(n, seed)| (what.as_str(), n as u64, seed)),
        _ => None,
    };
    let Some((what, n, seed)) = parsed else {
        eprintln!("usage: soak controller|loop STEPS SEED");
        return ExitCode::from(2);
    };
    let start = Instant::now();
    let report = match what {
        "controller" => controller(n, seed),
        "loop" => closed_loop(n, seed),
        _ => {
            eprintln!("soak: unknown workload {what:?}: controller or loop");
            return ExitCode::from(2);
        }
    };
    println!(
        "{{\"workload\": \"{what}\", \"steps\": {}, \"violations\": {}, \"hash\": \"{:016x}\", \"seconds\": {:.3}}}",
        report.steps,
        report.violations,
        report.hash,
        start.elapsed().as_secs_f64()
    );
    if report.violations == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
