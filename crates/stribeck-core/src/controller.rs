//! The controller of the paper's Fig. 8: PID loops, DOB, RTOB and friction compensation.
//!
//! Per control period, with the last command `i[k-1]` and measurements
//! `omega[k]`, `theta[k]`:
//!
//! ```text
//! tau_dis_hat = DOB(i[k-1], omega)                      (crate::dob)
//! tau_ext_hat = RTOB(i[k-1], omega)                     (crate::rtob)
//! omega_r     = omega_ref + PID_pos(theta_ref - theta)  (position mode; else omega_ref)
//! c           = 0                          compensation "none"
//!               F_hat(w)/Ktn               "model" (w = omega, or omega_r on request)
//!               tau_dis_hat/Ktn            "dob": rejects external torque too
//!               (tau_dis_hat+tau_ext_hat)/Ktn  "dob_rtob": all but the external torque
//!               F_lugre/Ktn                "lugre": LuGre observer (crate::lugre_observer)
//! i[k]        = sat(c, +-i_max)                       controller "none" (torque mode)
//!               PID_vel(omega_r - omega, offset c)    "velocity" / "position"
//! ```
//!
//! With equal cutoffs (`reaction_cutoff = None`), `tau_dis_hat + tau_ext_hat = g/(s+g) F_hat(omega)`:
//! the DOB terms cancel, so `"dob_rtob"` is low-pass-filtered model
//! feedforward, `Jn` has no effect on it and every model error passes
//! straight through (see the README). Near zero speed `F_hat` follows
//! [`crate::LowSpeed`] for `"model"`, `"dob_rtob"` and `"lugre"`;
//! [`crate::adaptation`] can adapt its Coulomb and viscous terms online.
//!
//! The observers are fed `i[k-1]` after saturation, i.e. the current the
//! plant was actually asked for. With `reaction_cutoff = None` the RTOB is
//! evaluated as `tau_ext_hat = g/(s+g) F_hat(omega) - tau_dis_hat` (the same
//! equation, one filter fewer).

use crate::adaptation::{AdaptationConfig, AdaptationParams, AdaptationState, AdaptedFriction};
pub use crate::blocks::Compensation;
use crate::blocks::{LowSpeedCompensation, Observers};
use crate::dob::{DobConfig, DobState, ObserverParams};
use crate::error::{coefficient, limit, ConfigError};
use crate::friction::{DirectionModel, FrictionModel, FrictionParams};
use crate::low_speed::{loop_demand, DemandRule, LowSpeed};
use crate::lugre_observer::{LugreObserverConfig, LugreObserverState};
use crate::pid::{PidConfig, PidNames, PidParams, PidState};
use crate::rtob::RtobConfig;
use crate::scalar::Scalar;
use crate::scaling::Scaling;
use crate::step_path::StepPath;

/// Which loop the controller closes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ControlMode {
    /// Torque mode: the command is the compensation alone (the paper's free-inertia test).
    #[default]
    None,
    /// Velocity PID.
    Velocity,
    /// Position PID around the velocity PID.
    Position,
}

impl ControlMode {
    /// Every name [`Self::parse`] reads (`Config.controller`), in the order of the variants.
    pub const NAMES: [&'static str; 3] = ["none", "velocity", "position"];

    /// Parses `"none" | "velocity" | "position"`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "none" => Some(Self::None),
            "velocity" => Some(Self::Velocity),
            "position" => Some(Self::Position),
            _ => None,
        }
    }
}

