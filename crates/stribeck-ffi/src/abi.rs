//! The exported functions and the `repr(C)` types they take.
//!
//! C passes plain numbers: the modes are `uint32_t` codes (a C enum holding
//! an unlisted value would be undefined behaviour in Rust), flags `uint8_t`.
//! Pointers must be valid for the call; init functions check for null.

use core::ffi::c_char;

use stribeck_core::{
    AdaptationParams, Compensation, ConfigError, ControlMode, ControllerConfig, ControllerParams,
    DirectionFriction, FrictionParams, LowSpeed, Lugre, Method, ObserverParams, PidParams, Scaling,
    Q24,
};

use crate::io::{
    input_f32, input_q24, COutput, StribeckInputF32, StribeckInputQ24, StribeckOutputF32,
    StribeckOutputQ24,
};
use crate::storage::{
    ConfigBlock, StribeckConfigF32, StribeckConfigQ24, StribeckStateF32, StribeckStateQ24,
};

/// Success.
pub const STRIBECK_OK: i32 = 0;
/// A parameter is out of range: see `StribeckError.parameter`.
pub const STRIBECK_BAD_PARAMETER: i32 = 1;
/// A pointer argument is null.
pub const STRIBECK_NULL_POINTER: i32 = 2;

/// `StribeckParams.mode`: torque mode, the command is the compensation alone.
pub const STRIBECK_MODE_TORQUE: u32 = 0;
/// `StribeckParams.mode`: velocity PID.
pub const STRIBECK_MODE_VELOCITY: u32 = 1;
/// `StribeckParams.mode`: position PID around the velocity PID.
pub const STRIBECK_MODE_POSITION: u32 = 2;

/// `StribeckParams.compensation`: none.
pub const STRIBECK_COMPENSATION_NONE: u32 = 0;
/// `StribeckParams.compensation`: feedforward of the friction model.
pub const STRIBECK_COMPENSATION_MODEL: u32 = 1;
/// `StribeckParams.compensation`: the DOB estimate (rejects external torque too).
pub const STRIBECK_COMPENSATION_DOB: u32 = 2;
/// `StribeckParams.compensation`: DOB + RTOB, all but the external torque.
pub const STRIBECK_COMPENSATION_DOB_RTOB: u32 = 3;

/// `StribeckParams.compensation`: the LuGre observer's friction (needs `bristle_stiffness`).
pub const STRIBECK_COMPENSATION_LUGRE: u32 = 4;

/// `StribeckParams.low_speed`: the model's ramp at the measured speed (the default).
pub const STRIBECK_LOW_SPEED_RAMP: u32 = 0;
/// `StribeckParams.low_speed`: the model at the reference speed.
pub const STRIBECK_LOW_SPEED_REFERENCE: u32 = 1;
/// `StribeckParams.low_speed`: inside the zero-speed band, the sign of the loop's demand.
pub const STRIBECK_LOW_SPEED_DEMAND: u32 = 2;

/// `StribeckParams.method`: zero-order hold (exact for a ZOH plant).
pub const STRIBECK_METHOD_ZOH: u32 = 0;
/// `StribeckParams.method`: bilinear (Tustin).
pub const STRIBECK_METHOD_BILINEAR: u32 = 1;
/// `StribeckParams.method`: backward difference.
pub const STRIBECK_METHOD_BACKWARD_DIFF: u32 = 2;

/// PID gains in SI units of the loop they close.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StribeckPid {
    /// `Kp` (velocity loop: A per rad/s; position loop: rad/s per rad).
    pub kp: f64,
    /// `Ki`, per second times the `Kp` unit.
    pub ki: f64,
    /// `Kd`, seconds times the `Kp` unit.
    pub kd: f64,
    /// Derivative filter time constant, s (0: unfiltered).
    pub derivative_filter: f64,
    /// Limit of the integral part (`INFINITY`: none).
    pub integral_limit: f64,
}

/// The identified friction law `F_hat`, per direction (magnitudes), SI units.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StribeckFriction {
    /// Coulomb friction for `omega >= 0`, N*m.
    pub coulomb: f64,
    /// Breakaway (static) friction for `omega >= 0`, N*m (>= coulomb).
    pub breakaway: f64,
    /// Viscous coefficient for `omega >= 0`, N*m*s/rad.
    pub viscous: f64,
    /// The same for `omega < 0`.
    pub coulomb_negative: f64,
    /// The same for `omega < 0`.
    pub breakaway_negative: f64,
    /// The same for `omega < 0`.
    pub viscous_negative: f64,
    /// Stribeck velocity, rad/s.
    pub stribeck_velocity: f64,
    /// Stribeck exponent.
    pub stribeck_exponent: f64,
}

