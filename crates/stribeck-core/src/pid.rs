//! PID with derivative on measurement, filtered derivative, clamping anti-windup.
//!
//! Difference equations at period `ts` (`r` setpoint, `y` measurement,
//! `e = r - y`, `o` an offset added before the output limit, e.g. feedforward):
//!
//! ```text
//! p[k] = Kp*e[k]
//! d[k] = alpha*d[k-1] - beta*(y[k] - y[k-1])        alpha = tau_d/(tau_d+ts), beta = Kd/(tau_d+ts)
//! I'   = sat(i[k-1] + Ki*ts*e[k], +-I_max)
//! u    = sat(p[k] + I' + d[k] + o[k], +-u_max)
//! i[k] = i[k-1] if u saturated and e[k] pushes further into saturation, else I'
//! ```
//!
//! The derivative is the backward difference of `Kd*s/(tau_d*s + 1)` acting
//! on `-y`, so a setpoint step causes no derivative kick; on the first step
//! after a reset `y[k-1] = y[k]`. `Ki*ts*z/(z-1)` is the integrator (backward
//! Euler). The integrator runs in [`Number::Integral`] with its gain in
//! [`Number::IntegralGain`]: in fixed point both hold more fraction bits than
//! the signals, so an increment `Ki*ts*e[k]` below one LSB is not lost.
//! Not checked in the step: finiteness of its inputs (the controller
//! saturates them first).

use crate::error::{coefficient, limit, non_negative, ConfigError, COEFFICIENT_RANGE};
use crate::lanes::Lanes;
use crate::scalar::{Number, Scalar};

/// PID gains in SI units of the loop they close.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidParams {
    /// Proportional gain `Kp` (output unit per input unit).
    pub kp: f64,
    /// Integral gain `Ki` (per second).
    pub ki: f64,
    /// Derivative gain `Kd` (seconds).
    pub kd: f64,
    /// Derivative filter time constant `tau_d`, s (0: unfiltered backward difference).
    pub derivative_filter: f64,
    /// Limit of the integral part `I_max` (`+inf`: only the output clamp limits it).
    pub integral_limit: f64,
}

impl PidParams {
    /// A loop that is switched off: every gain and the derivative filter 0,
    /// no integral limit (the Python `Pid()` default).
    pub const fn off() -> Self {
        Self {
            kp: 0.0,
            ki: 0.0,
            kd: 0.0,
            derivative_filter: 0.0,
            integral_limit: f64::INFINITY,
        }
    }
}

/// Names of the parameters of one loop, for error messages.
#[derive(Clone, Copy, Debug)]
pub struct PidNames {
    /// `kp`.
    pub kp: &'static str,
    /// `ki`.
    pub ki: &'static str,
    /// `kd`.
    pub kd: &'static str,
    /// `derivative_filter`.
    pub derivative_filter: &'static str,
    /// `integral_limit`.
    pub integral_limit: &'static str,
}

/// A PID built for a control period.
// Aligned as the config's f64 fields are, the compiler lays the velocity
// PID out next to the observer, not after the friction model's table: on
// Cortex-M4F a float load reaches 1020 bytes from its base, so the step
// then needs no address computed for each coefficient.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(8))]
pub struct PidConfig<T: Number> {
    /// `Kp`.
    pub kp: T,
    /// `Ki*ts`.
    pub ki_ts: T::IntegralGain,
    /// `alpha`.
    pub alpha: T,
    /// `beta`.
    pub beta: T,
    /// `I_max`.
    pub integral_limit: T,
    /// `-I_max` (kept so that a step does not negate it).
    integral_floor: T,
    /// Whether `tau_d` or `Kd` is non-zero; when neither is, `alpha = beta
    /// = 0` and `d[k]` is 0 whatever the state, so the step skips it.
    has_derivative: bool,
}

