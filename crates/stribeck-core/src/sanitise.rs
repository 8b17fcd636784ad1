//! What the controller steps on: inputs saturated, and NaN refused.
//!
//! A float controller must not be poisoned by one bad sample: an `inf` (an
//! `f64` of 1e39 converted to `f32`, an encoder glitch divided by a tiny
//! period) would turn into `inf - inf = NaN` inside the observers and stay in
//! their state for good. So the step first tests that every input the mode
//! reads is ordinary (within `+-SIGNAL_LIMIT`, which also rejects NaN: in
//! floats `|a| + |b|` against the limit, one compare for a pair of inputs,
//! [`Scalar::both_ordinary`]); the rare input
//! that is not goes to a cold path, which holds the last command on a NaN
//! ([`ControllerOutput::held`], the state untouched) and otherwise lets the
//! step go on with the input saturated at `+-SIGNAL_LIMIT`. The limits the state runs into
//! (current, speed command, integrator) are saturated the same way when the
//! config is built, so every state stays finite for every finite or infinite
//! input. Fixed point has neither `inf` nor NaN: the test compiles away.

use crate::controller::{
    ControlMode, ControllerConfig, ControllerInput, ControllerOutput, ControllerState,
};
use crate::scalar::Scalar;

/// Whether `a` or `b` is NaN: one unordered compare (x86 `ucomiss`, Arm
/// `vcmp`) tests both; never for fixed point.
#[inline(always)]
fn either_nan<T: Scalar>(a: T, b: T) -> bool {
    a.partial_cmp(&b).is_none()
}

/// Whether an input the controller reads in `mode` is NaN (the angles are
/// read in position mode only).
#[inline(always)]
pub fn has_nan<T: Scalar>(mode: ControlMode, input: &ControllerInput<T>) -> bool {
    either_nan(input.omega, input.omega_ref)
        || (mode == ControlMode::Position && either_nan(input.theta, input.theta_ref))
}

/// Whether every input the controller reads in `mode` is within
/// `+-Scalar::SIGNAL_LIMIT` (so none is NaN or infinite), or false for
/// some that are (see [`Scalar::both_ordinary`]: those take the path of
/// [`ControllerConfig::unusual`], which leaves them as they are).
#[inline(always)]
pub(crate) fn ordinary<T: Scalar>(mode: ControlMode, input: &ControllerInput<T>) -> bool {
    T::both_ordinary(input.omega, input.omega_ref)
        & (mode != ControlMode::Position || T::both_ordinary(input.theta, input.theta_ref))
}

impl<T: Scalar> ControllerConfig<T> {
    /// An input that is not [`ordinary`]: `Err` with the held output if
    /// one it reads is NaN, else `Ok` with every value saturated at
    /// `+-Scalar::SIGNAL_LIMIT` (the step then goes on with it).
    #[cold]
    #[inline(never)]
    pub(crate) fn unusual(
        &self,
        state: &ControllerState<T>,
        input: ControllerInput<T>,
    ) -> Result<ControllerInput<T>, ControllerOutput<T>> {
        // By value: a reference would make the caller keep its input in
        // memory on the common path too.
        if has_nan(self.mode(), &input) {
            return Err(self.hold(state));
        }
        Ok(ControllerInput {
            omega: input.omega.saturate_signal(),
            theta: input.theta.saturate_signal(),
            omega_ref: input.omega_ref.saturate_signal(),
            theta_ref: input.theta_ref.saturate_signal(),
        })
    }

    /// The output of a period that is skipped because an input is NaN: the
    /// last command `state.current`, `held` set, the other parts 0 (not
    /// computed). The state is not touched.
    #[cold]
    #[inline(never)]
    pub fn hold(&self, state: &ControllerState<T>) -> ControllerOutput<T> {
        ControllerOutput {
            current: state.current,
            held: true,
            ..ControllerOutput::default()
        }
    }
}
