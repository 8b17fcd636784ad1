//! Runs checked per chunk (`stribeck_batch::guard`): bit-identical to an
//! unbroken run, stopped by the cancel flag, and a diverging plant named
//! with its exact first out-of-range sample, through the lane kernel and
//! through the scalar group loop alike.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use stribeck_batch::guard::{self, Cancel, Stop, STATE_LIMIT};
use stribeck_batch::{kernel, simulate_with, BatchError, Job, MetricOptions, Overrides};
use stribeck_core::*;

const TS: f64 = 1e-4;

/// Table I in a velocity loop with proportional gain `kp` and no current limit.
fn velocity(kp: f64, substeps: u32) -> ClosedLoopConfig<f64> {
    let pid = PidParams {
        kp,
        ki: 0.0,
        kd: 0.0,
        derivative_filter: 0.0,
        integral_limit: f64::INFINITY,
    };
    let controller = ControllerParams {
        velocity_pid: pid,
        position_pid: pid,
        current_limit: f64::INFINITY,
        ..presets::table1_controller(ControlMode::Velocity, Compensation::DobRtob)
    };
    ClosedLoopConfig {
        motor: MotorConfig::new(presets::table1_motor(), TS, substeps).unwrap(),
        sensor: SensorConfig::new(&SensorParams::default(), TS).unwrap(),
        controller: ControllerConfig::new(&controller, TS).unwrap(),
    }
}

/// The first sample whose plant state is out of range, stepping by hand.
fn oracle(config: &ClosedLoopConfig<f64>, inputs: &Inputs<'_>, steps: usize) -> Option<usize> {
    let mut state = ClosedLoopState::default();
    (0..steps).find_map(|k| {
        config.step(&mut state, &inputs.at(k));
        let m = state.motor;
        let out = [m.theta, m.omega, m.current]
            .iter()
            .any(|x| x.is_nan() || x.abs() > STATE_LIMIT);
        out.then_some(k + 1)
    })
}

