//! Which step a controller runs, chosen once when its config is built.
//!
//! A config knows its loop, its compensation and which terms are off, so
//! the common case need not test them every period. The paper's controller
//! (velocity PI + DOB + RTOB with equal cutoffs, a one-term observer filter:
//! `"zoh"` or `"backward_diff"`, a Coulomb + viscous friction model, no
//! low-speed extension) takes the lean path:
//! [`ControllerConfig::step_shaped`] with a constant [`Shape`], so the tests
//! of the position loop, of the other compensations, of the derivative and
//! of the filter's second term compile away. Every other config without a
//! low-speed extension runs the same function with the shape read from the
//! config, and the extensions take `step_extended`. There is one
//! implementation of each equation: both paths call the same block functions
//! (the DOB, the friction model, the PID), only with their switches known or
//! not known at compile time; a test holds the two paths bit for bit equal.

use crate::blocks::{Command, Observers};
use crate::controller::{
    Compensation, ControlMode, ControllerConfig, ControllerInput, ControllerOutput,
    ControllerState, Estimates,
};
use crate::sanitise::ordinary;
use crate::scalar::Scalar;

/// The step a config runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum StepPath {
    /// [`Shape::LEAN`]: the paper's velocity PI + DOB + RTOB.
    Lean,
    /// The same step with the config's own [`Shape`].
    General,
    /// A low-speed extension is on: `step_extended`.
    Extended,
}

/// The switches of a step: constants on the lean path, the config's fields
/// on the general one.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shape {
    pub(crate) mode: ControlMode,
    /// `compensation == DobRtob` (tested before the other compensations).
    pub(crate) all_but_external: bool,
    /// The RTOB is evaluated through the DOB's filter (equal cutoffs).
    pub(crate) shared_filter: bool,
    /// The velocity PID computes a derivative.
    pub(crate) derivative: bool,
    /// The observer filters use their previous input (`"bilinear"`).
    pub(crate) previous_input: bool,
    /// The friction model may have a Stribeck bump (its own flag then
    /// decides; the paper's Coulomb + viscous model has none).
    pub(crate) stribeck: bool,
}

impl Shape {
    /// The paper's controller.
    const LEAN: Self = Self {
        mode: ControlMode::Velocity,
        all_but_external: true,
        shared_filter: true,
        derivative: false,
        previous_input: false,
        stribeck: false,
    };
}

impl StepPath {
    /// The path of a config whose other fields are set.
    pub(crate) fn of<T: Scalar>(config: &ControllerConfig<T>) -> Self {
        if config.is_extended() {
            Self::Extended
        } else if config.compensation == Compensation::DobRtob && config.shape_is(&Shape::LEAN) {
            Self::Lean
        } else {
            Self::General
        }
    }
}

impl<T: Scalar> ControllerConfig<T> {
    /// The switches as this config has them.
    #[inline(always)]
    pub(crate) fn shape(&self) -> Shape {
        Shape {
            mode: self.mode,
            all_but_external: self.compensates_all_but_external,
            shared_filter: self.rtob_shares_dob_filter,
            derivative: self.velocity_pid.has_derivative(),
            previous_input: self.dob.uses_previous_input,
            stribeck: self.friction.has_stribeck,
        }
    }

    fn shape_is(&self, s: &Shape) -> bool {
        let own = self.shape();
        own.mode == s.mode
            && own.all_but_external == s.all_but_external
            && own.shared_filter == s.shared_filter
            && own.derivative == s.derivative
            && own.previous_input == s.previous_input
            && own.stribeck == s.stribeck
    }

    /// One control period: see the module docs of [`crate::controller`]
    /// for the equations.
    #[inline]
    pub fn step(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
    ) -> ControllerOutput<T> {
        match self.path {
            StepPath::Lean => self.step_shaped(state, input, &Shape::LEAN),
            _ => self.step_other(state, input, |out| out),
        }
    }

    /// Whether this config takes the lean path (the paper's controller,
    /// see the module docs): fixed when the config is built.
    pub fn is_lean(&self) -> bool {
        self.path == StepPath::Lean
    }

    /// [`Self::step`] with its output handed to `sink`, for firmware: the
    /// lean path on an ordinary input is inlined into the caller and each
    /// path hands its output to `sink` where it is formed (the C ABI writes
    /// its own struct once, with no copy that the paths would share); the
    /// other paths, and an input to saturate or hold, are one call out of
    /// line, so that the lean path's code alone sets the caller's registers
    /// and stack, and calls nothing (no registers to save for a call).
    #[inline(always)]
    pub fn step_with<R>(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
        sink: impl FnOnce(ControllerOutput<T>) -> R,
    ) -> R {
        match self.path {
            // The general shape gives the same bits (tested), so the rare
            // unusual input takes it out of line.
            StepPath::Lean if ordinary(Shape::LEAN.mode, input) => {
                sink(self.step_shaped(state, input, &Shape::LEAN))
            }
            _ => self.step_out_of_line(state, input, sink),
        }
    }

