//! The substep integration of a plant with the static friction law (any
//! electrical model), in any [`Real`]: written once for the scalar
//! [`super::MotorConfig::step`] (`f64`) and the batch kernel (`Lanes<N>`,
//! gathered with [`StaticPlant::lanes`]).
//!
//! Each of the `n` substeps of `h = ts/n` holds the inputs and the
//! friction's nonlinear part, then applies the exact discretisation of the
//! linear part (viscous friction included) of the direction of motion:
//!
//! ```text
//! x <- phi_d*x + gamma_d*[i_ref, tau_ext - F_nl],
//! F_nl = +-(Tc_d + (Ts_d - Tc_d)*exp(-|omega/omega_s|^delta))   sliding,
//! F_nl = Kt*i + tau_ext                                          stuck
//! ```
//!
//! with `d` the direction of `omega` (of the net torque `Kt*i + tau_ext`
//! while `omega == 0`). The rotor is stuck at `omega == 0` while
//! `|Kt*i + tau_ext|` does not exceed the breakaway torque `Ts_d > 0`; a
//! substep that carries `omega` through zero ends at `omega = 0` when the
//! net torque there cannot break it away. With Coulomb friction alone (no
//! Stribeck bump in any lane) the input of a sliding substep is constant per
//! direction, so a run of substeps that keeps every lane's direction is
//! `x <- phi_d*x + gamma_u_d` with `gamma_u_d` computed once: the same
//! operations as the general substep, fewer of them.
//!
//! In lanes every branch of the scalar step is a per-lane select, taken as
//! a branch only where every lane agrees ([`Number::all`]), so each lane
//! does exactly the `f64` step's operations and gets its bits.

use super::linear::{Discrete, Linear};
use super::MotorStep;
use crate::friction::StaticLaw;
use crate::lanes::{all_of, Lanes};
use crate::real::Real;
use crate::scalar::Number;

/// The linear part of each electrical model.
#[derive(Clone, Copy, Debug, PartialEq)]
// Built once per config, never moved in a loop: the size difference is harmless.
#[allow(clippy::large_enum_variant)]
pub(super) enum Armature<T> {
    /// Ideal current source: `[theta, omega]`.
    Ideal(Linear<2, T>),
    /// Current-loop lag: `[theta, omega, i]`.
    Lag(Linear<3, T>),
    /// Voltage-driven armature under a PI current loop:
    /// `[theta, omega, i, int(i_ref - i)]`, with or without a supply limit.
    Voltage(Linear<4, T>, Option<VoltageLimit<T>>),
}

/// A supply voltage limit on the PI current loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct VoltageLimit<T> {
    pub(super) kp: T,
    pub(super) ki: T,
    pub(super) supply: T,
    /// `[theta, omega, i]` driven by `[v, tau]`, for substeps in saturation.
    pub(super) saturated: Linear<3, T>,
}

/// A plant with the static friction law, integrated in substeps (see the
/// module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticPlant<T> {
    pub(super) torque_constant: T,
    pub(super) law: StaticLaw<T>,
    /// No Stribeck bump in either direction (in any lane).
    pub(super) coulomb_only: bool,
    /// Both directions discretise alike (in every lane): no per-direction selects.
    pub(super) symmetric: bool,
    pub(super) substeps: u32,
    pub(super) armature: Armature<T>,
}

/// `a` where `m`, else `b`, entry by entry.
#[inline(always)]
fn select_all<T: Number, const D: usize>(m: T::Mask, a: [T; D], b: [T; D]) -> [T; D] {
    let mut out = b;
    for (o, a) in out.iter_mut().zip(a) {
        *o = T::select(m, a, *o);
    }
    out
}

impl<T: Real> StaticPlant<T> {
    /// One control period from `x = [theta, omega, i, int(i_ref - i)]`
    /// (states the electrical model lacks: the ideal source's current is
    /// set to `i_ref`, the lag's integral is left alone) with `i_ref` (A)
    /// and `tau_ext` (N*m) held; the friction and current of the first substep.
    #[inline(always)]
    pub fn step(&self, x: &mut [T; 4], i_ref: T, tau_ext: T) -> MotorStep<T> {
        match &self.armature {
            Armature::Ideal(l) => self.integrate(l, x, i_ref, tau_ext),
            Armature::Lag(l) => self.integrate(l, x, i_ref, tau_ext),
            Armature::Voltage(l, None) => self.integrate(l, x, i_ref, tau_ext),
            Armature::Voltage(l, Some(limit)) => {
                self.integrate_limited(l, limit, x, i_ref, tau_ext)
            }
        }
    }

    /// Substeps per control period.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// Whether the armature is voltage-driven (four states: `theta`,
    /// `omega`, `i` and the current loop's integral).
    pub fn is_voltage_driven(&self) -> bool {
        matches!(self.armature, Armature::Voltage(..))
    }

