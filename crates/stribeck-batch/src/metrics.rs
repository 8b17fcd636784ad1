//! Per-motor figures of merit, computed online from each sample so that a
//! run's memory does not grow with its number of steps.
//!
//! For samples `k = 0..steps` (sample `k` at `t = k*ts`, see
//! `stribeck_core::closed_loop`), with `e[k] = tau_ext_hat[k] - tau_ext[k]`,
//! `r` the final value of the speed reference and `k0` the first sample of
//! its final constant stretch (0 for a constant reference):
//!
//! ```text
//! final_omega   = omega[steps-1]                     rad/s
//! final_theta   = theta[steps-1]                     rad
//! peak_omega    = max |omega[k]|                     rad/s
//! omega_at      = omega[at]                          rad/s (NaN without `at`)
//! rtob_rms      = sqrt(sum e[k]^2 / steps)           N*m   (summed in order of k)
//! rtob_peak     = max |e[k]|                         N*m
//! peak_current  = max |i_ref[k]|                     A
//! overshoot     = 100 * max(0, max_{k>=k0} (omega[k] - r)/r)          %   (NaN if r = 0)
//! settling_time = (k_last + 1 - k0) * ts, k_last the last k >= k0 with
//!                 |omega[k] - r| > band*|r|; 0 if none; NaN if k_last = steps-1
//!                 (not settled by the end) or r = 0                   s
//! ```

use stribeck_core::{Inputs, Lanes, Number, Sample, Signal};

/// What the metrics need besides the samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricOptions {
    /// Control period, s (for the settling time).
    pub ts: f64,
    /// Sample whose speed is reported as `omega_at`.
    pub at: Option<usize>,
    /// Relative half-width of the settling band (0.02: 2 %).
    pub settling_band: f64,
}

impl Default for MetricOptions {
    fn default() -> Self {
        Self {
            ts: 1.0,
            at: None,
            settling_band: 0.02,
        }
    }
}

/// The figures of one motor (see the module docs for their definitions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Metrics {
    /// Speed at the last sample, rad/s.
    pub final_omega: f64,
    /// Angle at the last sample, rad.
    pub final_theta: f64,
    /// Largest |speed|, rad/s.
    pub peak_omega: f64,
    /// Speed at sample `at`, rad/s.
    pub omega_at: f64,
    /// RMS of the RTOB error `tau_ext_hat - tau_ext`, N*m.
    pub rtob_rms: f64,
    /// Largest |RTOB error|, N*m.
    pub rtob_peak: f64,
    /// Largest |current command|, A.
    pub peak_current: f64,
    /// Overshoot of the speed over its final reference, %.
    pub overshoot: f64,
    /// Time to stay within the settling band of the final reference, s.
    pub settling_time: f64,
}

/// Names of the fields of [`Metrics`], in the order of [`Metrics::values`].
pub const METRIC_NAMES: [&str; 9] = [
    "final_omega",
    "final_theta",
    "peak_omega",
    "omega_at",
    "rtob_rms",
    "rtob_peak",
    "peak_current",
    "overshoot",
    "settling_time",
];

impl Metrics {
    /// Every field NaN: a motor that diverged ([`crate::OnDivergence::Nan`]).
    pub const fn nan() -> Self {
        Self {
            final_omega: f64::NAN,
            final_theta: f64::NAN,
            peak_omega: f64::NAN,
            omega_at: f64::NAN,
            rtob_rms: f64::NAN,
            rtob_peak: f64::NAN,
            peak_current: f64::NAN,
            overshoot: f64::NAN,
            settling_time: f64::NAN,
        }
    }

    /// The fields in the order of [`METRIC_NAMES`].
    pub fn values(&self) -> [f64; 9] {
        [
            self.final_omega,
            self.final_theta,
            self.peak_omega,
            self.omega_at,
            self.rtob_rms,
            self.rtob_peak,
            self.peak_current,
            self.overshoot,
            self.settling_time,
        ]
    }
}

/// The final speed reference and where its last change is, shared by all motors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Final value `r`, rad/s.
    pub value: f64,
    /// First sample `k0` of the final constant stretch.
    pub from: usize,
}

impl Reference {
    /// Reads `r` and `k0` off the speed-reference input of a run of `steps`.
    pub fn of(inputs: &Inputs<'_>, steps: usize) -> Self {
        match inputs.omega_ref {
            Signal::Constant(value) => Self { value, from: 0 },
            Signal::Series(s) => {
                let value = s.last().copied().unwrap_or(0.0);
                let stretch = s.iter().rev().take_while(|v| **v == value).count();
                Self {
                    value,
                    from: steps.saturating_sub(stretch),
                }
            }
        }
    }
}