/// Everything a controller is built from, in SI units.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StribeckParams {
    /// Control period, s.
    pub ts: f64,
    /// `STRIBECK_MODE_*`.
    pub mode: u32,
    /// `STRIBECK_COMPENSATION_*`.
    pub compensation: u32,
    /// Velocity PID: rad/s in, A out.
    pub velocity_pid: StribeckPid,
    /// Position PID: rad in, rad/s out.
    pub position_pid: StribeckPid,
    /// Nominal inertia `Jn`, kg*m^2.
    pub nominal_inertia: f64,
    /// Nominal torque constant `Ktn`, N*m/A.
    pub nominal_torque_constant: f64,
    /// DOB cutoff, rad/s.
    pub cutoff: f64,
    /// RTOB cutoff, rad/s; 0: the DOB's cutoff, and the RTOB then runs
    /// through the DOB's own filter (one low-pass fewer; a cutoff equal to
    /// the DOB's builds a filter of its own, rounded differently).
    pub reaction_cutoff: f64,
    /// `STRIBECK_METHOD_*`: the observers' discretisation.
    pub method: u32,
    /// The friction model.
    pub friction: StribeckFriction,
    /// Width of the zero-speed ramp of the model, rad/s.
    pub zero_speed_band: f64,
    /// Non-zero: the `model` feedforward at the reference speed.
    pub friction_from_reference: u8,
    /// Current limit, A (`INFINITY`: none; the Q7.24 controller needs it finite).
    pub current_limit: f64,
    /// Limit of the position loop's speed command, rad/s (`INFINITY`: none).
    pub speed_limit: f64,
    /// Q7.24 only: the largest speed, rad/s (the speed unit).
    pub speed_range: f64,
    /// Q7.24 only: the largest angle, rad (the angle unit).
    pub position_range: f64,
    /// `STRIBECK_LOW_SPEED_*`: the friction model's rule near zero speed.
    pub low_speed: u32,
    /// `u_eps` of `STRIBECK_LOW_SPEED_DEMAND`, A (0: 1 % of the breakaway current).
    pub demand_band: f64,
    /// LuGre bristle stiffness, N*m/rad (0: no LuGre model).
    pub bristle_stiffness: f64,
    /// LuGre bristle damping, N*m*s/rad.
    pub bristle_damping: f64,
    /// Memory of the online friction adaptation, s (0: no adaptation).
    pub adaptation_memory: f64,
    /// Adaptation: samples are taken above this speed, rad/s.
    pub adaptation_band: f64,
    /// Adaptation: the second speed of its basis, rad/s.
    pub adaptation_speed: f64,
}

/// Why a config was refused.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct StribeckError {
    /// `STRIBECK_OK` or the error code the init returned.
    pub code: i32,
    /// The value given.
    pub value: f64,
    /// The parameter, NUL-terminated (e.g. `"observer.cutoff"`, Python's spelling).
    pub parameter: [c_char; 64],
    /// Its allowed range in words, NUL-terminated (cut to fit).
    pub allowed: [c_char; 192],
}

/// The units of the Q7.24 controller's signals (one unit of each, SI).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StribeckScaling {
    /// Speed unit, rad/s.
    pub omega: f64,
    /// Angle unit, rad.
    pub theta: f64,
    /// Current unit, A.
    pub current: f64,
    /// Torque unit, N*m.
    pub torque: f64,
}

fn pid(p: &StribeckPid) -> PidParams {
    PidParams {
        kp: p.kp,
        ki: p.ki,
        kd: p.kd,
        derivative_filter: p.derivative_filter,
        integral_limit: p.integral_limit,
    }
}

/// The value of C code `code` in `table`, or the error naming `name`.
fn decode<T: Copy>(
    name: &'static str,
    code: u32,
    allowed: &'static str,
    table: &[(u32, T)],
) -> Result<T, ConfigError> {
    table
        .iter()
        .find(|(c, _)| *c == code)
        .map(|(_, value)| *value)
        .ok_or_else(|| ConfigError::new(name, code as f64, allowed))
}