    /// The discretisation of the direction `forward` (lane by lane).
    #[inline(always)]
    fn toward<const D: usize>(&self, forward: T::Mask, linear: &Linear<D, T>) -> Discrete<D, T> {
        if self.symmetric {
            linear.forward
        } else {
            Discrete::pick(forward, &linear.forward, &linear.backward)
        }
    }

    /// The substeps of one control period on the leading `D` states of `full`.
    #[inline(always)]
    fn integrate<const D: usize>(
        &self,
        linear: &Linear<D, T>,
        full: &mut [T; 4],
        i_ref: T,
        tau_ext: T,
    ) -> MotorStep<T> {
        let mut x = [T::ZERO; D];
        for (v, f) in x.iter_mut().zip(full.iter()) {
            *v = *f;
        }
        let law = &self.law;
        let first = self.substep(linear, &mut x, i_ref, tau_ext);
        // Sliding with Coulomb friction, the input over a substep depends only
        // on the direction: hoist it out of the loop.
        let forward_input = linear
            .forward
            .input([i_ref, tau_ext - law.positive.coulomb]);
        let backward_input = linear
            .backward
            .input([i_ref, tau_ext + law.negative.coulomb]);
        let mut n = 1;
        while n < self.substeps {
            let omega = x.get(1).copied().unwrap_or(T::ZERO);
            if self.coulomb_only && T::all(!omega.cmp_eq(T::ZERO)) {
                let forward = omega.cmp_gt(T::ZERO);
                let discrete = self.toward(forward, linear);
                let input = select_all(forward, forward_input, backward_input);
                // Slide while every direction holds: the hot loop of a run.
                while n < self.substeps {
                    x = discrete.apply_with(&x, &input);
                    n += 1;
                    let crossed = (x.get(1).copied().unwrap_or(T::ZERO) * omega).cmp_le(T::ZERO);
                    if !T::all(!crossed) {
                        self.stick_at_zero(&mut x, omega, i_ref, tau_ext);
                        break;
                    }
                }
            } else {
                self.substep(linear, &mut x, i_ref, tau_ext);
                n += 1;
            }
        }
        for (f, v) in full.iter_mut().zip(x) {
            *f = v;
        }
        if D == 2 {
            if let Some(current) = full.get_mut(2) {
                *current = i_ref;
            }
        }
        first
    }

    /// The voltage-driven motor with a supply limit: each substep checks the
    /// PI output `v = Kp*(i_ref - i) + Ki*int(i_ref - i)` and takes the
    /// saturated model, driven by `v` limited to `+-V_max`, while `|v| >
    /// V_max` (the integral holds).
    #[inline(always)]
    fn integrate_limited(
        &self,
        linear: &Linear<4, T>,
        limit: &VoltageLimit<T>,
        x: &mut [T; 4],
        i_ref: T,
        tau_ext: T,
    ) -> MotorStep<T> {
        let mut first = MotorStep {
            friction: T::ZERO,
            current: T::ZERO,
        };
        for n in 0..self.substeps {
            let [_, _, current, integral] = *x;
            let v = limit.kp * (i_ref - current) + limit.ki * integral;
            let within = v.abs().cmp_le(limit.supply);
            let step = if T::all(within) {
                self.substep(linear, x, i_ref, tau_ext)
            } else if T::all(!within) {
                self.saturated_substep(limit, x, v, tau_ext)
            } else {
                let mut free = *x;
                let free_step = self.substep(linear, &mut free, i_ref, tau_ext);
                let held = self.saturated_substep(limit, x, v, tau_ext);
                *x = select_all(within, free, *x);
                MotorStep {
                    friction: T::select(within, free_step.friction, held.friction),
                    current: T::select(within, free_step.current, held.current),
                }
            };
            if n == 0 {
                first = step;
            }
        }
        first
    }

    /// A substep in saturation: the armature `[theta, omega, i]` driven by
    /// the PI output `v` limited to `+-V_max`; the integral holds. (A method,
    /// not a closure: a closure called twice is not inlined, and then runs
    /// without the kernel's SIMD features.)
    #[inline(always)]
    fn saturated_substep(
        &self,
        limit: &VoltageLimit<T>,
        x: &mut [T; 4],
        v: T,
        tau_ext: T,
    ) -> MotorStep<T> {
        let [theta, omega, current, _] = *x;
        let mut armature = [theta, omega, current];
        let v = v.clamp_to(-limit.supply, limit.supply);
        let step = self.substep(&limit.saturated, &mut armature, v, tau_ext);
        [x[0], x[1], x[2]] = armature;
        step
    }

    /// A substep that carried the rotor through zero ends there if the
    /// rotor sticks at zero: the net applied torque does not exceed the
    /// breakaway friction of its direction. Otherwise (always, without
    /// friction) it moves on, and the plant stays linear.
    #[inline(always)]
    fn stick_at_zero<const D: usize>(&self, x: &mut [T; D], heading: T, i_ref: T, tau_ext: T) {
        let current = x.get(2).copied().unwrap_or(i_ref);
        if let Some(omega) = x.get_mut(1) {
            let crossed = (*omega * heading).cmp_le(T::ZERO);
            if T::all(!crossed) {
                return;
            }
            let drive = self.torque_constant * current + tau_ext;
            let holds = drive.abs().cmp_le(self.law.direction(drive).breakaway);
            *omega = T::select(crossed & holds, T::ZERO, *omega);
        }
    }

