//! The plant's substep integration ([`StaticPlant::step`]) in `Lanes<4>`,
//! plants gathered from four different `MotorConfig`s of one structure,
//! against each lane's own `MotorConfig::step` (the oracle; for an ideal
//! source with Coulomb friction, which it steps a whole period at once
//! where it can, its substeps in `f64` alone): every state and
//! output bit for bit, for each electrical model (ideal source with a
//! Stribeck bump, current lag, voltage-driven with and without a supply
//! limit) and each friction law (Coulomb only, Stribeck with `delta = 2`
//! and with another exponent, different per direction, none at all).
//!
//! The drive sweeps both ways through stiction, so lanes slide both ways,
//! stick, break away and cross zero at different substeps from each other
//! (the lanes' shortcuts are taken only where every lane agrees, so the
//! mixed cases are what this checks); the supply limit is reached by some
//! lanes and not by others.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code may panic

use stribeck_core::motor::StaticPlant;
use stribeck_core::presets::{table1_motor, TS};
use stribeck_core::{DirectionFriction, Electrical, Lanes, MotorConfig, MotorState};

mod common;
use common::{assert_lane_is_scalar, drive, LANES};

#[derive(Clone, Copy, Debug)]
enum Law {
    Coulomb,
    Stribeck {
        exponent: f64,
    },
    /// A bump in one direction only, and another per lane.
    Mixed,
    Frictionless,
}

fn voltage(supply_voltage: f64) -> Electrical {
    Electrical::Voltage {
        resistance: 1.2,
        inductance: 1e-3,
        back_emf_constant: 0.134,
        current_loop_bandwidth: 4000.0,
        supply_voltage,
    }
}

/// Lane `l`'s plant: Table I scaled per lane, with `law` and `electrical`.
fn motors(electrical: Electrical, law: Law, substeps: u32) -> [MotorConfig; LANES] {
    core::array::from_fn(|l| {
        let mut p = table1_motor();
        p.inertia *= 1.0 + 0.3 * l as f64;
        p.electrical = match electrical {
            Electrical::CurrentLag { time_constant } => Electrical::CurrentLag {
                time_constant: time_constant * (1.0 + 0.5 * l as f64),
            },
            // one lane's supply is far higher: it never saturates
            Electrical::Voltage { supply_voltage, .. } if supply_voltage.is_finite() => {
                voltage(supply_voltage * if l == 2 { 100.0 } else { 1.0 + 0.1 * l as f64 })
            }
            other => other,
        };
        let f = &mut p.friction;
        let scale = 1.0 + 0.2 * l as f64;
        f.positive.coulomb *= scale;
        f.positive.viscous *= scale;
        f.positive.breakaway = f.positive.coulomb;
        f.negative = DirectionFriction {
            coulomb: 0.7 * f.positive.coulomb,
            breakaway: 0.7 * f.positive.coulomb,
            viscous: if l == 1 { 3.0 } else { 1.0 } * f.positive.viscous,
        };
        f.stribeck_velocity = 0.5 + 0.4 * l as f64;
        match law {
            Law::Coulomb => {}
            Law::Stribeck { exponent } => {
                f.stribeck_exponent = exponent;
                f.positive.breakaway = 1.6 * f.positive.coulomb;
                f.negative.breakaway = 1.3 * f.negative.coulomb;
            }
            Law::Mixed => {
                f.stribeck_exponent = [2.0, 1.0, 2.0, 0.7][l];
                if l % 2 == 0 {
                    f.positive.breakaway = 1.5 * f.positive.coulomb;
                }
            }
            Law::Frictionless => {
                f.positive = DirectionFriction {
                    coulomb: 0.0,
                    breakaway: 0.0,
                    viscous: 0.0,
                };
                f.negative = f.positive;
            }
        }
        MotorConfig::new(p, TS, substeps).unwrap()
    })
}

/// What the run went through, over all lanes.
#[derive(Default, Debug)]
struct Seen {
    stuck: usize,
    forward: usize,
    backward: usize,
}