/// The core's parameters, or the error of the code that is not listed.
pub(crate) fn controller_params(p: &StribeckParams) -> Result<ControllerParams, ConfigError> {
    use Compensation as C;
    let mode = decode(
        "mode",
        p.mode,
        "one of STRIBECK_MODE_*",
        &[
            (STRIBECK_MODE_TORQUE, ControlMode::None),
            (STRIBECK_MODE_VELOCITY, ControlMode::Velocity),
            (STRIBECK_MODE_POSITION, ControlMode::Position),
        ],
    )?;
    let compensation = decode(
        "compensation",
        p.compensation,
        "one of STRIBECK_COMPENSATION_*",
        &[
            (STRIBECK_COMPENSATION_NONE, C::None),
            (STRIBECK_COMPENSATION_MODEL, C::Model),
            (STRIBECK_COMPENSATION_DOB, C::Dob),
            (STRIBECK_COMPENSATION_DOB_RTOB, C::DobRtob),
            (STRIBECK_COMPENSATION_LUGRE, C::Lugre),
        ],
    )?;
    let method = decode(
        "observer.method",
        p.method,
        "one of STRIBECK_METHOD_*",
        &[
            (STRIBECK_METHOD_ZOH, Method::Zoh),
            (STRIBECK_METHOD_BILINEAR, Method::Bilinear),
            (STRIBECK_METHOD_BACKWARD_DIFF, Method::BackwardDiff),
        ],
    )?;
    let low_speed = decode(
        "low_speed",
        p.low_speed,
        "one of STRIBECK_LOW_SPEED_*",
        &[
            (STRIBECK_LOW_SPEED_RAMP, LowSpeed::Ramp),
            (STRIBECK_LOW_SPEED_REFERENCE, LowSpeed::Reference),
            (STRIBECK_LOW_SPEED_DEMAND, LowSpeed::Demand),
        ],
    )?;
    // 0 is "off" for C callers that zero their parameters; the core checks the rest.
    let given = |v: f64| (v != 0.0).then_some(v);
    let f = &p.friction;
    Ok(ControllerParams {
        mode,
        compensation,
        velocity_pid: pid(&p.velocity_pid),
        position_pid: pid(&p.position_pid),
        observer: ObserverParams {
            nominal_inertia: p.nominal_inertia,
            nominal_torque_constant: p.nominal_torque_constant,
            cutoff: p.cutoff,
            method,
        },
        reaction_cutoff: given(p.reaction_cutoff),
        friction_model: FrictionParams {
            positive: DirectionFriction {
                coulomb: f.coulomb,
                breakaway: f.breakaway,
                viscous: f.viscous,
            },
            negative: DirectionFriction {
                coulomb: f.coulomb_negative,
                breakaway: f.breakaway_negative,
                viscous: f.viscous_negative,
            },
            stribeck_velocity: f.stribeck_velocity,
            stribeck_exponent: f.stribeck_exponent,
            lugre: given(p.bristle_stiffness).map(|bristle_stiffness| Lugre {
                bristle_stiffness,
                bristle_damping: p.bristle_damping,
            }),
        },
        zero_speed_band: p.zero_speed_band,
        friction_from_reference: p.friction_from_reference != 0,
        low_speed,
        demand_band: given(p.demand_band),
        adaptation: given(p.adaptation_memory).map(|memory| AdaptationParams {
            memory,
            band: p.adaptation_band,
            speed: p.adaptation_speed,
        }),
        current_limit: p.current_limit,
        speed_limit: p.speed_limit,
    })
}

/// The per-unit scaling of the Q7.24 controller (as Python's `precision="q"`).
fn q_scaling(p: &StribeckParams) -> Result<Scaling, ConfigError> {
    Scaling::from_ranges(
        p.speed_range,
        p.position_range,
        p.current_limit,
        p.nominal_torque_constant,
    )
}

/// `text` into a NUL-terminated C buffer, cut to fit.
fn copy_text(text: &str, buffer: &mut [c_char]) {
    let room = buffer.len().saturating_sub(1);
    let mut end = 0;
    for (slot, byte) in buffer.iter_mut().zip(text.bytes().take(room)) {
        *slot = byte as c_char;
        end += 1;
    }
    if let Some(nul) = buffer.get_mut(end) {
        *nul = 0;
    }
}

/// Writes `result` into `error` (if not null) and returns its code.
fn report(result: Result<(), ConfigError>, error: Option<&mut StribeckError>) -> i32 {
    let code = match result {
        Ok(()) => STRIBECK_OK,
        Err(_) => STRIBECK_BAD_PARAMETER,
    };
    if let Some(e) = error {
        e.code = code;
        e.value = 0.0;
        copy_text("", &mut e.parameter);
        copy_text("", &mut e.allowed);
        if let Err(bad) = result {
            e.value = bad.value;
            copy_text(bad.parameter, &mut e.parameter);
            copy_text(bad.allowed, &mut e.allowed);
        }
    }
    code
}

/// Builds an f32 controller (SI units) into `config` from `params`.
///
/// Returns `STRIBECK_OK`, or `STRIBECK_BAD_PARAMETER` with the parameter's
/// name, value and range in `*error` (which may be null), or
/// `STRIBECK_NULL_POINTER`. On failure `config` is left as it was.
#[no_mangle]
pub extern "C" fn stribeck_config_f32_init(
    config: Option<&mut StribeckConfigF32>,
    params: Option<&StribeckParams>,
    error: Option<&mut StribeckError>,
) -> i32 {
    let (Some(config), Some(params)) = (config, params) else {
        if let Some(e) = error {
            report(Ok(()), Some(e));
            e.code = STRIBECK_NULL_POINTER;
        }
        return STRIBECK_NULL_POINTER;
    };
    let built = controller_params(params)
        .and_then(|p| ControllerConfig::<f32>::new(&p, params.ts))
        .map(|c| config.set(c));
    report(built, error)
}

