//! The LuGre plant ([`LugrePlant::step`]) in `Lanes<4>`, plants gathered
//! from four different `MotorConfig`s of one structure, against each lane's
//! own `MotorConfig::step` (the oracle): theta, omega, z, the current and
//! the first substep's friction bit for bit, with an ideal source and a
//! current lag, 1 and 10 substeps, and per lane a different bristle
//! stiffness and damping, Stribeck velocity and exponent (2 in some lanes,
//! not in others: the static law's mixed case), asymmetric friction.
//!
//! The drive sweeps both ways through the breakaway torque, so lanes
//! pre-slide, slide both ways and come back through zero speed at
//! different times from each other.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code may panic

use stribeck_core::friction::Lugre;
use stribeck_core::motor::LugrePlant;
use stribeck_core::presets::{table1_motor, TS};
use stribeck_core::{DirectionFriction, Electrical, Lanes, MotorConfig, MotorState};

mod common;
use common::{assert_lane_is_scalar, drive, LANES};

/// Lane `l`'s LuGre plant: Table I scaled per lane, with `electrical`.
fn motors(electrical: Electrical, substeps: u32) -> [MotorConfig; LANES] {
    core::array::from_fn(|l| {
        let mut p = table1_motor();
        p.inertia *= 1.0 + 0.3 * l as f64;
        p.electrical = match electrical {
            Electrical::CurrentLag { time_constant } => Electrical::CurrentLag {
                time_constant: time_constant * (1.0 + 0.5 * l as f64),
            },
            other => other,
        };
        let f = &mut p.friction;
        let scale = 1.0 + 0.2 * l as f64;
        f.positive = DirectionFriction {
            coulomb: f.positive.coulomb * scale,
            breakaway: 1.5 * f.positive.coulomb * scale,
            viscous: f.positive.viscous * scale,
        };
        f.negative = DirectionFriction {
            coulomb: 0.7 * f.positive.coulomb,
            // lane 3: no Stribeck bump backwards
            breakaway: if l == 3 { 0.7 } else { 1.1 } * f.positive.coulomb,
            viscous: if l == 1 { 3.0 } else { 1.0 } * f.positive.viscous,
        };
        f.stribeck_velocity = [1.0, 0.5, 2.0, 0.8][l];
        f.stribeck_exponent = [2.0, 1.3, 2.0, 0.7][l];
        f.lugre = Some(Lugre {
            bristle_stiffness: [65.0, 20.0, 300.0, 500.0][l],
            bristle_damping: [0.0769, 0.0, 0.02, 0.1][l],
        });
        MotorConfig::new(p, TS, substeps).unwrap()
    })
}

/// What the run went through, over all lanes.
#[derive(Default, Debug)]
struct Seen {
    forward: usize,
    backward: usize,
    /// Pre-sliding: `|omega|` below 1e-3 rad/s.
    creeping: usize,
}

fn lanes_equal_the_scalar_step(electrical: Electrical, substeps: u32) -> Seen {
    let motors = motors(electrical, substeps);
    let each = motors.each_ref().map(|m| m.lugre_plant().unwrap());
    let plant = LugrePlant::lanes(&each).unwrap();
    let mut states = [MotorState::default(); LANES];
    let mut seen = Seen::default();
    for k in 0..6000 {
        let (i, tau) = drive(k);
        let mut x =
            [0, 1, 2, 3].map(|r| Lanes(states.map(|s| [s.theta, s.omega, s.z, s.current][r])));
        let out = plant.step(&mut x, Lanes(i), Lanes(tau));
        for (l, (m, s)) in motors.iter().zip(states.iter_mut()).enumerate() {
            let want = m.step(s, i[l], tau[l]);
            let tag = format!("{electrical:?} substeps {substeps}: step {k} lane {l}");
            let expected = [s.theta, s.omega, s.z, s.current];
            assert_lane_is_scalar(
                &tag,
                l,
                (&x, &out),
                (expected, &want),
                ["theta", "omega", "z", "current"],
            );
            if s.omega.abs() < 1e-3 {
                seen.creeping += 1;
            } else if s.omega > 0.0 {
                seen.forward += 1;
            } else {
                seen.backward += 1;
            }
        }
    }
    seen
}

/// Both substep counts of one electrical model, each lane bit for bit
/// against its own scalar step (one test per model, so that the test threads
/// share them out).
fn both_substep_counts_bit_for_bit(electrical: Electrical) {
    for substeps in [1, 10] {
        let seen = lanes_equal_the_scalar_step(electrical, substeps);
        let tag = format!("{electrical:?} {substeps}: {seen:?}");
        assert!(seen.forward > 1000 && seen.backward > 1000, "{tag}");
        assert!(seen.creeping > 100, "{tag}");
    }
}

#[test]
fn the_lane_lugre_plant_of_an_ideal_current_source_is_each_lanes_scalar_step_bit_for_bit() {
    both_substep_counts_bit_for_bit(Electrical::IdealCurrent);
}

#[test]
fn the_lane_lugre_plant_of_a_current_lag_is_each_lanes_scalar_step_bit_for_bit() {
    both_substep_counts_bit_for_bit(Electrical::CurrentLag {
        time_constant: 3e-4,
    });
}

#[test]
fn plants_of_different_structure_do_not_share_lanes() {
    let lag = Electrical::CurrentLag {
        time_constant: 3e-4,
    };
    let ideal = motors(Electrical::IdealCurrent, 1);
    let lagging = motors(lag, 1);
    let finer = motors(Electrical::IdealCurrent, 10);
    let mut each = ideal.each_ref().map(|m| m.lugre_plant().unwrap());
    assert!(LugrePlant::lanes(&each).is_some());
    each[2] = lagging[2].lugre_plant().unwrap();
    assert!(LugrePlant::lanes(&each).is_none(), "ideal and lag mixed");
    each[2] = finer[2].lugre_plant().unwrap();
    assert!(
        LugrePlant::lanes(&each).is_none(),
        "1 and 10 substeps mixed"
    );
    // a static-law plant has no LuGre plant
    assert!(MotorConfig::new(table1_motor(), TS, 1)
        .unwrap()
        .lugre_plant()
        .is_none());
}
