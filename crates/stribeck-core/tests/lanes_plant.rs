//! The plant's whole-period step ([`IdealPeriod::step`]) in `Lanes<4>`,
//! plants gathered from four different `MotorConfig`s, against each lane's
//! own `MotorConfig::step` (the oracle, which takes the same step in `f64`
//! first and integrates the substeps where it is not done): every lane the
//! step is done in is the scalar step's, bit for bit (angle, speed,
//! friction); a lane it is not done in is left as it was, and there the
//! scalar step does take the substeps (a zero crossing or a breakaway).
//! The drive sweeps both ways through stiction, so every lane slides both
//! ways, sticks, breaks away and crosses zero; one lane's friction differs
//! by direction, one has none (it never sticks).
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code may panic

use stribeck_core::motor::IdealPeriod;
use stribeck_core::presets::{table1_motor, SUBSTEPS, TS};
use stribeck_core::{DirectionFriction, Lanes, MotorConfig, MotorState};

const LANES: usize = 4;

/// Lane `l`'s plant: Table I, scaled per lane; lane 1 per direction, lane 3
/// frictionless (unless `symmetric`: then every lane the same both ways).
fn motors(symmetric: bool) -> [MotorConfig; LANES] {
    core::array::from_fn(|l| {
        let mut p = table1_motor();
        p.inertia *= 1.0 + 0.3 * l as f64;
        let f = &mut p.friction;
        let scale = 1.0 + 0.2 * l as f64;
        f.positive.coulomb *= scale;
        f.positive.breakaway = f.positive.coulomb;
        f.positive.viscous *= scale;
        f.negative = f.positive;
        if !symmetric && l == 1 {
            f.negative = DirectionFriction {
                coulomb: 0.6 * f.positive.coulomb,
                breakaway: 0.6 * f.positive.coulomb,
                viscous: 3.0 * f.positive.viscous,
            };
        }
        if !symmetric && l == 3 {
            f.positive = DirectionFriction {
                coulomb: 0.0,
                breakaway: 0.0,
                viscous: f.positive.viscous,
            };
            f.negative = f.positive;
        }
        MotorConfig::new(p, TS, SUBSTEPS).unwrap()
    })
}

/// What the run went through, per lane.
#[derive(Default, Debug)]
struct Seen {
    forward: usize,
    backward: usize,
    stuck: usize,
    general: usize,
}

fn lanes_equal_the_scalar_step(symmetric: bool) -> [Seen; LANES] {
    let motors = motors(symmetric);
    let each = motors.each_ref().map(|m| m.ideal_plant().unwrap());
    let plant = IdealPeriod::lanes(&each);
    assert_eq!(plant.is_symmetric(), symmetric);
    let mut states = [MotorState::default(); LANES];
    let mut seen: [Seen; LANES] = Default::default();
    for k in 0..6000 {
        // a slow sine of current through the breakaway torque both ways,
        // an external torque that sometimes holds the rotor, exact zeros
        let t = k as f64 * TS;
        let i: [f64; LANES] = core::array::from_fn(|l| {
            0.06 * (t * (60.0 + 10.0 * l as f64)).sin() * if k % 997 == 0 { 0.0 } else { 1.0 }
        });
        let tau: [f64; LANES] =
            core::array::from_fn(|l| if (k / 700 + l) % 3 == 0 { -0.002 } else { 0.0 });
        let theta = Lanes(states.map(|s| s.theta));
        let omega = Lanes(states.map(|s| s.omega));
        let out = plant.step([theta, omega], Lanes(i), Lanes(tau), symmetric);
        for (l, (m, s)) in motors.iter().zip(states.iter_mut()).enumerate() {
            let before = *s;
            let want = m.step(s, i[l], tau[l]);
            let tag = format!("symmetric {symmetric}: step {k} lane {l}");
            if out.done.get(l) {
                let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
                assert!(same(out.theta.0[l], s.theta), "{tag}: theta");
                assert!(same(out.omega.0[l], s.omega), "{tag}: omega");
                assert!(same(out.friction.0[l], want.friction), "{tag}: friction");
                let w = before.omega;
                let counter = if w > 0.0 {
                    &mut seen[l].forward
                } else if w < 0.0 {
                    &mut seen[l].backward
                } else {
                    // stuck: where it was, the friction balancing the drive
                    assert_eq!((s.theta, s.omega), (before.theta, 0.0), "{tag}");
                    let drive = m.params().torque_constant * i[l] + tau[l];
                    assert_eq!(want.friction, drive, "{tag}");
                    &mut seen[l].stuck
                };
                *counter += 1;
            } else {
                // left as it was, for the general step
                assert_eq!(out.theta.0[l].to_bits(), before.theta.to_bits(), "{tag}");
                assert_eq!(out.omega.0[l].to_bits(), before.omega.to_bits(), "{tag}");
                seen[l].general += 1;
            }
        }
    }
    seen
}

#[test]
fn the_lane_plant_step_is_each_lanes_scalar_step_bit_for_bit() {
    for symmetric in [false, true] {
        let seen = lanes_equal_the_scalar_step(symmetric);
        for (l, s) in seen.iter().enumerate() {
            // both directions, a zero crossing or a breakaway
            assert!(s.forward > 100 && s.backward > 100, "{l}: {s:?}");
            assert!(s.general > 2, "{l}: {s:?}");
            // frictionless: never stuck; otherwise stuck for long stretches
            if !symmetric && l == 3 {
                assert_eq!(s.stuck, 0, "{l}: {s:?}");
            } else {
                assert!(s.stuck > 100, "{l}: {s:?}");
            }
        }
    }
}
