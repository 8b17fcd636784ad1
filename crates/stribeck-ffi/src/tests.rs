//! The ABI against the core it wraps, on the golden vectors' config and inputs,
//! its error reports, and the header against what cbindgen generates now.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // test code may panic

use std::collections::BTreeMap;
use std::ffi::CStr;
use std::path::Path;

use stribeck_core::{ControllerConfig, ControllerState, Q24};

use crate::*;

/// The eight outputs of a step, of the C struct or the core's, in one order.
macro_rules! parts {
    ($o:expr) => {
        [
            $o.current,
            $o.p,
            $o.i,
            $o.d,
            $o.compensation,
            $o.tau_dis_hat,
            $o.tau_ext_hat,
            $o.omega_ref,
        ]
    };
}

const INPUTS: &str = include_str!("../../stribeck-core/tests/golden/inputs.txt");

/// `key = value` lines and `(omega, omega_ref)` rows of the golden inputs.
fn golden() -> (BTreeMap<String, String>, Vec<(f64, f64)>) {
    let mut params = BTreeMap::new();
    let mut rows = Vec::new();
    for line in INPUTS.lines().map(str::trim) {
        if line.is_empty() || line.starts_with('#') || line == "omega omega_ref" {
            continue;
        }
        if let Some((k, v)) = line.split_once('=') {
            params.insert(k.trim().to_owned(), v.trim().to_owned());
        } else {
            let mut v = line.split_whitespace().map(|s| s.parse().unwrap());
            rows.push((v.next().unwrap(), v.next().unwrap()));
        }
    }
    (params, rows)
}

/// The C parameters from the golden lines, as a C caller fills them.
fn c_params(p: &BTreeMap<String, String>) -> StribeckParams {
    let f = |k: &str| -> f64 { p[k].parse().unwrap() };
    let pid = |prefix: &str| StribeckPid {
        kp: f(&format!("{prefix}.kp")),
        ki: f(&format!("{prefix}.ki")),
        kd: f(&format!("{prefix}.kd")),
        derivative_filter: f(&format!("{prefix}.derivative_filter")),
        integral_limit: f(&format!("{prefix}.integral_limit")),
    };
    assert_eq!(p["controller"], "velocity");
    assert_eq!(p["compensation"], "dob_rtob");
    assert_eq!(p["observer.method"], "zoh");
    assert!(!p.contains_key("low_speed"), "the paper's vectors");
    StribeckParams {
        ts: f("ts"),
        mode: STRIBECK_MODE_VELOCITY,
        compensation: STRIBECK_COMPENSATION_DOB_RTOB,
        velocity_pid: pid("velocity_pid"),
        position_pid: pid("position_pid"),
        nominal_inertia: f("observer.nominal_inertia"),
        nominal_torque_constant: f("observer.nominal_torque_constant"),
        cutoff: f("observer.cutoff"),
        reaction_cutoff: f("observer.reaction_cutoff"),
        method: STRIBECK_METHOD_ZOH,
        friction: StribeckFriction {
            coulomb: f("friction_model.coulomb"),
            breakaway: f("friction_model.static"),
            viscous: f("friction_model.viscous"),
            coulomb_negative: f("friction_model.coulomb_negative"),
            breakaway_negative: f("friction_model.static_negative"),
            viscous_negative: f("friction_model.viscous_negative"),
            stribeck_velocity: f("friction_model.stribeck_velocity"),
            stribeck_exponent: f("friction_model.stribeck_exponent"),
        },
        zero_speed_band: f("friction_model.zero_speed_band"),
        friction_from_reference: (p["friction_from_reference"] == "true") as u8,
        current_limit: f("current_limit"),
        speed_limit: f("speed_limit"),
        speed_range: f("ranges.speed"),
        position_range: f("ranges.position"),
        low_speed: STRIBECK_LOW_SPEED_RAMP,
        demand_band: 0.0,
        bristle_stiffness: 0.0,
        bristle_damping: 0.0,
        adaptation_memory: 0.0,
        adaptation_band: 0.0,
        adaptation_speed: 0.0,
    }
}

fn blank_error() -> StribeckError {
    StribeckError {
        code: -1,
        value: f64::NAN,
        parameter: [b'x' as _; 64],
        allowed: [b'x' as _; 192],
    }
}

fn text(buffer: &[core::ffi::c_char]) -> String {
    let bytes: Vec<u8> = buffer.iter().map(|&c| c as u8).collect();
    CStr::from_bytes_until_nul(&bytes)
        .unwrap()
        .to_str()
        .unwrap()
        .to_owned()
}

fn boxed_config_f32() -> Box<StribeckConfigF32> {
    Box::new(StribeckConfigF32 {
        opaque: [0; STRIBECK_CONFIG_WORDS],
        ready: 0,
    })
}

fn boxed_config_q24() -> Box<StribeckConfigQ24> {
    Box::new(StribeckConfigQ24 {
        opaque: [0; STRIBECK_CONFIG_WORDS],
        ready: 0,
    })
}

