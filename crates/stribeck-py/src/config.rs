//! Reads the Python dataclasses (`stribeck.Config` and its parts) into core parameters.
//!
//! Python has already checked the types (`__post_init__`); the core checks the
//! ranges. Here the mode strings are parsed; the numbers and their defaults
//! come from [`crate::resolve`].

use crate::resolve::{self, Raw};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use stribeck_core::{
    AdaptationParams, ClosedLoopConfig, Compensation, ConfigError, ControlMode, ControllerConfig,
    ControllerParams, DirectionFriction, Electrical, FrictionParams, LowSpeed, Lugre, Method,
    MotorConfig, MotorParams, ObserverParams, PidParams, Scalar, Scaling, SensorConfig,
    SensorParams, VelocitySource, Q24,
};

// The fields that are no parameter of `stribeck_batch::PARAM_NAMES` (those
// are read by `crate::resolve::Raw`).

#[derive(FromPyObject)]
struct PyMotor {
    electrical: String,
}

#[derive(FromPyObject)]
struct PyFriction {
    model: String,
    bristle_stiffness: Option<f64>,
    bristle_damping: Option<f64>,
}

#[derive(FromPyObject)]
struct PyObserver {
    method: String,
}

#[derive(FromPyObject)]
struct PySensor {
    /// Any Python int: range-checked in [`parse`] (a bad one would fail the
    /// whole extraction with an unhelpful `TypeError`).
    counts_per_revolution: Py<PyAny>,
    velocity: String,
    velocity_filter_cutoff: Option<f64>,
    computation_delay: bool,
}

#[derive(FromPyObject)]
struct PyRanges {
    speed: f64,
    position: f64,
}

#[derive(FromPyObject)]
struct PyConfig {
    motor: PyMotor,
    friction: PyFriction,
    friction_model: Option<PyFriction>,
    observer: PyObserver,
    sensor: PySensor,
    ts: f64,
    /// Any Python int, as `PySensor::counts_per_revolution`.
    substeps: Py<PyAny>,
    controller: String,
    compensation: String,
    friction_from_reference: bool,
    ranges: PyRanges,
    low_speed: String,
    demand_band: Option<f64>,
    adaptation: Option<PyAdaptation>,
}

#[derive(FromPyObject)]
struct PyAdaptation {
    memory: f64,
    band: Option<f64>,
    speed: f64,
}

/// A `ValueError` naming the parameter and its allowed range.
pub fn value_error(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn unknown(parameter: &str, value: &str, allowed: &str) -> PyErr {
    PyValueError::new_err(format!(
        "{parameter} = {value:?} is not known: must be one of {allowed}"
    ))
}

/// A friction law whose numbers [`crate::resolve::apply`] fills in.
const UNSET: DirectionFriction = DirectionFriction {
    coulomb: f64::NAN,
    breakaway: f64::NAN,
    viscous: f64::NAN,
};

impl PyFriction {
    /// `group` is `"friction"` or `"friction_model"`, for messages.
    fn params(&self, group: &str) -> PyResult<FrictionParams> {
        let lugre = match self.model.as_str() {
            "static" => None,
            "lugre" => {
                let missing = |field: &str| {
                    PyValueError::new_err(format!(
                        "{group}.{field} = None is out of range: must be given (finite and > 0) \
                         for model=\"lugre\""
                    ))
                };
                Some(Lugre {
                    bristle_stiffness: self
                        .bristle_stiffness
                        .ok_or_else(|| missing("bristle_stiffness"))?,
                    bristle_damping: self
                        .bristle_damping
                        .ok_or_else(|| missing("bristle_damping"))?,
                })
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "{group}.model = {other:?} is not known: must be one of \"static\", \"lugre\""
                )))
            }
        };
        Ok(FrictionParams {
            positive: UNSET,
            negative: UNSET,
            stribeck_velocity: f64::NAN,
            stribeck_exponent: f64::NAN,
            lugre,
        })
    }
}

/// Everything a run needs, in core types.
#[derive(Clone)]
pub struct Parsed {
    pub motor: MotorParams,
    pub sensor: SensorParams,
    pub controller: ControllerParams,
    pub ts: f64,
    pub substeps: u32,
    /// `Config.ranges`: (speed rad/s, position rad).
    pub ranges: (f64, f64),
    /// The config's numbers before their defaults (for per-motor overrides).
    pub raw: Raw,
}

/// A Python int as a `u32`, or a `ValueError` naming `parameter` and `allowed`.
fn integer(value: &Py<PyAny>, py: Python<'_>, parameter: &str, allowed: &str) -> PyResult<u32> {
    let value = value.bind(py);
    value.extract::<u32>().map_err(|_| {
        PyValueError::new_err(format!(
            "{parameter} = {value} is out of range: must be {allowed}"
        ))
    })
}

