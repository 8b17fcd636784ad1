//! The plant with LuGre friction: `[theta, omega, z, i]` advanced together.
//!
//! With `i_ref` and `tau_ext` held over the control period and the law of
//! [`crate::friction::Lugre`]:
//!
//! ```text
//! dtheta/dt = omega
//! J domega/dt = Kt*i + tau_ext - sigma0*z - sigma1*dz/dt - B_d*omega
//! dz/dt       = omega - a(omega)*z,         a(omega) = sigma0*|omega|/g(omega)  (1/s)
//! i = i_ref  (ideal source)   or   tau_c di/dt = i_ref - i  (current lag)
//! ```
//!
//! The stick/slip logic of the static law is bypassed: the bristles hold the
//! rotor themselves (pre-sliding `z ~ u/sigma0`). The bristle mode is stiff
//! (`sqrt(sigma0/J)` at rest, `a(omega)` while sliding, both unbounded in
//! `sigma0`), so each substep `h` is an L-stable, second-order, stiffly
//! accurate SDIRK (Alexander's two stages, `gamma = 1 - 1/sqrt(2)`) applied to
//! the system with `a` and `B_d` frozen, `x' = M x + c`:
//!
//! ```text
//! x = [theta, omega, z, i],  p = (sigma1 + B_d)/J,  q = (sigma0 - sigma1*a)/J
//! M = [[0, 1, 0, 0], [0, -p, -q, Kt/J], [0, 1, -a, 0], [0, 0, 0, -1/tau_c]]
//! c = [0, tau_ext/J, 0, i_ref/tau_c]          (ideal source: i = i_ref, no 4th row)
//! Y1 = x[n] + gamma*h*(M Y1 + c)
//! Y2 = x[n] + (1 - gamma)*h*(M Y1 + c) + gamma*h*(M Y2 + c),   x[n+1] = Y2
//! ```
//!
//! Both stages solve with the same block-triangular matrix `I - gamma*h*M`:
//! the current first (it feeds the rest and nothing feeds it), then the
//! `[omega, z]` block, whose determinant
//! `1 + gamma*h*(p + a) + (gamma*h)^2*(sigma0 + B_d*a)/J` is at least 1, so
//! the solve never fails. The scheme's stability function `R(h*lambda)` has
//! `|R| <= 1` on the left half-plane and `R -> 0` as `h*lambda -> inf`
//! (L-stability): an unresolved bristle mode is damped, not amplified or left
//! ringing, for any `sigma0`. `M Y1 + c` is taken as `(Y1 - x[n])/(gamma*h)` (the stage
//! equation), which keeps the stiff part from amplifying rounding.
//!
//! `a` depends on `omega`, so a substep is taken twice: first with `a` and
//! `B_d` at `omega[n]`, giving a predicted `omega*`; then, from `x[n]` again,
//! with both at the midpoint speed `(omega[n] + omega*)/2`. Freezing at a
//! second-order midpoint keeps the whole step second order (the local error
//! of the frozen coefficient is `O(h^3)`); tests show the error falling 4x
//! per doubling of the substeps.
//!
//! Written once in any [`Real`]: `f64` for [`super::MotorConfig::step`] and
//! `Lanes<N>` for the batch kernel ([`LugrePlant::lanes`]). The scheme has
//! no branch on the data (the static law's own per-lane selects aside), so
//! each lane does the `f64` step's operations and gets its bits; the ideal
//! source or the current lag is a choice of the structure, shared by every
//! lane.

use super::MotorStep;
use crate::friction::{Lugre, StaticLaw};
use crate::lanes::Lanes;
use crate::real::Real;

/// `gamma` of the two-stage L-stable SDIRK.
const GAMMA: f64 = 1.0 - core::f64::consts::FRAC_1_SQRT_2;

/// The LuGre plant of one substep length, in `f64` or lanes (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LugrePlant<T> {
    bristles: Lugre<T>,
    law: StaticLaw<T>,
    inv_inertia: T,
    torque_constant: T,
    /// `1/tau_c` of the current lag, 1/s; `None`: ideal current source.
    inv_lag: Option<T>,
    /// Substep length `h`, s.
    h: T,
    substeps: u32,
}

impl LugrePlant<f64> {
    /// `bristles` on the static law `law`, a rotor of inertia `j` (validated by the caller).
    pub(super) fn new(
        bristles: Lugre,
        law: StaticLaw<f64>,
        j: f64,
        torque_constant: f64,
        lag: Option<f64>,
        h: f64,
        substeps: u32,
    ) -> Self {
        Self {
            bristles,
            law,
            inv_inertia: 1.0 / j,
            torque_constant,
            inv_lag: lag.map(|tc| 1.0 / tc),
            h,
            substeps,
        }
    }
}