/// A PID's memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidState<T: Number> {
    /// Integral part `i[k-1]` (fixed point: with extra fraction bits).
    pub integral: T::Integral,
    /// Derivative part `d[k-1]`.
    pub derivative: T,
    /// `y[k-1]`.
    pub measurement: T,
    /// Whether `measurement` holds a sample yet.
    pub primed: bool,
}

impl<T: Number> PidState<T> {
    /// Back to rest.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// The parts of one PID output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidOutput<T> {
    /// Proportional part.
    pub p: T,
    /// Integral part (after anti-windup).
    pub i: T,
    /// Derivative part.
    pub d: T,
    /// `sat(p + i + d + offset)`.
    pub total: T,
}

/// `(kp, ki*ts, alpha, beta)` of the module docs for gains `kp`, `ki`, `kd`,
/// derivative filter `tau` (s) and period `ts` (s), unchecked
/// ([`PidConfig::new`] checks the ranges first).
pub fn discretise(kp: f64, ki: f64, kd: f64, tau: f64, ts: f64) -> (f64, f64, f64, f64) {
    (kp, ki * ts, tau / (tau + ts), kd / (tau + ts))
}

impl<T: Scalar> PidConfig<T> {
    /// Builds the PID for period `ts` (s, validated by the caller), SI units.
    pub fn new(params: &PidParams, ts: f64, names: &PidNames) -> Result<Self, ConfigError> {
        Self::new_scaled(params, ts, names, 1.0, 1.0)
    }

    /// The same with the input in units of `input_unit` and the output in
    /// units of `output_unit` (both in the loop's SI units).
    pub fn new_scaled(
        params: &PidParams,
        ts: f64,
        names: &PidNames,
        input_unit: f64,
        output_unit: f64,
    ) -> Result<Self, ConfigError> {
        let kp = non_negative(names.kp, params.kp, "finite and >= 0")?;
        let ki = non_negative(names.ki, params.ki, "finite and >= 0 (1/s)")?;
        let kd = non_negative(names.kd, params.kd, "finite and >= 0 (s)")?;
        let tau = non_negative(
            names.derivative_filter,
            params.derivative_filter,
            "finite and >= 0 s",
        )?;
        let limit = limit(
            names.integral_limit,
            params.integral_limit,
            "> 0 (inf for no limit)",
        )?;
        let gain = input_unit / output_unit;
        let fits = COEFFICIENT_RANGE;
        // Saturated at the signal limit, so that an integrator without a
        // limit of its own cannot run to infinity in floats.
        let integral_limit = T::from_f64((limit / output_unit).min(T::SIGNAL_LIMIT));
        let (kp, ki_ts, alpha, beta) = discretise(kp, ki, kd, tau, ts);
        let ki_ts = ki_ts * gain;
        coefficient::<T>(names.ki, ki_ts, fits)?;
        Ok(Self {
            kp: coefficient(names.kp, kp * gain, fits)?,
            ki_ts: T::integral_gain(ki_ts),
            alpha: T::from_f64(alpha),
            beta: coefficient(names.kd, beta * gain, fits)?,
            integral_limit,
            integral_floor: -integral_limit,
            has_derivative: tau != 0.0 || kd != 0.0,
        })
    }
}

impl<const N: usize> PidConfig<Lanes<N>> {
    /// The PIDs of `N` motors side by side, lane `l` that of `each[l]` (for
    /// the batch kernel). The derivative is computed if any lane has one:
    /// with `alpha = beta = 0` the formula gives the skipped `+0` (tested).
    pub fn lanes(each: &[&PidConfig<f64>; N]) -> Self {
        Self {
            kp: Lanes::gather(each, |c| c.kp),
            ki_ts: Lanes::gather(each, |c| c.ki_ts),
            alpha: Lanes::gather(each, |c| c.alpha),
            beta: Lanes::gather(each, |c| c.beta),
            integral_limit: Lanes::gather(each, |c| c.integral_limit),
            integral_floor: Lanes::gather(each, |c| c.integral_floor),
            has_derivative: each.iter().any(|c| c.has_derivative),
        }
    }
}

