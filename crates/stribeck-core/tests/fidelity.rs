//! Fixed-point fidelity and float robustness of the controller.
//!
//! - the Q7.24 integrator keeps increments below one LSB (oracle: the exact
//!   sum in f64) and its gain keeps its precision ([`FixedGain`] against the
//!   exact value);
//! - [`coarse_gains`] lists exactly the coefficients whose Q7.24 value is
//!   zero or more than 1 % off (oracle: rounding by hand);
//! - f32 and f64 controllers stay finite for every finite or infinite input,
//!   and a NaN input holds the last command without touching the state.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // test code may panic

use core::f64::consts::TAU;

use stribeck_core::fixed::FixedGain;
use stribeck_core::pid::{PidNames, PidOutput};
use stribeck_core::presets::{table1_controller, CURRENT_LIMIT, TORQUE_CONSTANT, TS};
use stribeck_core::quantisation::{coarse_gains, MAX_RELATIVE_ERROR};
use stribeck_core::*;

const NAMES: PidNames = PidNames {
    kp: "kp",
    ki: "ki",
    kd: "kd",
    derivative_filter: "tau",
    integral_limit: "ilim",
};

fn q_scaling() -> Scaling {
    Scaling::from_ranges(
        3000.0 * TAU / 60.0,
        100.0 * TAU,
        CURRENT_LIMIT,
        TORQUE_CONSTANT,
    )
    .unwrap()
}

#[test]
fn q24_integrator_keeps_increments_below_one_lsb() {
    // Ki*ts*e = 0.3 LSB of Q7.24 per step: rounding each step would give 0.
    let lsb = Q24::resolution();
    for per_step in [0.3 * lsb, -0.3 * lsb, 0.01 * lsb, 7.7 * lsb] {
        let error = 0.25f64.copysign(per_step);
        let params = PidParams {
            ki: per_step / error / TS,
            ..PidParams::off()
        };
        let pid = PidConfig::<Q24>::new(&params, TS, &NAMES).unwrap();
        let mut state = PidState::default();
        let (e, r) = (Q24::from_f64(error), Q24::ZERO);
        let mut out = PidOutput::default();
        let steps = 20_000;
        for _ in 0..steps {
            out = pid.step(&mut state, e, r, Q24::ZERO, Q24::from_f64(100.0));
        }
        let PidOutput { i, .. } = out;
        let exact = steps as f64 * per_step;
        assert!(
            (i.to_f64() - exact).abs() <= 1.0 * lsb,
            "{per_step:e}: {} against {exact:e}",
            i.to_f64()
        );
    }
}

#[test]
fn integral_gains_keep_thirty_bits_at_any_magnitude() {
    for &value in &[1e-12, 3.3e-9, -1.57e-6, 0.0157, 0.99, -5.0, 127.0] {
        let g = FixedGain::<24>::from_f64(value);
        let relative = (g.to_f64() - value).abs() / value.abs();
        // the mantissa holds at least 30 significant bits unless the extra
        // fraction bits run out (values below 2^-18)
        let bound = if value.abs() >= 2f64.powi(-18) {
            2f64.powi(-30)
        } else {
            0.5 * 2f64.powi(-48) / value.abs()
        };
        assert!(relative <= bound, "{value}: {relative:e} > {bound:e}");
    }
    assert_eq!(FixedGain::<24>::from_f64(f64::NAN).to_f64(), 0.0);
    assert_eq!(FixedGain::<24>::from_f64(1e9).mantissa, i32::MAX);
}

/// Rounds as Q7.24 does, by hand: the oracle of the fidelity check.
fn q24_relative_error(x: f64) -> f64 {
    let held = (x * 16_777_216.0).round() / 16_777_216.0;
    (held - x).abs() / x.abs()
}

