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
//! in `f64`: it may divide and round.

use crate::error::{positive, ConfigError};
use crate::lowpass::{LowpassConfig, LowpassState, Method};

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

/// The sensor built for a control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig {
    counts_per_radian: f64,
    radians_per_count: f64,
    velocity: VelocitySource,
    inv_ts: f64,
    filter: Option<LowpassConfig<f64>>,
    computation_delay: bool,
}

/// The sensor's memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorState {
    previous_theta: Option<f64>,
    filter: LowpassState<f64>,
}

/// One reading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement {
    /// Angle, rad.
    pub theta: f64,
    /// Speed, rad/s.
    pub omega: f64,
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
        self.radians_per_count == 0.0
            && self.velocity == VelocitySource::Ideal
            && self.filter.is_none()
            && !self.computation_delay
    }

    /// Reads the plant's `theta` (rad) and `omega` (rad/s), adding `velocity_noise` (rad/s).
    pub fn measure(
        &self,
        state: &mut SensorState,
        theta: f64,
        omega: f64,
        velocity_noise: f64,
    ) -> Measurement {
        let theta_meas = if self.radians_per_count > 0.0 {
            libm::floor(theta * self.counts_per_radian) * self.radians_per_count
        } else {
            theta
        };
        let raw = match self.velocity {
            VelocitySource::Ideal => omega,
            VelocitySource::Difference => {
                let previous = state.previous_theta.unwrap_or(theta_meas);
                (theta_meas - previous) * self.inv_ts
            }
        };
        state.previous_theta = Some(theta_meas);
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
