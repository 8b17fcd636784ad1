//! Disturbance observer (DOB) in pseudo-differentiation form.
//!
//! Continuous form (paper Figs. 3-5): with nominal inertia `Jn`,
//! nominal torque constant `Ktn` and cutoff `g` (rad/s),
//!
//! ```text
//! tau_dis_hat = g/(s+g) * (Ktn*i_ref + Jn*g*omega) - Jn*g*omega
//!             = g/(s+g) * (Ktn*i_ref - Jn*domega/dt)              (no differentiation done)
//! T_dis       = F(omega) - tau_ext + (J - Jn)*domega/dt + (Ktn - Kt)*i_ref
//! ```
//!
//! Discrete form, one step per control period `ts`. The current `i[k-1]`
//! commanded (after saturation) over the last period is paired with the speed
//! `omega[k]` measured at its end, which is the speed that current produced:
//!
//! ```text
//! u[k]           = Ktn*i[k-1] + c*omega[k] - f[k]        (f: friction removed, RTOB only)
//! y[k]           = a*y[k-1] + b_now*u[k] + b_prev*u[k-1]
//! tau_dis_hat[k] = y[k] - c*omega[k]
//! ```
//!
//! `(a, b_now, b_prev)` are the low-pass coefficients of [`crate::lowpass`]
//! and `c = Jn*g` for `"bilinear"` and `"backward_diff"`. For `"zoh"` the
//! filter's own one-sample delay is the one between current and speed, so it
//! is applied without it (`b_now = 1 - a`, `b_prev = 0`) and
//! `c = Jn*(exp(g*ts) - 1)/ts`; then, for an ideal current source and a
//! disturbance constant over each period, `tau_dis_hat[k]` equals the exact
//! continuous `g/(s+g)` response to the period-averaged disturbance:
//! `tau_dis_hat[k] = a*tau_dis_hat[k-1] + (1-a)*(Ktn*i[k-1] - Jn*(omega[k]-omega[k-1])/ts)`.
//!
//! Not checked in the step: that `omega` and `i` are finite and within the
//! ranges the number type can hold.

use crate::error::{coefficient, positive, ConfigError, COEFFICIENT_RANGE};
use crate::lanes::Lanes;
use crate::lowpass::{coefficients, Method};
use crate::scalar::{Number, Scalar};
use crate::scaling::Scaling;

/// Physical parameters of an observer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverParams {
    /// Nominal inertia `Jn`, kg*m^2 (or kg for a linear axis).
    pub nominal_inertia: f64,
    /// Nominal torque constant `Ktn`, N*m/A (or N/A, N/V, ...).
    pub nominal_torque_constant: f64,
    /// Cutoff `g`, rad/s.
    pub cutoff: f64,
    /// Discretisation method.
    pub method: Method,
}

/// `(a, b_now, b_prev, c)` of the module docs for `Jn`, cutoff `g` (rad/s),
/// period `ts` (s), SI units, unchecked: [`DobConfig::new`] checks the ranges
/// first; linear analysis may go beyond them.
pub fn discretise(nominal_inertia: f64, g: f64, ts: f64, method: Method) -> (f64, f64, f64, f64) {
    let (a, b0, b1) = crate::lowpass::discretise(g * ts, method);
    let (b_now, b_prev, c) = match method {
        Method::Zoh => (b1, 0.0, nominal_inertia * libm::expm1(g * ts) / ts),
        Method::Bilinear | Method::BackwardDiff => (b0, b1, nominal_inertia * g),
    };
    (a, b_now, b_prev, c)
}

/// The observer built for a control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DobConfig<T: Number> {
    /// Pole of the low-pass.
    pub a: T,
    /// Weight of `u[k]`.
    pub b_now: T,
    /// Weight of `u[k-1]`.
    pub b_prev: T,
    /// `Ktn`.
    pub torque_constant: T,
    /// Pseudo-differentiation gain `c` (see the module docs), N*m*s/rad.
    pub pseudo_gain: T,
    /// Whether `b_prev` is non-zero.
    pub uses_previous_input: bool,
    /// `a` and `b_now` for [`Number::filter_pair`] (both in (-1, 1) by
    /// construction, see [`crate::lowpass`]).
    pair: [T::UnitGain; 2],
}

