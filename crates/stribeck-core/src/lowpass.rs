//! First-order low-pass filter `g/(s+g)` and its discretisations.
//!
//! Difference equation (one step per sample, `u` input, `y` output):
//!
//! ```text
//! y[k] = a*y[k-1] + b0*u[k] + b1*u[k-1]
//! ```
//!
//! with, for `x = g*ts` (the coefficients of `scipy.signal.cont2discrete`):
//!
//! | method          | a             | b0          | b1       |
//! |-----------------|---------------|-------------|----------|
//! | `Zoh` (exact)   | `exp(-x)`     | `0`         | `1 - a`  |
//! | `Bilinear`      | `(2-x)/(2+x)` | `x/(2+x)`   | `b0`     |
//! | `BackwardDiff`  | `1/(1+x)`     | `x/(1+x)`   | `0`      |
//!
//! The DC gain `(b0+b1)/(1-a)` is 1 for each. Valid range of `x`: see
//! [`Method::max_cutoff_times_period`].

use crate::error::{positive, ConfigError};
use crate::scalar::{Number, Scalar};

/// How a continuous filter is turned into a difference equation
/// (scipy's method strings: `"zoh"`, `"bilinear"`, `"backward_diff"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Zero-order hold on the input: exact for piecewise-constant inputs.
    #[default]
    Zoh,
    /// Tustin's trapezoidal rule.
    Bilinear,
    /// Backward Euler, `s = (1 - z^-1)/ts`.
    BackwardDiff,
}

impl Method {
    /// The largest `g*ts` for which the discrete filter is within about 10 %
    /// of the continuous one (time constant for `BackwardDiff`, cutoff warping
    /// for `Bilinear`, phase lost to the hold for `Zoh`).
    pub const fn max_cutoff_times_period(self) -> f64 {
        match self {
            Method::Zoh | Method::Bilinear => 1.0,
            Method::BackwardDiff => 0.2,
        }
    }

    /// The allowed range of `g*ts`, in words, for error messages.
    pub const fn range_text(self) -> &'static str {
        match self {
            Method::Zoh => "in [1e-6, 1] for method \"zoh\" (cutoff times control period)",
            Method::Bilinear => {
                "in [1e-6, 1] for method \"bilinear\" (cutoff times control period)"
            }
            Method::BackwardDiff => {
                "in [1e-6, 0.2] for method \"backward_diff\" (cutoff times control period)"
            }
        }
    }

    /// The names [`Self::parse`] reads, one per method (it takes the aliases
    /// `"exact"` and `"tustin"` too), in the order of the variants.
    pub const NAMES: [&'static str; 3] = ["zoh", "bilinear", "backward_diff"];

    /// Parses scipy's method string.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "zoh" | "exact" => Some(Method::Zoh),
            "bilinear" | "tustin" => Some(Method::Bilinear),
            "backward_diff" => Some(Method::BackwardDiff),
            _ => None,
        }
    }
}

/// Smallest `g*ts` accepted: below it `1 - a` has too few significant bits in `f32`.
pub const MIN_CUTOFF_TIMES_PERIOD: f64 = 1e-6;

/// Coefficients `(a, b0, b1)` of `g/(s+g)` discretised at period `ts` (s).
///
/// `parameter` names the cutoff in the error (`g` in rad/s).
pub fn coefficients(
    parameter: &'static str,
    cutoff: f64,
    ts: f64,
    method: Method,
) -> Result<(f64, f64, f64), ConfigError> {
    let cutoff = positive(parameter, cutoff, method.range_text())?;
    let ts = positive("ts", ts, "finite and > 0 s")?;
    let x = cutoff * ts;
    if !(MIN_CUTOFF_TIMES_PERIOD..=method.max_cutoff_times_period()).contains(&x) {
        return Err(ConfigError::new(parameter, cutoff, method.range_text()));
    }
    Ok(discretise(x, method))
}