    /// One substep in general: stiction, breakaway and the Stribeck curve.
    #[inline(always)]
    fn substep<const D: usize>(
        &self,
        linear: &Linear<D, T>,
        x: &mut [T; D],
        i_ref: T,
        tau_ext: T,
    ) -> MotorStep<T> {
        let law = &self.law;
        // With an ideal source (D = 2) there is no current state.
        let current = x.get(2).copied().unwrap_or(i_ref);
        let drive = self.torque_constant * current + tau_ext;
        let omega = x.get(1).copied().unwrap_or(T::ZERO);
        // Direction of motion, or of the drive while stuck.
        let at_rest = omega.cmp_eq(T::ZERO);
        let heading = T::select(at_rest, drive, omega);
        let direction = law.direction(heading);
        // Without friction nothing holds the rotor, not even at zero torque.
        let stuck =
            at_rest & direction.breakaway.cmp_gt(T::ZERO) & drive.abs().cmp_le(direction.breakaway);
        let (nonlinear, total) = if T::all(stuck) {
            (drive, drive)
        } else {
            let kinetic = law.kinetic(heading);
            let sliding = kinetic + direction.viscous * omega;
            (
                T::select(stuck, drive, kinetic),
                T::select(stuck, drive, sliding),
            )
        };
        let discrete = self.toward(heading.cmp_ge(T::ZERO), linear);
        let theta = x.first().copied().unwrap_or(T::ZERO);
        let mut next = discrete.apply(x, [i_ref, tau_ext - nonlinear]);
        if T::all(!stuck) {
            self.stick_at_zero(&mut next, heading, i_ref, tau_ext);
        } else {
            // stuck lanes hold their angle at zero speed (the others have
            // not stuck: zero would not change a stuck lane's speed)
            if !T::all(stuck) {
                self.stick_at_zero(&mut next, heading, i_ref, tau_ext);
            }
            if let [theta_next, omega_next, ..] = next.as_mut_slice() {
                *theta_next = T::select(stuck, theta, *theta_next);
                *omega_next = T::select(stuck, T::ZERO, *omega_next);
            }
        }
        *x = next;
        MotorStep {
            friction: total,
            current,
        }
    }
}

impl<const N: usize> StaticPlant<Lanes<N>> {
    /// The plants of `N` motors side by side, lane `l` that of `each[l]`;
    /// `None` unless they share the structure of the step (electrical
    /// model, a supply limit or none, the number of substeps).
    pub fn lanes(each: &[&StaticPlant<f64>; N]) -> Option<Self> {
        let first = each.first()?;
        if each.iter().any(|p| p.substeps != first.substeps) {
            return None;
        }
        Some(Self {
            torque_constant: Lanes::gather(each, |p| p.torque_constant),
            law: StaticLaw::lanes(&each.map(|p| &p.law)),
            coulomb_only: each.iter().all(|p| p.coulomb_only),
            symmetric: each.iter().all(|p| p.symmetric),
            substeps: first.substeps,
            armature: Armature::lanes(&each.map(|p| &p.armature))?,
        })
    }
}

impl<const N: usize> Armature<Lanes<N>> {
    /// `N` armatures of one model side by side (`None` if the models differ).
    fn lanes(each: &[&Armature<f64>; N]) -> Option<Self> {
        Some(match each.first()? {
            Armature::Ideal(_) => Armature::Ideal(Linear::lanes(&all_of(each, |a| match a {
                Armature::Ideal(l) => Some(l),
                _ => None,
            })?)),
            Armature::Lag(_) => Armature::Lag(Linear::lanes(&all_of(each, |a| match a {
                Armature::Lag(l) => Some(l),
                _ => None,
            })?)),
            Armature::Voltage(_, None) => {
                let free = all_of(each, |a| match a {
                    Armature::Voltage(l, None) => Some(l),
                    _ => None,
                })?;
                Armature::Voltage(Linear::lanes(&free), None)
            }
            Armature::Voltage(_, Some(_)) => {
                let limited = all_of(each, |a| match a {
                    Armature::Voltage(l, Some(limit)) => Some((l, limit)),
                    _ => None,
                })?;
                let gather =
                    |f: fn(&VoltageLimit<f64>) -> f64| Lanes(limited.map(|(_, limit)| f(limit)));
                let limit = VoltageLimit {
                    kp: gather(|l| l.kp),
                    ki: gather(|l| l.ki),
                    supply: gather(|l| l.supply),
                    saturated: Linear::lanes(&limited.map(|(_, limit)| &limit.saturated)),
                };
                Armature::Voltage(Linear::lanes(&limited.map(|(l, _)| l)), Some(limit))
            }
        })
    }
}
