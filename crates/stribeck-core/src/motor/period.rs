//! The ideal-current plant with Coulomb + viscous friction over one whole
//! control period, in any [`Number`]: written once for the scalar
//! [`super::MotorConfig::step`] (`f64`) and the batch kernel (`Lanes<N>`,
//! gathered with [`IdealPeriod::lanes`]).
//!
//! Its two cheap cases, exactly those of the substep integration:
//!
//! - sliding: while the rotor slides one way, `J domega/dt = Kt*i - B*omega
//!   -+ Tc + tau_ext` has constant inputs, so `omega` moves monotonically
//!   towards its equilibrium and the substeps have no zero crossing to find
//!   if the sign at the end of the period is the sign at its start. Then the
//!   period is one exact step (equal to the substeps to rounding):
//!   `next[r] = (gamma[r][0]*i + gamma[r][1]*(tau - Tc_d)) + phi[r][0]*theta +
//!   phi[r][1]*omega`, left to right;
//! - stuck: at `omega == 0` the rotor stays where it is while the net torque
//!   `|Kt*i + tau|` does not exceed the breakaway torque of its direction
//!   (`Kt*i + tau >= 0`: positive), which is positive (without friction
//!   nothing holds it).
//!
//! Anything else (a zero crossing to find, a breakaway, a NaN) is the
//! general substep integration's: [`Period::done`] is clear there, and the
//! state is returned as it was.

use crate::lanes::Lanes;
use crate::scalar::Number;

/// One direction of motion over a whole period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slide<T> {
    /// State transition of `[theta, omega]`.
    pub phi: [[T; 2]; 2],
    /// Input matrix, columns `[i, tau]`.
    pub gamma: [[T; 2]; 2],
    /// Coulomb torque `Tc_d` (a magnitude), N*m.
    pub coulomb: T,
    /// Viscous coefficient `B_d`, N*m*s/rad.
    pub viscous: T,
}

/// The plant's whole-period step (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdealPeriod<T> {
    /// `Kt`, N*m/A.
    pub torque_constant: T,
    /// Breakaway torques `[positive, negative]` (magnitudes), N*m.
    pub breakaway: [T; 2],
    /// For `omega > 0`.
    pub forward: Slide<T>,
    /// For `omega < 0`.
    pub backward: Slide<T>,
}

/// What a period did.
#[derive(Clone, Copy, Debug)]
pub struct Period<T: Number> {
    /// `theta` at the end of the period (as it was where not done), rad.
    pub theta: T,
    /// `omega` at the end of the period (as it was where not done), rad/s.
    pub omega: T,
    /// Friction torque at the start of the period (sliding:
    /// `+-Tc_d + B_d*omega`; stuck: the balancing `Kt*i + tau`), N*m.
    pub friction: T,
    /// Where the period slid or stuck; elsewhere the general step must be taken.
    pub done: T::Mask,
    /// Whether it is done in every lane ([`Number::all`] of `done`, known
    /// without a test where every lane slid).
    pub all_done: bool,
}

impl<T: Number> IdealPeriod<T> {
    /// One control period from `[theta, omega]` with current `i` and
    /// external torque `tau_ext` held. `symmetric`: both directions are the
    /// same (the per-direction selects are skipped).
    #[inline(always)]
    pub fn step(&self, [theta, omega]: [T; 2], i: T, tau_ext: T, symmetric: bool) -> Period<T> {
        // `omega > 0` forward; at `omega == 0` (or NaN) nothing slides, so
        // the direction taken there does not matter.
        let forward = omega.cmp_gt(T::ZERO);
        let (f, b) = (&self.forward, &self.backward);
        let d = if symmetric {
            *f
        } else {
            let s = |a: T, b: T| T::select(forward, a, b);
            let m = |[[a, b], [c, d]]: [[T; 2]; 2], [[e, f], [g, h]]: [[T; 2]; 2]| {
                [[s(a, e), s(b, f)], [s(c, g), s(d, h)]]
            };
            let lanewise = Slide {
                phi: m(f.phi, b.phi),
                gamma: m(f.gamma, b.gamma),
                coulomb: s(f.coulomb, b.coulomb),
                viscous: s(f.viscous, b.viscous),
            };
            T::pick(forward, f, b, lanewise)
        };
        let kinetic = T::select(forward, d.coulomb, -d.coulomb);
        let u = tau_ext - kinetic;
        let ([[g00, g01], [g10, g11]], [[p00, p01], [p10, p11]]) = (d.gamma, d.phi);
        let theta_next = ((g00 * i + g01 * u) + p00 * theta) + p01 * omega;
        let omega_next = ((g10 * i + g11 * u) + p10 * theta) + p11 * omega;
        let slides = (omega_next * omega).cmp_gt(T::ZERO);
        let sliding = kinetic + d.viscous * omega;
        if T::all(slides) {
            // the common case, without the stuck test
            return Period {
                theta: theta_next,
                omega: omega_next,
                friction: sliding,
                done: slides,
                all_done: true,
            };
        }
        let drive = self.torque_constant * i + tau_ext;
        let [positive, negative] = self.breakaway;
        let breakaway = if symmetric {
            positive
        } else {
            T::select(drive.cmp_ge(T::ZERO), positive, negative)
        };
        let stuck =
            omega.cmp_eq(T::ZERO) & breakaway.cmp_gt(T::ZERO) & drive.abs().cmp_le(breakaway);
        let done = slides | stuck;
        Period {
            theta: T::select(slides, theta_next, theta),
            omega: T::select(slides, omega_next, T::select(stuck, T::ZERO, omega)),
            friction: T::select(slides, sliding, drive),
            done,
            all_done: T::all(done),
        }
    }

    /// Whether both directions are the same.
    pub fn is_symmetric(&self) -> bool
    where
        T: PartialEq,
    {
        self.forward == self.backward && self.breakaway[0] == self.breakaway[1]
    }
}

impl<const N: usize> IdealPeriod<Lanes<N>> {
    /// The plants of `N` motors side by side, lane `l` that of `each[l]`.
    pub fn lanes(each: &[&IdealPeriod<f64>; N]) -> Self {
        let gather = |f: &dyn Fn(&IdealPeriod<f64>) -> f64| Lanes::gather(each, f);
        let matrix = |f: &dyn Fn(&IdealPeriod<f64>) -> [[f64; 2]; 2]| {
            [
                [gather(&|p| f(p)[0][0]), gather(&|p| f(p)[0][1])],
                [gather(&|p| f(p)[1][0]), gather(&|p| f(p)[1][1])],
            ]
        };
        let slide = |d: fn(&IdealPeriod<f64>) -> &Slide<f64>| Slide {
            phi: matrix(&|p| d(p).phi),
            gamma: matrix(&|p| d(p).gamma),
            coulomb: gather(&|p| d(p).coulomb),
            viscous: gather(&|p| d(p).viscous),
        };
        Self {
            torque_constant: gather(&|p| p.torque_constant),
            breakaway: [gather(&|p| p.breakaway[0]), gather(&|p| p.breakaway[1])],
            forward: slide(|p| &p.forward),
            backward: slide(|p| &p.backward),
        }
    }
}
