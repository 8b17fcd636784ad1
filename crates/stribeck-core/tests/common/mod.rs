//! What the plant-in-lanes tests (`lanes_substeps.rs`, `lanes_lugre.rs`)
//! drive their lanes with.

use stribeck_core::motor::MotorStep;
use stribeck_core::presets::TS;
use stribeck_core::Lanes;

/// Lanes of a quad.
pub const LANES: usize = 4;

/// Step `k`'s current (A) and external torque (N*m) per lane: a sine of
/// current through the breakaway torque both ways, a while below it (the
/// rotor sticks, or its bristles hold it) and a short burst far beyond it
/// (to saturate a supply), exact zeros, and an external torque that
/// sometimes holds the rotor; each lane at its own frequency and phase.
pub fn drive(k: usize) -> ([f64; LANES], [f64; LANES]) {
    let t = k as f64 * TS;
    let i = core::array::from_fn(|l| {
        let amplitude = match k % 2000 {
            0..20 => 1.5,
            20..1000 => 0.025,
            _ => 0.06,
        };
        amplitude * (t * (60.0 + 10.0 * l as f64)).sin() * if k % 997 == 0 { 0.0 } else { 1.0 }
    });
    let tau = core::array::from_fn(|l| if (k / 700 + l) % 3 == 0 { -0.002 } else { 0.0 });
    (i, tau)
}

/// Lane `l` of the lanes' step (`states` after it, `got` its output) is,
/// bit for bit, the scalar step's (`expected` after it, `want`); `names`
/// names the four states, `tag` the step.
pub fn assert_lane_is_scalar(
    tag: &str,
    l: usize,
    (states, got): (&[Lanes<LANES>; 4], &MotorStep<Lanes<LANES>>),
    (expected, want): ([f64; 4], &MotorStep),
    names: [&str; 4],
) {
    for ((name, lanes), e) in names.iter().zip(states).zip(expected) {
        let g = lanes.0[l];
        assert_eq!(g.to_bits(), e.to_bits(), "{tag}: {name} {g:e} vs {e:e}");
    }
    let (friction, current) = (got.friction.0[l], got.current.0[l]);
    assert_eq!(
        friction.to_bits(),
        want.friction.to_bits(),
        "{tag}: friction"
    );
    assert_eq!(current.to_bits(), want.current.to_bits(), "{tag}: current");
}