/// The formula of [`coefficients`] alone, for `x = cutoff*ts`, unchecked
/// (linear analysis beyond the range the core accepts).
pub fn discretise(x: f64, method: Method) -> (f64, f64, f64) {
    match method {
        Method::Zoh => {
            let a = libm::exp(-x);
            // 1 - exp(-x) without cancellation for small x.
            (a, 0.0, -libm::expm1(-x))
        }
        Method::Bilinear => {
            let b = x / (2.0 + x);
            ((2.0 - x) / (2.0 + x), b, b)
        }
        Method::BackwardDiff => (1.0 / (1.0 + x), x / (1.0 + x), 0.0),
    }
}

/// A first-order low-pass, built once from its cutoff.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowpassConfig<T> {
    /// Pole `a`.
    pub a: T,
    /// Weight of the current input `b0`.
    pub b0: T,
    /// Weight of the previous input `b1`.
    pub b1: T,
}

/// The filter's memory: previous output and input.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LowpassState<T> {
    /// `y[k-1]`.
    pub y: T,
    /// `u[k-1]`.
    pub u: T,
}

impl<T: Scalar> LowpassState<T> {
    /// Back to rest (zeros).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

impl<T: Number> LowpassConfig<T> {
    /// One sample: `y[k] = a*y[k-1] + b0*u[k] + b1*u[k-1]`.
    #[inline(always)]
    pub fn step(&self, state: &mut LowpassState<T>, u: T) -> T {
        let y = T::settle(self.a.mul_acc(state.y) + self.b0.mul_acc(u) + self.b1.mul_acc(state.u));
        state.y = y;
        state.u = u;
        y
    }
}

impl<T: Scalar> LowpassConfig<T> {
    /// `g/(s+g)` with cutoff `cutoff` (rad/s) at period `ts` (s).
    pub fn new(
        parameter: &'static str,
        cutoff: f64,
        ts: f64,
        method: Method,
    ) -> Result<Self, ConfigError> {
        let (a, b0, b1) = coefficients(parameter, cutoff, ts, method)?;
        Ok(Self {
            a: T::from_f64(a),
            b0: T::from_f64(b0),
            b1: T::from_f64(b1),
        })
    }

    /// The filter over a block: `output[k]` from `input[k]`; the shorter of
    /// the two slices sets the length.
    pub fn block(&self, state: &mut LowpassState<T>, input: &[T], output: &mut [T]) {
        for (y, &u) in output.iter_mut().zip(input) {
            *y = self.step(state, u);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_step_response_is_exact_at_the_samples() {
        let (g, ts) = (200.0, 1e-3);
        let lp = LowpassConfig::<f64>::new("g", g, ts, Method::Zoh).unwrap();
        let mut st = LowpassState::default();
        for k in 0..50 {
            let y = lp.step(&mut st, 1.0);
            // one sample of delay: y[k] = 1 - exp(-g k ts)
            let expect = 1.0 - libm::exp(-g * ts * k as f64);
            assert!((y - expect).abs() < 1e-14, "k={k}: {y} vs {expect}");
        }
    }

    #[test]
    fn every_method_has_unit_dc_gain() {
        for m in [Method::Zoh, Method::Bilinear, Method::BackwardDiff] {
            let (a, b0, b1) = coefficients("g", 100.0, 1e-3, m).unwrap();
            assert!(((b0 + b1) / (1.0 - a) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn cutoff_outside_the_method_range_is_refused() {
        let e = coefficients("observer.cutoff", 1000.0, 1e-3, Method::BackwardDiff).unwrap_err();
        assert_eq!(e.parameter, "observer.cutoff");
        assert!(coefficients("g", 1000.0, 1e-3, Method::Zoh).is_ok());
        assert!(coefficients("g", f64::NAN, 1e-3, Method::Zoh).is_err());
        assert!(coefficients("g", 10.0, -1e-3, Method::Zoh).is_err());
    }
}
