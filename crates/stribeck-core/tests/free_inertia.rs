//! The paper's free-inertia experiment (Figs. 10-11) through the Rust API alone.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code may panic

use stribeck_core::*;

const J: f64 = presets::INERTIA;
const KT: f64 = presets::TORQUE_CONSTANT;
const TC: f64 = presets::COULOMB;
const TS: f64 = 1e-4;

fn table1<T: Scalar>(compensation: Compensation, scaling: Scaling) -> ClosedLoopConfig<T> {
    let controller = presets::table1_controller(ControlMode::None, compensation);
    ClosedLoopConfig {
        motor: MotorConfig::new(presets::table1_motor(), TS, 10).unwrap(),
        sensor: SensorConfig::new(&SensorParams::default(), TS).unwrap(),
        controller: ControllerConfig::new_scaled(&controller, TS, scaling).unwrap(),
    }
}

/// Speed trace of a 0.01 N*m, 0.1 s pulse starting at t = 0.
fn pulse_run<T: Scalar>(compensation: Compensation, steps: usize, scaling: Scaling) -> Vec<f64> {
    let config = table1::<T>(compensation, scaling);
    let tau: Vec<f64> = (0..steps)
        .map(|k| if k < 1000 { 0.01 } else { 0.0 })
        .collect();
    let inputs = Inputs {
        tau_ext: Signal::Series(&tau),
        ..Inputs::default()
    };
    let mut omega = Vec::with_capacity(steps);
    let mut state = ClosedLoopState::default();
    config
        .run(&mut state, steps, &inputs, |_, s| omega.push(s.omega))
        .unwrap();
    omega
}

/// The largest gap between two speed traces, and the first trace's peak.
fn gap(a: &[f64], b: &[f64]) -> (f64, f64) {
    let peak = a.iter().fold(0.0_f64, |m, w| m.max(w.abs()));
    let worst = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    (worst, peak)
}

#[test]
fn dob_rtob_leaves_the_rotor_at_impulse_over_inertia() {
    let omega = pulse_run::<f64>(Compensation::DobRtob, 30_000, Scaling::SI);
    let free = 0.001 / J;
    let after = omega[3000];
    assert!((after / free - 1.0).abs() < 0.03, "{after} vs {free}");
    let drift = omega[3000..]
        .iter()
        .map(|w| (w - after).abs())
        .fold(0.0, f64::max);
    assert!(drift < 0.005 * after);
}

#[test]
fn without_compensation_the_rotor_stops() {
    let omega = pulse_run::<f64>(Compensation::None, 5_000, Scaling::SI);
    let end = omega[1000];
    let stop = omega[1000..].iter().position(|&w| w == 0.0).unwrap() as f64 * TS;
    assert!(stop <= end * J / TC + TS);
}

#[test]
fn f32_controller_stays_within_its_bound_of_f64() {
    let a = pulse_run::<f64>(Compensation::DobRtob, 20_000, Scaling::SI);
    let b = pulse_run::<f32>(Compensation::DobRtob, 20_000, Scaling::SI);
    let (worst, peak) = gap(&a, &b);
    assert!(worst < 1e-4 * peak, "{worst}");
}

#[test]
fn a_mismatched_series_is_refused_not_read_past() {
    let config = table1::<f64>(Compensation::None, Scaling::SI);
    let short = [0.0; 3];
    let inputs = Inputs {
        omega_ref: Signal::Series(&short),
        ..Inputs::default()
    };
    let mut state = ClosedLoopState::default();
    let err = config.run(&mut state, 10, &inputs, |_, _| {}).unwrap_err();
    assert_eq!(err, "omega_ref");
}

#[test]
fn q24_controller_stays_within_half_a_percent_of_f64() {
    let scaling = Scaling::from_ranges(300.0, 1000.0, 2.0, KT).unwrap();
    let a = pulse_run::<f64>(Compensation::DobRtob, 50_000, Scaling::SI);
    let b = pulse_run::<Q24>(Compensation::DobRtob, 50_000, scaling);
    let (worst, peak) = gap(&a, &b);
    assert!(worst < 5e-3 * peak, "{worst} of {peak}");
}

#[test]
fn si_scaling_changes_nothing_in_f64() {
    let scaled = Scaling {
        omega: 100.0,
        theta: 10.0,
        current: 2.0,
        torque: 0.25,
    };
    let a = pulse_run::<f64>(Compensation::DobRtob, 10_000, Scaling::SI);
    let b = pulse_run::<f64>(Compensation::DobRtob, 10_000, scaled);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
}