/// Everything the controller is built from, in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// Loop closed.
    pub mode: ControlMode,
    /// Friction compensation.
    pub compensation: Compensation,
    /// Velocity PID: rad/s in, A out.
    pub velocity_pid: PidParams,
    /// Position PID: rad in, rad/s out (added to `omega_ref`).
    pub position_pid: PidParams,
    /// Nominal plant (`Jn`, `Ktn`), DOB cutoff and discretisation.
    pub observer: ObserverParams,
    /// RTOB cutoff, rad/s; `None`: the DOB's cutoff, and the RTOB then runs
    /// through the DOB's own filter (one low-pass fewer, see
    /// [`ControllerConfig::observe`]). `Some` of the DOB's cutoff builds a
    /// filter of its own: the same equation, rounded differently.
    pub reaction_cutoff: Option<f64>,
    /// The identified friction law `F_hat`.
    pub friction_model: FrictionParams,
    /// `omega_eps` of the zero-speed ramp, rad/s.
    pub zero_speed_band: f64,
    /// Evaluate the `model` feedforward at the reference speed instead of the
    /// measured one: another way to say `low_speed: LowSpeed::Reference`.
    pub friction_from_reference: bool,
    /// What the friction model does near zero speed ([`crate::low_speed`]).
    pub low_speed: LowSpeed,
    /// `u_eps` of [`LowSpeed::Demand`], A (`None`: 1 % of the breakaway current).
    pub demand_band: Option<f64>,
    /// Online adaptation of the model's Coulomb and viscous terms (`None`: off).
    pub adaptation: Option<AdaptationParams>,
    /// Output (current) limit, A (`inf`: off).
    pub current_limit: f64,
    /// Limit of the position loop's speed command, rad/s (`inf`: off).
    pub speed_limit: f64,
}

/// The controller built for a control period; one config can drive many states.
// `repr(C)`, the lean step's coefficients first: on a Cortex-M4F a float
// load reaches 1020 bytes from its base, and the friction model's tables
// (2 kB) would otherwise come first and put the rest out of reach of the
// config's own address (one base register and two addresses to build).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig<T: Scalar> {
    pub(crate) velocity_pid: PidConfig<T>,
    pub(crate) dob: DobConfig<T>,
    pub(crate) inv_torque_constant: T,
    pub(crate) current_limit: T,
    /// The identified friction law `F_hat`: what the RTOB removes and the
    /// `model` feedforward adds (its own coefficients before its table).
    pub(crate) friction: FrictionModel<T>,
    pub(crate) mode: ControlMode,
    pub(crate) compensation: Compensation,
    pub(crate) position_pid: PidConfig<T>,
    pub(crate) rtob: RtobConfig<T>,
    /// `reaction_cutoff` is `None`.
    pub(crate) rtob_shares_dob_filter: bool,
    /// `compensation == DobRtob`, tested on its own before the other
    /// compensations' jump table (the paper's case, one compare).
    pub(crate) compensates_all_but_external: bool,
    pub(crate) friction_from_reference: bool,
    low_speed: LowSpeed,
    demand: Option<DemandRule<T>>,
    lugre: Option<LugreObserverConfig<T>>,
    adaptation: Option<AdaptationConfig<T>>,
    /// Any of the low-speed extensions is on: the step takes
    /// [`Self::step_extended`], the paper's step stays as it was.
    extended: bool,
    /// The step this config runs ([`crate::step_path`]).
    pub(crate) path: StepPath,
    /// The model's own `Tc` and `B`, SI (reported while nothing adapts).
    model_friction: AdaptedFriction,
    pub(crate) speed_limit: T,
    scaling: Scaling,
    /// Controller units per rad/s and per rad (the inputs' conversion; the
    /// outputs convert with `scaling` itself).
    units_per_si: [f64; 2],
}

/// The controller's memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerState<T: Scalar> {
    /// Velocity loop.
    pub velocity_pid: PidState<T>,
    /// Position loop.
    pub position_pid: PidState<T>,
    /// DOB filter.
    pub dob: DobState<T>,
    /// RTOB filter.
    pub rtob: DobState<T>,
    /// Last command after saturation, `i[k-1]`, A.
    pub current: T,
    /// The velocity loop's demand `p + i + d` of the last period, A
    /// ([`LowSpeed::Demand`] only).
    pub demand: T,
    /// LuGre observer (`compensation = Lugre` only).
    pub lugre: LugreObserverState<T>,
    /// Online adaptation (when configured).
    pub adaptation: AdaptationState<T>,
}

impl<T: Scalar> ControllerState<T> {
    /// Back to rest.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// Measurements and references of one control period.
///
/// `repr(C)`: the C ABI (`stribeck-ffi`) steps on its own input struct of
/// the same four fields in place, without a copy.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerInput<T> {
    /// Measured speed, rad/s.
    pub omega: T,
    /// Measured angle, rad.
    pub theta: T,
    /// Speed reference (position mode: feedforward), rad/s.
    pub omega_ref: T,
    /// Angle reference (position mode only), rad.
    pub theta_ref: T,
}

