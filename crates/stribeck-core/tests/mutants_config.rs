//! What a config's switches do, held against properties rather than the code:
//! every name parses to its own variant (the Python API passes strings), a
//! rule that cannot hold is refused, and each low-speed extension alone
//! changes the command (so the step that runs it is the one taken). Mutation
//! testing found these untested (issue 11).
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // test code may panic

use core::f64::consts::TAU;

use stribeck_core::presets::{table1_controller, TS};
use stribeck_core::*;

#[test]
fn every_name_parses_to_its_own_variant_and_nothing_else_does() {
    let modes = [
        ("none", ControlMode::None),
        ("velocity", ControlMode::Velocity),
        ("position", ControlMode::Position),
    ];
    for (name, mode) in modes {
        assert_eq!(ControlMode::parse(name), Some(mode), "{name}");
    }
    let compensations = [
        ("none", Compensation::None),
        ("model", Compensation::Model),
        ("dob", Compensation::Dob),
        ("dob_rtob", Compensation::DobRtob),
        ("lugre", Compensation::Lugre),
    ];
    for (name, compensation) in compensations {
        assert_eq!(Compensation::parse(name), Some(compensation), "{name}");
    }
    for rule in [LowSpeed::Ramp, LowSpeed::Reference, LowSpeed::Demand] {
        assert_eq!(LowSpeed::parse(rule.name()), Some(rule));
    }
    let methods = [
        ("zoh", Method::Zoh),
        ("exact", Method::Zoh),
        ("bilinear", Method::Bilinear),
        ("tustin", Method::Bilinear),
        ("backward_diff", Method::BackwardDiff),
    ];
    for (name, method) in methods {
        assert_eq!(Method::parse(name), Some(method), "{name}");
    }
    for bad in ["", "Velocity", "dob-rtob", "ZOH", "position "] {
        assert_eq!(ControlMode::parse(bad), None, "{bad:?}");
        assert_eq!(Compensation::parse(bad), None, "{bad:?}");
        assert_eq!(LowSpeed::parse(bad), None, "{bad:?}");
        assert_eq!(Method::parse(bad), None, "{bad:?}");
    }
}

#[test]
fn the_demand_rule_needs_a_loop_whose_demand_it_follows() {
    let mut p = table1_controller(ControlMode::None, Compensation::DobRtob);
    p.low_speed = LowSpeed::Demand;
    let err = ControllerConfig::<f64>::new(&p, TS).unwrap_err();
    assert_eq!(err.parameter, "low_speed");
    assert_eq!(err.value_name, Some("demand"));
    p.mode = ControlMode::Velocity;
    assert!(ControllerConfig::<f64>::new(&p, TS).is_ok());
}

/// Currents over a slow reversal (0.5 rad/s at 0.2 Hz: the speeds the
/// low-speed rules are for), the measured speed lagging the reference.
fn currents(p: &ControllerParams) -> Vec<f64> {
    let c = ControllerConfig::<f64>::new(p, TS).unwrap();
    let mut state = ControllerState::default();
    (0..20_000)
        .map(|k| {
            let t = k as f64 * TS;
            let omega_ref = 0.5 * (TAU * 0.2 * t).sin();
            let omega = 0.5 * (TAU * 0.2 * (t - 0.05)).sin();
            let input = c.input_from_si(omega, 0.0, omega_ref, 0.0);
            c.step(&mut state, &input).current
        })
        .collect()
}

/// Stribeck friction, so the rules have a curve to differ on.
fn base() -> ControllerParams {
    let mut p = table1_controller(ControlMode::Velocity, Compensation::DobRtob);
    for d in [
        &mut p.friction_model.positive,
        &mut p.friction_model.negative,
    ] {
        d.breakaway = 1.5 * d.coulomb;
    }
    p
}

