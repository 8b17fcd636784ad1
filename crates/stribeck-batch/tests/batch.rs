//! The batch against single runs of the core: bit-identical traces and
//! metrics, whatever the thread count.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use stribeck_batch::{simulate, BatchError, Field, Job, MetricOptions, Overrides, Recording};
use stribeck_core::*;

const TS: f64 = 1e-4;

fn params() -> (MotorParams, ControllerParams) {
    let pid = PidParams {
        kp: 0.05,
        ki: 0.5,
        kd: 0.0,
        derivative_filter: 0.0,
        integral_limit: f64::INFINITY,
    };
    let controller = ControllerParams {
        velocity_pid: pid,
        position_pid: pid,
        ..presets::table1_controller(ControlMode::None, Compensation::DobRtob)
    };
    (presets::table1_motor(), controller)
}

fn build(m: &MotorParams, c: &ControllerParams) -> Result<ClosedLoopConfig<f64>, ConfigError> {
    Ok(ClosedLoopConfig {
        motor: MotorConfig::new(*m, TS, 10)?,
        sensor: SensorConfig::new(&SensorParams::default(), TS)?,
        controller: ControllerConfig::new(c, TS)?,
    })
}

fn pulse(steps: usize) -> Vec<f64> {
    (0..steps)
        .map(|k| if (1000..2000).contains(&k) { 0.01 } else { 0.0 })
        .collect()
}

#[test]
fn every_motor_matches_its_single_run_on_any_thread_count() {
    let (motors, steps) = (7, 3000);
    let inertia: Vec<f64> = (0..motors).map(|m| 6e-5 + 1e-5 * m as f64).collect();
    let coulomb: Vec<f64> = (0..motors).map(|m| 0.003 + 4e-4 * m as f64).collect();
    let mut overrides = Overrides::new();
    overrides.push("motor.inertia", &inertia, motors).unwrap();
    overrides
        .push("observer.nominal_inertia", &inertia, motors)
        .unwrap();
    // resolved values: Coulomb and breakaway, both directions, plant and
    // model (what Python passes for `friction.coulomb` when the others follow it)
    for group in ["friction", "friction_model"] {
        for field in ["coulomb", "static", "coulomb_negative", "static_negative"] {
            let name = format!("{group}.{field}");
            overrides.push(&name, &coulomb, motors).unwrap();
        }
    }
    let (motor, controller) = params();
    let configure = |m: usize| {
        let (mut mp, mut cp) = (motor, controller);
        overrides.apply(m, &mut mp, &mut cp);
        build(&mp, &cp)
    };
    let tau = pulse(steps);
    let inputs = Inputs {
        tau_ext: Signal::Series(&tau),
        ..Inputs::default()
    };
    let fields: Vec<Field> = Field::ALL.to_vec();
    let mut previous: Option<Vec<Vec<f64>>> = None;
    for threads in [1, 2, 3] {
        let job = Job {
            motors,
            steps,
            inputs,
            per_motor: Default::default(),
            metrics: MetricOptions {
                ts: TS,
                at: Some(2500),
                settling_band: 0.02,
            },
            threads,
            on_divergence: stribeck_batch::OnDivergence::Stop,
            simd: stribeck_batch::SimdLevel::default(),
        };
        let mut out = vec![vec![f64::NAN; motors * steps]; fields.len()];
        let recording = Recording {
            fields: fields.clone(),
            rows: out.iter_mut().map(|v| v.as_mut_slice()).collect(),
        };
        let outcome = simulate(&job, configure, Some(recording)).unwrap();
        assert_eq!(outcome.threads, threads);
        for m in 0..motors {
            let config = configure(m).unwrap();
            let mut state = ClosedLoopState::default();
            let mut omega = Vec::new();
            let mut all = Vec::new();
            config
                .run(&mut state, steps, &inputs, |_, s| {
                    omega.push(s.omega);
                    all.push(*s);
                })
                .unwrap();
            let row = |j: usize| &out[j][m * steps..(m + 1) * steps];
            for (j, field) in fields.iter().enumerate() {
                let single: Vec<f64> = all.iter().map(|s| s.get(*field)).collect();
                assert_eq!(row(j), single.as_slice(), "motor {m} field {field:?}");
            }
            let metrics = outcome.metrics[m];
            assert_eq!(metrics.final_omega, *omega.last().unwrap());
            assert_eq!(metrics.omega_at, omega[2500]);
            let peak = omega.iter().fold(0.0_f64, |a, w| a.max(w.abs()));
            assert_eq!(metrics.peak_omega, peak);
            // a pulse on a compensated inertia: impulse/J, less the observer's lag
            let impulse = 0.01 * 1000.0 * TS;
            let ratio = metrics.final_omega / (impulse / inertia[m]);
            assert!((0.9..1.0).contains(&ratio), "motor {m}: {ratio}");
        }
        if let Some(p) = &previous {
            assert_eq!(p, &out);
        }
        previous = Some(out);
    }
}