pub fn parse(config: &Bound<'_, PyAny>) -> PyResult<Parsed> {
    let py = config.py();
    let c: PyConfig = config.extract()?;
    let counts = integer(
        &c.sensor.counts_per_revolution,
        py,
        "sensor.counts_per_revolution",
        "an integer in [0, 4294967295] (0: an exact angle)",
    )?;
    let substeps = integer(&c.substeps, py, "substeps", "an integer in [1, 10000]")?;
    let friction = c.friction.params("friction")?;
    let friction_model = match &c.friction_model {
        Some(model) => model.params("friction_model")?,
        None => friction,
    };
    let m = &c.motor;
    let nan = f64::NAN;
    let electrical = match m.electrical.as_str() {
        "ideal" => Electrical::IdealCurrent,
        "lag" => Electrical::CurrentLag { time_constant: nan },
        "voltage" => Electrical::Voltage {
            resistance: nan,
            inductance: nan,
            back_emf_constant: nan,
            current_loop_bandwidth: nan,
            supply_voltage: nan,
        },
        other => {
            return Err(unknown(
                "motor.electrical",
                other,
                "\"ideal\", \"lag\", \"voltage\"",
            ))
        }
    };
    if friction.lugre.is_some() && matches!(electrical, Electrical::Voltage { .. }) {
        return Err(PyValueError::new_err(format!(
            "friction.model = \"lugre\" is not supported with motor.electrical = {:?}: \
             must be \"static\", or the motor must have electrical=\"ideal\" or \"lag\"",
            m.electrical
        )));
    }
    let method = Method::parse(&c.observer.method).ok_or_else(|| {
        unknown(
            "observer.method",
            &c.observer.method,
            &quoted(&Method::NAMES),
        )
    })?;
    let mode = ControlMode::parse(&c.controller)
        .ok_or_else(|| unknown("controller", &c.controller, &quoted(&ControlMode::NAMES)))?;
    let compensation = Compensation::parse(&c.compensation).ok_or_else(|| {
        unknown(
            "compensation",
            &c.compensation,
            &quoted(&Compensation::NAMES),
        )
    })?;
    let low_speed = LowSpeed::parse(&c.low_speed)
        .ok_or_else(|| unknown("low_speed", &c.low_speed, &quoted(&LowSpeed::NAMES)))?;
    let raw = Raw::read(config)?;
    let resolved = raw.resolve(&|_| None);
    let velocity = match c.sensor.velocity.as_str() {
        "ideal" => VelocitySource::Ideal,
        "difference" => VelocitySource::Difference,
        other => {
            return Err(unknown(
                "sensor.velocity",
                other,
                "\"ideal\", \"difference\"",
            ))
        }
    };
    let unset_pid = PidParams {
        kp: nan,
        ki: nan,
        kd: nan,
        derivative_filter: nan,
        integral_limit: nan,
    };
    let mut motor = MotorParams {
        inertia: nan,
        torque_constant: nan,
        electrical,
        friction,
    };
    let mut controller = ControllerParams {
        mode,
        compensation,
        velocity_pid: unset_pid,
        position_pid: unset_pid,
        observer: ObserverParams {
            nominal_inertia: nan,
            nominal_torque_constant: nan,
            cutoff: nan,
            method,
        },
        reaction_cutoff: None,
        friction_model,
        zero_speed_band: nan,
        friction_from_reference: c.friction_from_reference,
        low_speed,
        demand_band: c.demand_band,
        adaptation: None,
        current_limit: nan,
        speed_limit: nan,
    };
    resolve::apply(&resolved, &mut motor, &mut controller);
    controller.adaptation = c.adaptation.as_ref().map(|a| AdaptationParams {
        memory: a.memory,
        band: a.band.unwrap_or(controller.zero_speed_band),
        speed: a.speed,
    });
    Ok(Parsed {
        motor,
        sensor: SensorParams {
            counts_per_revolution: counts,
            velocity,
            velocity_filter_cutoff: c.sensor.velocity_filter_cutoff.unwrap_or(0.0),
            computation_delay: c.sensor.computation_delay,
        },
        controller,
        ts: c.ts,
        substeps,
        ranges: (c.ranges.speed, c.ranges.position),
        raw,
    })
}

/// The number types a controller can run in.
pub trait Precision: Scalar + Send + Sync {
    /// The units its signals are in for this config.
    fn scaling(parsed: &Parsed) -> PyResult<Scaling>;
}

impl Precision for f64 {
    fn scaling(_: &Parsed) -> PyResult<Scaling> {
        Ok(Scaling::SI)
    }
}

impl Precision for f32 {
    fn scaling(_: &Parsed) -> PyResult<Scaling> {
        Ok(Scaling::SI)
    }
}

impl Precision for Q24 {
    /// Per-unit signals from `Config.ranges` and the current limit.
    fn scaling(parsed: &Parsed) -> PyResult<Scaling> {
        let (speed, position) = parsed.ranges;
        Scaling::from_ranges(
            speed,
            position,
            parsed.controller.current_limit,
            parsed.controller.observer.nominal_torque_constant,
        )
        .map_err(value_error)
    }
}

impl Parsed {
    pub fn controller<T: Precision>(&self) -> PyResult<ControllerConfig<T>> {
        ControllerConfig::new_scaled(&self.controller, self.ts, T::scaling(self)?)
            .map_err(value_error)
    }

    pub fn closed_loop<T: Precision>(&self) -> PyResult<ClosedLoopConfig<T>> {
        Ok(ClosedLoopConfig {
            motor: MotorConfig::new(self.motor, self.ts, self.substeps).map_err(value_error)?,
            sensor: SensorConfig::new(&self.sensor, self.ts).map_err(value_error)?,
            controller: self.controller()?,
        })
    }
}

/// A `precision=` argument, parsed once: which number type the controllers run in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PrecisionName {
    /// `"f64"`.
    F64,
    /// `"f32"`.
    F32,
    /// `"q"`: Q7.24 fixed point.
    Q,
}

impl PrecisionName {
    /// Every name, in the order of the variants (`_native.PRECISIONS`).
    pub const NAMES: [&'static str; 3] = ["f64", "f32", "q"];

    /// The precision of `name`, or the `ValueError` listing the allowed names.
    pub fn parse(name: &str) -> PyResult<Self> {
        match name {
            "f64" => Ok(Self::F64),
            "f32" => Ok(Self::F32),
            "q" => Ok(Self::Q),
            other => Err(unknown("precision", other, &quoted(&Self::NAMES))),
        }
    }
}

/// `"a", "b", "c"`: the allowed names of a message.
pub fn quoted(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    quoted.join(", ")
}