/// The observer's memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DobState<T> {
    /// `y[k-1]`.
    pub y: T,
    /// `u[k-1]`.
    pub u: T,
}

impl<T: Number> DobState<T> {
    /// Back to rest (zeros).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

impl<T: Scalar> DobConfig<T> {
    /// Builds the observer in SI units; `cutoff_name` names `g` in errors.
    pub fn new(
        params: &ObserverParams,
        ts: f64,
        cutoff_name: &'static str,
    ) -> Result<Self, ConfigError> {
        Self::new_scaled(params, ts, cutoff_name, &Scaling::SI)
    }

    /// The same with current, speed and torque in the units of `scaling`.
    pub fn new_scaled(
        params: &ObserverParams,
        ts: f64,
        cutoff_name: &'static str,
        scaling: &Scaling,
    ) -> Result<Self, ConfigError> {
        let scaling = scaling.checked()?;
        let jn = positive(
            "observer.nominal_inertia",
            params.nominal_inertia,
            "finite and > 0 kg*m^2",
        )?;
        let ktn = positive(
            "observer.nominal_torque_constant",
            params.nominal_torque_constant,
            "finite and > 0 N*m/A",
        )?;
        coefficients(cutoff_name, params.cutoff, ts, params.method)?; // the range check
        let g = params.cutoff;
        let (a, b_now, b_prev, c) = discretise(jn, g, ts, params.method);
        let (a, b_now) = (T::from_f64(a), T::from_f64(b_now));
        Ok(Self {
            a,
            b_now,
            pair: [T::unit_gain(a), T::unit_gain(b_now)],
            b_prev: T::from_f64(b_prev),
            uses_previous_input: b_prev != 0.0,
            torque_constant: coefficient(
                "observer.nominal_torque_constant",
                ktn * scaling.current / scaling.torque,
                COEFFICIENT_RANGE,
            )?,
            pseudo_gain: coefficient(
                cutoff_name,
                c * scaling.omega / scaling.torque,
                "",
            )
            .map_err(|_| {
                ConfigError::new(
                    cutoff_name,
                    g,
                    "small enough that nominal_inertia*cutoff*ranges.speed/torque unit fits the number type",
                )
            })?,
        })
    }

    /// The observer over logged arrays: `current[k]` is the command applied
    /// from sample `k` to `k+1`, so `tau_dis_hat[k]` uses `current[k-1]`
    /// (zero before the log starts). The shortest slice sets the length.
    pub fn block(&self, state: &mut DobState<T>, current: &[T], omega: &[T], out: &mut [T]) {
        let previous = core::iter::once(T::ZERO).chain(current.iter().copied());
        for ((o, i), &w) in out.iter_mut().zip(previous).zip(omega) {
            *o = self.step(state, i, w);
        }
    }
}

impl<const N: usize> DobConfig<Lanes<N>> {
    /// The observers of `N` motors side by side, lane `l` that of `each[l]`
    /// (for the batch kernel; their `uses_previous_input` must agree, the
    /// lanes take the first's).
    pub fn lanes(each: &[&DobConfig<f64>; N]) -> Self {
        let (a, b_now) = (
            Lanes::gather(each, |c| c.a),
            Lanes::gather(each, |c| c.b_now),
        );
        Self {
            a,
            b_now,
            b_prev: Lanes::gather(each, |c| c.b_prev),
            torque_constant: Lanes::gather(each, |c| c.torque_constant),
            pseudo_gain: Lanes::gather(each, |c| c.pseudo_gain),
            uses_previous_input: each.first().is_some_and(|c| c.uses_previous_input),
            // an f64 unit gain is the value itself
            pair: [a, b_now],
        }
    }
}

// The step, written once for scalars and lanes.
impl<T: Number> DobConfig<T> {
    /// The observer's low-pass alone, `a*y[k-1] + b_now*x[k] + b_prev*x[k-1]`
    /// (the last term only for `"bilinear"`, the one method with `b_prev != 0`).
    #[inline(always)]
    pub fn smooth(&self, state: &mut DobState<T>, x: T) -> T {
        self.smooth_shaped(state, x, self.uses_previous_input)
    }