fn job(motors: usize, steps: usize, inputs: Inputs<'_>, threads: usize) -> Job<'_> {
    Job {
        motors,
        steps,
        inputs,
        per_motor: Default::default(),
        metrics: MetricOptions::default(),
        threads,
        on_divergence: stribeck_batch::OnDivergence::Stop,
        simd: stribeck_batch::SimdLevel::default(),
    }
}

#[test]
fn a_chunked_run_is_bit_identical_to_an_unbroken_one() {
    let reference: Vec<f64> = (0..20_000).map(|k| (k as f64 * 1e-3).sin()).collect();
    for substeps in [10, 100, 3000] {
        // Three chunks and a part of one.
        let steps = 3 * guard::chunk(substeps, 1) + 7;
        let inputs = Inputs {
            omega_ref: Signal::Series(&reference[..steps]),
            ..Inputs::default()
        };
        let config = velocity(0.01, substeps);
        let (mut whole, mut chunked) = (Vec::new(), Vec::new());
        let mut state = ClosedLoopState::default();
        config
            .run(&mut state, steps, &inputs, |_, s| {
                whole.push(s.omega.to_bits())
            })
            .unwrap();
        guard::run(&config, steps, &inputs, &Cancel::new(), |_, s| {
            chunked.push(s.omega.to_bits())
        })
        .unwrap();
        assert_eq!(whole, chunked, "substeps = {substeps}");
    }
}

#[test]
fn samples_stepped_into_the_recorder_are_the_unbroken_runs_bit_for_bit() {
    use stribeck_batch::record::{Rows, SampleRecorder};
    // stribeck.simulate's loop: each step writes its sample into the
    // recorder's block (`step_into`); oracle: the core's own run, every
    // signal. Lengths: under a block (204 samples), a block and one, blocks
    // and chunks and a part of each.
    let reference: Vec<f64> = (0..20_000).map(|k| (k as f64 * 1e-3).sin()).collect();
    let subsets: [&[Field]; 3] = [
        &Field::ALL,
        &[
            Field::Omega,
            Field::IRef,
            Field::TauDisHat,
            Field::TauExtHat,
        ],
        &[Field::Z, Field::Theta, Field::CoulombHat],
    ];
    for steps in [1, 203, 205, 2 * guard::chunk(10, 1) + 3] {
        let inputs = Inputs {
            omega_ref: Signal::Series(&reference[..steps]),
            ..Inputs::default()
        };
        let config = velocity(0.01, 10);
        let mut whole = Vec::new();
        config
            .run(&mut ClosedLoopState::default(), steps, &inputs, |_, s| {
                whole.push(*s)
            })
            .unwrap();
        for fields in subsets {
            let mut out = vec![vec![f64::NAN; steps]; fields.len()];
            let mut rows: Vec<&mut [f64]> = out.iter_mut().map(|r| r.as_mut_slice()).collect();
            let mut recorder = SampleRecorder::<1>::new(Rows::new(fields, &mut rows, 1, steps));
            guard::run_with(&config, steps, &inputs, &Cancel::new(), |k, state| {
                recorder.push_with(|s| config.step_into(state, &inputs.at(k), s))
            })
            .unwrap();
            recorder.flush();
            for (row, field) in out.iter().zip(fields) {
                let want: Vec<u64> = whole.iter().map(|s| s.get(*field).to_bits()).collect();
                let got: Vec<u64> = row.iter().map(|v| v.to_bits()).collect();
                assert_eq!(
                    got,
                    want,
                    "{} of {} signals, {steps} steps",
                    field.name(),
                    fields.len()
                );
            }
        }
    }
}

#[test]
fn a_cancelled_run_stops_at_its_first_check() {
    let config = velocity(0.01, 10);
    let cancel = Cancel::new();
    cancel.request();
    let mut seen = 0;
    let stop = guard::run(&config, 1 << 30, &Inputs::default(), &cancel, |_, _| {
        seen += 1
    });
    assert_eq!(stop, Err(Stop::Cancelled));
    assert_eq!(seen, guard::chunk(10, 1));
    let batch = simulate_with(
        &job(40, 1 << 30, Inputs::default(), 2),
        |_| Ok::<_, ConfigError>(config),
        None,
        &cancel,
    );
    assert!(matches!(batch, Err(BatchError::Cancelled)));
}

#[test]
fn an_unstable_loop_is_named_with_its_exact_step() {
    // kp = 1e3 A per rad/s: the loop gain per period is about -147.
    let unstable = velocity(1e3, 10);
    let inputs = Inputs {
        omega_ref: Signal::Constant(1.0),
        ..Inputs::default()
    };
    let steps = 5000;
    let first = oracle(&unstable, &inputs, steps).unwrap();
    assert!(first > 1 && first < 100, "{first}");
    let stop = guard::run(&unstable, steps, &inputs, &Cancel::new(), |_, _| {});
    assert_eq!(stop, Err(Stop::Diverged { step: first }));
    // Motors 0..40 are stable but for 23 and 37; with an ideal current
    // plant with static friction, LuGre friction and the LuGre observer, or
    // adaptation, the group of 23 takes the lane kernel, limited to
    // `SimdLevel::Scalar` the scalar group loop, and each names motor 23 and
    // its exact step.
    let mut kp = vec![0.01; 40];
    kp[23] = 1e3;
    kp[37] = 1e3;
    let mut overrides = Overrides::new();
    overrides.push("velocity_pid.kp", &kp, 40).unwrap();
    for variant in Variant::ALL {
        let build = table1_velocity(&overrides, variant);
        let group: Vec<_> = (16..32).map(|m| build(m).unwrap()).collect();
        assert_eq!(
            stribeck_batch::kernel::takes_at(&group, variant.simd()),
            variant != Variant::ScalarLoop && kernel::available()
        );
        let first = oracle(&build(23).unwrap(), &inputs, steps).unwrap();
        for threads in [1, 2] {
            match simulate_with(
                &Job {
                    simd: variant.simd(),
                    ..job(40, steps, inputs, threads)
                },
                &build,
                None,
                &Cancel::new(),
            ) {
                Err(BatchError::Diverged { motor, step }) => {
                    assert_eq!((motor, step), (23, first), "{variant:?}")
                }
                other => panic!("{other:?}"),
            }
        }
    }
}

#[test]
fn with_on_divergence_nan_the_diverged_motors_are_nan_and_the_others_unchanged() {
    // Motors 0..40, unstable 23 and 37 (as above): in NaN mode the batch runs
    // to its end, those two have NaN metrics and NaN samples from their first
    // out-of-range one on, and every other motor is bit for bit what a batch
    // of stable motors gives it (through the kernel and the scalar loop).
    let inputs = Inputs {
        omega_ref: Signal::Constant(1.0),
        ..Inputs::default()
    };
    // (the unstable motors leave the range at step 14; 1000 steps are more
    // than two of the kernel's chunks, so NaN mode runs on past a check)
    let (motors, steps) = (40, 1000);
    for variant in Variant::ALL {
        let mut kp = vec![0.01; motors];
        kp[23] = 1e3;
        kp[37] = 1e3;
        let all_stable = vec![0.01; motors];
        let (mut mixed_overrides, mut stable_overrides) = (Overrides::new(), Overrides::new());
        mixed_overrides
            .push("velocity_pid.kp", &kp, motors)
            .unwrap();
        stable_overrides
            .push("velocity_pid.kp", &all_stable, motors)
            .unwrap();
        let stable = table1_velocity(&stable_overrides, variant);
        let mixed = table1_velocity(&mixed_overrides, variant);
        let first = oracle(&mixed(23).unwrap(), &inputs, steps).unwrap();
        let fields = vec![stribeck_batch::Field::Omega];
        let run = |build: &(dyn Fn(usize) -> Result<ClosedLoopConfig<f64>, ConfigError> + Sync),
                   mode| {
            let mut row = vec![0.0; motors * steps];
            let recording = stribeck_batch::Recording {
                fields: fields.clone(),
                rows: vec![row.as_mut_slice()],
            };
            let job = Job {
                on_divergence: mode,
                simd: variant.simd(),
                ..job(motors, steps, inputs, 2)
            };
            let outcome = simulate_with(&job, build, Some(recording), &Cancel::new()).unwrap();
            (outcome.metrics, row)
        };
        let (clean, clean_row) = run(&stable, stribeck_batch::OnDivergence::Nan);
        let (metrics, row) = run(&mixed, stribeck_batch::OnDivergence::Nan);
        for m in 0..motors {
            let own = &row[m * steps..(m + 1) * steps];
            if m == 23 || m == 37 {
                assert!(metrics[m].values().iter().all(|x| x.is_nan()), "motor {m}");
                assert!(own[first..].iter().all(|x| x.is_nan()), "motor {m}");
                assert!(own[..first].iter().all(|x| x.is_finite()), "motor {m}");
            } else {
                let bits = |v: [f64; 9]| v.map(f64::to_bits);
                assert_eq!(
                    bits(metrics[m].values()),
                    bits(clean[m].values()),
                    "motor {m}"
                );
                let clean_own = &clean_row[m * steps..(m + 1) * steps];
                assert!(own
                    .iter()
                    .zip(clean_own)
                    .all(|(a, b)| a.to_bits() == b.to_bits()));
            }
        }
        // The default still stops the batch.
        let job = Job {
            simd: variant.simd(),
            ..job(motors, steps, inputs, 1)
        };
        assert!(matches!(
            simulate_with(&job, &mixed, None, &Cancel::new()),
            Err(BatchError::Diverged { motor: 23, .. })
        ));
    }
}

/// The plants and controllers the guard is checked on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Variant {
    /// Ideal current source, static friction, `dob_rtob` (the lane kernel).
    Static,
    /// LuGre friction and the LuGre observer (the lane kernel too).
    LugreObserver,
    /// `model` compensation with online adaptation (the lane kernel as well).
    Adapting,
    /// [`Variant::Static`] on the scalar group loop (`SimdLevel::Scalar`).
    ScalarLoop,
}