#[test]
fn the_abi_steps_exactly_the_core_controller() {
    let (p, rows) = golden();
    let params = c_params(&p);
    let core = crate::abi::controller_params(&params).unwrap();
    let mut error = blank_error();

    let mut f = boxed_config_f32();
    assert_eq!(
        stribeck_config_f32_init(Some(&mut f), Some(&params), Some(&mut error)),
        STRIBECK_OK
    );
    assert_eq!(
        (error.code, text(&error.parameter).as_str()),
        (STRIBECK_OK, "")
    );
    let reference = ControllerConfig::<f32>::new(&core, params.ts).unwrap();
    // zeroed memory is the reset state
    let mut state = StribeckStateF32 {
        opaque: [0; STRIBECK_STATE_WORDS],
    };
    assert_eq!(*state.get_mut(), ControllerState::<f32>::default());
    let mut ref_state = ControllerState::default();
    let mut out = StribeckOutputF32::default();
    for &(omega, omega_ref) in &rows {
        let input = StribeckInputF32 {
            omega: omega as f32,
            omega_ref: omega_ref as f32,
            ..Default::default()
        };
        stribeck_step_f32(&f, &mut state, &input, &mut out);
        let want = reference.step(
            &mut ref_state,
            &reference.input_from_si(omega, 0.0, omega_ref, 0.0),
        );
        let got = parts!(out);
        let want_all = parts!(want);
        assert_eq!(got.map(f32::to_bits), want_all.map(f32::to_bits));
        assert_eq!(out.held, 0);
    }

    let mut q = boxed_config_q24();
    assert_eq!(
        stribeck_config_q24_init(Some(&mut q), Some(&params), None),
        STRIBECK_OK
    );
    let mut scaling = StribeckScaling {
        omega: 0.0,
        theta: 0.0,
        current: 0.0,
        torque: 0.0,
    };
    assert_eq!(
        stribeck_config_q24_scaling(Some(&q), Some(&mut scaling)),
        STRIBECK_OK
    );
    assert_eq!(scaling.omega, params.speed_range);
    assert_eq!(scaling.current, params.current_limit);
    assert_eq!(
        scaling.torque,
        params.current_limit * params.nominal_torque_constant
    );
    let reference = ControllerConfig::<Q24>::new_scaled(
        &core,
        params.ts,
        stribeck_core::Scaling::from_ranges(
            params.speed_range,
            params.position_range,
            params.current_limit,
            params.nominal_torque_constant,
        )
        .unwrap(),
    )
    .unwrap();
    let mut state = StribeckStateQ24 {
        opaque: [7; STRIBECK_STATE_WORDS],
    };
    stribeck_state_q24_reset(Some(&mut state));
    let mut ref_state = ControllerState::default();
    let mut out = StribeckOutputQ24::default();
    for &(omega, omega_ref) in &rows {
        let want_in = reference.input_from_si(omega, 0.0, omega_ref, 0.0);
        let input = StribeckInputQ24 {
            omega: want_in.omega.to_bits(),
            omega_ref: want_in.omega_ref.to_bits(),
            ..Default::default()
        };
        stribeck_step_q24(&q, &mut state, &input, &mut out);
        let want = reference.step(&mut ref_state, &want_in);
        assert_eq!(
            [out.current, out.i, out.d, out.tau_dis_hat, out.tau_ext_hat],
            [
                want.current,
                want.i,
                want.d,
                want.tau_dis_hat,
                want.tau_ext_hat
            ]
            .map(Q24::to_bits)
        );
    }
    assert_eq!(*state.get_mut(), ref_state);
}