// The step, written once for scalars and lanes.
impl<T: Number> PidConfig<T> {
    /// One step; `offset` is added before the symmetric output limit `limit` (> 0).
    #[inline(always)]
    pub fn step(
        &self,
        state: &mut PidState<T>,
        setpoint: T,
        measurement: T,
        offset: T,
        limit: T,
    ) -> PidOutput<T> {
        self.step_shaped(
            state,
            setpoint,
            measurement,
            offset,
            limit,
            self.has_derivative,
        )
    }

    /// Whether the derivative is computed ([`Self::step`] skips it when
    /// neither `tau_d` nor `Kd` is set).
    pub fn has_derivative(&self) -> bool {
        self.has_derivative
    }

    /// [`Self::step`] with `derivative` in place of [`Self::has_derivative`]:
    /// a step path chosen when the controller is built passes a constant, so
    /// the test compiles away. `derivative = false` is only correct where
    /// `has_derivative()` is false.
    #[inline(always)]
    pub(crate) fn step_shaped(
        &self,
        state: &mut PidState<T>,
        setpoint: T,
        measurement: T,
        offset: T,
        limit: T,
        derivative: bool,
    ) -> PidOutput<T> {
        let error = setpoint - measurement;
        let p = self.kp * error;
        // Without a derivative, alpha = beta = 0 and the formula gives 0 (in
        // floats +0 from a reset state), so skipping it changes no result.
        // The sum leaves an absent derivative out (`ABSENT`, not a float's
        // +0.0: adding that is an instruction, and it would only turn a -0
        // into +0, where `p + i` is never -0: the integrator starts at +0,
        // and a float sum is -0 only of two -0).
        let (d, d_term) = if derivative {
            let previous = if state.primed {
                state.measurement
            } else {
                measurement
            };
            let d = T::settle(
                self.alpha.mul_acc(state.derivative) - self.beta.mul_acc(measurement - previous),
            );
            (d, d)
        } else {
            (T::ZERO, T::ABSENT)
        };
        let integral = T::integrate(
            state.integral,
            self.ki_ts,
            error,
            self.integral_floor,
            self.integral_limit,
        );
        let candidate = T::integral_value(integral);
        // The output before its limit is kept exact (not saturated), so the
        // anti-windup test sees the true excess.
        let sum = |i: T| p.acc() + i.acc() + d_term.acc() + offset.acc();
        let unsaturated = sum(candidate);
        let (i, total) = if T::all(T::acc_within(unsaturated, limit)) {
            // Not limited (in every lane), so nothing winds up: clamp_acc
            // would return the settled sum.
            state.integral = integral;
            (candidate, T::settle(unsaturated))
        } else {
            crate::scalar::unlikely();
            self.limited(state, integral, candidate, error, unsaturated, limit, sum)
        };
        state.derivative = d;
        state.measurement = measurement;
        state.primed = true;
        PidOutput { p, i, d, total }
    }