/// What every sample updates, in any [`Number`]: `f64` for the scalar
/// [`Accumulator`], `Lanes<N>` for the lane-parallel kernel, so that both
/// take the same values in the same order. The running peaks are
/// [`Number::peak`], `if x > peak { x } else { peak }`: `f64::max` for every
/// value a metric meets (a peak that starts at 0 or -inf never becomes NaN,
/// and a NaN sample leaves it as it is), spelt as one compare and one select
/// so that scalar and lanes agree to the bit, on the sign of a zero too.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Running<T> {
    pub(crate) peak_omega: T,
    pub(crate) error_squares: T,
    pub(crate) rtob_peak: T,
    pub(crate) peak_current: T,
    /// The largest signed excess over the final reference (-inf: none yet).
    pub(crate) excess: T,
}

/// The sign of the excess over a nonzero reference `r`: 1 if `r > 0`, else -1.
pub(crate) fn direction(r: f64) -> f64 {
    if r > 0.0 {
        1.0
    } else {
        -1.0
    }
}

impl<T: Number> Running<T> {
    /// Nothing recorded yet.
    fn new(neg_infinity: T) -> Self {
        Self {
            peak_omega: T::ZERO,
            error_squares: T::ZERO,
            rtob_peak: T::ZERO,
            peak_current: T::ZERO,
            excess: neg_infinity,
        }
    }

    /// The speed, the RTOB error `tau_ext_hat - tau_ext` and the current
    /// command of a sample.
    #[inline(always)]
    pub(crate) fn record(&mut self, omega: T, rtob_error: T, i_ref: T) {
        self.peak_omega = self.peak_omega.peak(omega.abs());
        self.error_squares = self.error_squares + rtob_error * rtob_error;
        self.rtob_peak = self.rtob_peak.peak(rtob_error.abs());
        self.peak_current = self.peak_current.peak(i_ref.abs());
    }

    /// A sample of the final stretch of a nonzero reference `r` (settling
    /// band `band`, `sign` its [`direction`]): the excess peaks
    /// `if r > 0 { off } else { -off }` with `off = omega - r`, as
    /// `off * sign` (the same value: a product with -1 only flips the sign
    /// bit, and a NaN, whose sign it may not flip, leaves a peak as it is;
    /// lanes with a shared reference then need no mask); returns where the
    /// sample is outside the band.
    #[inline(always)]
    pub(crate) fn track(&mut self, omega: T, r: T, sign: T, band: T) -> T::Mask {
        let off = omega - r;
        self.excess = self.excess.peak(off * sign);
        off.abs().cmp_gt(band)
    }
}

/// Running state of the metrics of one motor.
#[derive(Clone, Copy, Debug)]
pub struct Accumulator {
    metrics: Metrics,
    running: Running<f64>,
    last_outside: Option<usize>,
    samples: usize,
    reference: Reference,
    band: f64,
    options: MetricOptions,
}

impl Accumulator {
    /// Nothing recorded yet.
    pub fn new(options: MetricOptions, reference: Reference) -> Self {
        Self {
            metrics: Metrics {
                omega_at: f64::NAN,
                ..Metrics::default()
            },
            running: Running::new(f64::NEG_INFINITY),
            last_outside: None,
            samples: 0,
            band: options.settling_band * reference.value.abs(),
            reference,
            options,
        }
    }

    /// Takes sample `k` into account.
    #[inline(always)]
    pub fn record(&mut self, k: usize, s: &Sample) {
        let m = &mut self.metrics;
        m.final_omega = s.omega;
        m.final_theta = s.theta;
        if self.options.at == Some(k) {
            m.omega_at = s.omega;
        }
        let running = &mut self.running;
        running.record(s.omega, s.tau_ext_hat - s.tau_ext, s.i_ref);
        let r = self.reference.value;
        if k >= self.reference.from
            && r != 0.0
            && running.track(s.omega, r, direction(r), self.band)
        {
            self.last_outside = Some(k);
        }
        self.samples += 1;
    }

