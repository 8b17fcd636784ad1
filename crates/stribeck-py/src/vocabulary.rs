//! What Python reads from the core instead of keeping copies: the names the
//! core accepts and the discrete coefficients it builds (its own formulas, so the linear
//! analysis cannot drift from the controller).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use stribeck_core::{Compensation, ControlMode, LowSpeed, Method};

use crate::config::{quoted, PrecisionName};

/// A `ValueError` unless `value` is finite and > 0 (or >= 0 with `zero`).
fn real(name: &str, value: f64, zero: bool) -> PyResult<f64> {
    let ok = value.is_finite() && (value > 0.0 || (zero && value == 0.0));
    if ok {
        return Ok(value);
    }
    let allowed = if zero {
        "finite and >= 0"
    } else {
        "finite and > 0"
    };
    Err(PyValueError::new_err(format!(
        "{name} = {value} is out of range: must be {allowed}"
    )))
}

/// `(a, b_now, b_prev, c)` of an observer (`crates/stribeck-core/src/dob.rs`),
/// SI: `y[k] = a*y[k-1] + b_now*u[k] + b_prev*u[k-1]` and the
/// pseudo-differentiation gain `c`. Any cutoff > 0 (the controller itself
/// accepts `cutoff*ts` in a range, see `Observer.cutoff`).
#[pyfunction]
#[pyo3(signature = (nominal_inertia, cutoff, ts, method = "zoh"))]
pub fn observer_coefficients(
    nominal_inertia: f64,
    cutoff: f64,
    ts: f64,
    method: &str,
) -> PyResult<(f64, f64, f64, f64)> {
    let method = Method::parse(method).ok_or_else(|| {
        PyValueError::new_err(format!(
            "method = {method:?} is not known: must be one of {}",
            quoted(&Method::NAMES)
        ))
    })?;
    Ok(stribeck_core::dob::discretise(
        real("nominal_inertia", nominal_inertia, false)?,
        real("cutoff", cutoff, false)?,
        real("ts", ts, false)?,
        method,
    ))
}

/// `(kp, ki_ts, alpha, beta)` of a PID (`crates/stribeck-core/src/pid.rs`), SI.
#[pyfunction]
pub fn pid_coefficients(
    kp: f64,
    ki: f64,
    kd: f64,
    derivative_filter: f64,
    ts: f64,
) -> PyResult<(f64, f64, f64, f64)> {
    Ok(stribeck_core::pid::discretise(
        real("kp", kp, true)?,
        real("ki", ki, true)?,
        real("kd", kd, true)?,
        real("derivative_filter", derivative_filter, true)?,
        real("ts", ts, false)?,
    ))
}

/// `precision` if it names a number type (else the binding's `ValueError`):
/// for Python callers that must check before they allocate.
#[pyfunction]
pub fn check_precision(precision: &str) -> PyResult<&str> {
    PrecisionName::parse(precision).map(|_| precision)
}

/// The name tuples of `_native`, each in the order the core defines.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PRECISIONS", PyTuple::new(py, PrecisionName::NAMES)?)?;
    m.add("CONTROLLERS", PyTuple::new(py, ControlMode::NAMES)?)?;
    m.add("COMPENSATIONS", PyTuple::new(py, Compensation::NAMES)?)?;
    m.add("LOW_SPEEDS", PyTuple::new(py, LowSpeed::NAMES)?)?;
    m.add("METHODS", PyTuple::new(py, Method::NAMES)?)?;
    m.add("METRICS", PyTuple::new(py, stribeck_batch::METRIC_NAMES)?)?;
    m.add("PARAMETERS", PyTuple::new(py, stribeck_batch::PARAM_NAMES)?)?;
    m.add_function(wrap_pyfunction!(observer_coefficients, m)?)?;
    m.add_function(wrap_pyfunction!(pid_coefficients, m)?)?;
    m.add_function(wrap_pyfunction!(check_precision, m)?)?;
    m.add_function(wrap_pyfunction!(crate::resolve::resolve, m)?)?;
    Ok(())
}
