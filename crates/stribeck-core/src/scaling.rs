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

impl Scaling {
    /// `self` if every base is finite and > 0 (a scaled constructor's first
    /// check: a negative or zero base would flip or collapse the signals it
    /// scales, and a coefficient scaled by it could overflow to an infinity
    /// that the first step turns into NaN).
    pub fn checked(&self) -> Result<&Self, ConfigError> {
        positive("scaling.omega", self.omega, "finite and > 0 rad/s")?;
        positive("scaling.theta", self.theta, "finite and > 0 rad")?;
        positive("scaling.current", self.current, "finite and > 0 A")?;
        positive("scaling.torque", self.torque, "finite and > 0 N*m")?;
        Ok(self)
    }
}

impl Default for Scaling {
    fn default() -> Self {
        Self::SI
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{
        Compensation, ControlMode, ControllerConfig, ControllerInput, ControllerState,
    };
    use crate::presets::{table1_controller, TS};
    use crate::Q24;

    fn with(field: usize, value: f64) -> Scaling {
        let mut s = Scaling::from_ranges(400.0, 100.0, 2.0, 0.0589).unwrap();
        *[&mut s.omega, &mut s.theta, &mut s.current, &mut s.torque][field] = value;
        s
    }

    #[test]
    fn a_base_not_finite_and_positive_is_refused_naming_it() {
        let params = table1_controller(ControlMode::Velocity, Compensation::DobRtob);
        let names = [
            "scaling.omega",
            "scaling.theta",
            "scaling.current",
            "scaling.torque",
        ];
        for (field, name) in names.into_iter().enumerate() {
            for bad in [
                0.0,
                -0.0,
                -128.0,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ] {
                let e =
                    ControllerConfig::<f32>::new_scaled(&params, TS, with(field, bad)).unwrap_err();
                assert_eq!(e.parameter, name, "{bad}");
                assert!(e.allowed.contains("> 0"), "{e}");
                let e =
                    ControllerConfig::<Q24>::new_scaled(&params, TS, with(field, bad)).unwrap_err();
                assert_eq!(e.parameter, name, "{bad}");
            }
            // a valid base of any size is taken
            assert!(ControllerConfig::<f64>::new_scaled(&params, TS, with(field, 3.5)).is_ok());
        }
    }

    /// Found by the config fuzzer: a negative speed unit made the scaled
    /// zero-speed band negative, the f32 ramp's gain -inf, and the first
    /// step from rest `-inf * 0` = NaN in tau_ext_hat.
    #[test]
    fn the_fuzzed_negative_speed_unit_is_refused_and_si_still_steps() {
        let params = crate::controller::ControllerParams {
            zero_speed_band: 2.121_995_791e-314,
            ..table1_controller(ControlMode::None, Compensation::DobRtob)
        };
        let s = Scaling {
            omega: -128.0,
            theta: 1.0,
            current: 2.98,
            torque: 2.98,
        };
        let e = ControllerConfig::<f32>::new_scaled(&params, TS, s).unwrap_err();
        assert_eq!(e.parameter, "scaling.omega");
        // in SI units the band is positive: refused as too narrow for f32, or built and finite
        match ControllerConfig::<f32>::new_scaled(&params, TS, Scaling::SI) {
            Ok(c) => {
                let out = c.step(&mut ControllerState::default(), &ControllerInput::default());
                assert!(
                    out.tau_ext_hat.is_finite() && out.current.is_finite(),
                    "{out:?}"
                );
            }
            Err(e) => assert_eq!(e.parameter, "friction_model.zero_speed_band", "{e}"),
        }
    }
}