impl<T: Real> LugrePlant<T> {
    /// One control period from `x = [theta, omega, z, i]` with `i_ref` (A)
    /// and `tau_ext` (N*m) held; the friction and current at its start.
    /// With an ideal source `x[3]` is set to `i_ref`.
    #[inline(always)]
    pub fn step(&self, x: &mut [T; 4], i_ref: T, tau_ext: T) -> MotorStep<T> {
        if self.inv_lag.is_none() {
            x[3] = i_ref;
        }
        let [_, omega, z, current] = *x;
        let first = MotorStep {
            friction: self.bristles.torque_in(&self.law, omega, z),
            current,
        };
        for _ in 0..self.substeps {
            let [_, predicted, ..] = self.frozen_step(x, i_ref, tau_ext, x[1]);
            *x = self.frozen_step(x, i_ref, tau_ext, T::splat(0.5) * (x[1] + predicted));
        }
        first
    }

    /// The SDIRK substep with `a` and `B_d` frozen at speed `at`.
    #[inline(always)]
    fn frozen_step(&self, x: &[T; 4], i_ref: T, tau_ext: T, at: T) -> [T; 4] {
        let one = T::ONE;
        let [theta, omega, z, current] = *x;
        let a = self.bristles.relaxation_rate_in(&self.law, at);
        let sigma1 = self.bristles.bristle_damping;
        let p = (sigma1 + self.law.direction(at).viscous) * self.inv_inertia;
        let q = (self.bristles.bristle_stiffness - sigma1 * a) * self.inv_inertia;
        let gh = T::splat(GAMMA) * self.h;
        let (d_omega, d_z, coupling) = (one + gh * p, one + gh * a, gh * q);
        let inv_det = one.div(d_omega * d_z + gh * coupling);
        let stage = Stage {
            gh,
            d_omega,
            d_z,
            coupling,
            inv_det,
            i_ref,
            tau_ext,
        };
        let (w1, z1, i1) = self.solve(&stage, omega, z, current);
        // x[n] + (1 - gamma)*h*k1 with k1 = (Y1 - x[n])/(gamma*h)
        let c = T::splat((1.0 - GAMMA) / GAMMA);
        let (theta_r, w_r, z_r, i_r) = (
            theta + T::splat(1.0 - GAMMA) * self.h * w1,
            omega + c * (w1 - omega),
            z + c * (z1 - z),
            current + c * (i1 - current),
        );
        let (w2, z2, i2) = self.solve(&stage, w_r, z_r, i_r);
        [theta_r + gh * w2, w2, z2, i2]
    }

    /// A stage's solve: the current, then
    /// `(I - gh*M) [w, z] = [w_rhs + gh*(Kt*i + tau)/J, z_rhs]`.
    /// (A function, always inlined, where a closure was left a call outside
    /// the kernel's SIMD context.)
    #[inline(always)]
    fn solve(&self, s: &Stage<T>, w_rhs: T, z_rhs: T, i_rhs: T) -> (T, T, T) {
        let gh = s.gh;
        let i = match self.inv_lag {
            None => s.i_ref,
            Some(k) => (i_rhs + gh * k * s.i_ref).div(T::ONE + gh * k),
        };
        let w_rhs = w_rhs + gh * (self.torque_constant * i + s.tau_ext) * self.inv_inertia;
        (
            (w_rhs * s.d_z - s.coupling * z_rhs) * s.inv_det,
            (s.d_omega * z_rhs + gh * w_rhs) * s.inv_det,
            i,
        )
    }
}

/// What both stages of a frozen substep solve with: `I - gh*M` (its
/// diagonal `d_omega`, `d_z`, the coupling `gh*q`, `1/det`) and the inputs.
#[derive(Clone, Copy)]
struct Stage<T> {
    gh: T,
    d_omega: T,
    d_z: T,
    coupling: T,
    inv_det: T,
    i_ref: T,
    tau_ext: T,
}

impl<const N: usize> LugrePlant<Lanes<N>> {
    /// The plants of `N` motors side by side, lane `l` that of `each[l]`;
    /// `None` unless they share the structure of the step (ideal source or
    /// current lag, the number of substeps).
    pub fn lanes(each: &[&LugrePlant<f64>; N]) -> Option<Self> {
        let first = each.first()?;
        let lag = first.inv_lag.is_some();
        if each
            .iter()
            .any(|p| p.substeps != first.substeps || p.inv_lag.is_some() != lag)
        {
            return None;
        }
        Some(Self {
            bristles: Lugre::lanes(&each.map(|p| &p.bristles)),
            law: StaticLaw::lanes(&each.map(|p| &p.law)),
            inv_inertia: Lanes::gather(each, |p| p.inv_inertia),
            torque_constant: Lanes::gather(each, |p| p.torque_constant),
            inv_lag: lag.then(|| Lanes::gather(each, |p| p.inv_lag.unwrap_or(0.0))),
            h: Lanes::gather(each, |p| p.h),
            substeps: first.substeps,
        })
    }
}