fn lanes_equal_the_scalar_step(electrical: Electrical, law: Law, substeps: u32) -> Seen {
    let motors = motors(electrical, law, substeps);
    let each = motors.each_ref().map(|m| m.static_plant().unwrap());
    let plant = StaticPlant::lanes(&each).unwrap();
    let mut states = [MotorState::default(); LANES];
    let mut seen = Seen::default();
    for k in 0..6000 {
        let (i, tau) = drive(k);
        let mut x = [0, 1, 2, 3].map(|r| {
            Lanes(states.map(|s| [s.theta, s.omega, s.current, s.current_error_integral][r]))
        });
        let out = plant.step(&mut x, Lanes(i), Lanes(tau));
        for (l, (m, s)) in motors.iter().zip(states.iter_mut()).enumerate() {
            let want = if m.ideal_plant().is_some() {
                // MotorConfig::step would take the whole period at once
                // first: the substeps alone are the oracle here
                let mut x = [s.theta, s.omega, s.current, s.current_error_integral];
                let want = m.static_plant().unwrap().step(&mut x, i[l], tau[l]);
                [s.theta, s.omega, s.current, s.current_error_integral] = x;
                want
            } else {
                m.step(s, i[l], tau[l])
            };
            let tag = format!("{electrical:?} {law:?} substeps {substeps}: step {k} lane {l}");
            let expected = [s.theta, s.omega, s.current, s.current_error_integral];
            assert_lane_is_scalar(
                &tag,
                l,
                (&x, &out),
                (expected, &want),
                ["theta", "omega", "current", "integral"],
            );
            if s.omega > 0.0 {
                seen.forward += 1;
            } else if s.omega < 0.0 {
                seen.backward += 1;
            } else {
                seen.stuck += 1;
            }
        }
    }
    seen
}

/// Every friction law and both substep counts of one electrical model, each
/// lane bit for bit against its own scalar step (one test per model, so that
/// the test threads share them out).
fn every_law_bit_for_bit(electrical: Electrical) {
    let laws = [
        Law::Coulomb,
        Law::Stribeck { exponent: 2.0 },
        Law::Stribeck { exponent: 1.4 },
        Law::Mixed,
        Law::Frictionless,
    ];
    for law in laws {
        for substeps in [1, 10] {
            let seen = lanes_equal_the_scalar_step(electrical, law, substeps);
            let tag = format!("{electrical:?} {law:?} {substeps}: {seen:?}");
            assert!(seen.forward > 1000 && seen.backward > 1000, "{tag}");
            // with friction the rotor sticks (a Stribeck bump or not);
            // without it, it never stays at rest
            match law {
                Law::Frictionless => assert!(seen.stuck < 10, "{tag}"),
                _ => assert!(seen.stuck > 100, "{tag}"),
            }
        }
    }
}

#[test]
fn the_lane_substeps_of_an_ideal_current_source_are_each_lanes_scalar_step_bit_for_bit() {
    every_law_bit_for_bit(Electrical::IdealCurrent);
}

#[test]
fn the_lane_substeps_of_a_current_lag_are_each_lanes_scalar_step_bit_for_bit() {
    every_law_bit_for_bit(Electrical::CurrentLag {
        time_constant: 3e-4,
    });
}

#[test]
fn the_lane_substeps_of_a_voltage_drive_are_each_lanes_scalar_step_bit_for_bit() {
    every_law_bit_for_bit(voltage(f64::INFINITY));
}

#[test]
fn the_lane_substeps_of_a_voltage_drive_at_its_supply_limit_are_each_lanes_scalar_step_bit_for_bit()
{
    every_law_bit_for_bit(voltage(1.0));
}

#[test]
fn plants_of_different_structure_are_not_gathered() {
    let lag = Electrical::CurrentLag {
        time_constant: 3e-4,
    };
    let [a, b, ..] = motors(Electrical::IdealCurrent, Law::Coulomb, 10);
    let [c, ..] = motors(lag, Law::Coulomb, 10);
    let [d, ..] = motors(Electrical::IdealCurrent, Law::Coulomb, 5);
    let [e, ..] = motors(voltage(1.0), Law::Coulomb, 10);
    let [f, ..] = motors(voltage(f64::INFINITY), Law::Coulomb, 10);
    let plant =
        |m: [&MotorConfig; LANES]| StaticPlant::lanes(&m.map(|m| m.static_plant().unwrap()));
    assert!(plant([&a, &b, &a, &b]).is_some());
    assert!(
        plant([&a, &b, &c, &a]).is_none(),
        "electrical models differ"
    );
    assert!(plant([&a, &b, &d, &a]).is_none(), "substeps differ");
    assert!(plant([&e, &e, &f, &e]).is_none(), "a supply limit and none");
}