#[test]
fn coarse_gains_lists_what_q24_rounds_away_and_nothing_else() {
    let mut params = table1_controller(ControlMode::Velocity, Compensation::DobRtob);
    let s = q_scaling();
    let gain = s.omega / s.current; // kp in per-unit: A/(rad/s) * unit
    for (kp, listed) in [
        (0.01, false),
        (1e-9 / gain, true),   // rounds to zero
        (2.3e-6 / gain, true), // 38.6 LSB: 1.1 % off
        (4.0e-5 / gain, false),
    ] {
        params.velocity_pid.kp = kp;
        let found: Vec<_> = coarse_gains::<Q24>(&params, TS, s).unwrap().collect();
        let kp_listed = found.iter().find(|g| g.parameter == "velocity_pid.kp");
        let expected = q24_relative_error(kp * gain) > MAX_RELATIVE_ERROR;
        assert_eq!(expected, listed, "the oracle agrees with the table");
        assert_eq!(kp_listed.is_some(), listed, "kp = {kp:e}: {found:?}");
        if let Some(g) = kp_listed {
            assert!((g.exact - kp * gain).abs() <= 1e-15 * g.exact.abs());
            assert_eq!(g.relative_error(), q24_relative_error(kp * gain));
            assert_eq!(g.rounds_to_zero(), g.held == 0.0);
        }
        // the other coefficients of Table I are held well in Q7.24, and the
        // sub-LSB integrator gain (Ki*ts = 1.6e-6 per unit) with them
        assert!(
            found.iter().all(|g| g.parameter == "velocity_pid.kp"),
            "{found:?}"
        );
    }
    // nothing is coarse in floats
    params.velocity_pid.kp = 1e-9;
    assert_eq!(
        coarse_gains::<f32>(&params, TS, Scaling::SI)
            .unwrap()
            .count(),
        0
    );
}

/// Inputs that break a float controller that does not saturate.
const HOSTILE: [f64; 9] = [
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e39, // finite in f64, inf in f32
    -1e39,
    f64::MAX,
    3.4e38,
    -3.4e38,
    1e300,
    -1e12,
];

fn finite_state<T: Scalar>(state: &ControllerState<T>) -> bool {
    // Every number in the Debug text, as a token (field names hold "inf" too).
    let text = format!("{state:?}");
    text.split(|c: char| !(c.is_alphanumeric() || c == '.' || c == '-'))
        .all(|token| !matches!(token, "NaN" | "inf" | "-inf"))
}

/// `nan_holds`: whether the number type can hold a NaN at all.
fn robust<T: Scalar>(scaling: Scaling, nan_holds: bool) {
    for mode in [
        ControlMode::None,
        ControlMode::Velocity,
        ControlMode::Position,
    ] {
        for compensation in [
            Compensation::DobRtob,
            Compensation::Dob,
            Compensation::Model,
            Compensation::Lugre,
        ] {
            let mut params = table1_controller(mode, compensation);
            // the low-speed extensions (the extended step) where the mode has them
            if compensation == Compensation::Lugre {
                params.friction_model.lugre = Some(Lugre {
                    bristle_stiffness: 65.0,
                    bristle_damping: 0.077,
                });
            }
            if mode == ControlMode::Velocity && compensation != Compensation::Dob {
                params.low_speed = LowSpeed::Demand;
                params.adaptation = Some(AdaptationParams {
                    memory: 0.5,
                    band: 0.1,
                    speed: 10.0,
                });
            }
            params.current_limit = f64::INFINITY; // the hardest case: nothing else bounds it
            params.position_pid.ki = 1.0;
            let c = ControllerConfig::<T>::new_scaled(&params, TS, scaling).unwrap();
            let mut state = ControllerState::default();
            let mut seed = 0x1234_5678_u32;
            for k in 0..3000 {
                seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                let pick = |shift: u32| {
                    let r = (seed >> shift) as usize;
                    if r % 3 == 0 {
                        HOSTILE[r % HOSTILE.len()]
                    } else {
                        (r % 200) as f64 - 100.0
                    }
                };
                let input = c.input_from_si(pick(0), pick(5), pick(11), pick(17));
                let out = c.step(&mut state, &input);
                assert!(!out.held, "{mode:?} step {k}: no NaN given");
                assert!(
                    finite_state(&state),
                    "{mode:?} {compensation:?} step {k}: {state:?}"
                );
                assert!(!out.current.to_f64().is_nan());
                if nan_holds && k % 97 == 0 {
                    // a NaN in what the mode reads holds the command, state untouched
                    let before = state;
                    let bad = ControllerInput {
                        omega: T::from_f64(f64::NAN),
                        ..input
                    };
                    let held = c.step(&mut state, &bad);
                    assert!(held.held && held.current == before.current);
                    assert_eq!(state, before);
                }
            }
            // and normal inputs steer it back
            for _ in 0..2000 {
                let out = c.step(&mut state, &c.input_from_si(10.0, 0.0, 10.0, 0.0));
                assert!(out.current.to_f64().is_finite());
            }
        }
    }
}

// one test per number type, so that the test threads share them out
#[test]
fn f32_controllers_stay_finite_for_every_finite_or_infinite_input() {
    robust::<f32>(Scaling::SI, true);
}

