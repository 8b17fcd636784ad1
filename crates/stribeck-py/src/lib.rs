//! `stribeck._native`: the PyO3 face of `stribeck-core`.
//!
//! Thin on purpose: read the config, check array inputs, release the GIL, call
//! the core, hand the recorded arrays to numpy without copying.

use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stribeck_batch::record::{Rows, SampleRecorder};
use stribeck_batch::{guard, Cancel, Stop};
use stribeck_core::{ControllerConfig, ControllerState, Field, Inputs, Signal, Q24};

mod batch;
mod config;
mod controller;
mod interrupt;
mod presets;
mod resolve;
mod vocabulary;

use config::{parse, Parsed, Precision, PrecisionName};
use interrupt::interruptible;

/// An input that is either one float for every step or one value per step.
///
/// A series is copied while the GIL is held: the run reads its own copy, so
/// another Python thread writing into the caller's array mid-run (with the
/// GIL released) cannot change it, nor slip a NaN past the check below.
enum Input {
    Constant(f64),
    Series(Vec<f64>),
}

impl Input {
    fn read(name: &str, value: &Bound<'_, PyAny>, steps: usize) -> PyResult<Self> {
        if let Ok(v) = value.extract::<f64>() {
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "{name} = {v} must be finite"
                )));
            }
            return Ok(Input::Constant(v));
        }
        let values = owned(name, value)?;
        if values.len() != steps {
            return Err(PyValueError::new_err(format!(
                "{name} has {} values: must be a float or have one value per control step ({steps})",
                values.len()
            )));
        }
        check_finite(name, &values)?;
        Ok(Input::Series(values))
    }

    fn signal(&self) -> Signal<'_> {
        match self {
            Input::Constant(v) => Signal::Constant(*v),
            Input::Series(a) => Signal::Series(a),
        }
    }
}

/// A private copy of a C-contiguous 1-D float64 array (see [`Input`]).
fn owned(name: &str, value: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let array: PyReadonlyArray1<'_, f64> = value.extract()?;
    let slice = array.as_slice().map_err(|_| {
        PyValueError::new_err(format!("{name} must be a C-contiguous 1-D float64 array"))
    })?;
    Ok(slice.to_vec())
}

/// A `ValueError` naming the first non-finite value of `values`.
fn check_finite(name: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(PyValueError::new_err(format!(
            "{name}[{k}] = {} must be finite",
            values.get(k).copied().unwrap_or(f64::NAN)
        ))),
        None => Ok(()),
    }
}

/// The five input signals of a run, each read and checked by [`Input::read`]
/// (`simulate` and `simulate_batch` take the same ones).
struct RunInputs([Input; 5]);

impl RunInputs {
    /// `tau_ext`, `omega_ref`, `theta_ref`, `current_noise`, `velocity_noise`,
    /// in that order, each a float or one value per step of `steps`.
    fn read(values: [&Bound<'_, PyAny>; 5], steps: usize) -> PyResult<Self> {
        let [tau_ext, omega_ref, theta_ref, current_noise, velocity_noise] = values;
        Ok(Self([
            Input::read("tau_ext", tau_ext, steps)?,
            Input::read("omega_ref", omega_ref, steps)?,
            Input::read("theta_ref", theta_ref, steps)?,
            Input::read("current_noise", current_noise, steps)?,
            Input::read("velocity_noise", velocity_noise, steps)?,
        ]))
    }

    /// The signals, borrowing the copies.
    fn signals(&self) -> Inputs<'_> {
        let [tau_ext, omega_ref, theta_ref, current_noise, velocity_noise] = &self.0;
        Inputs {
            tau_ext: tau_ext.signal(),
            omega_ref: omega_ref.signal(),
            theta_ref: theta_ref.signal(),
            current_noise: current_noise.signal(),
            velocity_noise: velocity_noise.signal(),
        }
    }
}

