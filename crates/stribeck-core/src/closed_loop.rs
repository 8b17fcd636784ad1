//! Plant + sensor + controller, one control period at a time, recorded.
//!
//! Timeline of control period `k` (`t = k*ts`):
//!
//! 1. the sensor reads the plant at `t` (plus velocity noise `n_omega[k]`);
//! 2. the controller computes `i[k]` from that reading and the references;
//! 3. the plant receives `i[k]` (or `i[k-1]` with a computation delay) plus
//!    current noise `n_i[k]`, and `tau_ext[k]`, both held over `[t, t+ts)`,
//!    and integrates with its substeps;
//! 4. the sample recorded for `k` holds the state at `t` and what was applied
//!    over the period that starts there.
//!
//! The plant is `f64`; the controller runs in any [`Scalar`] and in the units
//! of its [`crate::Scaling`], converted at the boundary, so an `f32` or fixed-point
//! controller sees exactly the rounding firmware would.

use crate::controller::{ControllerConfig, ControllerState};
use crate::motor::{MotorConfig, MotorState};
pub use crate::sample::Sample;
use crate::scalar::Scalar;
use crate::sensor::{SensorConfig, SensorState};

/// Plant, sensor and controller built for one control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedLoopConfig<T: Scalar> {
    /// The plant.
    pub motor: MotorConfig,
    /// The sensor.
    pub sensor: SensorConfig,
    /// The controller.
    pub controller: ControllerConfig<T>,
}

/// Memory of the whole loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClosedLoopState<T: Scalar> {
    /// Plant.
    pub motor: MotorState,
    /// Sensor.
    pub sensor: SensorState,
    /// Controller.
    pub controller: ControllerState<T>,
    /// Command waiting for the next period (computation delay only), A.
    pub pending_current: f64,
}

/// Inputs of one control period, SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepInput {
    /// External torque on the rotor, N*m.
    pub tau_ext: f64,
    /// Speed reference, rad/s.
    pub omega_ref: f64,
    /// Angle reference, rad.
    pub theta_ref: f64,
    /// Noise added to the current the plant receives, A.
    pub current_noise: f64,
    /// Noise added to the measured speed, rad/s.
    pub velocity_noise: f64,
}

/// One input signal over a run: a constant or one value per control period.
#[derive(Clone, Copy, Debug)]
pub enum Signal<'a> {
    /// The same value every period.
    Constant(f64),
    /// `values[k]` at period `k`.
    Series(&'a [f64]),
}

impl Signal<'_> {
    #[inline(always)]
    fn at(&self, k: usize) -> f64 {
        match self {
            Signal::Constant(v) => *v,
            Signal::Series(s) => s.get(k).copied().unwrap_or(0.0),
        }
    }

    fn fits(&self, steps: usize) -> bool {
        match self {
            Signal::Constant(_) => true,
            Signal::Series(s) => s.len() == steps,
        }
    }
}

/// The inputs of a whole run.
#[derive(Clone, Copy, Debug)]
pub struct Inputs<'a> {
    /// See [`StepInput::tau_ext`].
    pub tau_ext: Signal<'a>,
    /// See [`StepInput::omega_ref`].
    pub omega_ref: Signal<'a>,
    /// See [`StepInput::theta_ref`].
    pub theta_ref: Signal<'a>,
    /// See [`StepInput::current_noise`].
    pub current_noise: Signal<'a>,
    /// See [`StepInput::velocity_noise`].
    pub velocity_noise: Signal<'a>,
}

impl Default for Inputs<'_> {
    fn default() -> Self {
        Self {
            tau_ext: Signal::Constant(0.0),
            omega_ref: Signal::Constant(0.0),
            theta_ref: Signal::Constant(0.0),
            current_noise: Signal::Constant(0.0),
            velocity_noise: Signal::Constant(0.0),
        }
    }
}

impl Inputs<'_> {
    /// The name of the first series whose length is not `steps`.
    pub fn mismatch(&self, steps: usize) -> Option<&'static str> {
        [
            (self.tau_ext, "tau_ext"),
            (self.omega_ref, "omega_ref"),
            (self.theta_ref, "theta_ref"),
            (self.current_noise, "current_noise"),
            (self.velocity_noise, "velocity_noise"),
        ]
        .into_iter()
        .find(|(s, _)| !s.fits(steps))
        .map(|(_, name)| name)
    }

    /// The inputs of period `k`.
    #[inline(always)]
    pub fn at(&self, k: usize) -> StepInput {
        StepInput {
            tau_ext: self.tau_ext.at(k),
            omega_ref: self.omega_ref.at(k),
            theta_ref: self.theta_ref.at(k),
            current_noise: self.current_noise.at(k),
            velocity_noise: self.velocity_noise.at(k),
        }
    }
}

impl<T: Scalar> ClosedLoopConfig<T> {
    /// One control period (see the module docs for the timeline).
    #[inline]
    pub fn step(&self, state: &mut ClosedLoopState<T>, input: &StepInput) -> Sample {
        self.period(state, input)
    }

    /// [`Self::step`], its sample written into `out`: the caller's storage
    /// (a recorder's buffer), so that a caller that keeps every sample does
    /// not copy each one again (the step's own stores land there).
    #[inline]
    pub fn step_into(&self, state: &mut ClosedLoopState<T>, input: &StepInput, out: &mut Sample) {
        // `period` in line: `*out = self.step(..)` would build the sample in
        // a temporary and copy it (a call to memcpy)
        *out = self.period(state, input);
    }

    /// The body of [`Self::step`] and [`Self::step_into`].
    #[inline(always)]
    fn period(&self, state: &mut ClosedLoopState<T>, input: &StepInput) -> Sample {
        let (theta, omega, z) = (state.motor.theta, state.motor.omega, state.motor.z);
        let meas = self
            .sensor
            .measure(&mut state.sensor, theta, omega, input.velocity_noise);
        let controller_input =
            self.controller
                .input_from_si(meas.omega, meas.theta, input.omega_ref, input.theta_ref);
        let raw = self
            .controller
            .step(&mut state.controller, &controller_input);
        let out = self.controller.output_to_si(&raw);
        let estimate = self.controller.friction_estimate(&state.controller);
        let command = out.current;
        let applied = if self.sensor.computation_delay() {
            core::mem::replace(&mut state.pending_current, command)
        } else {
            command
        };
        let plant = self.motor.step(
            &mut state.motor,
            applied + input.current_noise,
            input.tau_ext,
        );
        Sample {
            theta,
            omega,
            theta_meas: meas.theta,
            omega_meas: meas.omega,
            i_ref: command,
            current: plant.current,
            tau_dis_hat: out.tau_dis_hat,
            tau_ext_hat: out.tau_ext_hat,
            tau_fric: plant.friction,
            tau_ext: input.tau_ext,
            p: out.p,
            i: out.i,
            d: out.d,
            compensation: out.compensation,
            omega_ref: out.omega_ref,
            z,
            ..Sample::default()
        }
        .with_friction_estimate(&estimate)
    }

    /// `steps` control periods; `record(k, &sample)` receives each one.
    ///
    /// Returns the name of an input series whose length is not `steps`
    /// (and runs nothing) instead of reading past its end.
    pub fn run(
        &self,
        state: &mut ClosedLoopState<T>,
        steps: usize,
        inputs: &Inputs<'_>,
        mut record: impl FnMut(usize, &Sample),
    ) -> Result<(), &'static str> {
        if let Some(name) = inputs.mismatch(steps) {
            return Err(name);
        }
        for k in 0..steps {
            let sample = self.step(state, &inputs.at(k));
            record(k, &sample);
        }
        Ok(())
    }
}
