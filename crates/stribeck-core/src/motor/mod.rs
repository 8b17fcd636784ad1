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
pub mod substeps;

use linear::{Linear, N};
pub use lugre::LugrePlant;
pub use period::{IdealPeriod, Period, Slide};
pub use substeps::StaticPlant;
use substeps::{Armature, VoltageLimit};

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

/// The plant: the static law integrated in substeps (with the whole-period
/// step taken first when the current source is ideal and the friction
/// Coulomb + viscous), or LuGre friction.
#[derive(Clone, Copy, Debug, PartialEq)]
// Built once per config, never moved in a loop: the size difference is harmless.
#[allow(clippy::large_enum_variant)]
enum Plant {
    Static(StaticPlant<f64>, Option<IdealPeriod<f64>>),
    /// LuGre friction, ideal current source or current lag.
    Lugre(LugrePlant<f64>),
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
pub struct MotorStep<T = f64> {
    /// Friction torque acting at the start of the period, N*m (the full
    /// balancing torque while stuck).
    pub friction: T,
    /// Armature current at the start of the period, A.
    pub current: T,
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
            let plant = LugrePlant::new(bristles, params.friction.law(), j, kt, lag, h, substeps);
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
        let (armature, period) = match kind {
            2 => {
                let linear = Linear::new::<4>(f, r, &b, h, substeps);
                let period = (!params.friction.has_stribeck())
                    .then(|| ideal_period(&linear, kt, &params.friction));
                (Armature::Ideal(linear), period)
            }
            3 => (Armature::Lag(Linear::new::<5>(f, r, &b, h, substeps)), None),
            _ => (
                Armature::Voltage(
                    Linear::new::<6>(f, r, &b, h, substeps),
                    limit.map(|(kp, ki, supply, fs, bs, b_sat)| VoltageLimit {
                        kp,
                        ki,
                        supply,
                        saturated: Linear::new::<5>(&fs, &bs, &b_sat, h, substeps),
                    }),
                ),
                None,
            ),
        };
        let friction = &params.friction;
        let plant = StaticPlant {
            torque_constant: kt,
            law: friction.law(),
            coulomb_only: !friction.has_stribeck(),
            // the viscous coefficients alone set the linear part's direction
            symmetric: friction.positive.viscous == friction.negative.viscous,
            substeps,
            armature,
        };
        let plant = Plant::Static(plant, period);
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
            Plant::Static(
                StaticPlant {
                    armature: Armature::Ideal(l),
                    ..
                },
                Some(_),
            ) => {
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
            Plant::Static(_, period) => period.as_ref(),
            Plant::Lugre(_) => None,
        }
    }

    /// The substep integration [`MotorConfig::step`] runs for every plant
    /// with the static friction law (`None` with LuGre friction), for
    /// lane-parallel kernels to run in lanes ([`StaticPlant::lanes`]).
    pub fn static_plant(&self) -> Option<&StaticPlant<f64>> {
        match &self.plant {
            Plant::Static(plant, _) => Some(plant),
            Plant::Lugre(_) => None,
        }
    }

    /// The LuGre plant [`MotorConfig::step`] runs with LuGre friction
    /// (`None` with the static law), for lane-parallel kernels to run in
    /// lanes ([`LugrePlant::lanes`]).
    pub fn lugre_plant(&self) -> Option<&LugrePlant<f64>> {
        match &self.plant {
            Plant::Static(..) => None,
            Plant::Lugre(plant) => Some(plant),
        }
    }

    /// Advances the plant by one control period with the current reference
    /// `i_ref` (A) and external torque `tau_ext` (N*m) held constant.
    pub fn step(&self, state: &mut MotorState, i_ref: f64, tau_ext: f64) -> MotorStep {
        match &self.plant {
            Plant::Static(plant, period) => {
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
                let mut x = [
                    state.theta,
                    state.omega,
                    state.current,
                    state.current_error_integral,
                ];
                let first = plant.step(&mut x, i_ref, tau_ext);
                [
                    state.theta,
                    state.omega,
                    state.current,
                    state.current_error_integral,
                ] = x;
                first
            }
            Plant::Lugre(l) => {
                let mut x = [state.theta, state.omega, state.z, state.current];
                let first = l.step(&mut x, i_ref, tau_ext);
                [state.theta, state.omega, state.z, state.current] = x;
                first
            }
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