/// What the observers estimate in one control period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimates<T> {
    /// DOB estimate, torque units.
    pub tau_dis_hat: T,
    /// RTOB estimate, torque units.
    pub tau_ext_hat: T,
    /// The friction model at the measured speed, torque units.
    pub friction: T,
}

/// The command and every part of it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerOutput<T> {
    /// Current command after saturation, A.
    pub current: T,
    /// Velocity PID proportional part, A.
    pub p: T,
    /// Velocity PID integral part, A.
    pub i: T,
    /// Velocity PID derivative part, A.
    pub d: T,
    /// Friction compensation current, A (before saturation).
    pub compensation: T,
    /// DOB estimate, N*m.
    pub tau_dis_hat: T,
    /// RTOB estimate, N*m.
    pub tau_ext_hat: T,
    /// Speed reference the velocity loop followed, rad/s.
    pub omega_ref: T,
    /// Whether an input was NaN, so the period was skipped and the last
    /// command held (see [`crate::sanitise`]).
    pub held: bool,
}

pub(crate) const VELOCITY_NAMES: PidNames = PidNames {
    kp: "velocity_pid.kp",
    ki: "velocity_pid.ki",
    kd: "velocity_pid.kd",
    derivative_filter: "velocity_pid.derivative_filter",
    integral_limit: "velocity_pid.integral_limit",
};

pub(crate) const POSITION_NAMES: PidNames = PidNames {
    kp: "position_pid.kp",
    ki: "position_pid.ki",
    kd: "position_pid.kd",
    derivative_filter: "position_pid.derivative_filter",
    integral_limit: "position_pid.integral_limit",
};

/// `1/Ktn` in the controller's units (torque to current), refused where it
/// is beyond the number type's signal limit: a positive but tiny `Ktn`
/// passes the observer's own check, and its inverse would turn every
/// compensation current into `inf`.
fn inverse_torque_constant<T: Scalar>(ktn: f64, s: &Scaling) -> Result<T, ConfigError> {
    coefficient::<T>(
        "observer.nominal_torque_constant",
        s.torque / (ktn * s.current),
        "",
    )
    .map_err(|_| {
        ConfigError::new(
            "observer.nominal_torque_constant",
            ktn,
            "large enough that 1/Ktn is within +-2^256 (f64), +-2^32 (f32) or +-128 (Q7.24) \
             in the controller's units",
        )
    })
}

impl<T: Scalar> ControllerConfig<T> {
    /// Builds the controller for control period `ts` (s), signals in SI units.
    pub fn new(params: &ControllerParams, ts: f64) -> Result<Self, ConfigError> {
        Self::new_scaled(params, ts, Scaling::SI)
    }