    #[inline(never)]
    fn step_out_of_line<R>(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
        sink: impl FnOnce(ControllerOutput<T>) -> R,
    ) -> R {
        self.step_other(state, input, sink)
    }

    /// The paths other than the lean one.
    #[inline(always)]
    fn step_other<R>(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
        sink: impl FnOnce(ControllerOutput<T>) -> R,
    ) -> R {
        match self.path {
            StepPath::Extended => sink(self.step_extended_sanitised(state, input)),
            _ => sink(self.step_shaped(state, input, &self.shape())),
        }
    }

    /// The extended step on a sanitised input.
    #[inline(always)]
    fn step_extended_sanitised(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
    ) -> ControllerOutput<T> {
        if ordinary(self.mode, input) {
            // A copy: were the caller's input passed by reference to the
            // out-of-line step, the caller would keep it in memory on every
            // path (the C ABI builds it from its own struct).
            let copy = *input;
            self.step_extended(state, &copy)
        } else {
            match self.unusual(state, *input) {
                Ok(within) => self.step_extended(state, &within),
                Err(held) => held,
            }
        }
    }

    /// The step without low-speed extensions, its switches in `shape`.
    #[inline(always)]
    fn step_shaped(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
        shape: &Shape,
    ) -> ControllerOutput<T> {
        // A NaN holds the command, huge inputs are saturated: crate::sanitise.
        let saturated;
        let input = if ordinary(shape.mode, input) {
            input
        } else {
            match self.unusual(state, *input) {
                Ok(within) => {
                    saturated = within;
                    &saturated
                }
                Err(held) => return held,
            }
        };
        let omega = input.omega;
        let Estimates {
            tau_dis_hat,
            tau_ext_hat,
            friction: friction_measured,
        } = self.observe_shaped(state, omega, shape);
        let omega_ref = self.speed_command(state, input, shape.mode);
        let torque = if shape.all_but_external {
            tau_dis_hat + tau_ext_hat
        } else {
            self.compensation.torque(
                [tau_dis_hat, tau_ext_hat],
                friction_measured,
                self.friction_from_reference,
                || self.friction.torque(omega_ref),
            )
        };
        self.command(
            state,
            shape,
            omega,
            omega_ref,
            torque,
            [tau_dis_hat, tau_ext_hat],
        )
    }

    /// [`Self::observe`] with the switches of `shape`.
    #[inline(always)]
    pub(crate) fn observe_shaped(
        &self,
        state: &mut ControllerState<T>,
        omega: T,
        shape: &Shape,
    ) -> Estimates<T> {
        let observers = Observers {
            dob: &self.dob,
            rtob: &self.rtob,
            shared_filter: shape.shared_filter,
            previous_input: shape.previous_input,
        };
        let current = state.current;
        let tau_dis_hat = observers.disturbance(&mut state.dob, current, omega);
        let friction = self.friction.torque_shaped(omega, shape.stribeck);
        let tau_ext_hat =
            observers.reaction(&mut state.rtob, current, omega, friction, tau_dis_hat);
        Estimates {
            tau_dis_hat,
            tau_ext_hat,
            friction,
        }
    }

    /// The speed the velocity loop follows: the position loop's output plus
    /// `omega_ref` in position mode, else `omega_ref`.
    #[inline(always)]
    pub(crate) fn speed_command(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
        mode: ControlMode,
    ) -> T {
        match mode {
            ControlMode::Position => {
                self.position_pid
                    .step(
                        &mut state.position_pid,
                        input.theta_ref,
                        input.theta,
                        input.omega_ref,
                        self.speed_limit,
                    )
                    .total
            }
            _ => input.omega_ref,
        }
    }

