//! The plant: a DC motor with friction, integrated with fixed substeps.
//!
//! Mechanics (SI units, `tau_ext` positive when it accelerates the rotor forward):
//!
//! ```text
//! J domega/dt = Kt*i - F(omega) + tau_ext,     dtheta/dt = omega
//! ```
//!
//! Electrical part, selectable ([`Electrical`]):
//! - ideal current source: `i = i_ref` (the paper's assumption);
//! - first-order current-loop lag: `tau_c di/dt = i_ref - i`;
//! - voltage-driven armature `L di/dt = v - R*i - Ke*omega` with a continuous
//!   PI current loop `v = Kp*(i_ref - i) + Ki*int(i_ref - i)`, tuned by
//!   pole-zero cancellation (`Kp = L*wc`, `Ki = R*wc`) to bandwidth `wc`;
//!   `v` saturates at the supply voltage (checked per substep; while
//!   saturated the armature is driven by `+-V_max` and the integral holds).
//!
//! The linear part (including viscous friction) is discretised exactly over
//! one substep `h = ts/substeps` with a matrix exponential when the config is
//! built; the Coulomb/Stribeck part is held constant over each substep.
//! Stiction: while `omega == 0` the rotor stays stuck as long as the net
//! applied torque `|Kt*i + tau_ext|` does not exceed the breakaway friction of
//! its direction; a substep that would carry `omega` through zero ends at
//! `omega = 0` when the net torque there cannot break the rotor away, so it
//! sticks instead of chattering (without friction nothing is clamped).

use nalgebra::SMatrix;

use crate::error::{positive, ConfigError};
use crate::friction::{FrictionParams, FrictionRole};

/// How the current follows its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Electrical {
    /// `i = i_ref`.
    IdealCurrent,
    /// `tau_c di/dt = i_ref - i`, time constant in s.
    CurrentLag {
        /// `tau_c`, s.
        time_constant: f64,
    },
    /// Armature `L di/dt = v - R i - Ke omega` under a PI current loop.
    Voltage {
        /// Armature resistance `R`, ohm.
        resistance: f64,
        /// Armature inductance `L`, H.
        inductance: f64,
        /// Back-EMF constant `Ke`, V*s/rad.
        back_emf_constant: f64,
        /// Current-loop bandwidth `wc`, rad/s.
        current_loop_bandwidth: f64,
        /// Supply voltage `V_max`, V: the current loop's output saturates at
        /// `+-V_max` and its integrator holds while saturated (`inf`: no limit).
        supply_voltage: f64,
    },
}

/// Physical parameters of the motor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorParams {
    /// Rotor inertia `J`, kg*m^2.
    pub inertia: f64,
    /// Torque constant `Kt`, N*m/A.
    pub torque_constant: f64,
    /// Electrical model.
    pub electrical: Electrical,
    /// True friction `F(omega)`.
    pub friction: FrictionParams,
}

/// Number of plant states: `[theta, omega, i, int(i_ref - i)]`.
const N: usize = 4;

/// `x[k+1] = phi*x[k] + gamma*[i_ref, tau]` over one substep, for the
/// leading `D` plant states (2: ideal source, 3: current lag, 4: voltage).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Discrete<const D: usize> {
    phi: [[f64; D]; D],
    gamma: [[f64; 2]; D],
}

impl<const D: usize> Discrete<D> {
    /// Exact discretisation of `dx/dt = a x + b u` over `h` via the exponential
    /// of the block matrix `[[a, b], [0, 0]] * h`. States beyond `D` must not
    /// feed the first `D` (true for each electrical model).
    #[allow(clippy::indexing_slicing)] // constant-bounded indices into fixed-size matrices
    fn exact(a: &SMatrix<f64, N, N>, b: &SMatrix<f64, N, 2>, h: f64) -> Self {
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<N, N>(0, 0).copy_from(&(a * h));
        m.fixed_view_mut::<N, 2>(0, N).copy_from(&(b * h));
        let e = expm(&m);
        let mut phi = [[0.0; D]; D];
        let mut gamma = [[0.0; 2]; D];
        for (r, (pr, gr)) in phi.iter_mut().zip(gamma.iter_mut()).enumerate() {
            for (c, v) in pr.iter_mut().enumerate() {
                *v = e[(r, c)];
            }
            for (c, v) in gr.iter_mut().enumerate() {
                *v = e[(r, N + c)];
            }
        }
        Self { phi, gamma }
    }

