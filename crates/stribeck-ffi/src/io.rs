//! The C types of one control period: the inputs, read in place as the
//! core's [`ControllerInput`], and the outputs, built from its
//! [`ControllerOutput`].

use core::mem::{align_of, offset_of, size_of};

use stribeck_core::{ControllerInput, ControllerOutput, Q24};

/// Inputs of one period, f32, SI units (rad/s, rad).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StribeckInputF32 {
    /// Measured speed.
    pub omega: f32,
    /// Measured angle (position mode).
    pub theta: f32,
    /// Speed reference (position mode: feedforward).
    pub omega_ref: f32,
    /// Angle reference (position mode).
    pub theta_ref: f32,
}

/// Outputs of one period, f32, SI units (A, N*m, rad/s).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StribeckOutputF32 {
    /// Current command after saturation: send this to the drive.
    pub current: f32,
    /// Velocity PID proportional part.
    pub p: f32,
    /// Velocity PID integral part.
    pub i: f32,
    /// Velocity PID derivative part.
    pub d: f32,
    /// Friction compensation current (before saturation).
    pub compensation: f32,
    /// DOB estimate.
    pub tau_dis_hat: f32,
    /// RTOB estimate.
    pub tau_ext_hat: f32,
    /// Speed reference the velocity loop followed.
    pub omega_ref: f32,
    /// 1: an input was NaN and the last command was held; 2: the config was
    /// never initialised (the output is 0); else 0.
    pub held: u8,
}

/// Inputs of one period, Q7.24 raw bits of per-unit values (see `StribeckScaling`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StribeckInputQ24 {
    /// Measured speed, speed units.
    pub omega: i32,
    /// Measured angle, angle units.
    pub theta: i32,
    /// Speed reference, speed units.
    pub omega_ref: i32,
    /// Angle reference, angle units.
    pub theta_ref: i32,
}

/// Outputs of one period, Q7.24 raw bits of per-unit values.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StribeckOutputQ24 {
    /// Current command, current units.
    pub current: i32,
    /// Velocity PID proportional part, current units.
    pub p: i32,
    /// Velocity PID integral part, current units.
    pub i: i32,
    /// Velocity PID derivative part, current units.
    pub d: i32,
    /// Friction compensation, current units.
    pub compensation: i32,
    /// DOB estimate, torque units.
    pub tau_dis_hat: i32,
    /// RTOB estimate, torque units.
    pub tau_ext_hat: i32,
    /// Speed reference followed, speed units.
    pub omega_ref: i32,
    /// 2: the config was never initialised (the output is 0); else 0.
    pub held: u8,
}

/// `held` of a step on a config that no init wrote.
const NOT_READY: u8 = 2;

// The C inputs are read in place as the core's input (repr(C), the same four
// fields in the same order; Q24 is a repr(transparent) i32): no copy, so the
// step can hand them on without a frame of its own.
macro_rules! input_view {
    ($name:ident, $c:ty, $t:ty) => {
        const _: () = assert!(
            size_of::<$c>() == size_of::<ControllerInput<$t>>()
                && align_of::<$c>() == align_of::<ControllerInput<$t>>()
                && offset_of!($c, omega) == offset_of!(ControllerInput<$t>, omega)
                && offset_of!($c, theta) == offset_of!(ControllerInput<$t>, theta)
                && offset_of!($c, omega_ref) == offset_of!(ControllerInput<$t>, omega_ref)
                && offset_of!($c, theta_ref) == offset_of!(ControllerInput<$t>, theta_ref)
                && size_of::<$t>() == 4,
            "the C input and the core's input differ in layout"
        );

        /// The C input as the core's input.
        pub(crate) fn $name(input: &$c) -> &ControllerInput<$t> {
            // SAFETY: the same layout (asserted above), and every bit
            // pattern is a valid f32 / i32.
            unsafe { &*(input as *const $c).cast::<ControllerInput<$t>>() }
        }
    };
}

input_view!(input_f32, StribeckInputF32, f32);
input_view!(input_q24, StribeckInputQ24, Q24);

/// A C output struct: a step's output in the C types.
pub(crate) trait COutput<T> {
    fn from_step(o: ControllerOutput<T>) -> Self;
    /// The output of a step on a config that no init wrote.
    fn not_ready() -> Self;
}

// The field list once for both precisions; `$c` turns a core number into
// its C field (f32 as it is, Q7.24 as its raw bits).
macro_rules! c_output {
    ($out:ty, $t:ty, $c:expr) => {
        impl COutput<$t> for $out {
            #[inline(always)]
            fn from_step(o: ControllerOutput<$t>) -> Self {
                Self {
                    current: $c(o.current),
                    p: $c(o.p),
                    i: $c(o.i),
                    d: $c(o.d),
                    compensation: $c(o.compensation),
                    tau_dis_hat: $c(o.tau_dis_hat),
                    tau_ext_hat: $c(o.tau_ext_hat),
                    omega_ref: $c(o.omega_ref),
                    held: o.held as u8,
                }
            }

            fn not_ready() -> Self {
                Self {
                    held: NOT_READY,
                    ..Self::default()
                }
            }
        }
    };
}

c_output!(StribeckOutputF32, f32, |x: f32| x);
c_output!(StribeckOutputQ24, Q24, Q24::to_bits);