/// Runs the loop with the GIL released (interruptible, see [`interrupt`]),
/// writing the signals `fields` straight into the numpy arrays `traces`
/// (one per field, `steps` long), a block of samples at a time
/// ([`stribeck_batch::record`]).
fn run<T: Precision>(
    py: Python<'_>,
    parsed: &Parsed,
    steps: usize,
    inputs: &Inputs<'_>,
    fields: &[Field],
    traces: &mut [&mut [f64]],
) -> PyResult<f64> {
    let config = parsed.closed_loop::<T>()?;
    if let Some(name) = inputs.mismatch(steps) {
        return Err(PyValueError::new_err(format!(
            "{name} has the wrong length"
        )));
    }
    let (result, seconds) = interruptible(py, |cancel| {
        let start = std::time::Instant::now();
        let mut recorder = SampleRecorder::<1>::new(Rows::new(fields, traces, 1, steps));
        // the step writes each sample straight into the recorder's block
        let result = guard::run_with(&config, steps, inputs, cancel, |k, state| {
            recorder.push_with(|sample| config.step_into(state, &inputs.at(k), sample));
        });
        recorder.flush();
        (result, start.elapsed().as_secs_f64())
    })?;
    result.map_err(|stop| stopped(stop, parsed, None))?;
    Ok(seconds)
}

/// The signals called `names` (`None`: every one, in table order); a
/// `ValueError` lists the known names for an unknown one.
pub(crate) fn fields(names: Option<Vec<String>>) -> PyResult<Vec<Field>> {
    let Some(names) = names else {
        return Ok(Field::ALL.to_vec());
    };
    let mut fields = Vec::with_capacity(names.len());
    for name in names {
        let field = Field::parse(&name).ok_or_else(|| unknown_signal(&name))?;
        if fields.contains(&field) {
            return Err(PyValueError::new_err(format!(
                "signals names {name:?} twice: each signal is recorded once"
            )));
        }
        fields.push(field);
    }
    Ok(fields)
}

/// The `ValueError` of a signal name that is not in the table.
pub(crate) fn unknown_signal(name: &str) -> PyErr {
    let allowed: Vec<&str> = Field::ALL.iter().map(|f| f.name()).collect();
    PyValueError::new_err(format!(
        "signal {name:?} is not known: must be one of {}",
        allowed.join(", ")
    ))
}

/// The Python error of a run that stopped early (`motor`: its index in a batch).
fn stopped(stop: Stop, parsed: &Parsed, motor: Option<(usize, usize)>) -> PyErr {
    match stop {
        Stop::Diverged { step } => {
            interrupt::diverged(step, parsed.ts, parsed.controller.current_limit, motor)
        }
        // `interruptible` returns the handler's exception first; this is for completeness.
        Stop::Cancelled => PyKeyboardInterrupt::new_err("the run was cancelled"),
    }
}

/// Simulates `steps` control periods of `config`; returns a dict of arrays,
/// one per recorded signal (`signals`: names, default every one).
#[pyfunction]
#[pyo3(signature = (config, steps, tau_ext, omega_ref, theta_ref, current_noise, velocity_noise, precision = "f64", signals = None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    steps: usize,
    tau_ext: &Bound<'py, PyAny>,
    omega_ref: &Bound<'py, PyAny>,
    theta_ref: &Bound<'py, PyAny>,
    current_noise: &Bound<'py, PyAny>,
    velocity_noise: &Bound<'py, PyAny>,
    precision: &str,
    signals: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let fields = fields(signals)?;
    let parsed = parse(config)?;
    let inputs = RunInputs::read(
        [tau_ext, omega_ref, theta_ref, current_noise, velocity_noise],
        steps,
    )?;
    let signals = inputs.signals();
    // numpy.empty: no zero-fill (every sample is written), and numpy asks for
    // transparent huge pages on large arrays.
    let empty = py.import("numpy")?.getattr("empty")?;
    let arrays = fields
        .iter()
        .map(|_| Ok(empty.call1((steps,))?.cast_into::<PyArray1<f64>>()?))
        .collect::<PyResult<Vec<_>>>()?;
    let mut guards = arrays
        .iter()
        .map(|a| a.try_readwrite())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let mut traces = guards
        .iter_mut()
        .map(|g| g.as_slice_mut())
        .collect::<Result<Vec<_>, _>>()?;
    let seconds = match PrecisionName::parse(precision)? {
        PrecisionName::F64 => run::<f64>(py, &parsed, steps, &signals, &fields, &mut traces)?,
        PrecisionName::F32 => run::<f32>(py, &parsed, steps, &signals, &fields, &mut traces)?,
        PrecisionName::Q => run::<Q24>(py, &parsed, steps, &signals, &fields, &mut traces)?,
    };
    drop(traces);
    drop(guards);
    let out = PyDict::new(py);
    for (field, array) in fields.iter().zip(arrays) {
        out.set_item(field.name(), array)?;
    }
    out.set_item("loop_seconds", seconds)?;
    Ok(out)
}