    /// `gamma*u`.
    #[inline(always)]
    fn input(&self, u: [f64; 2]) -> [f64; D] {
        self.gamma.map(|g| g[0] * u[0] + g[1] * u[1])
    }

    /// `phi*x + gamma_u`.
    #[inline(always)]
    fn apply_with(&self, x: &[f64; D], gamma_u: &[f64; D]) -> [f64; D] {
        let mut next = *gamma_u;
        for (n, pr) in next.iter_mut().zip(&self.phi) {
            for (p, xv) in pr.iter().zip(x) {
                *n += p * xv;
            }
        }
        next
    }

    /// `phi*x + gamma*u`.
    #[inline(always)]
    fn apply(&self, x: &[f64; D], u: [f64; 2]) -> [f64; D] {
        self.apply_with(x, &self.input(u))
    }
}

/// One discretisation for `omega >= 0` and one for `omega < 0`: the viscous
/// coefficient may differ per direction.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Linear<const D: usize> {
    forward: Discrete<D>,
    backward: Discrete<D>,
    /// The same over a whole control period (all substeps at once).
    forward_period: Discrete<D>,
    backward_period: Discrete<D>,
}

impl<const D: usize> Linear<D> {
    fn new(
        forward: &SMatrix<f64, N, N>,
        backward: &SMatrix<f64, N, N>,
        b: &SMatrix<f64, N, 2>,
        h: f64,
        substeps: u32,
    ) -> Self {
        let period = h * substeps as f64;
        Self {
            forward: Discrete::exact(forward, b, h),
            backward: Discrete::exact(backward, b, h),
            forward_period: Discrete::exact(forward, b, period),
            backward_period: Discrete::exact(backward, b, period),
        }
    }
}

/// A supply voltage limit on the PI current loop.
#[derive(Clone, Copy, Debug, PartialEq)]
struct VoltageLimit {
    kp: f64,
    ki: f64,
    supply: f64,
    /// `[theta, omega, i]` driven by `[v, tau]`, for substeps in saturation.
    saturated: Linear<3>,
}

/// The linear part, sized for the electrical model so the substep loop is
/// fully unrolled.
#[derive(Clone, Copy, Debug, PartialEq)]
// Built once per config, never moved in a loop: the size difference is harmless.
#[allow(clippy::large_enum_variant)]
enum Plant {
    Ideal(Linear<2>),
    Lag(Linear<3>),
    Voltage(Linear<4>, Option<VoltageLimit>),
}

/// Matrix exponential by scaling and squaring of a Taylor series.
///
/// nalgebra's `exp` needs `std`; this core is `no_std`. After scaling to a
/// norm <= 1/2, 20 Taylor terms leave a truncation error below 1e-25, so the
/// result is exact to rounding for the small `A*h` of a substep.
fn expm(m: &SMatrix<f64, 6, 6>) -> SMatrix<f64, 6, 6> {
    let norm = m
        .row_iter()
        .map(|r| r.iter().map(|v| libm::fabs(*v)).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 64 {
        scale *= 0.5;
        squarings += 1;
    }
    let a = m * scale;
    let mut term = SMatrix::<f64, 6, 6>::identity();
    let mut sum = term;
    for k in 1..=20 {
        term = term * a / k as f64;
        sum += term;
    }
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum
}

/// The plant built for a control period: exact matrices, substep count, friction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorConfig {
    params: MotorParams,
    plant: Plant,
    substeps: u32,
}

