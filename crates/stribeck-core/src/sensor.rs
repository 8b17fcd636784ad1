//! What the controller sees of the plant: encoder, velocity estimate, noise.
//!
//! ```text
//! theta_meas[k] = floor(theta[k] * N/(2*pi)) * 2*pi/N        (N counts/rev; N = 0: exact)
//! omega_raw[k]  = omega[k]                                   velocity "ideal"
//!                 (theta_meas[k] - theta_meas[k-1]) / ts     velocity "difference"
//! omega_meas[k] = LP(omega_raw)[k] + n_omega[k]              (LP optional, zoh)
//! ```
//!
//! Noise samples `n_omega` come in as inputs (seeded by the caller), so the
//! sensor has no random state of its own. The sensor runs on the plant side
//! in `f64` (it may divide and round), for one motor or for [`Lanes`] of
//! motors with one structure (the batch kernel): [`SensorConfig::measure`]
//! is written once for both.

use crate::error::{positive, ConfigError};
use crate::lanes::Lanes;
use crate::lowpass::{LowpassConfig, LowpassState, Method};
use crate::real::Real;

/// How the measured speed is obtained.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VelocitySource {
    /// The plant's true speed.
    #[default]
    Ideal,
    /// Backward difference of the (quantised) angle.
    Difference,
}

/// Sensor parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorParams {
    /// Encoder counts per revolution (0: exact angle).
    pub counts_per_revolution: u32,
    /// Speed source.
    pub velocity: VelocitySource,
    /// Cutoff of a first-order low-pass on the speed, rad/s (0: none).
    pub velocity_filter_cutoff: f64,
    /// Whether the command computed at sample `k` only reaches the plant at `k+1`.
    pub computation_delay: bool,
}

/// The sensor built for a control period (`T = Lanes<N>`: `N` sensors of
/// one structure, see [`SensorConfig::lanes`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig<T = f64> {
    /// Whether the angle is quantised (an encoder).
    encoder: bool,
    counts_per_radian: T,
    radians_per_count: T,
    velocity: VelocitySource,
    inv_ts: T,
    filter: Option<LowpassConfig<T>>,
    computation_delay: bool,
}

/// The sensor's memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorState<T = f64> {
    previous_theta: Option<T>,
    filter: LowpassState<T>,
}

/// One reading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement<T = f64> {
    /// Angle, rad.
    pub theta: T,
    /// Speed, rad/s.
    pub omega: T,
}

impl<T: Real> Measurement<T> {
    /// What [`SensorConfig::measure`] reads when the sensor is exact
    /// ([`SensorConfig::is_exact`]): the angle, and the speed plus its noise.
    #[inline(always)]
    pub fn exact(theta: T, omega: T, velocity_noise: T) -> Self {
        Self {
            theta,
            omega: omega + velocity_noise,
        }
    }
}

impl SensorConfig {
    /// Builds the sensor for period `ts` (s).
    pub fn new(params: &SensorParams, ts: f64) -> Result<Self, ConfigError> {
        let ts = positive("ts", ts, "finite and > 0 s")?;
        let counts = params.counts_per_revolution as f64;
        let filter = if params.velocity_filter_cutoff == 0.0 {
            None
        } else {
            Some(LowpassConfig::new(
                "sensor.velocity_filter_cutoff",
                params.velocity_filter_cutoff,
                ts,
                Method::Zoh,
            )?)
        };
        Ok(Self {
            encoder: counts > 0.0,
            counts_per_radian: counts / core::f64::consts::TAU,
            radians_per_count: if counts > 0.0 {
                core::f64::consts::TAU / counts
            } else {
                0.0
            },
            velocity: params.velocity,
            inv_ts: 1.0 / ts,
            filter,
            computation_delay: params.computation_delay,
        })
    }

    /// Whether commands reach the plant one period late.
    pub fn computation_delay(&self) -> bool {
        self.computation_delay
    }

    /// Whether [`SensorConfig::measure`] passes the plant through: exact
    /// angle (no encoder), true speed, no low-pass, and no computation delay,
    /// so a reading is `(theta, omega + velocity_noise)`.
    pub fn is_exact(&self) -> bool {
        !self.encoder
            && self.velocity == VelocitySource::Ideal
            && self.filter.is_none()
            && !self.computation_delay
    }

    /// What decides the code a reading runs (an encoder or not, the speed
    /// source, a low-pass or not, the delay), not its coefficients: the
    /// sensors of one [`SensorConfig::lanes`] must share it.
    pub fn structure(&self) -> (bool, VelocitySource, bool, bool) {
        (
            self.encoder,
            self.velocity,
            self.filter.is_some(),
            self.computation_delay,
        )
    }
}

impl<const N: usize> SensorConfig<Lanes<N>> {
    /// The sensors `each` side by side, lane `l` that of `each[l]`; they
    /// share the structure of `each[0]` ([`SensorConfig::structure`], which
    /// the caller checks).
    pub fn lanes(each: &[&SensorConfig; N]) -> Self {
        let lanes = |f: fn(&SensorConfig) -> f64| Lanes::gather(each, f);
        let filter = |f: fn(&LowpassConfig<f64>) -> f64| {
            Lanes::gather(each, |s| s.filter.as_ref().map_or(0.0, f))
        };
        let first = each.first();
        Self {
            encoder: first.is_some_and(|s| s.encoder),
            counts_per_radian: lanes(|s| s.counts_per_radian),
            radians_per_count: lanes(|s| s.radians_per_count),
            velocity: first.map_or(VelocitySource::Ideal, |s| s.velocity),
            inv_ts: lanes(|s| s.inv_ts),
            filter: first.and_then(|s| s.filter).map(|_| LowpassConfig {
                a: filter(|f| f.a),
                b0: filter(|f| f.b0),
                b1: filter(|f| f.b1),
            }),
            computation_delay: first.is_some_and(|s| s.computation_delay),
        }
    }
}

impl<T: Real> SensorConfig<T> {
    /// Reads the plant's `theta` (rad) and `omega` (rad/s), adding `velocity_noise` (rad/s).
    #[inline(always)]
    pub fn measure(
        &self,
        state: &mut SensorState<T>,
        theta: T,
        omega: T,
        velocity_noise: T,
    ) -> Measurement<T> {
        let theta_meas = if self.encoder {
            (theta * self.counts_per_radian).floor() * self.radians_per_count
        } else {
            theta
        };
        let raw = match self.velocity {
            VelocitySource::Ideal => omega,
            VelocitySource::Difference => {
                let previous = state.previous_theta.replace(theta_meas);
                (theta_meas - previous.unwrap_or(theta_meas)) * self.inv_ts
            }
        };
        let filtered = match &self.filter {
            Some(f) => f.step(&mut state.filter, raw),
            None => raw,
        };
        Measurement {
            theta: theta_meas,
            omega: filtered + velocity_noise,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoder_quantises_and_differences() {
        let p = SensorParams {
            counts_per_revolution: 1000,
            velocity: VelocitySource::Difference,
            ..SensorParams::default()
        };
        let s = SensorConfig::new(&p, 1e-3).unwrap();
        let mut st = SensorState::default();
        let q = core::f64::consts::TAU / 1000.0;
        let m0 = s.measure(&mut st, 2.5 * q, 0.0, 0.0);
        assert_eq!(m0.theta, 2.0 * q);
        assert_eq!(m0.omega, 0.0);
        let m1 = s.measure(&mut st, 5.2 * q, 0.0, 0.0);
        assert!((m1.omega - 3.0 * q / 1e-3).abs() < 1e-9);
    }
}