impl Variant {
    const ALL: [Self; 4] = [
        Self::Static,
        Self::LugreObserver,
        Self::Adapting,
        Self::ScalarLoop,
    ];

    /// The SIMD level its batches may use.
    fn simd(self) -> stribeck_batch::SimdLevel {
        match self {
            Self::ScalarLoop => stribeck_batch::SimdLevel::Scalar,
            _ => stribeck_batch::SimdLevel::default(),
        }
    }
}

/// Table I in a velocity loop without a current limit, with `overrides`,
/// as `variant` has it.
fn table1_velocity<'a>(
    overrides: &'a Overrides<'a>,
    variant: Variant,
) -> impl Fn(usize) -> Result<ClosedLoopConfig<f64>, ConfigError> + Sync + 'a {
    move |m| {
        let mut motor = presets::table1_motor();
        if variant == Variant::LugreObserver {
            motor.friction.lugre = Some(Lugre {
                bristle_stiffness: 50.0,
                bristle_damping: 0.05,
            });
        }
        let compensation = match variant {
            Variant::Static | Variant::ScalarLoop => Compensation::DobRtob,
            Variant::LugreObserver => Compensation::Lugre,
            Variant::Adapting => Compensation::Model,
        };
        let mut controller = ControllerParams {
            current_limit: f64::INFINITY,
            friction_model: motor.friction,
            adaptation: (variant == Variant::Adapting).then_some(AdaptationParams {
                memory: 0.05,
                band: 0.5,
                speed: 5.0,
            }),
            ..presets::table1_controller(ControlMode::Velocity, compensation)
        };
        overrides.apply(m, &mut motor, &mut controller);
        Ok(ClosedLoopConfig {
            motor: MotorConfig::new(motor, TS, 10)?,
            sensor: SensorConfig::new(&SensorParams::default(), TS)?,
            controller: ControllerConfig::<f64>::new(&controller, TS)?,
        })
    }
}