    /// The same with every signal (inputs, outputs, state) in the units of
    /// `scaling`: `omega` and `omega_ref` in `scaling.omega`, angles in
    /// `scaling.theta`, the command in `scaling.current`, the estimates in
    /// `scaling.torque`. Fixed point runs this way.
    pub fn new_scaled(
        params: &ControllerParams,
        ts: f64,
        scaling: Scaling,
    ) -> Result<Self, ConfigError> {
        let s = scaling.checked()?;
        let model = FrictionModel::new_scaled(&params.friction_model, params.zero_speed_band, s)?;
        // Shared or not, the RTOB's own filter is built (at the DOB's cutoff
        // when shared), so `rtob()` always describes the RTOB's filter.
        let reaction = ObserverParams {
            cutoff: params.reaction_cutoff.unwrap_or(params.observer.cutoff),
            ..params.observer
        };
        let dob = DobConfig::new_scaled(&params.observer, ts, "observer.cutoff", s)?;
        let ktn = params.observer.nominal_torque_constant;
        let low_speed = match (params.friction_from_reference, params.low_speed) {
            (false, rule) | (true, rule @ (LowSpeed::Ramp | LowSpeed::Reference)) => {
                if params.friction_from_reference {
                    LowSpeed::Reference
                } else {
                    rule
                }
            }
            (true, rule) => {
                return Err(ConfigError::choice(
                    "low_speed",
                    rule.name(),
                    "\"reference\" (or \"ramp\") when friction_from_reference is True",
                ))
            }
        };
        let fm = &params.friction_model;
        let breakaway = fm.positive.breakaway.max(fm.negative.breakaway);
        let demand = match low_speed {
            LowSpeed::Demand if params.mode == ControlMode::None => {
                return Err(ConfigError::choice(
                    "low_speed",
                    "demand",
                    "\"ramp\" or \"reference\" in torque mode (controller=\"none\"): \
                     \"demand\" follows the velocity loop's demand",
                ))
            }
            LowSpeed::Demand => Some(DemandRule::new(
                params.demand_band,
                breakaway,
                ktn,
                s.current,
            )?),
            _ => None,
        };
        let lugre = match params.compensation {
            Compensation::Lugre => Some(LugreObserverConfig::new(fm, ts, s)?),
            _ => None,
        };
        let adaptation = match &params.adaptation {
            Some(a) => Some(AdaptationConfig::new(a, fm, params.observer.cutoff, ts, s)?),
            None => None,
        };
        let extended = demand.is_some()
            || lugre.is_some()
            || adaptation.is_some()
            || (low_speed == LowSpeed::Reference && params.compensation == Compensation::DobRtob);
        let model_friction = AdaptedFriction {
            coulomb: [fm.positive.coulomb, fm.negative.coulomb],
            viscous: [fm.positive.viscous, fm.negative.viscous],
        };
        let mut config = Self {
            path: StepPath::Extended,
            mode: params.mode,
            compensation: params.compensation,
            velocity_pid: PidConfig::new_scaled(
                &params.velocity_pid,
                ts,
                &VELOCITY_NAMES,
                s.omega,
                s.current,
            )?,
            position_pid: PidConfig::new_scaled(
                &params.position_pid,
                ts,
                &POSITION_NAMES,
                s.theta,
                s.omega,
            )?,
            dob,
            rtob: RtobConfig::new_scaled(&reaction, ts, s)?,
            friction: model,
            rtob_shares_dob_filter: params.reaction_cutoff.is_none(),
            compensates_all_but_external: params.compensation == Compensation::DobRtob,
            inv_torque_constant: inverse_torque_constant(ktn, s)?,
            friction_from_reference: low_speed == LowSpeed::Reference,
            low_speed,
            demand,
            lugre,
            adaptation,
            extended,
            model_friction,
            current_limit: T::from_f64(
                (limit(
                    "current_limit",
                    params.current_limit,
                    "> 0 A (None or inf for no limit)",
                )? / s.current)
                    .min(T::SIGNAL_LIMIT),
            ),
            speed_limit: T::from_f64(
                (limit(
                    "speed_limit",
                    params.speed_limit,
                    "> 0 rad/s (None or inf for no limit)",
                )? / s.omega)
                    .min(T::SIGNAL_LIMIT),
            ),
            scaling,
            units_per_si: [1.0 / s.omega, 1.0 / s.theta],
        };
        config.path = StepPath::of(&config);
        Ok(config)
    }

    /// The units the signals are in.
    pub fn scaling(&self) -> &Scaling {
        &self.scaling
    }

    /// Measurements and references in SI units (rad/s, rad) converted to the
    /// controller's units and number type.
    #[inline]
    pub fn input_from_si(
        &self,
        omega: f64,
        theta: f64,
        omega_ref: f64,
        theta_ref: f64,
    ) -> ControllerInput<T> {
        let [per_omega, per_theta] = self.units_per_si;
        ControllerInput {
            omega: T::from_f64(omega * per_omega),
            theta: T::from_f64(theta * per_theta),
            omega_ref: T::from_f64(omega_ref * per_omega),
            theta_ref: T::from_f64(theta_ref * per_theta),
        }
    }

    /// An output converted to SI units (A, N*m, rad/s) in `f64`.
    #[inline]
    pub fn output_to_si(&self, out: &ControllerOutput<T>) -> ControllerOutput<f64> {
        let s = &self.scaling;
        let amps = |v: T| v.to_f64() * s.current;
        ControllerOutput {
            current: amps(out.current),
            p: amps(out.p),
            i: amps(out.i),
            d: amps(out.d),
            compensation: amps(out.compensation),
            tau_dis_hat: out.tau_dis_hat.to_f64() * s.torque,
            tau_ext_hat: out.tau_ext_hat.to_f64() * s.torque,
            omega_ref: out.omega_ref.to_f64() * s.omega,
            held: out.held,
        }
    }

