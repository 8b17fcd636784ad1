//! Tests of the plant against closed forms.

use super::*;

fn rotor(friction: FrictionParams) -> MotorParams {
    MotorParams {
        inertia: 9.1e-5,
        torque_constant: 0.134,
        electrical: Electrical::IdealCurrent,
        friction,
    }
}

#[test]
fn frictionless_constant_torque_gives_the_closed_form() {
    let m = MotorConfig::new(rotor(FrictionParams::frictionless()), 1e-3, 10).unwrap();
    let mut s = MotorState::default();
    for _ in 0..100 {
        m.step(&mut s, 0.0, 0.01);
    }
    let t = 0.1;
    assert!((s.omega - 0.01 * t / 9.1e-5).abs() < 1e-9);
    assert!((s.theta - 0.5 * 0.01 * t * t / 9.1e-5).abs() < 1e-9);
}

#[test]
fn coulomb_rotor_stops_at_the_closed_form_time() {
    let tc = 0.0043119;
    let m = MotorConfig::new(rotor(FrictionParams::coulomb_viscous(tc, 0.0)), 1e-4, 10).unwrap();
    let mut s = MotorState {
        omega: 5.0,
        ..MotorState::default()
    };
    let stop = 5.0 * 9.1e-5 / tc;
    let mut k = 0;
    while s.omega > 0.0 {
        m.step(&mut s, 0.0, 0.0);
        k += 1;
    }
    assert!((k as f64 * 1e-4 - stop).abs() <= 1e-4, "{k} vs {stop}");
    for _ in 0..100 {
        m.step(&mut s, 0.0, 0.0);
        assert_eq!(s.omega, 0.0);
    }
}

#[test]
fn sliding_with_coulomb_and_viscous_follows_the_exponential() {
    let (tc, b, j) = (0.004, 2e-5, 9.1e-5);
    let m = MotorConfig::new(rotor(FrictionParams::coulomb_viscous(tc, b)), 1e-3, 10).unwrap();
    let mut s = MotorState {
        omega: 50.0,
        ..MotorState::default()
    };
    let (i, tau) = (0.02, 0.001);
    let omega_inf = (0.134 * i + tau - tc) / b;
    for k in 1..=200 {
        m.step(&mut s, i, tau);
        let t = k as f64 * 1e-3;
        let expect = omega_inf + (50.0 - omega_inf) * libm::exp(-b * t / j);
        assert!((s.omega - expect).abs() < 1e-9 * expect.abs(), "k={k}");
    }
}

#[test]
fn stuck_rotor_needs_more_than_breakaway() {
    let mut f = FrictionParams::coulomb_viscous(0.004, 0.0);
    f.positive.breakaway = 0.006;
    f.negative.breakaway = 0.006;
    let m = MotorConfig::new(rotor(f), 1e-3, 10).unwrap();
    let mut s = MotorState::default();
    let out = m.step(&mut s, 0.0, 0.0059);
    assert_eq!(s.omega, 0.0);
    assert_eq!(out.friction, 0.0059);
    m.step(&mut s, 0.0, 0.0061);
    assert!(s.omega > 0.0);
}

#[test]
fn current_lag_reaches_its_reference() {
    let mut p = rotor(FrictionParams::frictionless());
    p.electrical = Electrical::CurrentLag {
        time_constant: 1e-3,
    };
    let m = MotorConfig::new(p, 1e-3, 10).unwrap();
    let mut s = MotorState::default();
    m.step(&mut s, 1.0, 0.0);
    assert!((s.current - (1.0 - libm::exp(-1.0))).abs() < 1e-12);
}

#[test]
fn voltage_loop_tracks_current_with_its_bandwidth() {
    let mut p = rotor(FrictionParams::frictionless());
    p.inertia = 1e3; // nearly locked rotor: back-EMF negligible
    p.electrical = Electrical::Voltage {
        resistance: 1.0,
        inductance: 1e-3,
        back_emf_constant: 0.134,
        current_loop_bandwidth: 2000.0,
        supply_voltage: f64::INFINITY,
    };
    let m = MotorConfig::new(p, 5e-4, 10).unwrap();
    let mut s = MotorState::default();
    m.step(&mut s, 1.0, 0.0);
    assert!(
        (s.current - (1.0 - libm::exp(-1.0))).abs() < 1e-3,
        "{}",
        s.current
    );
}

#[test]
fn supply_voltage_limits_the_current_rise() {
    let mut p = rotor(FrictionParams::frictionless());
    p.inertia = 1e3; // locked rotor
    let (r, l) = (1.0, 1e-3);
    let electrical = |supply_voltage| Electrical::Voltage {
        resistance: r,
        inductance: l,
        back_emf_constant: 0.134,
        current_loop_bandwidth: 2000.0,
        supply_voltage,
    };
    p.electrical = electrical(2.0);
    let m = MotorConfig::new(p, 1e-4, 100).unwrap();
    let mut s = MotorState::default();
    // a 10 A step asks for 20 V at once; 2 V drive the R-L circuit
    m.step(&mut s, 10.0, 0.0);
    let expect = 2.0 / r * (1.0 - libm::exp(-r / l * 1e-4));
    assert!(
        (s.current - expect).abs() < 1e-3 * expect,
        "{} vs {expect}",
        s.current
    );
    assert_eq!(
        s.current_error_integral, 0.0,
        "the integrator holds in saturation"
    );
    p.electrical = electrical(0.0);
    assert_eq!(
        MotorConfig::new(p, 1e-4, 10).unwrap_err().parameter,
        "motor.supply_voltage"
    );
}

#[test]
fn bad_parameters_are_named() {
    let mut p = rotor(FrictionParams::frictionless());
    p.inertia = -1.0;
    assert_eq!(
        MotorConfig::new(p, 1e-3, 10).unwrap_err().parameter,
        "motor.inertia"
    );
    let p = rotor(FrictionParams::frictionless());
    assert_eq!(
        MotorConfig::new(p, 1e-3, 0).unwrap_err().parameter,
        "substeps"
    );
    assert_eq!(
        MotorConfig::new(p, f64::NAN, 10).unwrap_err().parameter,
        "ts"
    );
}