/// The plant's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorState {
    /// Shaft angle `theta`, rad.
    pub theta: f64,
    /// Shaft speed `omega`, rad/s; exactly 0 while stuck.
    pub omega: f64,
    /// Armature current `i`, A (unused with an ideal current source).
    pub current: f64,
    /// Integral of the current-loop error, A*s (voltage-driven motor only).
    pub current_error_integral: f64,
}

impl MotorState {
    /// Back to rest.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// What the plant did over one control period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorStep {
    /// Friction torque acting at the start of the period, N*m (the full
    /// balancing torque while stuck).
    pub friction: f64,
    /// Armature current at the start of the period, A.
    pub current: f64,
}

/// Largest number of substeps per control period.
pub const MAX_SUBSTEPS: u32 = 10_000;

impl MotorConfig {
    /// The plant for control period `ts` (s) with `substeps` (1..=10000) substeps.
    #[allow(clippy::indexing_slicing)] // constant indices into fixed-size matrices
    pub fn new(params: MotorParams, ts: f64, substeps: u32) -> Result<Self, ConfigError> {
        let j = positive("motor.inertia", params.inertia, "finite and > 0 kg*m^2")?;
        let kt = positive(
            "motor.torque_constant",
            params.torque_constant,
            "finite and > 0 N*m/A",
        )?;
        let ts = positive("ts", ts, "finite and > 0 s")?;
        if !(1..=MAX_SUBSTEPS).contains(&substeps) {
            return Err(ConfigError::new(
                "substeps",
                substeps as f64,
                "an integer in [1, 10000]",
            ));
        }
        params.friction.validate(FrictionRole::Plant)?;
        let h = ts / substeps as f64;
        let mut b = SMatrix::<f64, N, 2>::zeros();
        b[(1, 1)] = 1.0 / j;
        let mut a = SMatrix::<f64, N, N>::zeros();
        a[(0, 1)] = 1.0;
        let mut limit = None;
        let kind = match params.electrical {
            Electrical::IdealCurrent => {
                b[(1, 0)] = kt / j;
                2
            }
            Electrical::CurrentLag { time_constant } => {
                let tc = positive(
                    "motor.current_time_constant",
                    time_constant,
                    "finite and > 0 s",
                )?;
                a[(1, 2)] = kt / j;
                a[(2, 2)] = -1.0 / tc;
                b[(2, 0)] = 1.0 / tc;
                3
            }
            Electrical::Voltage {
                resistance,
                inductance,
                back_emf_constant,
                current_loop_bandwidth,
                supply_voltage,
            } => {
                let r = positive("motor.resistance", resistance, "finite and > 0 ohm")?;
                let l = positive("motor.inductance", inductance, "finite and > 0 H")?;
                let ke = positive(
                    "motor.back_emf_constant",
                    back_emf_constant,
                    "finite and > 0 V*s/rad",
                )?;
                let wc = positive(
                    "motor.current_loop_bandwidth",
                    current_loop_bandwidth,
                    "finite and > 0 rad/s",
                )?;
                let (kp, ki) = (l * wc, r * wc);
                if supply_voltage.is_nan() || supply_voltage <= 0.0 {
                    return Err(ConfigError::new(
                        "motor.supply_voltage",
                        supply_voltage,
                        "> 0 V (None or inf for no limit)",
                    ));
                }
                if supply_voltage.is_finite() {
                    // In saturation: L di/dt = v - R i - Ke omega, v an input.
                    let mut a_sat = SMatrix::<f64, N, N>::zeros();
                    a_sat[(0, 1)] = 1.0;
                    a_sat[(1, 2)] = kt / j;
                    a_sat[(2, 1)] = -ke / l;
                    a_sat[(2, 2)] = -r / l;
                    let mut b_sat = SMatrix::<f64, N, 2>::zeros();
                    b_sat[(1, 1)] = 1.0 / j;
                    b_sat[(2, 0)] = 1.0 / l;
                    let mut forward_sat = a_sat;
                    forward_sat[(1, 1)] = -params.friction.positive.viscous / j;
                    let mut backward_sat = a_sat;
                    backward_sat[(1, 1)] = -params.friction.negative.viscous / j;
                    limit = Some((kp, ki, supply_voltage, forward_sat, backward_sat, b_sat));
                }
                a[(1, 2)] = kt / j;
                a[(2, 1)] = -ke / l;
                a[(2, 2)] = -(kp + r) / l;
                a[(2, 3)] = ki / l;
                a[(3, 2)] = -1.0;
                b[(2, 0)] = kp / l;
                b[(3, 0)] = 1.0;
                4
            }
        };
        let mut forward_a = a;
        forward_a[(1, 1)] = -params.friction.positive.viscous / j;
        let mut backward_a = a;
        backward_a[(1, 1)] = -params.friction.negative.viscous / j;
        let (f, r) = (&forward_a, &backward_a);
        let plant = match kind {
            2 => Plant::Ideal(Linear::new(f, r, &b, h, substeps)),
            3 => Plant::Lag(Linear::new(f, r, &b, h, substeps)),
            _ => Plant::Voltage(
                Linear::new(f, r, &b, h, substeps),
                limit.map(|(kp, ki, supply, fs, bs, b_sat)| VoltageLimit {
                    kp,
                    ki,
                    supply,
                    saturated: Linear::new(&fs, &bs, &b_sat, h, substeps),
                }),
            ),
        };
        Ok(Self {
            params,
            plant,
            substeps,
        })
    }

