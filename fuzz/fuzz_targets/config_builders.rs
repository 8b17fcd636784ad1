//! Every config builder from arbitrary bytes: `Ok` or `Err`, never a panic.
//!
//! Each parameter is any f64 (NaN, infinities, subnormals, the edges of
//! f32 and Q7.24 often). An `Err` must name a parameter and render; an
//! `Ok` controller must survive one step from rest.
#![no_main]

use libfuzzer_sys::fuzz_target;
use stribeck_core::dob::DobConfig;
use stribeck_core::pid::PidConfig;
use stribeck_core::quantisation::coarse_gains;
use stribeck_core::{
    ConfigError, ControllerConfig, ControllerInput, ControllerState, Electrical, FrictionModel,
    LowpassConfig, MotorConfig, MotorParams, ObserverParams, RtobConfig, Scalar, Scaling,
    SensorConfig, SensorParams, VelocitySource, Q24,
};
use stribeck_fuzz::{non_finite, Reader};

fn named<T>(built: Result<T, ConfigError>) -> Option<T> {
    match built {
        Ok(value) => Some(value),
        Err(e) => {
            assert!(!e.parameter.is_empty() && !e.allowed.is_empty(), "{e:?}");
            assert!(!e.to_string().is_empty());
            None
        }
    }
}

fn controller<T: Scalar>(params: &stribeck_core::ControllerParams, ts: f64, scaling: Scaling) {
    if let Some(c) = named(ControllerConfig::<T>::new_scaled(params, ts, scaling)) {
        let mut state = ControllerState::<T>::default();
        let out = c.step(&mut state, &ControllerInput::default());
        assert!(non_finite(&out).is_none(), "{out:?}");
    }
}

const PID_NAMES: stribeck_core::pid::PidNames = stribeck_core::pid::PidNames {
    kp: "kp",
    ki: "ki",
    kd: "kd",
    derivative_filter: "derivative_filter",
    integral_limit: "integral_limit",
};

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(data);
    let ts = if r.flag() {
        r.any_f64()
    } else {
        stribeck_fuzz::PERIOD
    };
    let params = r.any_controller();
    let scaling = if r.flag() {
        Scaling {
            omega: r.any_f64(),
            theta: r.any_f64(),
            current: r.any_f64(),
            torque: r.any_f64(),
        }
    } else {
        let ranges = [r.any_f64(), r.any_f64(), r.any_f64(), r.any_f64()];
        named(Scaling::from_ranges(
            ranges[0], ranges[1], ranges[2], ranges[3],
        ))
        .unwrap_or(Scaling::SI)
    };
    controller::<f64>(&params, ts, Scaling::SI);
    controller::<f32>(&params, ts, Scaling::SI);
    controller::<Q24>(&params, ts, scaling);
    controller::<f32>(&params, ts, scaling);
    if let Some(gains) = named(coarse_gains::<Q24>(&params, ts, scaling)) {
        for g in gains {
            let _ = (g.relative_error(), g.rounds_to_zero());
        }
    }

    let electrical = match r.byte() % 3 {
        0 => Electrical::IdealCurrent,
        1 => Electrical::CurrentLag {
            time_constant: r.any_f64(),
        },
        _ => Electrical::Voltage {
            resistance: r.any_f64(),
            inductance: r.any_f64(),
            back_emf_constant: r.any_f64(),
            current_loop_bandwidth: r.any_f64(),
            supply_voltage: r.any_f64(),
        },
    };
    let motor = MotorParams {
        inertia: r.any_f64(),
        torque_constant: r.any_f64(),
        electrical,
        friction: r.any_friction(),
    };
    let substeps = r.u32() % 20_000;
    named(MotorConfig::new(motor, ts, substeps));
    let sensor = SensorParams {
        counts_per_revolution: r.u32(),
        velocity: r.pick(&[VelocitySource::Ideal, VelocitySource::Difference]),
        velocity_filter_cutoff: r.any_f64(),
        computation_delay: r.flag(),
    };
    named(SensorConfig::new(&sensor, ts));

    // The parts on their own, in every number type.
    let (cutoff, band) = (r.any_f64(), r.any_f64());
    let method = r.method();
    named(LowpassConfig::<Q24>::new("cutoff", cutoff, ts, method));
    named(LowpassConfig::<f32>::new("cutoff", cutoff, ts, method));
    named(PidConfig::<Q24>::new(&params.velocity_pid, ts, &PID_NAMES));
    named(PidConfig::<f32>::new(&params.position_pid, ts, &PID_NAMES));
    let observer = ObserverParams {
        cutoff,
        method,
        ..params.observer
    };
    named(DobConfig::<Q24>::new_scaled(
        &observer, ts, "cutoff", &scaling,
    ));
    named(DobConfig::<f32>::new(&observer, ts, "cutoff"));
    named(FrictionModel::<Q24>::new_scaled(
        &params.friction_model,
        band,
        &scaling,
    ));
    named(RtobConfig::<Q24>::new_scaled(&observer, ts, &scaling));
    named(FrictionModel::<f32>::new(&motor.friction, band));
});
