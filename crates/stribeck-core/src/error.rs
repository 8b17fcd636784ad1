//! Configuration errors: every check happens when a config is built.

use core::fmt;

/// A parameter that cannot be used, with the range it must lie in.
///
/// Built by the `new` constructors of every config; steps never fail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigError {
    /// The parameter's name, as the Python API spells it (e.g. `"motor.inertia"`).
    pub parameter: &'static str,
    /// The value that was given.
    pub value: f64,
    /// The allowed range, in words (e.g. `"finite and > 0 kg*m^2"`).
    pub allowed: &'static str,
    /// The value in words when it is not a number (a mode name such as
    /// `"demand"`); then `value` is NaN and the message shows this instead.
    pub value_name: Option<&'static str>,
}

impl ConfigError {
    /// A new error for `parameter` = `value`, which must be `allowed`.
    pub const fn new(parameter: &'static str, value: f64, allowed: &'static str) -> Self {
        Self {
            parameter,
            value,
            allowed,
            value_name: None,
        }
    }

    /// A mode that cannot be combined with the rest of the config: `parameter`
    /// = `value_name` is not allowed here, and must be `allowed`.
    pub const fn choice(
        parameter: &'static str,
        value_name: &'static str,
        allowed: &'static str,
    ) -> Self {
        Self {
            parameter,
            value: f64::NAN,
            allowed,
            value_name: Some(value_name),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.value_name {
            Some(name) => write!(
                f,
                "{} = {:?} is not allowed here: must be {}",
                self.parameter, name, self.allowed
            ),
            None => {
                write!(f, "{} = ", self.parameter)?;
                // Far from 1, the exponent form: "1e-30", not thirty zeros.
                let v = self.value;
                if v.is_finite() && v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
                    write!(f, "{v:e}")?;
                } else {
                    write!(f, "{v}")?;
                }
                write!(f, " is out of range: must be {}", self.allowed)
            }
        }
    }
}

impl core::error::Error for ConfigError {}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(
    parameter: &'static str,
    value: f64,
    allowed: &'static str,
) -> Result<f64, ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::new(parameter, value, allowed))
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(
    parameter: &'static str,
    value: f64,
    allowed: &'static str,
) -> Result<f64, ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::new(parameter, value, allowed))
    }
}

/// Checks that `value` is strictly positive; `+inf` is allowed (a limit that is off).
pub(crate) fn limit(
    parameter: &'static str,
    value: f64,
    allowed: &'static str,
) -> Result<f64, ConfigError> {
    if value > 0.0 && !value.is_nan() {
        Ok(value)
    } else {
        Err(ConfigError::new(parameter, value, allowed))
    }
}

/// The range of a config's coefficients, in words (see [`coefficient`]).
pub(crate) const COEFFICIENT_RANGE: &str =
    "within +-2^256 (f64), +-2^32 (f32) or +-128 (Q7.24) in the controller's units";

/// Converts a finite coefficient to `T`, refusing one beyond
/// `T::SIGNAL_LIMIT`: any coefficient below it times any (saturated) signal,
/// summed a few times, stays finite, so a gain of 1e300 fails here with its
/// range instead of turning a step's term into `inf`. In fixed point the
/// limit is the whole range (ill-chosen units fail here); `allowed`
/// explains the range.
pub(crate) fn coefficient<T: crate::Scalar>(
    parameter: &'static str,
    value: f64,
    allowed: &'static str,
) -> Result<T, ConfigError> {
    if value.is_finite() && libm::fabs(value) <= T::SIGNAL_LIMIT {
        Ok(T::from_f64(value))
    } else {
        Err(ConfigError::new(parameter, value, allowed))
    }
}
