//! Per-unit scaling of the controller's signals.
//!
//! The controller may run on signals divided by a base value each: speed in
//! units of `omega` rad/s, angle in units of `theta` rad, current in units of
//! `current` A, torque in units of `torque` N*m. Every coefficient is scaled
//! when the config is built, so the step code is the same for any base; with
//! [`Scaling::SI`] (all bases 1) the signals are plain SI values, which is what
//! `f32` and `f64` use. Fixed point needs signals of order 1:
//! [`Scaling::from_ranges`] picks the bases from the physical ranges.

use crate::error::{positive, ConfigError};

/// The base value of each signal, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scaling {
    /// One speed unit, rad/s.
    pub omega: f64,
    /// One angle unit, rad.
    pub theta: f64,
    /// One current unit, A.
    pub current: f64,
    /// One torque unit, N*m.
    pub torque: f64,
}

impl Scaling {
    /// No scaling: signals in SI units.
    pub const SI: Scaling = Scaling {
        omega: 1.0,
        theta: 1.0,
        current: 1.0,
        torque: 1.0,
    };

    /// Bases from the ranges the drive works in: the largest speed (rad/s),
    /// the largest angle (rad), the current limit (A) and the nominal torque
    /// constant (N*m/A). Each range maps to 1; torque is based on the torque
    /// at the current limit.
    pub fn from_ranges(
        max_speed: f64,
        max_angle: f64,
        current_limit: f64,
        torque_constant: f64,
    ) -> Result<Self, ConfigError> {
        let omega = positive("ranges.speed", max_speed, "finite and > 0 rad/s")?;
        let theta = positive("ranges.position", max_angle, "finite and > 0 rad")?;
        let current = positive(
            "current_limit",
            current_limit,
            "finite and > 0 A (fixed point needs a current limit)",
        )?;
        let kt = positive(
            "observer.nominal_torque_constant",
            torque_constant,
            "finite and > 0 N*m/A",
        )?;
        Ok(Self {
            omega,
            theta,
            current,
            torque: kt * current,
        })
    }
}

impl Default for Scaling {
    fn default() -> Self {
        Self::SI
    }
}