#[test]
fn each_low_speed_extension_alone_changes_the_command() {
    let plain = base();
    assert!(!ControllerConfig::<f64>::new(&plain, TS)
        .unwrap()
        .is_extended());
    let reference = ControllerParams {
        low_speed: LowSpeed::Reference,
        ..plain
    };
    let adapted = ControllerParams {
        adaptation: Some(AdaptationParams {
            memory: 0.5,
            band: 0.1,
            speed: 10.0,
        }),
        ..plain
    };
    let mut lugre = ControllerParams {
        compensation: Compensation::Lugre,
        ..plain
    };
    lugre.friction_model.lugre = Some(Lugre {
        bristle_stiffness: 65.0,
        bristle_damping: 0.077,
    });
    let lugre_at_reference = ControllerParams {
        low_speed: LowSpeed::Reference,
        ..lugre
    };
    let without = currents(&plain);
    for (name, p, other) in [
        ("reference", reference, &without),
        ("adaptation", adapted, &without),
        ("lugre", lugre, &without),
        // the observer driven by the reference speed, not the measured one
        (
            "lugre at the reference speed",
            lugre_at_reference,
            &currents(&lugre),
        ),
    ] {
        assert!(
            ControllerConfig::<f64>::new(&p, TS).unwrap().is_extended(),
            "{name}"
        );
        let with = currents(&p);
        let change = with
            .iter()
            .zip(other)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            change > 1e-4,
            "{name}: the command moved by {change} A at most"
        );
    }
}

#[test]
fn the_demand_kept_for_the_next_period_is_p_plus_i_plus_d() {
    let mut p = base();
    p.low_speed = LowSpeed::Demand;
    p.velocity_pid.kd = 2e-4; // a derivative term the size of the others
    let c = ControllerConfig::<f64>::new(&p, TS).unwrap();
    let mut state = ControllerState::default();
    let mut derivative_seen = false;
    for k in 0..2000 {
        let t = k as f64 * TS;
        let input = c.input_from_si((TAU * 3.0 * t).sin(), 0.0, 0.2, 0.0);
        let out = c.step(&mut state, &input);
        assert_eq!(state.demand, out.p + out.i + out.d, "step {k}");
        derivative_seen |= out.d.abs() > 0.1 * (out.p + out.i).abs();
    }
    assert!(derivative_seen);
}

#[test]
fn observe_block_and_the_accessors_agree_with_the_step() {
    let mut p = base();
    p.reaction_cutoff = Some(0.5 * p.observer.cutoff);
    let c = ControllerConfig::<f64>::new(&p, TS).unwrap();
    assert_eq!(c.mode(), ControlMode::Velocity);
    assert_eq!(c.compensation(), Compensation::DobRtob);
    assert!(!c.rtob_shares_dob_filter());
    assert_eq!(c.low_speed(), LowSpeed::Ramp);
    assert_eq!(
        c.inv_torque_constant(),
        1.0 / p.observer.nominal_torque_constant
    );
    assert_eq!(c.current_limit(), p.current_limit);
    let reference = ControllerParams {
        low_speed: LowSpeed::Reference,
        ..p
    };
    let c_ref = ControllerConfig::<f64>::new(&reference, TS).unwrap();
    assert_eq!(c_ref.low_speed(), LowSpeed::Reference);
    let inputs: Vec<_> = (0..500)
        .map(|k| c.input_from_si(0.3 * (k as f64 * 0.01).sin(), 0.0, 0.25, 0.0))
        .collect();
    let (mut stepped, mut observed) = (ControllerState::default(), ControllerState::default());
    let mut outputs = vec![ControllerOutput::default(); inputs.len()];
    let mut blocked = ControllerState::default();
    c.block(&mut blocked, &inputs, &mut outputs);
    for (input, from_block) in inputs.iter().zip(&outputs) {
        let out = c.step(&mut stepped, input);
        assert_eq!(out, *from_block);
        // observe() is the step's observer half: the same estimates from the same state
        let estimates = c.observe(&mut observed, input.omega);
        assert_eq!(
            (estimates.tau_dis_hat, estimates.tau_ext_hat),
            (out.tau_dis_hat, out.tau_ext_hat)
        );
        observed = stepped;
    }
    assert_eq!(blocked, stepped);
    let torque = ControllerConfig::<f64>::new(
        &table1_controller(ControlMode::Position, Compensation::Model),
        TS,
    )
    .unwrap();
    assert_eq!(
        (torque.mode(), torque.compensation()),
        (ControlMode::Position, Compensation::Model)
    );
}