    /// The metrics of the samples recorded.
    pub fn finish(&self) -> Metrics {
        let mut m = self.metrics;
        let running = &self.running;
        (m.peak_omega, m.rtob_peak) = (running.peak_omega, running.rtob_peak);
        m.peak_current = running.peak_current;
        m.rtob_rms = if self.samples > 0 {
            (running.error_squares / self.samples as f64).sqrt()
        } else {
            f64::NAN
        };
        let r = self.reference.value;
        if r == 0.0 || self.samples == 0 {
            m.overshoot = f64::NAN;
            m.settling_time = f64::NAN;
        } else {
            m.overshoot = 100.0 * running.excess.max(0.0) / r.abs();
            m.settling_time = match self.last_outside {
                None => 0.0,
                Some(k) if k + 1 >= self.samples => f64::NAN,
                Some(k) => (k + 1 - self.reference.from) as f64 * self.options.ts,
            };
        }
        m
    }
}

/// The running state of [`Accumulator`] for `N` motors at once, one array
/// per field (structure of arrays), so that the lane-parallel kernel
/// (`crate::kernel`) updates it with packed instructions. Its [`Running`]
/// terms are those of [`Accumulator::record`], and
/// [`LaneAccumulator::finish`] hands each lane to [`Accumulator::finish`].
#[derive(Clone, Copy, Debug)]
#[cfg_attr(not(feature = "simd"), allow(dead_code))]
pub(crate) struct LaneAccumulator<const N: usize> {
    pub(crate) final_omega: [f64; N],
    pub(crate) final_theta: [f64; N],
    pub(crate) omega_at: [f64; N],
    pub(crate) running: Running<Lanes<N>>,
    /// Last sample outside the band, -1 for none.
    pub(crate) last_outside: [i64; N],
}

#[cfg_attr(not(feature = "simd"), allow(dead_code))]
impl<const N: usize> LaneAccumulator<N> {
    /// Nothing recorded yet (the values of [`Accumulator::new`]).
    pub(crate) fn new() -> Self {
        Self {
            final_omega: [0.0; N],
            final_theta: [0.0; N],
            omega_at: [f64::NAN; N],
            running: Running::new(Lanes::splat(f64::NEG_INFINITY)),
            last_outside: [-1; N],
        }
    }

    /// The metrics of lane `l` after `samples` samples.
    pub(crate) fn finish(
        &self,
        l: usize,
        samples: usize,
        options: MetricOptions,
        reference: Reference,
    ) -> Metrics {
        let at = |v: &[f64; N]| v.get(l).copied().unwrap_or(f64::NAN);
        let mut a = Accumulator::new(options, reference);
        a.metrics.final_omega = at(&self.final_omega);
        a.metrics.final_theta = at(&self.final_theta);
        a.metrics.omega_at = at(&self.omega_at);
        let r = &self.running;
        a.running = Running {
            peak_omega: at(&r.peak_omega.0),
            error_squares: at(&r.error_squares.0),
            rtob_peak: at(&r.rtob_peak.0),
            peak_current: at(&r.peak_current.0),
            excess: at(&r.excess.0),
        };
        a.last_outside = self
            .last_outside
            .get(l)
            .and_then(|&k| usize::try_from(k).ok());
        a.samples = samples;
        a.finish()
    }
}

#[cfg(test)]
#[path = "metrics_lanes.rs"]
mod lanes_tests;

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(omega: f64) -> Sample {
        Sample {
            omega,
            ..Sample::default()
        }
    }

    #[test]
    fn overshoot_and_settling_of_a_step_response() {
        let r = [0.0, 0.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0];
        let inputs = Inputs {
            omega_ref: Signal::Series(&r),
            ..Inputs::default()
        };
        let reference = Reference::of(&inputs, r.len());
        assert_eq!(
            reference,
            Reference {
                value: 10.0,
                from: 2
            }
        );
        let options = MetricOptions {
            ts: 0.5,
            at: Some(3),
            settling_band: 0.02,
        };
        let mut a = Accumulator::new(options, reference);
        for (k, w) in [0.0, 0.0, 4.0, 11.5, 9.9, 10.1, 10.0, 10.0]
            .iter()
            .enumerate()
        {
            a.record(k, &sample(*w));
        }
        let m = a.finish();
        assert!((m.overshoot - 15.0).abs() < 1e-12);
        assert_eq!(m.settling_time, (3 + 1 - 2) as f64 * 0.5);
        assert_eq!(m.omega_at, 11.5);
        assert_eq!(m.peak_omega, 11.5);
        // still outside at the end: not settled
        a.record(8, &sample(12.0));
        assert!(a.finish().settling_time.is_nan());
    }
}
