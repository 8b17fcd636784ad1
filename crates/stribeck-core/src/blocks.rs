//! The controller step's blocks, written once for every [`Number`]: the
//! scalar step ([`crate::ControllerConfig::step`], firmware and `simulate`)
//! and the batch kernel's ([`crate::Lanes`], `N` motors at once) both run
//! these, so there is one implementation of each equation.
//!
//! - [`Observers::disturbance`], [`Observers::reaction`]: the DOB, and the
//!   RTOB through the DOB's filter or its own ([`crate::dob`], [`crate::rtob`]);
//!   the friction model is evaluated between them, where the scalar step's
//!   registers are freest (a closure passed in would not always be inlined);
//! - [`Compensation::torque`]: the compensation choice;
//! - [`Command::step`]: torque mode or the velocity PID with clamping
//!   anti-windup ([`crate::pid`]), after the compensation current;
//! - [`LowSpeedCompensation`]: the low-speed extensions' friction (the rule
//!   of [`LowSpeed`] and the LuGre observer) and compensation, which the
//!   extended step ([`crate::ControllerConfig::step`] with a low-speed
//!   extension) and the kernel's extended groups run.
//!
//! The friction model's torque is [`crate::friction::StribeckModel::torque`]
//! or, without a Stribeck bump, [`crate::friction::CoulombViscous::torque`]
//! (lanes), and [`crate::FrictionModel::torque`] (scalars), one function
//! under all three.

use crate::dob::{DobConfig, DobState};
use crate::friction::{ModelView, StribeckShape};
use crate::low_speed::{demand_sign, demand_torque, DemandRule, LowSpeed};
use crate::lugre_observer::{observe, Decay};
use crate::pid::{PidConfig, PidOutput, PidState};
use crate::rtob::RtobConfig;
use crate::scalar::Number;

/// The two observers of a step and how they are evaluated.
#[derive(Clone, Copy, Debug)]
pub struct Observers<'a, T: Number> {
    /// The DOB.
    pub dob: &'a DobConfig<T>,
    /// The RTOB (its own filter, unused when `shared_filter`).
    pub rtob: &'a RtobConfig<T>,
    /// The RTOB runs through the DOB's filter (`reaction_cutoff = None`).
    pub shared_filter: bool,
    /// The DOB's filter uses its previous input (`"bilinear"`; a constant
    /// `false` only where the DOB's `uses_previous_input` is false).
    pub previous_input: bool,
}

impl<T: Number> Observers<'_, T> {
    /// `tau_dis_hat` from the last command `current` and the measured speed
    /// `omega` (the DOB).
    #[inline(always)]
    pub fn disturbance(&self, dob: &mut DobState<T>, current: T, omega: T) -> T {
        self.dob
            .step_shaped(dob, current, omega, self.previous_input)
    }

    /// `tau_ext_hat` from the same inputs, `friction = F_hat(omega)` and the
    /// DOB's `tau_dis_hat` (the RTOB). With a shared filter it is
    /// `g/(s+g) F_hat - tau_dis_hat`, the RTOB equation rearranged (the
    /// filter is linear): one low-pass fewer.
    #[inline(always)]
    pub fn reaction(
        &self,
        rtob: &mut DobState<T>,
        current: T,
        omega: T,
        friction: T,
        tau_dis_hat: T,
    ) -> T {
        if self.shared_filter {
            self.dob.smooth_shaped(rtob, friction, self.previous_input) - tau_dis_hat
        } else {
            self.rtob.step_with_friction(rtob, current, omega, friction)
        }
    }
}

/// What is added to the command to cancel friction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Compensation {
    /// Nothing.
    #[default]
    None,
    /// Feedforward of the identified friction law.
    Model,
    /// The whole DOB estimate (external torque is rejected too).
    Dob,
    /// DOB + RTOB (paper Figs. 7-8); with equal cutoffs `g/(s+g) F_hat(omega)`.
    DobRtob,
    /// The LuGre observer-based compensator ([`crate::lugre_observer`]).
    Lugre,
}

impl Compensation {
    /// Every name [`Self::parse`] reads (`Config.compensation`), in the order of the variants.
    pub const NAMES: [&'static str; 5] = ["none", "model", "dob", "dob_rtob", "lugre"];

    /// Parses `"none" | "model" | "dob" | "dob_rtob" | "lugre"`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "none" => Some(Self::None),
            "model" => Some(Self::Model),
            "dob" => Some(Self::Dob),
            "dob_rtob" => Some(Self::DobRtob),
            "lugre" => Some(Self::Lugre),
            _ => None,
        }
    }
}

impl Compensation {
    /// The torque to compensate: nothing, the model (at the measured speed,
    /// or at the reference when `from_reference`: `at_reference()`), the DOB
    /// estimate, or DOB + RTOB (`Lugre` takes the extended step; here it
    /// counts as `DobRtob`).
    #[inline(always)]
    pub fn torque<T: Number>(
        self,
        [tau_dis_hat, tau_ext_hat]: [T; 2],
        friction: T,
        from_reference: bool,
        at_reference: impl FnOnce() -> T,
    ) -> T {
        match self {
            Compensation::None => T::ZERO,
            Compensation::Model if from_reference => at_reference(),
            Compensation::Model => friction,
            Compensation::Dob => tau_dis_hat,
            Compensation::DobRtob | Compensation::Lugre => tau_dis_hat + tau_ext_hat,
        }
    }
}