/// The observers of `controller` over the log, or `None` if cancelled
/// (checked once per [`guard::CHECK_BUDGET`] samples).
fn replay<T: Precision>(
    controller: &ControllerConfig<T>,
    omega: &[f64],
    current: &[f64],
    cancel: &Cancel,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let units = *controller.scaling();
    let (per_amp, per_rad_s) = (1.0 / units.current, 1.0 / units.omega);
    let mut state = ControllerState::<T>::default();
    let (mut dis, mut ext) = (
        Vec::with_capacity(omega.len()),
        Vec::with_capacity(omega.len()),
    );
    // i_ref[k-1] is the command the observers see at sample k (0 at k = 0).
    let mut previous = 0.0;
    let chunks = omega.chunks(guard::CHECK_BUDGET);
    for (ws, is) in chunks.zip(current.chunks(guard::CHECK_BUDGET)) {
        if cancel.requested() {
            return None;
        }
        for (&w, &i) in ws.iter().zip(is) {
            state.current = T::from_f64(previous * per_amp);
            let e = controller.observe(&mut state, T::from_f64(w * per_rad_s));
            dis.push(e.tau_dis_hat.to_f64() * units.torque);
            ext.push(e.tau_ext_hat.to_f64() * units.torque);
            previous = i;
        }
    }
    Some((dis, ext))
}

fn observe_in<T: Precision>(
    py: Python<'_>,
    parsed: &Parsed,
    omega: &[f64],
    current: &[f64],
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let controller = parsed.controller::<T>()?;
    interruptible(py, |cancel| replay(&controller, omega, current, cancel))?
        .ok_or_else(|| PyKeyboardInterrupt::new_err("the replay was cancelled"))
}

/// The observers of `config` replayed over logged `omega` and `i_ref`
/// (both copied first, see [`Input`]).
#[pyfunction]
#[pyo3(signature = (config, omega, i_ref, precision = "f64"))]
fn observe<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    omega: &Bound<'py, PyAny>,
    i_ref: &Bound<'py, PyAny>,
    precision: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let parsed = parse(config)?;
    let (omega, current) = (owned("omega", omega)?, owned("i_ref", i_ref)?);
    if omega.len() != current.len() {
        return Err(PyValueError::new_err(format!(
            "i_ref has {} values: must have as many as omega ({})",
            current.len(),
            omega.len()
        )));
    }
    check_finite("omega", &omega)?;
    check_finite("i_ref", &current)?;
    let (dis, ext) = match PrecisionName::parse(precision)? {
        PrecisionName::F64 => observe_in::<f64>(py, &parsed, &omega, &current)?,
        PrecisionName::F32 => observe_in::<f32>(py, &parsed, &omega, &current)?,
        PrecisionName::Q => observe_in::<Q24>(py, &parsed, &omega, &current)?,
    };
    Ok((
        dis.into_pyarray(py).into_any(),
        ext.into_pyarray(py).into_any(),
    ))
}