#[test]
fn a_bad_parameter_is_reported_by_name_and_the_config_kept() {
    let (p, _) = golden();
    let good = c_params(&p);
    let mut f = boxed_config_f32();
    let mut error = blank_error();
    type Case = (fn(&mut StribeckParams), &'static str, f64);
    let cases: [Case; 4] = [
        (|p| p.cutoff = -5.0, "observer.cutoff", -5.0),
        (|p| p.mode = 7, "mode", 7.0),
        (
            |p| p.velocity_pid.kp = f64::NAN,
            "velocity_pid.kp",
            f64::NAN,
        ),
        (|p| p.nominal_inertia = 0.0, "observer.nominal_inertia", 0.0),
    ];
    for (spoil, name, value) in cases {
        let mut bad = good;
        spoil(&mut bad);
        let code = stribeck_config_f32_init(Some(&mut f), Some(&bad), Some(&mut error));
        assert_eq!(
            (code, error.code),
            (STRIBECK_BAD_PARAMETER, STRIBECK_BAD_PARAMETER)
        );
        assert_eq!(text(&error.parameter), name);
        assert!(error.value == value || (value.is_nan() && error.value.is_nan()));
        assert!(!text(&error.allowed).is_empty());
        assert!(f.get().is_none(), "a refused config is not marked ready");
    }
    // Q7.24 needs a finite current limit: the scaling names it
    let mut bad = good;
    bad.current_limit = f64::INFINITY;
    let mut q = boxed_config_q24();
    assert_eq!(
        stribeck_config_q24_init(Some(&mut q), Some(&bad), Some(&mut error)),
        STRIBECK_BAD_PARAMETER
    );
    assert!(
        text(&error.parameter).contains("current_limit"),
        "{}",
        text(&error.parameter)
    );
    // null pointers
    assert_eq!(
        stribeck_config_f32_init(None, Some(&good), Some(&mut error)),
        STRIBECK_NULL_POINTER
    );
    assert_eq!(error.code, STRIBECK_NULL_POINTER);
    assert_eq!(
        stribeck_config_q24_init(Some(&mut q), None, None),
        STRIBECK_NULL_POINTER
    );
    // a step on a config that no init wrote does nothing but say so
    let mut state = StribeckStateF32 {
        opaque: [0; STRIBECK_STATE_WORDS],
    };
    let mut out = StribeckOutputF32 {
        current: 9.0,
        ..Default::default()
    };
    stribeck_step_f32(&f, &mut state, &StribeckInputF32::default(), &mut out);
    assert_eq!((out.current, out.held), (0.0, 2));
}

#[test]
fn a_nan_input_holds_the_last_command_through_the_abi() {
    let (p, _) = golden();
    let mut f = boxed_config_f32();
    assert_eq!(
        stribeck_config_f32_init(Some(&mut f), Some(&c_params(&p)), None),
        STRIBECK_OK
    );
    let mut state = StribeckStateF32 {
        opaque: [0; STRIBECK_STATE_WORDS],
    };
    let mut out = StribeckOutputF32::default();
    let input = StribeckInputF32 {
        omega: 1.0,
        omega_ref: 50.0,
        ..Default::default()
    };
    stribeck_step_f32(&f, &mut state, &input, &mut out);
    let last = out.current;
    assert!(last != 0.0);
    stribeck_step_f32(
        &f,
        &mut state,
        &StribeckInputF32 {
            omega: f32::NAN,
            ..input
        },
        &mut out,
    );
    assert_eq!((out.current, out.held), (last, 1));
}

#[test]
fn header_is_current() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .unwrap()
        .write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = crate_dir.join("include/stribeck.h");
    if std::env::var_os("STRIBECK_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/stribeck.h is not what cbindgen generates from src/: \
         run `STRIBECK_BLESS=1 cargo test -p stribeck-ffi header_is_current` and commit it"
    );
}

/// The lean step (the paper's PI, no derivative: one compare of the ready
/// word picks it) against the core's step, every output bit and the state,
/// through inputs that are saturated or held; a config with a derivative
/// takes the other path.
#[test]
fn the_lean_step_is_the_core_step_through_unusual_inputs() {
    let (p, rows) = golden();
    let mut params = c_params(&p);
    params.velocity_pid.kd = 0.0;
    params.velocity_pid.derivative_filter = 0.0;
    let general = StribeckParams {
        velocity_pid: StribeckPid {
            kd: 1e-4,
            ..params.velocity_pid
        },
        ..params
    };
    let mut g = boxed_config_f32();
    assert_eq!(
        stribeck_config_f32_init(Some(&mut g), Some(&general), None),
        STRIBECK_OK
    );
    assert!(g.lean().is_none() && g.get().is_some_and(|c| !c.is_lean()));

    let core = crate::abi::controller_params(&params).unwrap();
    let reference = ControllerConfig::<f32>::new(&core, params.ts).unwrap();
    assert!(reference.is_lean());
    let mut f = boxed_config_f32();
    assert_eq!(
        stribeck_config_f32_init(Some(&mut f), Some(&params), None),
        STRIBECK_OK
    );
    assert!(f.lean().is_some() && f.other().is_none());
    let mut state = StribeckStateF32 {
        opaque: [0; STRIBECK_STATE_WORDS],
    };
    let mut ref_state = ControllerState::default();
    let mut out = StribeckOutputF32::default();
    for (k, &(omega, omega_ref)) in rows.iter().enumerate().take(1500) {
        let special = [f32::NAN, f32::INFINITY, -f32::INFINITY, 3e38][k % 4];
        let (omega, omega_ref) = match k % 31 {
            7 => (special, omega_ref as f32),
            19 => (omega as f32, special),
            _ => (omega as f32, omega_ref as f32),
        };
        let input = StribeckInputF32 {
            omega,
            omega_ref,
            ..Default::default()
        };
        stribeck_step_f32(&f, &mut state, &input, &mut out);
        let want = reference.step(
            &mut ref_state,
            &stribeck_core::ControllerInput {
                omega,
                theta: 0.0,
                omega_ref,
                theta_ref: 0.0,
            },
        );
        let got = parts!(out);
        let want_all = parts!(want);
        assert_eq!(
            got.map(f32::to_bits),
            want_all.map(f32::to_bits),
            "step {k}"
        );
        assert_eq!(out.held, want.held as u8, "step {k}");
        assert_eq!(*state.get_mut(), ref_state, "step {k}");
    }
    assert!(ref_state.current.is_finite());
}
