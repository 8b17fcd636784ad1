//! Reads the Python dataclasses (`stribeck.Config` and its parts) into core parameters.
//!
//! Python has already checked the types (`__post_init__`); the core checks the
//! ranges. Here only the mode strings are parsed.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use stribeck_core::{
    AdaptationParams, ClosedLoopConfig, Compensation, ConfigError, ControlMode, ControllerConfig,
    ControllerParams, DirectionFriction, Electrical, FrictionParams, LowSpeed, Lugre, Method,
    MotorConfig, MotorParams, ObserverParams, PidParams, Scalar, Scaling, SensorConfig,
    SensorParams, VelocitySource, Q24,
};

#[derive(FromPyObject)]
struct PyMotor {
    inertia: f64,
    torque_constant: f64,
    electrical: String,
    current_time_constant: f64,
    resistance: f64,
    inductance: f64,
    back_emf_constant: Option<f64>,
    current_loop_bandwidth: f64,
    supply_voltage: Option<f64>,
}

#[derive(FromPyObject)]
struct PyFriction {
    coulomb: f64,
    viscous: f64,
    #[pyo3(attribute("static"))]
    static_: Option<f64>,
    stribeck_velocity: f64,
    stribeck_exponent: f64,
    coulomb_negative: Option<f64>,
    viscous_negative: Option<f64>,
    static_negative: Option<f64>,
    zero_speed_band: f64,
    model: String,
    bristle_stiffness: Option<f64>,
    bristle_damping: Option<f64>,
}

#[derive(FromPyObject)]
struct PyObserver {
    cutoff: f64,
    reaction_cutoff: Option<f64>,
    method: String,
    nominal_inertia: Option<f64>,
    nominal_torque_constant: Option<f64>,
}

#[derive(FromPyObject)]
struct PyPid {
    kp: f64,
    ki: f64,
    kd: f64,
    derivative_filter: f64,
    integral_limit: Option<f64>,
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
    velocity_pid: PyPid,
    position_pid: PyPid,
    sensor: PySensor,
    ts: f64,
    /// Any Python int, as `PySensor::counts_per_revolution`.
    substeps: Py<PyAny>,
    controller: String,
    compensation: String,
    current_limit: Option<f64>,
    speed_limit: Option<f64>,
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

impl PyFriction {
    /// `group` is `"friction"` or `"friction_model"`, for messages.
    fn params(&self, group: &str) -> PyResult<(FrictionParams, f64)> {
        let positive = DirectionFriction {
            coulomb: self.coulomb,
            breakaway: self.static_.unwrap_or(self.coulomb),
            viscous: self.viscous,
        };
        let coulomb_negative = self.coulomb_negative.unwrap_or(self.coulomb);
        let negative = DirectionFriction {
            coulomb: coulomb_negative,
            breakaway: self
                .static_negative
                .or(self.static_)
                .unwrap_or(coulomb_negative),
            viscous: self.viscous_negative.unwrap_or(self.viscous),
        };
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
        let params = FrictionParams {
            positive,
            negative,
            stribeck_velocity: self.stribeck_velocity,
            stribeck_exponent: self.stribeck_exponent,
            lugre,
        };
        Ok((params, self.zero_speed_band))
    }
}

impl PyPid {
    fn params(&self) -> PidParams {
        PidParams {
            kp: self.kp,
            ki: self.ki,
            kd: self.kd,
            derivative_filter: self.derivative_filter,
            integral_limit: self.integral_limit.unwrap_or(f64::INFINITY),
        }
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
    let (friction, _) = c.friction.params("friction")?;
    let (friction_model, zero_speed_band) = match &c.friction_model {
        Some(model) => model.params("friction_model")?,
        None => c.friction.params("friction")?,
    };
    let m = &c.motor;
    let electrical = match m.electrical.as_str() {
        "ideal" => Electrical::IdealCurrent,
        "lag" => Electrical::CurrentLag {
            time_constant: m.current_time_constant,
        },
        "voltage" => Electrical::Voltage {
            resistance: m.resistance,
            inductance: m.inductance,
            back_emf_constant: m.back_emf_constant.unwrap_or(m.torque_constant),
            current_loop_bandwidth: m.current_loop_bandwidth,
            supply_voltage: m.supply_voltage.unwrap_or(f64::INFINITY),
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
            "\"zoh\", \"bilinear\", \"backward_diff\"",
        )
    })?;
    let mode = ControlMode::parse(&c.controller).ok_or_else(|| {
        unknown(
            "controller",
            &c.controller,
            "\"none\", \"velocity\", \"position\"",
        )
    })?;
    let compensation = Compensation::parse(&c.compensation).ok_or_else(|| {
        unknown(
            "compensation",
            &c.compensation,
            "\"none\", \"model\", \"dob\", \"dob_rtob\", \"lugre\"",
        )
    })?;
    let low_speed = LowSpeed::parse(&c.low_speed).ok_or_else(|| {
        unknown(
            "low_speed",
            &c.low_speed,
            "\"ramp\", \"reference\", \"demand\"",
        )
    })?;
    let adaptation = c.adaptation.as_ref().map(|a| AdaptationParams {
        memory: a.memory,
        band: a.band.unwrap_or(zero_speed_band),
        speed: a.speed,
    });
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
    let observer = ObserverParams {
        nominal_inertia: c.observer.nominal_inertia.unwrap_or(m.inertia),
        nominal_torque_constant: c
            .observer
            .nominal_torque_constant
            .unwrap_or(m.torque_constant),
        cutoff: c.observer.cutoff,
        method,
    };
    Ok(Parsed {
        motor: MotorParams {
            inertia: m.inertia,
            torque_constant: m.torque_constant,
            electrical,
            friction,
        },
        sensor: SensorParams {
            counts_per_revolution: counts,
            velocity,
            velocity_filter_cutoff: c.sensor.velocity_filter_cutoff.unwrap_or(0.0),
            computation_delay: c.sensor.computation_delay,
        },
        controller: ControllerParams {
            mode,
            compensation,
            velocity_pid: c.velocity_pid.params(),
            position_pid: c.position_pid.params(),
            observer,
            reaction_cutoff: c.observer.reaction_cutoff.unwrap_or(c.observer.cutoff),
            friction_model,
            zero_speed_band,
            friction_from_reference: c.friction_from_reference,
            low_speed,
            demand_band: c.demand_band,
            adaptation,
            current_limit: c.current_limit.unwrap_or(f64::INFINITY),
            speed_limit: c.speed_limit.unwrap_or(f64::INFINITY),
        },
        ts: c.ts,
        substeps,
        ranges: (c.ranges.speed, c.ranges.position),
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