/// Builds a Q7.24 controller into `config`: signals per unit of
/// `speed_range` (rad/s), `position_range` (rad), `current_limit` (A) and
/// `nominal_torque_constant * current_limit` (N*m). Errors as
/// `stribeck_config_f32_init`.
#[no_mangle]
pub extern "C" fn stribeck_config_q24_init(
    config: Option<&mut StribeckConfigQ24>,
    params: Option<&StribeckParams>,
    error: Option<&mut StribeckError>,
) -> i32 {
    let (Some(config), Some(params)) = (config, params) else {
        if let Some(e) = error {
            report(Ok(()), Some(e));
            e.code = STRIBECK_NULL_POINTER;
        }
        return STRIBECK_NULL_POINTER;
    };
    let built = controller_params(params)
        .and_then(|p| ControllerConfig::<Q24>::new_scaled(&p, params.ts, q_scaling(params)?))
        .map(|c| config.set(c));
    report(built, error)
}

/// The units of an initialised Q7.24 config into `*scaling`; returns
/// `STRIBECK_OK`, or `STRIBECK_NULL_POINTER` (also for a config no init wrote).
#[no_mangle]
pub extern "C" fn stribeck_config_q24_scaling(
    config: Option<&StribeckConfigQ24>,
    scaling: Option<&mut StribeckScaling>,
) -> i32 {
    match (config.and_then(StribeckConfigQ24::get), scaling) {
        (Some(c), Some(out)) => {
            let s = c.scaling();
            *out = StribeckScaling {
                omega: s.omega,
                theta: s.theta,
                current: s.current,
                torque: s.torque,
            };
            STRIBECK_OK
        }
        _ => STRIBECK_NULL_POINTER,
    }
}

/// Resets an f32 state (observers, integrators, last command to 0).
#[no_mangle]
pub extern "C" fn stribeck_state_f32_reset(state: Option<&mut StribeckStateF32>) {
    if let Some(s) = state {
        s.reset();
    }
}

/// Resets a Q7.24 state.
#[no_mangle]
pub extern "C" fn stribeck_state_q24_reset(state: Option<&mut StribeckStateQ24>) {
    if let Some(s) = state {
        s.reset();
    }
}

/// One control period of the f32 controller: call every `ts` (in the ISR).
/// Infinite inputs are saturated; a NaN input holds the last command.
#[no_mangle]
pub extern "C" fn stribeck_step_f32(
    config: &StribeckConfigF32,
    state: &mut StribeckStateF32,
    input: &StribeckInputF32,
    output: &mut StribeckOutputF32,
) {
    // The lean config (the common one) in line, every other case one call.
    match config.lean() {
        Some(c) => c.step_with(state.get_mut(), input_f32(input), |o| {
            *output = StribeckOutputF32::from_step(o)
        }),
        None => step_f32_other(config, state, input, output),
    }
}

/// [`stribeck_step_f32`] on a config that is not lean, or not ready.
// Written out per precision, not generic: a generic one inlined the general
// step into itself on Thumb-2, 4 to 8 instructions a step more.
#[inline(never)]
fn step_f32_other(
    config: &StribeckConfigF32,
    state: &mut StribeckStateF32,
    input: &StribeckInputF32,
    output: &mut StribeckOutputF32,
) {
    match config.other() {
        Some(c) => c.step_with(state.get_mut(), input_f32(input), |o| {
            *output = StribeckOutputF32::from_step(o)
        }),
        None => *output = StribeckOutputF32::not_ready(),
    }
}

/// One control period of the Q7.24 controller (raw bits, per unit).
#[no_mangle]
pub extern "C" fn stribeck_step_q24(
    config: &StribeckConfigQ24,
    state: &mut StribeckStateQ24,
    input: &StribeckInputQ24,
    output: &mut StribeckOutputQ24,
) {
    match config.lean() {
        Some(c) => c.step_with(state.get_mut(), input_q24(input), |o| {
            *output = StribeckOutputQ24::from_step(o)
        }),
        None => step_q24_other(config, state, input, output),
    }
}

/// [`stribeck_step_q24`] on a config that is not lean, or not ready.
#[inline(never)]
fn step_q24_other(
    config: &StribeckConfigQ24,
    state: &mut StribeckStateQ24,
    input: &StribeckInputQ24,
    output: &mut StribeckOutputQ24,
) {
    match config.other() {
        Some(c) => c.step_with(state.get_mut(), input_q24(input), |o| {
            *output = StribeckOutputQ24::from_step(o)
        }),
        None => *output = StribeckOutputQ24::not_ready(),
    }
}
