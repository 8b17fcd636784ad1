//! What the plant-in-lanes tests (`lanes_substeps.rs`, `lanes_lugre.rs`)
//! drive their lanes with.

use stribeck_core::presets::TS;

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