/// `(a, b0, b1)` of `g/(s+g)` discretised at period `ts` by `method`.
#[pyfunction]
#[pyo3(signature = (cutoff, ts, method = "zoh"))]
fn lowpass_coefficients(cutoff: f64, ts: f64, method: &str) -> PyResult<(f64, f64, f64)> {
    let method = stribeck_core::Method::parse(method).ok_or_else(|| {
        PyValueError::new_err(format!(
            "method = {method:?} is not known: must be one of {}",
            config::quoted(&stribeck_core::Method::NAMES)
        ))
    })?;
    stribeck_core::lowpass::coefficients("cutoff", cutoff, ts, method).map_err(config::value_error)
}

/// Checks a config without running anything (raises `ValueError` if it is out of range).
#[pyfunction]
fn validate(config: &Bound<'_, PyAny>) -> PyResult<()> {
    let parsed = parse(config)?;
    parsed.closed_loop::<f64>().map(|_| ())
}

/// The coefficients the Q7.24 controller holds as zero or more than 1 % off:
/// `[(parameter, exact, held)]` in the controller's per-unit values.
#[pyfunction]
fn coarse_gains(config: &Bound<'_, PyAny>) -> PyResult<Vec<(&'static str, f64, f64)>> {
    let parsed = parse(config)?;
    let scaling = <stribeck_core::Q24 as config::Precision>::scaling(&parsed)?;
    let gains = stribeck_core::quantisation::coarse_gains::<stribeck_core::Q24>(
        &parsed.controller,
        parsed.ts,
        scaling,
    )
    .map_err(config::value_error)?;
    Ok(gains.map(|g| (g.parameter, g.exact, g.held)).collect())
}

/// Initialises rust-numpy's array API and borrow checker now, at import.
///
/// Both initialise lazily on first use and panic if that fails, and the
/// first use would import numpy's C module, running Python code where a
/// pending Ctrl-C raises: the first native call of a process could turn a
/// KeyboardInterrupt into an uncatchable `PanicException`. Importing numpy
/// first (a Python error here fails the import cleanly) leaves nothing for
/// the lazy steps to run but lookups in `sys.modules`.
fn init_numpy(py: Python<'_>) -> PyResult<()> {
    py.import("numpy")?;
    let probe = PyArray1::<f64>::zeros(py, 0, false);
    probe
        .try_readonly()
        .map(drop)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    init_numpy(m.py())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "build_profile",
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
    )?;
    // Motors per group of a batch worker (the lane-parallel kernel's width).
    m.add("GROUP_SIZE", stribeck_batch::GROUP_SIZE)?;
    // The widest instruction set of the lane-parallel kernel on this CPU, if
    // any, and every level a batch may be limited to here (`simd=`).
    let widest = stribeck_batch::SimdLevel::available();
    let simd = (widest > stribeck_batch::SimdLevel::Scalar).then_some(widest.name());
    m.add("SIMD_KERNEL", simd)?;
    let levels: Vec<&str> = stribeck_batch::SimdLevel::ALL
        .iter()
        .filter(|l| **l <= widest)
        .map(|l| l.name())
        .collect();
    m.add("SIMD_LEVELS", pyo3::types::PyTuple::new(m.py(), levels)?)?;
    // The recorded-signal table (names in recording order), the one of the core.
    let signals: Vec<&str> = Field::ALL.iter().map(|f| f.name()).collect();
    m.add("SIGNALS", pyo3::types::PyTuple::new(m.py(), signals)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(observe, m)?)?;
    m.add_function(wrap_pyfunction!(batch::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(lowpass_coefficients, m)?)?;
    m.add_function(wrap_pyfunction!(coarse_gains, m)?)?;
    m.add_function(wrap_pyfunction!(presets::lugre_table1_friction, m)?)?;
    m.add_function(wrap_pyfunction!(presets::table1_differences, m)?)?;
    vocabulary::add(m)?;
    m.add_class::<controller::NativeController>()?;
    Ok(())
}
