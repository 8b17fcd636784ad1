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
//!
//! With LuGre friction ([`FrictionParams::lugre`]) the plant is
//! `[theta, omega, z]` with the bristle state `z` (rad), no stick logic, and
//! an L-stable implicit substep (see [`lugre`]); ideal current source or
//! current lag (a voltage-driven motor is refused).

use nalgebra::SMatrix;

use crate::error::{positive, ConfigError};
use crate::friction::{FrictionParams, FrictionRole};

pub mod limits;
mod linear;
pub mod lugre;
pub mod period;

use linear::{Linear, N};
use lugre::LugrePlant;
pub use period::{IdealPeriod, Period, Slide};

#[cfg(test)]
mod tests;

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
    /// With the whole-period step when the friction is Coulomb + viscous.
    Ideal(Linear<2>, Option<IdealPeriod<f64>>),
    Lag(Linear<3>),
    Voltage(Linear<4>, Option<VoltageLimit>),
    /// LuGre friction, ideal current source or current lag.
    Lugre(LugrePlant),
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
    /// LuGre bristle deflection `z`, rad (0 for the static friction law).
    pub z: f64,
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

/// One exact step of the ideal-current plant over a whole control period,
/// `[theta, omega] <- phi*[theta, omega] + gamma*[i_ref, tau]`, evaluated by
/// [`MotorConfig::step`] as
/// `next[r] = (gamma[r][0]*i_ref + gamma[r][1]*tau) + phi[r][0]*theta + phi[r][1]*omega`,
/// left to right. Read-only, for
/// lane-parallel kernels that mirror the whole-period slide (see
/// [`MotorConfig::ideal_period`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodStep {
    /// State transition.
    pub phi: [[f64; 2]; 2],
    /// Input matrix, columns `[i_ref, tau]`.
    pub gamma: [[f64; 2]; 2],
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
        if let Some(bristles) = params.friction.lugre {
            let lag = match params.electrical {
                Electrical::IdealCurrent => None,
                Electrical::CurrentLag { time_constant } => Some(positive(
                    "motor.current_time_constant",
                    time_constant,
                    "finite and > 0 s",
                )?),
                Electrical::Voltage { .. } => {
                    return Err(ConfigError::new(
                        "friction.model",
                        f64::NAN,
                        "\"static\" for a voltage-driven motor: LuGre friction is supported \
                         with motor.electrical=\"ideal\" or \"lag\"",
                    ))
                }
            };
            limits::check(&params, h)?;
            let plant = LugrePlant::new(bristles, params.friction, j, kt, lag, h, substeps);
            return Ok(Self {
                params,
                plant: Plant::Lugre(plant),
                substeps,
            });
        }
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
            2 => {
                let linear = Linear::new(f, r, &b, h, substeps);
                let period = (!params.friction.has_stribeck())
                    .then(|| ideal_period(&linear, kt, &params.friction));
                Plant::Ideal(linear, period)
            }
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
        // After the checks above: every parameter is finite and positive here.
        limits::check(&params, h)?;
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

    /// `Some([forward, backward])` when [`MotorConfig::step`] slides a whole
    /// control period in one exact step whenever the speed keeps its sign
    /// (ideal current source, Coulomb + viscous friction, no Stribeck bump):
    /// the period discretisations for `omega > 0` and `omega < 0`. `None`
    /// for every other plant. Read-only; the step itself is unchanged.
    pub fn ideal_period(&self) -> Option<[PeriodStep; 2]> {
        match &self.plant {
            Plant::Ideal(l, Some(_)) => {
                let step = |d: &linear::Discrete<2>| {
                    let (phi, gamma) = d.parts();
                    PeriodStep { phi, gamma }
                };
                Some([step(&l.forward_period), step(&l.backward_period)])
            }
            _ => None,
        }
    }

    /// The whole-period step [`MotorConfig::step`] takes first, for the
    /// plants of [`MotorConfig::ideal_period`] (`None` for every other), for
    /// lane-parallel kernels to run in lanes ([`IdealPeriod::lanes`]).
    pub fn ideal_plant(&self) -> Option<&IdealPeriod<f64>> {
        match &self.plant {
            Plant::Ideal(_, period) => period.as_ref(),
            _ => None,
        }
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
            Plant::Ideal(l, period) => {
                if let Some(p) = period {
                    let out = p.step([state.theta, state.omega], i_ref, tau_ext, false);
                    if out.done {
                        [state.theta, state.omega, state.current] = [out.theta, out.omega, i_ref];
                        return MotorStep {
                            friction: out.friction,
                            current: i_ref,
                        };
                    }
                }
                self.integrate(l, &mut x, i_ref, tau_ext)
            }
            Plant::Lag(l) => self.integrate(l, &mut x, i_ref, tau_ext),
            Plant::Voltage(l, None) => self.integrate(l, &mut x, i_ref, tau_ext),
            Plant::Voltage(l, Some(limit)) => {
                self.integrate_limited(l, limit, &mut x, i_ref, tau_ext)
            }
            Plant::Lugre(l) => {
                let mut x = [state.theta, state.omega, state.z, state.current];
                let first = l.step(&mut x, i_ref, tau_ext);
                [state.theta, state.omega, state.z, state.current] = x;
                return first;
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
        // Without friction nothing holds the rotor, not even at zero torque.
        let stuck =
            omega == 0.0 && direction.breakaway > 0.0 && libm::fabs(drive) <= direction.breakaway;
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

/// The whole-period step of an ideal-current plant with Coulomb + viscous friction.
fn ideal_period(linear: &Linear<2>, kt: f64, friction: &FrictionParams) -> IdealPeriod<f64> {
    let slide = |d: &linear::Discrete<2>, f: &crate::friction::DirectionFriction| {
        let (phi, gamma) = d.parts();
        Slide {
            phi,
            gamma,
            coulomb: f.coulomb,
            viscous: f.viscous,
        }
    };
    IdealPeriod {
        torque_constant: kt,
        breakaway: [friction.positive.breakaway, friction.negative.breakaway],
        forward: slide(&linear.forward_period, &friction.positive),
        backward: slide(&linear.backward_period, &friction.negative),
    }
}