#[test]
fn a_motor_that_cannot_be_built_is_named() {
    let (motor, controller) = params();
    let inertia = [9e-5, -1.0, 9e-5, -2.0, 9e-5];
    let mut overrides = Overrides::new();
    overrides.push("motor.inertia", &inertia, 5).unwrap();
    let job = Job {
        motors: 5,
        steps: 10,
        inputs: Inputs::default(),
        per_motor: Default::default(),
        metrics: MetricOptions::default(),
        threads: 2,
        on_divergence: stribeck_batch::OnDivergence::Stop,
        simd: stribeck_batch::SimdLevel::default(),
    };
    let err = simulate(
        &job,
        |m| {
            let (mut mp, mut cp) = (motor, controller);
            overrides.apply(m, &mut mp, &mut cp);
            build(&mp, &cp)
        },
        None,
    )
    .unwrap_err();
    match err {
        BatchError::Motor { motor, error } => {
            assert_eq!(motor, 1);
            assert_eq!(error.parameter, "motor.inertia");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn inputs_and_recordings_of_the_wrong_size_are_refused() {
    let (motor, controller) = params();
    let tau = vec![0.0; 9];
    let job = Job {
        motors: 2,
        steps: 10,
        inputs: Inputs {
            tau_ext: Signal::Series(&tau),
            ..Inputs::default()
        },
        per_motor: Default::default(),
        metrics: MetricOptions::default(),
        threads: 1,
        on_divergence: stribeck_batch::OnDivergence::Stop,
        simd: stribeck_batch::SimdLevel::default(),
    };
    let configure = |_| build(&motor, &controller);
    assert!(matches!(
        simulate(&job, configure, None),
        Err(BatchError::Input("tau_ext"))
    ));
    // a per-motor series needs motors x steps values
    let job = Job {
        inputs: Inputs::default(),
        ..job
    };
    for (rows, name) in [(&tau[..], "tau_ext"), (&[0.0; 20][..], "velocity_noise")] {
        let per_motor = stribeck_batch::MotorInputs {
            tau_ext: Some(if name == "tau_ext" { rows } else { &[0.0; 20] }),
            velocity_noise: (name == "velocity_noise").then_some(&[0.0; 21][..]),
            ..Default::default()
        };
        let job = Job { per_motor, ..job };
        assert!(matches!(
            simulate(&job, configure, None),
            Err(BatchError::Input(n)) if n == name
        ));
    }
    let mut short = vec![0.0; 19];
    let recording = Recording {
        fields: vec![Field::Omega],
        rows: vec![short.as_mut_slice()],
    };
    assert!(matches!(
        simulate(&job, configure, Some(recording)),
        Err(BatchError::Recording {
            expected: 20,
            found: 19
        })
    ));
}

/// Records `fields` of `motors` Table I motors (inertia spread) over the pulse.
fn recorded(fields: &[Field], motors: usize, steps: usize) -> Vec<Vec<f64>> {
    let inertia: Vec<f64> = (0..motors).map(|m| 6e-5 + 3e-6 * m as f64).collect();
    let mut overrides = Overrides::new();
    overrides.push("motor.inertia", &inertia, motors).unwrap();
    let (motor, controller) = params();
    let tau = pulse(steps);
    let job = Job {
        motors,
        steps,
        inputs: Inputs {
            tau_ext: Signal::Series(&tau),
            ..Inputs::default()
        },
        metrics: MetricOptions {
            ts: TS,
            at: None,
            settling_band: 0.02,
        },
        threads: 1,
        on_divergence: stribeck_batch::OnDivergence::Stop,
        simd: stribeck_batch::SimdLevel::default(),
        per_motor: Default::default(),
    };
    let mut out = vec![vec![f64::NAN; motors * steps]; fields.len()];
    let recording = Recording {
        fields: fields.to_vec(),
        rows: out.iter_mut().map(|v| v.as_mut_slice()).collect(),
    };
    let configure = |m: usize| {
        let (mut mp, mut cp) = (motor, controller);
        overrides.apply(m, &mut mp, &mut cp);
        build(&mp, &cp)
    };
    simulate(&job, configure, Some(recording)).unwrap();
    out
}

#[test]
fn a_subset_of_signals_is_bit_identical_to_the_same_signals_of_a_full_recording() {
    // 19 motors: a full group and a part one; 2345 steps: not a whole number of blocks
    let (motors, steps) = (19, 2345);
    let all = recorded(&Field::ALL, motors, steps);
    let subset = [
        Field::Z,
        Field::CoulombHat,
        Field::TauExt,
        Field::Omega,
        Field::ThetaMeas,
        Field::TauFric,
    ];
    let part = recorded(&subset, motors, steps);
    for (row, field) in part.iter().zip(subset) {
        let want = &all[field.index()];
        let same = row
            .iter()
            .zip(want)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "{}", field.name());
    }
}