    /// [`Self::smooth`] with `previous` in place of `uses_previous_input`: a
    /// step path chosen when the controller is built passes a constant
    /// (`false` only where `uses_previous_input` is false).
    #[inline(always)]
    pub(crate) fn smooth_shaped(&self, state: &mut DobState<T>, x: T, previous: bool) -> T {
        let y = if previous {
            T::settle(
                self.a.mul_acc(state.y) + self.b_now.mul_acc(x) + self.b_prev.mul_acc(state.u),
            )
        } else {
            // The same sum of two products, saturated once.
            let [a, b_now] = self.pair;
            T::filter_pair(a, state.y, b_now, x)
        };
        state.y = y;
        state.u = x;
        y
    }

    /// One step of the filter with `friction` (N*m) removed from its input;
    /// returns `y[k] - c*omega[k]`.
    #[inline(always)]
    pub(crate) fn filter(&self, state: &mut DobState<T>, current: T, omega: T, friction: T) -> T {
        self.filter_shaped(state, current, omega, friction, self.uses_previous_input)
    }

    /// [`Self::filter`] with `previous` as in [`Self::smooth_shaped`].
    #[inline(always)]
    fn filter_shaped(
        &self,
        state: &mut DobState<T>,
        current: T,
        omega: T,
        friction: T,
        previous: bool,
    ) -> T {
        let velocity_term = self.pseudo_gain * omega;
        let u =
            T::settle(self.torque_constant.mul_acc(current) + velocity_term.acc() - friction.acc());
        self.smooth_shaped(state, u, previous) - velocity_term
    }

    /// `tau_dis_hat[k]` (N*m) from the current `i[k-1]` (A) commanded over the
    /// last period and the speed `omega[k]` (rad/s) at its end.
    #[inline(always)]
    pub fn step(&self, state: &mut DobState<T>, current: T, omega: T) -> T {
        self.filter(state, current, omega, T::ZERO)
    }

    /// [`Self::step`] with `previous` as in [`Self::smooth_shaped`].
    #[inline(always)]
    pub(crate) fn step_shaped(
        &self,
        state: &mut DobState<T>,
        current: T,
        omega: T,
        previous: bool,
    ) -> T {
        self.filter_shaped(state, current, omega, T::ZERO, previous)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(method: Method) -> ObserverParams {
        ObserverParams {
            nominal_inertia: 9.1e-5,
            nominal_torque_constant: 0.134,
            cutoff: 200.0,
            method,
        }
    }

    /// A free rotor under a constant external torque from t = 0: the exact
    /// plant speed, sampled, drives the observer.
    fn external_step(method: Method, ts: f64) -> f64 {
        let dob = DobConfig::<f64>::new(&params(method), ts, "observer.cutoff").unwrap();
        let mut st = DobState::default();
        let (tau, j, g) = (0.01, 9.1e-5, 200.0);
        let mut worst: f64 = 0.0;
        for k in 0..400 {
            let t = k as f64 * ts;
            let est = dob.step(&mut st, 0.0, tau * t / j);
            let expect = -tau * (1.0 - libm::exp(-g * t));
            worst = worst.max((est - expect).abs() / tau);
        }
        worst
    }

    #[test]
    fn zoh_is_exact_for_a_torque_step() {
        assert!(external_step(Method::Zoh, 1e-4) < 1e-10);
    }

    #[test]
    fn other_methods_err_by_their_own_discretisation_error() {
        // backward Euler: O(g*ts); Tustin: O((g*ts)^2) plus half a sample of lead
        let gts = 200.0 * 1e-4;
        assert!(external_step(Method::BackwardDiff, 1e-4) < gts);
        assert!(external_step(Method::Bilinear, 1e-4) < gts);
    }

    #[test]
    fn steady_current_is_read_back_as_torque() {
        let dob = DobConfig::<f32>::new(&params(Method::Bilinear), 1e-3, "g").unwrap();
        let mut st = DobState::default();
        let mut est = 0.0;
        for _ in 0..2000 {
            est = dob.step(&mut st, 0.5, 10.0);
        }
        assert!((est - 0.067).abs() < 1e-5);
    }
}
