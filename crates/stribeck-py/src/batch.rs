//! `simulate_batch`: many motors in one call, through `stribeck-batch`.
//!
//! Thin like the rest of the binding: read the config and copy the inputs
//! (each shared by the motors or one row per motor) and per-motor parameter
//! arrays, borrow the caller's output arrays, release the
//! GIL, let `stribeck_batch::simulate_with` run (interruptible, see
//! [`crate::interrupt`]), hand the metrics back as numpy arrays.

use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stribeck_batch::{
    BatchError, Field, GroupScalar, Job, MetricOptions, MotorInputs, OnDivergence, Overrides,
    Recording, SimdLevel, METRIC_NAMES,
};
use stribeck_core::{ClosedLoopConfig, Inputs, MotorConfig, Signal, Q24};

use crate::config::{parse, value_error, Parsed, Precision, PrecisionName};
use crate::interrupt::interruptible;
use crate::resolve;
use crate::{owned, stopped, Input};
use stribeck_batch::Stop;

/// An input of the batch: shared by every motor (a float or one value per
/// step, [`Input`]) or a `(motors, steps)` array, one row per motor, copied
/// like a shared series.
enum BatchInput {
    Shared(Input),
    PerMotor(Vec<f64>),
}

impl BatchInput {
    fn read(name: &str, value: &Bound<'_, PyAny>, motors: usize, steps: usize) -> PyResult<Self> {
        let Ok(array) = value.cast::<PyArray2<f64>>() else {
            return Input::read(name, value, steps).map(Self::Shared);
        };
        if array.shape() != [motors, steps] {
            return Err(PyValueError::new_err(format!(
                "{name} has shape {:?}: must be a float, ({steps},) shared by every motor or \
                 ({motors}, {steps}), one row per motor",
                array.shape()
            )));
        }
        let array: PyReadonlyArray2<'_, f64> = array.readonly();
        let values = array.as_slice().map_err(|_| {
            PyValueError::new_err(format!("{name} must be a C-contiguous float64 array"))
        })?;
        if let Some(at) = values.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{name}[{}, {}] = {} must be finite",
                at / steps.max(1),
                at % steps.max(1),
                values.get(at).copied().unwrap_or(f64::NAN)
            )));
        }
        Ok(Self::PerMotor(values.to_vec()))
    }

    /// The shared signal (a placeholder when the input is per motor: the
    /// batch reads the rows instead).
    fn signal(&self) -> Signal<'_> {
        match self {
            Self::Shared(input) => input.signal(),
            Self::PerMotor(_) => Signal::Constant(0.0),
        }
    }

    fn rows(&self) -> Option<&[f64]> {
        match self {
            Self::Shared(_) => None,
            Self::PerMotor(rows) => Some(rows),
        }
    }
}

/// Runs the batch in number type `T` with the GIL released.
fn run<T: Precision + GroupScalar>(
    py: Python<'_>,
    parsed: &Parsed,
    overrides: &Overrides<'_>,
    job: &Job<'_>,
    recording: Option<Recording<'_>>,
) -> PyResult<(stribeck_batch::Outcome, f64)> {
    let nominal: ClosedLoopConfig<T> = parsed.closed_loop::<T>()?;
    // Each motor's fields resolved as `simulate` resolves its config's (a
    // per-motor `motor.inertia` moves `Jn` too when the config leaves it
    // None); a part whose parameters came out nominal is shared.
    let build = |m: usize| -> PyResult<ClosedLoopConfig<T>> {
        if overrides.is_empty() {
            return Ok(nominal);
        }
        let mut p = parsed.clone();
        let resolved = p.raw.resolve(&|q| overrides.value(m, q));
        resolve::apply(&resolved, &mut p.motor, &mut p.controller);
        Ok(ClosedLoopConfig {
            motor: if p.motor != parsed.motor {
                MotorConfig::new(p.motor, p.ts, p.substeps).map_err(value_error)?
            } else {
                nominal.motor
            },
            sensor: nominal.sensor,
            controller: if p.controller != parsed.controller {
                p.controller::<T>()?
            } else {
                nominal.controller
            },
        })
    };
    let (result, seconds) = interruptible(py, |cancel| {
        let start = std::time::Instant::now();
        let result = stribeck_batch::simulate_with(job, build, recording, cancel);
        (result, start.elapsed().as_secs_f64())
    })?;
    let outcome = result.map_err(|e| match e {
        BatchError::Input(name) => PyValueError::new_err(format!("{name} has the wrong length")),
        BatchError::Recording { expected, found } => PyValueError::new_err(format!(
            "an output array has {found} values: must have motors*steps ({expected})"
        )),
        BatchError::Threads(why) => {
            PyValueError::new_err(format!("threads = {}: {why}", job.threads))
        }
        BatchError::Motor { motor, error } => PyValueError::new_err(format!(
            "motor {motor} of {}: {}",
            job.motors,
            error.value(py)
        )),
        BatchError::Cancelled => stopped(Stop::Cancelled, parsed, None),
        BatchError::Diverged { motor, step } => {
            stopped(Stop::Diverged { step }, parsed, Some((motor, job.motors)))
        }
    })?;
    Ok((outcome, seconds))
}