    /// The command from the compensation torque: torque mode or the velocity
    /// PID; `estimates` are `[tau_dis_hat, tau_ext_hat]`, reported.
    #[inline(always)]
    pub(crate) fn command(
        &self,
        state: &mut ControllerState<T>,
        shape: &Shape,
        omega: T,
        omega_ref: T,
        torque: T,
        estimates: [T; 2],
    ) -> ControllerOutput<T> {
        let [tau_dis_hat, tau_ext_hat] = estimates;
        let command = Command {
            pid: &self.velocity_pid,
            inv_torque_constant: self.inv_torque_constant,
            current_limit: self.current_limit,
            velocity: shape.mode != ControlMode::None,
            derivative: shape.derivative,
        };
        let (compensation, pid) = command.step(&mut state.velocity_pid, omega, omega_ref, torque);
        state.current = pid.total;
        ControllerOutput {
            current: pid.total,
            p: pid.p,
            i: pid.i,
            d: pid.d,
            compensation,
            tau_dis_hat,
            tau_ext_hat,
            omega_ref,
            held: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::{table1_controller, TS};
    use crate::{ControllerParams, PidParams, Scaling, Q24};

    fn paper_pi() -> ControllerParams {
        ControllerParams {
            velocity_pid: PidParams {
                kd: 0.0,
                derivative_filter: 0.0,
                ki: 0.05,
                integral_limit: 0.5,
                ..table1_controller(ControlMode::Velocity, Compensation::DobRtob).velocity_pid
            },
            ..table1_controller(ControlMode::Velocity, Compensation::DobRtob)
        }
    }

    /// The lean path against the general one on the same config: every
    /// output and every state bit for bit, over inputs that saturate the
    /// ramp, the integrator and the output, and hold on NaN.
    fn lean_equals_general<T: Scalar>(scaling: Scaling) {
        let lean = ControllerConfig::<T>::new_scaled(&paper_pi(), TS, scaling).unwrap();
        assert_eq!(lean.path, StepPath::Lean);
        let mut general = lean;
        general.path = StepPath::General;
        let (mut a, mut b) = (ControllerState::default(), ControllerState::default());
        let mut seed = 0x9e37_79b9_u32;
        let mut noise = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            seed as f64 / u32::MAX as f64 - 0.5
        };
        for k in 0..4000 {
            let special = match k % 97 {
                13 => f64::NAN,
                29 => 1e39,
                41 => -f64::INFINITY,
                _ => 0.0,
            };
            let omega = 40.0 * noise() + special;
            let reference = 30.0 * (k as f64 * 2e-3).sin() + 2.0 * noise();
            let input = lean.input_from_si(omega, 0.0, reference, 0.0);
            let mut c = a;
            let x = lean.step(&mut a, &input);
            let y = general.step(&mut b, &input);
            assert_eq!(x, y, "step {k}");
            assert_eq!(a, b, "state after step {k}");
            // and the sink form is the same step
            assert_eq!(lean.step_with(&mut c, &input, |o| o), x);
            assert_eq!(c, a);
        }
    }

    #[test]
    fn the_lean_path_is_the_general_step_bit_for_bit() {
        lean_equals_general::<f32>(Scaling::SI);
        lean_equals_general::<f64>(Scaling::SI);
        let q = Scaling::from_ranges(100.0, 100.0, 3.0, crate::presets::TORQUE_CONSTANT).unwrap();
        lean_equals_general::<Q24>(q);
    }

    #[test]
    fn only_the_paper_controller_takes_the_lean_path() {
        let path = |p: &ControllerParams| ControllerConfig::<f32>::new(p, TS).unwrap().path;
        assert_eq!(path(&paper_pi()), StepPath::Lean);
        let with_d = table1_controller(ControlMode::Velocity, Compensation::DobRtob);
        assert_eq!(path(&with_d), StepPath::General);
        let torque = ControllerParams {
            mode: ControlMode::None,
            ..paper_pi()
        };
        assert_eq!(path(&torque), StepPath::General);
        let split = ControllerParams {
            reaction_cutoff: Some(100.0),
            ..paper_pi()
        };
        assert_eq!(path(&split), StepPath::General);
        let mut tustin = paper_pi();
        tustin.observer.method = crate::Method::Bilinear;
        tustin.reaction_cutoff = None;
        assert_eq!(path(&tustin), StepPath::General);
        let demand = ControllerParams {
            low_speed: crate::LowSpeed::Demand,
            ..paper_pi()
        };
        assert_eq!(path(&demand), StepPath::Extended);
        // A Stribeck bump in the model: the general step (which evaluates it).
        let mut bumped = paper_pi();
        bumped.friction_model.positive.breakaway = 2.0 * bumped.friction_model.positive.coulomb;
        assert_eq!(path(&bumped), StepPath::General);
        let general = ControllerConfig::<f32>::new(&bumped, TS).unwrap();
        let mut lean = general;
        lean.path = StepPath::Lean;
        let (mut a, mut b) = (ControllerState::default(), ControllerState::default());
        let input = general.input_from_si(0.3, 0.0, 1.0, 0.0);
        // The lean step leaves the bump out: the general one is the model.
        let (x, y) = (general.step(&mut a, &input), lean.step(&mut b, &input));
        assert_ne!(x.tau_ext_hat, y.tau_ext_hat);
    }
}
