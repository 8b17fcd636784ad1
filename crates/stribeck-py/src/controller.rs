//! A stateful controller for hardware-in-the-loop use from Python.

use pyo3::prelude::*;
use stribeck_core::sanitise::has_nan;
use stribeck_core::{
    ControllerConfig, ControllerInput, ControllerOutput, ControllerState, Scalar, Q24,
};

use crate::config::{parse, PrecisionName};

// One per Python object, never moved in a hot loop: the size difference is harmless.
#[allow(clippy::large_enum_variant)]
enum Precision {
    F64(ControllerConfig<f64>, ControllerState<f64>),
    F32(ControllerConfig<f32>, ControllerState<f32>),
    Q(ControllerConfig<Q24>, ControllerState<Q24>),
}

/// `(current, p, i, d, compensation, tau_dis_hat, tau_ext_hat, omega_ref, held)`.
type StepTuple = (f64, f64, f64, f64, f64, f64, f64, f64, bool);

/// The core controller with its state; `configure` swaps the config and keeps the state.
#[pyclass(module = "stribeck._native", name = "Controller")]
pub struct NativeController {
    inner: Precision,
}

fn step<T: Scalar>(
    config: &ControllerConfig<T>,
    state: &mut ControllerState<T>,
    [omega, theta, omega_ref, theta_ref]: [f64; 4],
) -> ControllerOutput<f64> {
    // Tested in SI: fixed point would read a NaN as 0 after the conversion.
    let si = ControllerInput {
        omega,
        theta,
        omega_ref,
        theta_ref,
    };
    if has_nan(config.mode(), &si) {
        return config.output_to_si(&config.hold(state));
    }
    let input = config.input_from_si(omega, theta, omega_ref, theta_ref);
    config.output_to_si(&config.step(state, &input))
}

#[pymethods]
impl NativeController {
    #[new]
    #[pyo3(signature = (config, precision = "f64"))]
    fn new(config: &Bound<'_, PyAny>, precision: &str) -> PyResult<Self> {
        let parsed = parse(config)?;
        let inner = match PrecisionName::parse(precision)? {
            PrecisionName::F64 => Precision::F64(parsed.controller()?, ControllerState::default()),
            PrecisionName::F32 => Precision::F32(parsed.controller()?, ControllerState::default()),
            PrecisionName::Q => Precision::Q(parsed.controller()?, ControllerState::default()),
        };
        Ok(Self { inner })
    }

    /// Replaces the config and keeps the state (bumpless).
    fn configure(&mut self, config: &Bound<'_, PyAny>) -> PyResult<()> {
        let parsed = parse(config)?;
        match &mut self.inner {
            Precision::F64(c, _) => *c = parsed.controller()?,
            Precision::F32(c, _) => *c = parsed.controller()?,
            Precision::Q(c, _) => *c = parsed.controller()?,
        }
        Ok(())
    }

    /// One control period; returns the command and its parts as a tuple
    /// `(current, p, i, d, compensation, tau_dis_hat, tau_ext_hat, omega_ref, held)`.
    /// Infinite inputs are saturated; a NaN holds the last command (`held`).
    fn step(
        &mut self,
        omega: f64,
        theta: f64,
        omega_ref: f64,
        theta_ref: f64,
    ) -> PyResult<StepTuple> {
        let values = [omega, theta, omega_ref, theta_ref];
        let o = match &mut self.inner {
            Precision::F64(c, s) => step(c, s, values),
            Precision::F32(c, s) => step(c, s, values),
            Precision::Q(c, s) => step(c, s, values),
        };
        Ok((
            o.current,
            o.p,
            o.i,
            o.d,
            o.compensation,
            o.tau_dis_hat,
            o.tau_ext_hat,
            o.omega_ref,
            o.held,
        ))
    }

    /// The controller's friction terms now, SI:
    /// `(coulomb, coulomb_negative, viscous, viscous_negative)`.
    fn friction_estimate(&self) -> (f64, f64, f64, f64) {
        let f = match &self.inner {
            Precision::F64(c, s) => c.friction_estimate(s),
            Precision::F32(c, s) => c.friction_estimate(s),
            Precision::Q(c, s) => c.friction_estimate(s),
        };
        let ([cp, cn], [vp, vn]) = (f.coulomb, f.viscous);
        (cp, cn, vp, vn)
    }

    /// Back to rest.
    fn reset(&mut self) {
        match &mut self.inner {
            Precision::F64(_, s) => s.reset(),
            Precision::F32(_, s) => s.reset(),
            Precision::Q(_, s) => s.reset(),
        }
    }
}