/// Simulates `motors` closed loops of `steps` periods; returns a dict of
/// per-motor metric arrays plus "loop_seconds", "threads", "lane_parallel_motors" and
/// "simd" (the level the kernel ran at: "avx512", "avx2", or "scalar" if no group took it). `params` maps
/// config fields (dotted paths) to one float64 value per motor, replacing the
/// field before its defaults are resolved (as `dataclasses.replace` of the
/// config would); each input is a float, a `(steps,)` float64 array shared by
/// every motor or a `(motors, steps)` one, row `m` for motor `m`; `out` maps
/// signal names to `(motors, steps)` float64 arrays that receive the traces.
#[pyfunction]
#[pyo3(signature = (config, steps, motors, params, tau_ext, omega_ref, theta_ref, current_noise, velocity_noise, out, at = None, settling_band = 0.02, threads = 0, precision = "f64", on_divergence = "raise", simd = "auto"))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    steps: usize,
    motors: usize,
    params: &Bound<'py, PyDict>,
    tau_ext: &Bound<'py, PyAny>,
    omega_ref: &Bound<'py, PyAny>,
    theta_ref: &Bound<'py, PyAny>,
    current_noise: &Bound<'py, PyAny>,
    velocity_noise: &Bound<'py, PyAny>,
    out: &Bound<'py, PyDict>,
    at: Option<usize>,
    settling_band: f64,
    threads: usize,
    precision: &str,
    on_divergence: &str,
    simd: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let parsed = parse(config)?;
    let precision = PrecisionName::parse(precision)?;
    let on_divergence = OnDivergence::parse(on_divergence).ok_or_else(|| {
        PyValueError::new_err(format!(
            "on_divergence = {on_divergence:?} is not known: must be 'raise' or 'nan'"
        ))
    })?;
    let simd = simd_level(simd)?;
    let names = [
        "tau_ext",
        "omega_ref",
        "theta_ref",
        "current_noise",
        "velocity_noise",
    ];
    let values = [tau_ext, omega_ref, theta_ref, current_noise, velocity_noise];
    let mut read = Vec::with_capacity(names.len());
    for (name, value) in names.into_iter().zip(values) {
        read.push(BatchInput::read(name, value, motors, steps)?);
    }
    let [tau_ext, omega_ref, theta_ref, current_noise, velocity_noise] = &read[..] else {
        return Err(PyValueError::new_err("five inputs are expected"));
    };
    let signals = Inputs {
        tau_ext: tau_ext.signal(),
        omega_ref: omega_ref.signal(),
        theta_ref: theta_ref.signal(),
        current_noise: current_noise.signal(),
        velocity_noise: velocity_noise.signal(),
    };
    let per_motor = MotorInputs {
        tau_ext: tau_ext.rows(),
        omega_ref: omega_ref.rows(),
        theta_ref: theta_ref.rows(),
        current_noise: current_noise.rows(),
        velocity_noise: velocity_noise.rows(),
    };
    if !(settling_band.is_finite() && settling_band > 0.0) {
        return Err(PyValueError::new_err(format!(
            "settling_band = {settling_band} is out of range: must be finite and > 0"
        )));
    }
    if let Some(k) = at.filter(|k| *k >= steps) {
        return Err(PyValueError::new_err(format!(
            "at = {k} is out of range: must be a sample index in [0, {steps})"
        )));
    }

    // Copied, like the inputs: the run reads its own values.
    let arrays = params
        .iter()
        .map(|(name, values)| {
            let name: String = name.extract()?;
            let values = owned(&format!("params[{name:?}]"), &values)?;
            Ok((name, values))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let mut overrides = Overrides::new();
    for (name, values) in &arrays {
        overrides
            .push(name, values, motors)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }

    let mut fields = Vec::new();
    let mut guards = Vec::new();
    for (name, array) in out.iter() {
        let name: String = name.extract()?;
        let field = Field::parse(&name).ok_or_else(|| crate::unknown_signal(&name))?;
        let array = array.cast_into::<PyArray2<f64>>()?;
        if array.shape() != [motors, steps] {
            return Err(PyValueError::new_err(format!(
                "out[{name:?}] has shape {:?}: must be ({motors}, {steps})",
                array.shape()
            )));
        }
        fields.push(field);
        guards.push(
            array
                .try_readwrite()
                .map_err(|e| PyValueError::new_err(e.to_string()))?,
        );
    }
    let rows = guards
        .iter_mut()
        .map(|g| g.as_slice_mut())
        .collect::<Result<Vec<_>, _>>()?;
    let recording = (!fields.is_empty()).then_some(Recording { fields, rows });

    let job = Job {
        motors,
        steps,
        inputs: signals,
        per_motor,
        metrics: MetricOptions {
            ts: parsed.ts,
            at,
            settling_band,
        },
        threads,
        on_divergence,
        simd,
    };
    let (outcome, seconds) = match precision {
        PrecisionName::F64 => run::<f64>(py, &parsed, &overrides, &job, recording)?,
        PrecisionName::F32 => run::<f32>(py, &parsed, &overrides, &job, recording)?,
        PrecisionName::Q => run::<Q24>(py, &parsed, &overrides, &job, recording)?,
    };
    drop(guards);
    let result = PyDict::new(py);
    for (j, name) in METRIC_NAMES.iter().enumerate() {
        let column: Vec<f64> = outcome
            .metrics
            .iter()
            .map(|m| m.values().get(j).copied().unwrap_or(f64::NAN))
            .collect();
        result.set_item(*name, column.into_pyarray(py))?;
    }
    result.set_item("loop_seconds", seconds)?;
    result.set_item("threads", outcome.threads)?;
    result.set_item("lane_parallel_motors", outcome.lane_parallel_motors)?;
    let level = if outcome.lane_parallel_motors == 0 {
        SimdLevel::Scalar
    } else {
        outcome.simd
    };
    result.set_item("simd", level.name())?;
    Ok(result)
}

/// Parses `simd`: `"auto"` (the widest level this CPU has) or a level this
/// CPU has (`"avx512"`, `"avx2"`, `"scalar"`).
fn simd_level(simd: &str) -> PyResult<SimdLevel> {
    let available = SimdLevel::available();
    let allowed = || {
        let names: Vec<String> = SimdLevel::ALL
            .iter()
            .filter(|l| **l <= available)
            .map(|l| format!("'{}'", l.name()))
            .collect();
        format!("'auto', {}", names.join(", "))
    };
    match simd {
        "auto" => Ok(available),
        name => match SimdLevel::parse(name) {
            Some(level) if level <= available => Ok(level),
            Some(_) => Err(PyValueError::new_err(format!(
                "simd = {name:?} is not available on this CPU: must be one of {}",
                allowed()
            ))),
            None => Err(PyValueError::new_err(format!(
                "simd = {name:?} is not known: must be one of {}",
                allowed()
            ))),
        },
    }
}
