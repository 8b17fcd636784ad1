//! Reaction torque observer (RTOB): the DOB with the friction model removed.
//!
//! ```text
//! tau_ext_hat = -( g/(s+g) * (Ktn*i_ref + Jn*g*omega - F_hat(omega)) - Jn*g*omega )
//! ```
//!
//! discretised exactly as the DOB ([`crate::dob`]) with `f[k] = F_hat(omega[k])`,
//! the controller's friction model ([`crate::friction::FrictionModel`], which
//! the controller owns: [`crate::ControllerConfig::friction_model`]).
//! With a perfect model it estimates the external torque alone, positive when
//! it accelerates the rotor forward.

use crate::dob::{DobConfig, DobState, ObserverParams};
use crate::error::ConfigError;
use crate::friction::FrictionModel;
use crate::lanes::Lanes;
use crate::scalar::{Number, Scalar};
use crate::scaling::Scaling;

/// The reaction torque observer built for a control period.
///
/// The friction model `F_hat` it removes is the controller's (one model for
/// the RTOB and the `model` feedforward), passed to each step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RtobConfig<T: Number> {
    /// The observer filter (its own cutoff, which may differ from the DOB's).
    pub observer: DobConfig<T>,
}

impl<T: Scalar> RtobConfig<T> {
    /// Builds the RTOB from observer parameters (SI units).
    pub fn new(params: &ObserverParams, ts: f64) -> Result<Self, ConfigError> {
        Self::new_scaled(params, ts, &Scaling::SI)
    }

    /// The same in the units of `scaling`.
    pub fn new_scaled(
        params: &ObserverParams,
        ts: f64,
        scaling: &Scaling,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            observer: DobConfig::new_scaled(params, ts, "observer.reaction_cutoff", scaling)?,
        })
    }

    /// `tau_ext_hat[k]` (N*m) from `i[k-1]` (A) and `omega[k]` (rad/s), with
    /// `F_hat` the friction model `friction` (in the same units).
    #[inline(always)]
    pub fn step(
        &self,
        state: &mut DobState<T>,
        current: T,
        omega: T,
        friction: &FrictionModel<T>,
    ) -> T {
        self.step_with_friction(state, current, omega, friction.torque(omega))
    }
}

impl<const N: usize> RtobConfig<Lanes<N>> {
    /// The RTOBs of `N` motors side by side (see [`DobConfig::lanes`]).
    pub fn lanes(each: &[&RtobConfig<f64>; N]) -> Self {
        Self {
            observer: DobConfig::lanes(&each.map(|r| &r.observer)),
        }
    }
}

// The step, written once for scalars and lanes.
impl<T: Number> RtobConfig<T> {
    /// `tau_ext_hat[k]` (N*m) given `F_hat(omega[k])` already evaluated.
    #[inline(always)]
    pub fn step_with_friction(
        &self,
        state: &mut DobState<T>,
        current: T,
        omega: T,
        friction: T,
    ) -> T {
        -self.observer.filter(state, current, omega, friction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::FrictionParams;
    use crate::lowpass::Method;

    #[test]
    fn friction_at_constant_speed_is_not_external_torque() {
        let law = FrictionParams::coulomb_viscous(0.0043, 2e-5);
        let model = FrictionModel::<f64>::new(&law, 0.01).unwrap();
        let p = ObserverParams {
            nominal_inertia: 9.1e-5,
            nominal_torque_constant: 0.134,
            cutoff: 200.0,
            method: Method::Zoh,
        };
        let rtob = RtobConfig::new(&p, 1e-4).unwrap();
        let mut st = DobState::default();
        // current exactly balancing friction plus a 1 mN*m push backwards
        let omega = 20.0;
        let current = (law.torque(omega) + 0.001) / 0.134;
        let mut est = 0.0;
        for _ in 0..5000 {
            est = rtob.step(&mut st, current, omega, &model);
        }
        assert!((est + 0.001).abs() < 1e-12, "{est}");
    }
}
