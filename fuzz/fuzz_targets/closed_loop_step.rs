//! The closed-loop step (plant, sensor, controller) in f64, f32 and Q7.24.
//!
//! Any input at all (NaN, infinities, 1e308 torques): never a panic, and the
//! controller's state stays free of NaN and infinity whatever the plant does.
//! Inputs within physical bounds (|tau_ext| <= 0.1 N*m, |omega_ref| <= 500
//! rad/s, ...): nothing anywhere is NaN or infinite, plant included.
#![no_main]

use libfuzzer_sys::fuzz_target;
use stribeck_core::presets;
use stribeck_core::{
    ClosedLoopConfig, ClosedLoopState, ControllerConfig, Electrical, MotorConfig, Scalar, Scaling,
    SensorConfig, SensorParams, StepInput, VelocitySource, Q24,
};
use stribeck_fuzz::{non_finite, q_scaling, Reader, PERIOD};

struct Run<T: Scalar> {
    config: ClosedLoopConfig<T>,
    state: ClosedLoopState<T>,
}

impl<T: Scalar> Run<T> {
    fn new(
        motor: MotorConfig,
        sensor: SensorConfig,
        params: &stribeck_core::ControllerParams,
        scaling: Scaling,
    ) -> Option<Self> {
        let controller = ControllerConfig::new_scaled(params, PERIOD, scaling).ok()?;
        Some(Self {
            config: ClosedLoopConfig {
                motor,
                sensor,
                controller,
            },
            state: ClosedLoopState::default(),
        })
    }

    fn step(&mut self, input: &StepInput, bounded: bool) {
        let sample = self.config.step(&mut self.state, input);
        let limit = self.config.controller.current_limit();
        let command = self.state.controller.current;
        assert!(command <= limit && command >= -limit, "{command:?}");
        // what the controller puts out is finite whatever the plant does
        let out = [
            sample.i_ref,
            sample.tau_dis_hat,
            sample.tau_ext_hat,
            sample.p,
            sample.i,
        ];
        assert!(
            out.iter().all(|x| x.is_finite()),
            "{sample:?} after {input:?}"
        );
        if bounded {
            let plant = [
                sample.theta,
                sample.omega,
                sample.current,
                sample.omega_meas,
            ];
            assert!(
                plant.iter().all(|x| x.is_finite()),
                "{sample:?} after {input:?}"
            );
        }
    }

    /// Every float in the state (its Debug rendering: slow, so not every step).
    fn check_state(&self, bounded: bool) {
        if let Some(what) = non_finite(&self.state.controller) {
            panic!("{what} in the controller {:?}", self.state.controller);
        }
        if let (true, Some(what)) = (bounded, non_finite(&self.state)) {
            panic!("{what} in {:?}", self.state);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(data);
    let motor = match r.byte() % 4 {
        0 => presets::table1_motor(),
        1 => presets::hardware_realistic_motor(),
        2 => presets::lugre_table1_motor(),
        _ => stribeck_core::MotorParams {
            electrical: Electrical::CurrentLag {
                time_constant: 2e-4,
            },
            ..presets::table1_motor()
        },
    };
    let Ok(motor) = MotorConfig::new(motor, PERIOD, r.pick(&[1, 10, presets::SUBSTEPS])) else {
        return;
    };
    let sensor = SensorParams {
        counts_per_revolution: r.pick(&[0, 4096, 1 << 20]),
        velocity: r.pick(&[VelocitySource::Ideal, VelocitySource::Difference]),
        velocity_filter_cutoff: r.pick(&[0.0, 1000.0]),
        computation_delay: r.flag(),
    };
    let Ok(sensor) = SensorConfig::new(&sensor, PERIOD) else {
        return;
    };
    let params = r.plausible_controller();
    let bounded = r.flag();
    let (Some(mut a), Some(mut b), Some(mut c)) = (
        Run::<f64>::new(motor, sensor, &params, Scaling::SI),
        Run::<f32>::new(motor, sensor, &params, Scaling::SI),
        Run::<Q24>::new(motor, sensor, &params, q_scaling(&params)),
    ) else {
        return;
    };
    let mut steps = 0;
    while !r.is_empty() && steps < 512 {
        steps += 1;
        let repeat = 1 + (r.byte() >> 5) as usize * 4;
        let input = if bounded {
            StepInput {
                tau_ext: r.decimal(1).clamp(-0.1, 0.1),
                omega_ref: r.decimal(3).clamp(-500.0, 500.0),
                theta_ref: r.decimal(3),
                current_noise: r.decimal(0).clamp(-0.1, 0.1),
                velocity_noise: r.decimal(0),
            }
        } else {
            StepInput {
                tau_ext: r.any_f64(),
                omega_ref: r.any_f64(),
                theta_ref: r.any_f64(),
                current_noise: r.any_f64(),
                velocity_noise: r.any_f64(),
            }
        };
        for _ in 0..repeat {
            a.step(&input, bounded);
            b.step(&input, bounded);
            c.step(&input, bounded);
        }
        if steps & 31 == 0 {
            a.check_state(bounded);
            b.check_state(bounded);
            c.check_state(bounded);
        }
    }
    a.check_state(bounded);
    b.check_state(bounded);
    c.check_state(bounded);
});