    /// The output and integral of a step whose output `unsaturated` is
    /// beyond `limit` (or NaN) in some lane: limited, and the integrator
    /// held in each lane where the error pushes further into the limit
    /// (clamping anti-windup).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn limited(
        &self,
        state: &mut PidState<T>,
        integral: T::Integral,
        candidate: T,
        error: T,
        unsaturated: T::Acc,
        limit: T,
        sum: impl Fn(T) -> T::Acc,
    ) -> (T, T) {
        let total = T::clamp_acc(unsaturated, limit);
        let winding_up = (T::acc_gt(unsaturated, total.acc()) & error.cmp_gt(T::ZERO))
            | (T::acc_lt(unsaturated, total.acc()) & error.cmp_lt(T::ZERO));
        if T::all(!winding_up) {
            state.integral = integral;
            (candidate, total)
        } else {
            // (a scalar: winding up, the selects take their first operand)
            let held = T::integral_value(state.integral);
            let held_total = T::clamp_acc(sum(held), limit);
            state.integral = T::select_integral(winding_up, state.integral, integral);
            (
                T::select(winding_up, held, candidate),
                T::select(winding_up, held_total, total),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: PidNames = PidNames {
        kp: "kp",
        ki: "ki",
        kd: "kd",
        derivative_filter: "tau",
        integral_limit: "ilim",
    };

    fn pid(kp: f64, ki: f64, kd: f64, tau: f64) -> PidConfig<f64> {
        let p = PidParams {
            kp,
            ki,
            kd,
            derivative_filter: tau,
            integral_limit: f64::INFINITY,
        };
        PidConfig::new(&p, 1e-3, &NAMES).unwrap()
    }

    #[test]
    fn integrator_is_backward_euler() {
        let c = pid(0.0, 2.0, 0.0, 0.0);
        let mut s = PidState::default();
        let mut out = PidOutput::default();
        for _ in 0..10 {
            out = c.step(&mut s, 1.0, 0.0, 0.0, f64::INFINITY);
        }
        assert!((out.i - 10.0 * 2.0 * 1e-3).abs() < 1e-15);
    }

    #[test]
    fn derivative_acts_on_measurement_only() {
        let c = pid(0.0, 0.0, 1e-2, 1e-3);
        let mut s = PidState::default();
        let out = c.step(&mut s, 5.0, 1.0, 0.0, f64::INFINITY);
        assert_eq!(out.d, 0.0, "no kick on the first sample");
        let out = c.step(&mut s, 100.0, 2.0, 0.0, f64::INFINITY);
        assert!((out.d + 1e-2 / 2e-3).abs() < 1e-12);
    }

    #[test]
    fn integrator_stops_while_output_is_saturated() {
        let c = pid(1.0, 100.0, 0.0, 0.0);
        let mut s = PidState::default();
        for _ in 0..1000 {
            let out = c.step(&mut s, 10.0, 0.0, 0.0, 2.0);
            assert!(out.total <= 2.0);
        }
        assert_eq!(s.integral, 0.0, "p alone saturates: nothing is integrated");
        // on reversal the output leaves saturation at once
        let out = c.step(&mut s, -1.0, 0.0, 0.0, 2.0);
        assert!(out.total < 0.0);
    }

    #[test]
    fn negative_gain_is_named() {
        let p = PidParams {
            kp: -1.0,
            ki: 0.0,
            kd: 0.0,
            derivative_filter: 0.0,
            integral_limit: 1.0,
        };
        assert_eq!(
            PidConfig::<f64>::new(&p, 1e-3, &NAMES)
                .unwrap_err()
                .parameter,
            "kp"
        );
    }

    #[test]
    fn skipping_an_absent_derivative_changes_no_result() {
        // the same PI once with the skip and once through the full formula
        // (alpha = beta = 0), from a state a derivative config left behind
        let with_d = pid(0.5, 20.0, 1e-2, 1e-3);
        let skipping = pid(0.5, 20.0, 0.0, 0.0);
        assert!(!skipping.has_derivative);
        let full = PidConfig {
            has_derivative: true,
            ..skipping
        };
        let mut seed = 0x2545_f491_u32;
        let mut noise = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            seed as f64 / u32::MAX as f64 - 0.5
        };
        let mut s = PidState::default();
        for _ in 0..20 {
            with_d.step(&mut s, 1.0, noise(), 0.0, 0.8);
        }
        assert!(s.derivative != 0.0);
        let (mut a, mut b) = (s, s);
        for _ in 0..500 {
            let (r, y, o) = (noise(), noise(), 0.1 * noise());
            let x = skipping.step(&mut a, r, y, o, 0.8);
            let z = full.step(&mut b, r, y, o, 0.8);
            assert_eq!(x, z);
            assert_eq!(x.d, 0.0);
        }
        assert_eq!(a, b);
    }
}