    /// The disturbance observer.
    pub fn dob(&self) -> &DobConfig<T> {
        &self.dob
    }

    /// The reaction torque observer.
    pub fn rtob(&self) -> &RtobConfig<T> {
        &self.rtob
    }

    /// The identified friction law `F_hat` (the RTOB's and the feedforward's).
    pub fn friction_model(&self) -> &FrictionModel<T> {
        &self.friction
    }

    /// The observers' part of a step: DOB and RTOB estimates from the last
    /// command `state.current` and the measured speed `omega`.
    ///
    /// When the RTOB has the DOB's filter (same cutoff), its estimate is
    /// computed as `g/(s+g) F_hat - tau_dis_hat`, which is the RTOB equation
    /// rearranged (the filter is linear): one low-pass instead of a second
    /// observer.
    #[inline]
    pub fn observe(&self, state: &mut ControllerState<T>, omega: T) -> Estimates<T> {
        self.observe_shaped(state, omega, &self.shape())
    }

    /// The step with the low-speed extensions: the rule of
    /// [`LowSpeed`], the LuGre observer and the adaptation.
    ///
    /// The rule's `F_hat` is what `"model"` adds and what the RTOB removes
    /// under `"dob_rtob"` (so that mode is `g/(s+g)` of it); under the other
    /// compensations the RTOB keeps the model at the measured speed.
    // Out of line, so the paper's step above keeps its own register allocation.
    #[inline(never)]
    pub(crate) fn step_extended(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
    ) -> ControllerOutput<T> {
        let model = &self.friction;
        let adaptation = self.adaptation.as_ref();
        match adaptation {
            // A float step takes a copy of its own with adaptation: the adapted
            // magnitudes stay its locals, in registers, and the copy without
            // reads the model's in place (one copy behind a pointer to either
            // kept the adapted ones in memory: x86 f32 +10 instructions a step
            // with adaptation, +21 without). Fixed point (the type that
            // splits its gains) keeps the one copy: with its wider
            // accumulators live, two cost it 16 instructions with adaptation.
            Some(a) if !T::SPLITS_GAINS => {
                let adapted = a
                    .law()
                    .directions(&mut state.adaptation, model.directions());
                let [positive, negative] = &adapted;
                self.extended_with(state, input, [positive, negative], adaptation)
            }
            _ => {
                let adapted;
                let dirs = match adaptation {
                    Some(a) => {
                        adapted = a
                            .law()
                            .directions(&mut state.adaptation, model.directions());
                        let [positive, negative] = &adapted;
                        [positive, negative]
                    }
                    None => model.directions(),
                };
                self.extended_with(state, input, dirs, adaptation)
            }
        }
    }

    /// [`Self::step_extended`] with the model's magnitudes `dirs` (its own,
    /// or adapted by `adaptation`).
    #[inline(always)]
    fn extended_with(
        &self,
        state: &mut ControllerState<T>,
        input: &ControllerInput<T>,
        dirs: [&DirectionModel<T>; 2],
        adaptation: Option<&AdaptationConfig<T>>,
    ) -> ControllerOutput<T> {
        let omega = input.omega;
        let omega_ref = self.speed_command(state, input, self.mode);
        let previous = state.current;
        let observers = Observers {
            dob: &self.dob,
            rtob: &self.rtob,
            shared_filter: self.rtob_shares_dob_filter,
            previous_input: self.dob.uses_previous_input,
        };
        let tau_dis_hat = observers.disturbance(&mut state.dob, previous, omega);
        let low_speed = self.low_speed_compensation(dirs);
        let [rule, removed] = low_speed.friction(omega, omega_ref, state.demand);
        let tau_ext_hat =
            observers.reaction(&mut state.rtob, previous, omega, removed, tau_dis_hat);
        let estimates = [tau_dis_hat, tau_ext_hat];
        let speeds = [omega, omega_ref, state.demand];
        let bristle = &mut state.lugre.bristle_torque;
        let torque = low_speed.torque(bristle, estimates, rule, speeds);
        if let Some(a) = adaptation {
            a.law().update(
                &mut state.adaptation,
                &self.dob,
                &low_speed.model,
                omega,
                tau_dis_hat,
            );
        }
        let out = self.command(state, &self.shape(), omega, omega_ref, torque, estimates);
        state.demand = loop_demand([out.p, out.i, out.d]);
        out
    }

