//! What the friction model's Coulomb/breakaway term does near zero speed.
//!
//! The law `F = g(omega) sgn(omega) + B omega` jumps at `omega = 0`, where a
//! stuck rotor's friction is anything between `-Ts` and `Ts`. A compensator
//! has to choose what to add there; [`LowSpeed`] names the choice, with
//! `g_hat` the model's magnitude and `omega_eps` its zero-speed band:
//!
//! ```text
//! "ramp"       F_hat = sat(omega/omega_eps) g_hat(omega) + B omega            (measured speed)
//! "reference"  F_hat = sat(omega_r/omega_eps) g_hat(omega_r) + B omega_r      (reference speed)
//! "demand"     |omega| >= omega_eps:  as "ramp"
//!              |omega| <  omega_eps:  F_hat = sat(u[k-1]/u_eps) g_hat(omega) + B omega
//! ```
//!
//! `u[k-1]` is the velocity loop's own demand of the last period (its
//! `p + i + d`, the command without the compensation) and `u_eps` the demand
//! band ([`crate::ControllerParams::demand_band`], by default 1 % of the
//! breakaway current `max(Ts)/Ktn`). That is Karnopp's stick model turned into
//! a compensator: while the rotor is in the band, friction opposes whatever the
//! loop asks for, up to the breakaway level, so the compensation follows the
//! demand's sign and breaks the rotor away as soon as the loop asks it to move,
//! instead of waiting for the integrator to wind up `Tc + Ts`. Below `u_eps`
//! the term is proportional, so a loop at rest does not chatter.
//!
//! `"ramp"` gives `F_hat(0) = 0` while stuck, and since DOB+RTOB compensation
//! with equal cutoffs is `g/(s+g) F_hat(omega)` it shares that weakness.
//! `"demand"` needs a velocity loop (it is refused in torque mode).

use crate::error::ConfigError;
use crate::friction::{saturated_product, split_gain, ModelView, StribeckShape};
use crate::scalar::{Number, Scalar};

/// The zero-speed rule of the friction model (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LowSpeed {
    /// `sat(omega/omega_eps)` at the measured speed (the default).
    #[default]
    Ramp,
    /// The model at the reference speed `omega_r`.
    Reference,
    /// Inside the zero-speed band, the sign of the loop's demand.
    Demand,
}

impl LowSpeed {
    /// Every name [`Self::parse`] reads, in the order of the variants.
    pub const NAMES: [&'static str; 3] = ["ramp", "reference", "demand"];

    /// Parses `"ramp" | "reference" | "demand"`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "ramp" => Some(Self::Ramp),
            "reference" => Some(Self::Reference),
            "demand" => Some(Self::Demand),
            _ => None,
        }
    }

    /// The name [`LowSpeed::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ramp => "ramp",
            Self::Reference => "reference",
            Self::Demand => "demand",
        }
    }
}

/// The `"demand"` rule built for a controller: `1/u_eps` in the controller's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemandRule<T> {
    /// `1/u_eps` per current unit as two factors (see [`crate::friction::Ramp::gain`]).
    pub gain: [T; 2],
}

impl<T: Scalar> DemandRule<T> {
    /// `band` is `u_eps` in A (`None`: 1 % of `max(Ts)/Ktn`); `current_unit`
    /// the controller's current unit, A.
    pub fn new(
        band: Option<f64>,
        breakaway: f64,
        torque_constant: f64,
        current_unit: f64,
    ) -> Result<Self, ConfigError> {
        // A model without breakaway friction has no term to steer: any band will do.
        let band = band.unwrap_or(if breakaway > 0.0 {
            0.01 * breakaway / torque_constant
        } else {
            current_unit
        });
        if !(band.is_finite() && band > 0.0) {
            return Err(ConfigError::new(
                "demand_band",
                band,
                "finite and > 0 A (None: 1 % of the breakaway current)",
            ));
        }
        // The first product may saturate: the sign survives, and a saturated
        // demand lies beyond the band anyway, so the factors may use the full range.
        let gain = current_unit / band;
        let gain = split_gain::<T>(gain)
            .or_else(|| {
                let first = T::MAX / 2.0;
                (gain / first <= T::MAX).then(|| [T::from_f64(first), T::from_f64(gain / first)])
            })
            .ok_or(ConfigError::new(
                "demand_band",
                band,
                "wider for this number type: (current unit / demand_band) must not exceed \
                 max value^2 / 2, i.e. current_limit / 8192 in fixed point",
            ))?;
        Ok(Self { gain })
    }
}

/// The `"demand"` rule's sign function from the ramp `sat(omega/omega_eps)`
/// and the loop's `demand` (current units), `gain` its `1/u_eps` as two
/// factors: `sat(demand/u_eps)` inside the zero-speed band (`|ramp| < 1`),
/// the ramp outside. Written once for scalars and lanes.
#[inline(always)]
pub fn demand_sign<T: Number>(gain: &[T; 2], ramp: T, demand: T) -> T {
    let inside = ramp.abs().cmp_lt(T::ONE);
    if T::all(!inside) {
        return ramp;
    }
    T::select(inside, saturated_product(demand, gain), ramp)
}

/// The loop's demand `p + i + d` (current units, before the compensation
/// and the limit), saturated once: the `"demand"` rule's input in the next period.
#[inline(always)]
pub fn loop_demand<T: Number>([p, i, d]: [T; 3]) -> T {
    T::settle(p.acc() + i.acc() + d.acc())
}

/// `F_hat` under the `"demand"` rule ([`demand_sign`]) with the magnitudes
/// `model` carries.
#[inline(always)]
pub fn demand_torque<T: Number, S: StribeckShape<T>>(
    model: &ModelView<'_, T, S>,
    gain: &[T; 2],
    omega: T,
    demand: T,
) -> T {
    let sign = demand_sign(gain, model.ramp(omega), demand);
    model.torque_with(&model.direction(sign), sign, omega)
}