/// How the command is formed from the compensation torque.
#[derive(Clone, Copy, Debug)]
pub struct Command<'a, T: Number> {
    /// The velocity PID.
    pub pid: &'a PidConfig<T>,
    /// `1/Ktn`, torque to current.
    pub inv_torque_constant: T,
    /// The current limit.
    pub current_limit: T,
    /// The velocity loop is closed (else torque mode: the compensation alone).
    pub velocity: bool,
    /// The PID computes its derivative (`false` only where it has none).
    pub derivative: bool,
}

impl<T: Number> Command<'_, T> {
    /// The compensation current `torque/Ktn` and the command after the
    /// limit with its PID parts (torque mode: `total` alone).
    #[inline(always)]
    pub fn step(
        &self,
        state: &mut PidState<T>,
        omega: T,
        omega_ref: T,
        torque: T,
    ) -> (T, PidOutput<T>) {
        let compensation = T::settle(torque.mul_acc(self.inv_torque_constant));
        let limit = self.current_limit;
        let pid = if self.velocity {
            self.pid.step_shaped(
                state,
                omega_ref,
                omega,
                compensation,
                limit,
                self.derivative,
            )
        } else {
            PidOutput {
                total: compensation.clamp_symmetric(limit),
                ..PidOutput::default()
            }
        };
        (compensation, pid)
    }
}

/// The friction and compensation of the low-speed extensions (see
/// [`crate::low_speed`] and [`crate::lugre_observer`]), written once for
/// scalars and lanes.
#[derive(Clone, Copy, Debug)]
pub struct LowSpeedCompensation<'a, T: Number, S, D> {
    /// The model, with its magnitudes (adapted ones where adaptation is on).
    pub model: ModelView<'a, T, S>,
    /// The zero-speed rule.
    pub rule: LowSpeed,
    /// The rule of [`LowSpeed::Demand`] (`None` under the other rules).
    pub demand: &'a Option<DemandRule<T>>,
    /// The LuGre observer (`Compensation::Lugre` only).
    pub lugre: &'a Option<D>,
    /// The compensation.
    pub compensation: Compensation,
}

impl<T: Number, S: StribeckShape<T>, D: Decay<T>> LowSpeedCompensation<'_, T, S, D> {
    /// `[rule, removed]`: the rule's `F_hat` (at the reference speed, with
    /// the demand's sign in the band, or the ramp), which `"model"` adds,
    /// and the one the RTOB removes: the rule's under `"dob_rtob"` (so that
    /// mode is `g/(s+g)` of it) or the ramp, else the model at the measured speed.
    #[inline(always)]
    pub fn friction(&self, omega: T, omega_ref: T, demand: T) -> [T; 2] {
        let model = &self.model;
        let rule = match (self.rule, self.demand) {
            (LowSpeed::Reference, _) => model.torque(omega_ref),
            (LowSpeed::Demand, Some(rule)) => demand_torque(model, &rule.gain, omega, demand),
            _ => model.torque(omega),
        };
        let removed = if self.compensation == Compensation::DobRtob || self.rule == LowSpeed::Ramp {
            rule
        } else {
            model.torque(omega)
        };
        [rule, removed]
    }

    /// The torque to compensate from the estimates `[tau_dis_hat,
    /// tau_ext_hat]` and the rule's `F_hat`; under `"lugre"` the observer's
    /// (its bristle torque `bristle` updated).
    #[inline(always)]
    pub fn torque(
        &self,
        bristle: &mut T,
        [tau_dis_hat, tau_ext_hat]: [T; 2],
        rule: T,
        [omega, omega_ref, demand]: [T; 3],
    ) -> T {
        match (self.compensation, self.lugre) {
            (Compensation::None, _) => T::ZERO,
            (Compensation::Model, _) => rule,
            (Compensation::Dob, _) => tau_dis_hat,
            (Compensation::DobRtob, _) => tau_dis_hat + tau_ext_hat,
            (Compensation::Lugre, Some(lugre)) => {
                self.lugre_friction(lugre, bristle, omega, omega_ref, demand)
            }
            (Compensation::Lugre, None) => T::ZERO, // refused when built
        }
    }

    /// The LuGre observer's `F_hat`, driven by the speed the rule names;
    /// under [`LowSpeed::Demand`] the rule's breakaway term replaces it
    /// inside the zero-speed band (a lane at a time: a select) and the
    /// observer resumes from there.
    #[inline(always)]
    fn lugre_friction(&self, lugre: &D, bristle: &mut T, omega: T, omega_ref: T, demand: T) -> T {
        let model = &self.model;
        match (self.rule, self.demand) {
            (LowSpeed::Demand, Some(rule)) => {
                let ramp = model.ramp(omega);
                let inside = ramp.abs().cmp_lt(T::ONE);
                if T::all(!inside) {
                    return observe(lugre, model, bristle, omega);
                }
                let sign = demand_sign(&rule.gain, ramp, demand);
                let d = model.direction(sign);
                let breakaway = T::settle(sign.mul_acc(model.magnitude(&d, omega)));
                let held = T::settle(breakaway.acc() + d.viscous.mul_acc(omega));
                if T::all(inside) {
                    *bristle = breakaway;
                    return held;
                }
                let mut moving = *bristle;
                let observed = observe(lugre, model, &mut moving, omega);
                *bristle = T::select(inside, breakaway, moving);
                T::select(inside, held, observed)
            }
            (LowSpeed::Reference, _) => observe(lugre, model, bristle, omega_ref),
            _ => observe(lugre, model, bristle, omega),
        }
    }
}