    /// The low-speed extensions' block with the magnitudes `dirs`.
    #[inline(always)]
    fn low_speed_compensation<'a>(
        &'a self,
        dirs: [&'a DirectionModel<T>; 2],
    ) -> LowSpeedCompensation<'a, T, FrictionModel<T>, LugreObserverConfig<T>> {
        LowSpeedCompensation {
            model: self.friction.view(dirs),
            rule: self.low_speed,
            demand: &self.demand,
            lugre: &self.lugre,
            compensation: self.compensation,
        }
    }

    /// The `"demand"` rule (`None` under the other rules), for
    /// lane-parallel kernels.
    pub fn demand_rule(&self) -> Option<&DemandRule<T>> {
        self.demand.as_ref()
    }

    /// The LuGre observer (`compensation = "lugre"` only).
    pub fn lugre_observer(&self) -> Option<&LugreObserverConfig<T>> {
        self.lugre.as_ref()
    }

    /// The adaptation (when configured), for lane-parallel kernels.
    pub fn adaptation(&self) -> Option<&AdaptationConfig<T>> {
        self.adaptation.as_ref()
    }

    /// Whether adaptation is on.
    pub fn adapts(&self) -> bool {
        self.adaptation.is_some()
    }

    /// The controller over a block of inputs; the shorter slice sets the length.
    pub fn block(
        &self,
        state: &mut ControllerState<T>,
        inputs: &[ControllerInput<T>],
        outputs: &mut [ControllerOutput<T>],
    ) {
        for (o, i) in outputs.iter_mut().zip(inputs) {
            *o = self.step(state, i);
        }
    }

    /// Loop closed (read-only, for kernels that mirror [`Self::step`]).
    pub fn mode(&self) -> ControlMode {
        self.mode
    }

    /// Friction compensation.
    pub fn compensation(&self) -> Compensation {
        self.compensation
    }

    /// Whether the RTOB is evaluated through the DOB's filter (`reaction_cutoff = None`).
    pub fn rtob_shares_dob_filter(&self) -> bool {
        self.rtob_shares_dob_filter
    }

    /// The factor from compensation torque to current, `1/Ktn` in the controller's units.
    pub fn inv_torque_constant(&self) -> T {
        self.inv_torque_constant
    }

    /// Whether the `model` feedforward is evaluated at the reference speed.
    pub fn friction_from_reference(&self) -> bool {
        self.friction_from_reference
    }

    /// The zero-speed rule of the friction model.
    pub fn low_speed(&self) -> LowSpeed {
        self.low_speed
    }

    /// Whether the step uses a low-speed extension (the `"demand"` rule, the
    /// LuGre observer, adaptation, or the reference rule under `"dob_rtob"`);
    /// lane-parallel kernels that mirror only the paper's step must decline it.
    pub fn is_extended(&self) -> bool {
        self.extended
    }

    /// The friction model's Coulomb and viscous terms now, SI units: the
    /// adapted ones when adaptation is on, else the model's own.
    pub fn friction_estimate(&self, state: &ControllerState<T>) -> AdaptedFriction {
        match &self.adaptation {
            Some(a) => a.adapted(&state.adaptation),
            None => self.model_friction,
        }
    }

    /// The current limit in the controller's units.
    pub fn current_limit(&self) -> T {
        self.current_limit
    }

    /// The velocity PID.
    pub fn velocity_pid(&self) -> &PidConfig<T> {
        &self.velocity_pid
    }

    /// The position PID.
    pub fn position_pid(&self) -> &PidConfig<T> {
        &self.position_pid
    }

    /// The limit of the position loop's speed command in the controller's units.
    pub fn speed_limit(&self) -> T {
        self.speed_limit
    }
}