    /// The parameters this config was built from.
    pub fn params(&self) -> &MotorParams {
        &self.params
    }

    /// Substeps per control period.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// Advances the plant by one control period with the current reference
    /// `i_ref` (A) and external torque `tau_ext` (N*m) held constant.
    pub fn step(&self, state: &mut MotorState, i_ref: f64, tau_ext: f64) -> MotorStep {
        let mut x = [
            state.theta,
            state.omega,
            state.current,
            state.current_error_integral,
        ];
        let first = match &self.plant {
            Plant::Ideal(l) => self.integrate(l, &mut x, i_ref, tau_ext),
            Plant::Lag(l) => self.integrate(l, &mut x, i_ref, tau_ext),
            Plant::Voltage(l, None) => self.integrate(l, &mut x, i_ref, tau_ext),
            Plant::Voltage(l, Some(limit)) => {
                self.integrate_limited(l, limit, &mut x, i_ref, tau_ext)
            }
        };
        [
            state.theta,
            state.omega,
            state.current,
            state.current_error_integral,
        ] = x;
        first
    }

    /// The substeps of one control period on the leading `D` states of `full`.
    #[inline(always)]
    fn integrate<const D: usize>(
        &self,
        linear: &Linear<D>,
        full: &mut [f64; N],
        i_ref: f64,
        tau_ext: f64,
    ) -> MotorStep {
        let mut x = [0.0; D];
        for (v, f) in x.iter_mut().zip(full.iter()) {
            *v = *f;
        }
        let friction = &self.params.friction;
        let coulomb_only = !friction.has_stribeck();
        if D == 2 && coulomb_only {
            if let Some(first) = self.slide_whole_period(linear, &mut x, i_ref, tau_ext) {
                for (f, v) in full.iter_mut().zip(x) {
                    *f = v;
                }
                full[2] = i_ref;
                return first;
            }
        }
        let first = self.substep(linear, &mut x, i_ref, tau_ext);
        // Sliding with Coulomb friction, the input over a substep depends only
        // on the direction: hoist it out of the loop.
        let forward_input = linear
            .forward
            .input([i_ref, tau_ext - friction.positive.coulomb]);
        let backward_input = linear
            .backward
            .input([i_ref, tau_ext + friction.negative.coulomb]);
        let mut n = 1;
        while n < self.substeps {
            let omega = x.get(1).copied().unwrap_or(0.0);
            if coulomb_only && omega != 0.0 {
                let (discrete, input) = if omega > 0.0 {
                    (&linear.forward, &forward_input)
                } else {
                    (&linear.backward, &backward_input)
                };
                // Slide while the direction holds: the hot loop of a run.
                while n < self.substeps {
                    x = discrete.apply_with(&x, input);
                    n += 1;
                    if x.get(1).copied().unwrap_or(0.0) * omega <= 0.0 {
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
            full[2] = i_ref;
        }
        first
    }

    /// The voltage-driven motor with a supply limit: each substep checks the
    /// PI output `v` and takes the saturated model while `|v| > V_max`.
    fn integrate_limited(
        &self,
        linear: &Linear<4>,
        limit: &VoltageLimit,
        x: &mut [f64; N],
        i_ref: f64,
        tau_ext: f64,
    ) -> MotorStep {
        let mut first = None;
        for _ in 0..self.substeps {
            let [theta, omega, current, integral] = *x;
            let v = limit.kp * (i_ref - current) + limit.ki * integral;
            let step = if libm::fabs(v) <= limit.supply {
                self.substep(linear, x, i_ref, tau_ext)
            } else {
                let mut armature = [theta, omega, current];
                let v = v.clamp(-limit.supply, limit.supply);
                let step = self.substep(&limit.saturated, &mut armature, v, tau_ext);
                [x[0], x[1], x[2]] = armature;
                step
            };
            first.get_or_insert(step);
        }
        first.unwrap_or_default()
    }

    /// Ideal current source and Coulomb friction: while the rotor slides one
    /// way, `J domega/dt = Kt*i - B*omega -+ Tc + tau_ext` has constant inputs,
    /// so `omega` moves monotonically towards its equilibrium and the substeps
    /// have no zero crossing to find if the sign at the end of the period is
    /// the sign at its start. Then the period is one exact step (equal to the
    /// substeps to rounding); otherwise `None` and `x` is untouched.
    #[inline(always)]
    fn slide_whole_period<const D: usize>(
        &self,
        linear: &Linear<D>,
        x: &mut [f64; D],
        i_ref: f64,
        tau_ext: f64,
    ) -> Option<MotorStep> {
        let omega = x.get(1).copied().unwrap_or(0.0);
        if omega == 0.0 {
            return None;
        }
        let friction = &self.params.friction;
        let (period, direction) = if omega > 0.0 {
            (&linear.forward_period, &friction.positive)
        } else {
            (&linear.backward_period, &friction.negative)
        };
        let kinetic = friction.kinetic(omega);
        let next = period.apply(x, [i_ref, tau_ext - kinetic]);
        if next.get(1).copied().unwrap_or(0.0) * omega > 0.0 {
            *x = next;
            Some(MotorStep {
                friction: kinetic + direction.viscous * omega,
                current: i_ref,
            })
        } else {
            None
        }
    }

    /// A substep that carried the rotor through zero ends there if the
    /// rotor sticks at zero: the net applied torque does not exceed the
    /// breakaway friction of its direction. Otherwise (always, without
    /// friction) it moves on, and the plant stays linear.
    #[inline(always)]
    fn stick_at_zero<const D: usize>(
        &self,
        x: &mut [f64; D],
        heading: f64,
        i_ref: f64,
        tau_ext: f64,
    ) {
        let current = x.get(2).copied().unwrap_or(i_ref);
        if let Some(omega) = x.get_mut(1) {
            if *omega * heading <= 0.0 {
                let drive = self.params.torque_constant * current + tau_ext;
                if libm::fabs(drive) <= self.params.friction.direction(drive).breakaway {
                    *omega = 0.0;
                }
            }
        }
    }

    /// One substep in general: stiction, breakaway and the Stribeck curve.
    #[inline(always)]
    fn substep<const D: usize>(
        &self,
        linear: &Linear<D>,
        x: &mut [f64; D],
        i_ref: f64,
        tau_ext: f64,
    ) -> MotorStep {
        let friction = &self.params.friction;
        // With an ideal source (D = 2) there is no current state.
        let current = x.get(2).copied().unwrap_or(i_ref);
        let drive = self.params.torque_constant * current + tau_ext;
        let omega = x.get(1).copied().unwrap_or(0.0);
        // Direction of motion, or of the drive while stuck.
        let heading = if omega != 0.0 { omega } else { drive };
        let direction = friction.direction(heading);
        let stuck = omega == 0.0 && libm::fabs(drive) <= direction.breakaway;
        let (nonlinear, total) = if stuck {
            (drive, drive)
        } else {
            let kinetic = friction.kinetic(heading);
            (kinetic, kinetic + direction.viscous * omega)
        };
        let discrete = if heading >= 0.0 {
            &linear.forward
        } else {
            &linear.backward
        };
        let theta = x.first().copied().unwrap_or(0.0);
        let mut next = discrete.apply(x, [i_ref, tau_ext - nonlinear]);
        if stuck {
            if let [theta_next, omega_next, ..] = next.as_mut_slice() {
                *theta_next = theta;
                *omega_next = 0.0;
            }
        } else {
            self.stick_at_zero(&mut next, heading, i_ref, tau_ext);
        }
        *x = next;
        MotorStep {
            friction: total,
            current,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotor(friction: FrictionParams) -> MotorParams {
        MotorParams {
            inertia: 9.1e-5,
            torque_constant: 0.134,
            electrical: Electrical::IdealCurrent,
            friction,
        }
    }

    #[test]
    fn frictionless_constant_torque_gives_the_closed_form() {
        let m = MotorConfig::new(rotor(FrictionParams::frictionless()), 1e-3, 10).unwrap();
        let mut s = MotorState::default();
        for _ in 0..100 {
            m.step(&mut s, 0.0, 0.01);
        }
        let t = 0.1;
        assert!((s.omega - 0.01 * t / 9.1e-5).abs() < 1e-9);
        assert!((s.theta - 0.5 * 0.01 * t * t / 9.1e-5).abs() < 1e-9);
    }

    #[test]
    fn coulomb_rotor_stops_at_the_closed_form_time() {
        let tc = 0.0043119;
        let m =
            MotorConfig::new(rotor(FrictionParams::coulomb_viscous(tc, 0.0)), 1e-4, 10).unwrap();
        let mut s = MotorState {
            omega: 5.0,
            ..MotorState::default()
        };
        let stop = 5.0 * 9.1e-5 / tc;
        let mut k = 0;
        while s.omega > 0.0 {
            m.step(&mut s, 0.0, 0.0);
            k += 1;
        }
        assert!((k as f64 * 1e-4 - stop).abs() <= 1e-4, "{k} vs {stop}");
        for _ in 0..100 {
            m.step(&mut s, 0.0, 0.0);
            assert_eq!(s.omega, 0.0);
        }
    }

    #[test]
    fn sliding_with_coulomb_and_viscous_follows_the_exponential() {
        let (tc, b, j) = (0.004, 2e-5, 9.1e-5);
        let m = MotorConfig::new(rotor(FrictionParams::coulomb_viscous(tc, b)), 1e-3, 10).unwrap();
        let mut s = MotorState {
            omega: 50.0,
            ..MotorState::default()
        };
        let (i, tau) = (0.02, 0.001);
        let omega_inf = (0.134 * i + tau - tc) / b;
        for k in 1..=200 {
            m.step(&mut s, i, tau);
            let t = k as f64 * 1e-3;
            let expect = omega_inf + (50.0 - omega_inf) * libm::exp(-b * t / j);
            assert!((s.omega - expect).abs() < 1e-9 * expect.abs(), "k={k}");
        }
    }

    #[test]
    fn stuck_rotor_needs_more_than_breakaway() {
        let mut f = FrictionParams::coulomb_viscous(0.004, 0.0);
        f.positive.breakaway = 0.006;
        f.negative.breakaway = 0.006;
        let m = MotorConfig::new(rotor(f), 1e-3, 10).unwrap();
        let mut s = MotorState::default();
        let out = m.step(&mut s, 0.0, 0.0059);
        assert_eq!(s.omega, 0.0);
        assert_eq!(out.friction, 0.0059);
        m.step(&mut s, 0.0, 0.0061);
        assert!(s.omega > 0.0);
    }

    #[test]
    fn current_lag_reaches_its_reference() {
        let mut p = rotor(FrictionParams::frictionless());
        p.electrical = Electrical::CurrentLag {
            time_constant: 1e-3,
        };
        let m = MotorConfig::new(p, 1e-3, 10).unwrap();
        let mut s = MotorState::default();
        m.step(&mut s, 1.0, 0.0);
        assert!((s.current - (1.0 - libm::exp(-1.0))).abs() < 1e-12);
    }

    #[test]
    fn voltage_loop_tracks_current_with_its_bandwidth() {
        let mut p = rotor(FrictionParams::frictionless());
        p.inertia = 1e3; // nearly locked rotor: back-EMF negligible
        p.electrical = Electrical::Voltage {
            resistance: 1.0,
            inductance: 1e-3,
            back_emf_constant: 0.134,
            current_loop_bandwidth: 2000.0,
            supply_voltage: f64::INFINITY,
        };
        let m = MotorConfig::new(p, 5e-4, 10).unwrap();
        let mut s = MotorState::default();
        m.step(&mut s, 1.0, 0.0);
        assert!(
            (s.current - (1.0 - libm::exp(-1.0))).abs() < 1e-3,
            "{}",
            s.current
        );
    }

    #[test]
    fn supply_voltage_limits_the_current_rise() {
        let mut p = rotor(FrictionParams::frictionless());
        p.inertia = 1e3; // locked rotor
        let (r, l) = (1.0, 1e-3);
        let electrical = |supply_voltage| Electrical::Voltage {
            resistance: r,
            inductance: l,
            back_emf_constant: 0.134,
            current_loop_bandwidth: 2000.0,
            supply_voltage,
        };
        p.electrical = electrical(2.0);
        let m = MotorConfig::new(p, 1e-4, 100).unwrap();
        let mut s = MotorState::default();
        // a 10 A step asks for 20 V at once; 2 V drive the R-L circuit
        m.step(&mut s, 10.0, 0.0);
        let expect = 2.0 / r * (1.0 - libm::exp(-r / l * 1e-4));
        assert!(
            (s.current - expect).abs() < 1e-3 * expect,
            "{} vs {expect}",
            s.current
        );
        assert_eq!(
            s.current_error_integral, 0.0,
            "the integrator holds in saturation"
        );
        p.electrical = electrical(0.0);
        assert_eq!(
            MotorConfig::new(p, 1e-4, 10).unwrap_err().parameter,
            "motor.supply_voltage"
        );
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut p = rotor(FrictionParams::frictionless());
        p.inertia = -1.0;
        assert_eq!(
            MotorConfig::new(p, 1e-3, 10).unwrap_err().parameter,
            "motor.inertia"
        );
        let p = rotor(FrictionParams::frictionless());
        assert_eq!(
            MotorConfig::new(p, 1e-3, 0).unwrap_err().parameter,
            "substeps"
        );
        assert_eq!(
            MotorConfig::new(p, f64::NAN, 10).unwrap_err().parameter,
            "ts"
        );
    }
}