#[test]
fn f64_controllers_stay_finite_for_every_finite_or_infinite_input() {
    robust::<f64>(Scaling::SI, true);
}

#[test]
fn q24_controllers_stay_finite_for_every_finite_or_infinite_input() {
    robust::<Q24>(q_scaling(), false);
}

#[test]
fn nan_is_only_looked_at_where_the_mode_reads_it() {
    let nan = f64::NAN;
    for (mode, held) in [
        (ControlMode::Velocity, false),
        (ControlMode::Position, true),
    ] {
        let c = ControllerConfig::<f32>::new(&table1_controller(mode, Compensation::DobRtob), TS)
            .unwrap();
        let mut state = ControllerState::default();
        let input = c.input_from_si(1.0, nan, 2.0, 0.0);
        assert_eq!(sanitise::has_nan(mode, &input), held);
        assert_eq!(c.step(&mut state, &input).held, held);
        assert!(finite_state(&state));
    }
}

/// Every gain is bounded by the number type's signal limit at config time
/// (issue 11: a velocity kp of 1e300 used to be accepted, and a saturated
/// input times it gave `p = inf`); just inside the bound, the most hostile
/// inputs still give finite outputs.
fn gains_at_the_bound<T: Scalar>() {
    let limit = T::SIGNAL_LIMIT;
    let base = table1_controller(ControlMode::Velocity, Compensation::DobRtob);
    let set = |which: &str, scale: f64| {
        let mut p = base;
        match which {
            "kp" => p.velocity_pid.kp = scale * limit,
            "ki" => p.velocity_pid.ki = scale * limit / TS,
            _ => {
                p.velocity_pid.kd = scale * limit * TS;
                p.velocity_pid.derivative_filter = 0.0;
            }
        }
        p
    };
    for which in ["kp", "ki", "kd"] {
        let err = ControllerConfig::<T>::new(&set(which, 1.01), TS).unwrap_err();
        assert_eq!(err.parameter, format!("velocity_pid.{which}"), "{err}");
        assert!(
            err.allowed.contains("2^256") && err.allowed.contains("2^32"),
            "{err}"
        );
        let c = ControllerConfig::<T>::new(&set(which, 0.99), TS).unwrap();
        let mut state = ControllerState::default();
        for (k, x) in HOSTILE
            .iter()
            .chain(&[1.0, -1.0, 0.0])
            .cycle()
            .take(60)
            .enumerate()
        {
            let out = c.step(&mut state, &c.input_from_si(*x, 0.0, -*x, 0.0));
            let terms = [out.current, out.p, out.i, out.d, out.compensation];
            let finite = terms.iter().all(|t| t.to_f64().is_finite());
            assert!(finite, "{which} step {k} input {x}: {out:?}");
            assert!(finite_state(&state), "{which} step {k}: {state:?}");
        }
    }
}

#[test]
fn gains_beyond_the_signal_limit_fail_at_config_time() {
    gains_at_the_bound::<f32>();
    gains_at_the_bound::<f64>();
}

/// A positive but tiny nominal torque constant (found by the config fuzzer:
/// 6.5e-125 in f32 gave a NaN current from rest): its inverse, the
/// compensation's torque-to-current factor, is a coefficient like any other.
fn tiny_torque_constant<T: Scalar>() {
    let limit = T::SIGNAL_LIMIT;
    let mut p = table1_controller(ControlMode::Position, Compensation::DobRtob);
    p.observer.nominal_torque_constant = 1.0 / (1.01 * limit);
    let err = ControllerConfig::<T>::new(&p, TS).unwrap_err();
    assert_eq!(err.parameter, "observer.nominal_torque_constant", "{err}");
    assert_eq!(err.value, p.observer.nominal_torque_constant, "{err}");
    assert!(
        err.allowed.contains("1/Ktn") && err.allowed.contains("2^32"),
        "{err}"
    );
    p.observer.nominal_torque_constant = 1.0 / (0.99 * limit);
    let c = ControllerConfig::<T>::new(&p, TS).unwrap();
    let out = c.step(
        &mut ControllerState::default(),
        &c.input_from_si(0.0, 0.0, 0.0, 0.0),
    );
    assert!(
        out.current.to_f64().is_finite() && out.compensation.to_f64().is_finite(),
        "{out:?}"
    );
}

#[test]
fn a_torque_constant_whose_inverse_overflows_fails_at_config_time() {
    tiny_torque_constant::<f32>();
    tiny_torque_constant::<f64>();
}
