//! The defaults of a `stribeck.Config`: which field left `None` follows which
//! other field. Written once, here:
//!
//! - [`crate::config::parse`] builds every run from it;
//! - `simulate_batch` resolves each motor's own config with it, so a
//!   per-motor `motor.inertia` carries the observers' `Jn` along when the
//!   config gives no `observer.nominal_inertia`;
//! - `_native.resolve` hands it to Python (the analysis, the robustness study
//!   and the batch's memory estimate read it).
//!
//! The parameters are those of `stribeck_batch::PARAM_NAMES`, by dotted path.

use std::collections::HashMap;

use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stribeck_batch::params::{FrictionField, MotorField, ObserverField, PidField};
use stribeck_batch::{Overrides, Param, PARAM_NAMES};
use stribeck_core::{ControllerParams, MotorParams};

/// Every parameter of [`PARAM_NAMES`], in its order.
pub fn params() -> Vec<Param> {
    PARAM_NAMES.iter().filter_map(|n| Param::parse(n)).collect()
}

/// The numbers of a config as Python holds them: `None` where a field is left
/// to its default.
#[derive(Clone, Debug)]
pub struct Raw {
    /// Every parameter, in the order of [`PARAM_NAMES`] (parsed once).
    params: Vec<Param>,
    /// By [`Param::index`].
    values: Vec<Option<f64>>,
    /// `Config.friction_model` is given (else the model is the true friction).
    model_given: bool,
    /// `Config.friction.zero_speed_band` (the model's when there is no model).
    friction_band: Option<f64>,
}

/// `obj.a.b` of a dotted path, as a float or `None`.
fn field(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Option<f64>> {
    let mut value = obj.clone();
    for part in path.split('.') {
        value = value.getattr(part)?;
    }
    value.extract()
}

impl Raw {
    /// The numbers of `config` (a `stribeck.Config`, types checked by Python).
    pub fn read(config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let model_given = !config.getattr("friction_model")?.is_none();
        let values = PARAM_NAMES
            .iter()
            .filter_map(|n| Param::parse(n).map(|p| (p, *n)))
            .map(|(p, name)| {
                let own_group = !matches!(p, Param::FrictionModel(_) | Param::ZeroSpeedBand);
                let value = if own_group || model_given {
                    field(config, name)?
                } else {
                    None
                };
                Ok(value)
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            params: params(),
            values,
            model_given,
            friction_band: field(config, "friction.zero_speed_band")?,
        })
    }

    /// The field of `p` with `over` replacing fields (a motor's overrides);
    /// without a model, `friction_model.*` reads the (overridden) friction.
    pub fn get(&self, p: Param, over: &impl Fn(Param) -> Option<f64>) -> Option<f64> {
        if let Some(v) = over(p) {
            return Some(v);
        }
        match p {
            Param::FrictionModel(f) if !self.model_given => self.get(Param::Friction(f), over),
            Param::ZeroSpeedBand if !self.model_given => self.friction_band,
            _ => self.values.get(p.index()).copied().flatten(),
        }
    }

    /// Every parameter resolved, with `over` replacing fields.
    pub fn resolve(&self, over: &impl Fn(Param) -> Option<f64>) -> Vec<(Param, Option<f64>)> {
        let raw = |p: Param| self.get(p, over);
        self.params
            .iter()
            .map(|&p| (p, resolved(p, &raw)))
            .collect()
    }
}

/// The value `p` takes in a run, from the raw fields `raw`. `None` only for
/// `observer.reaction_cutoff` (the RTOB shares the DOB's cutoff and filter)
/// and for a field the config lacks.
pub fn resolved(p: Param, raw: &impl Fn(Param) -> Option<f64>) -> Option<f64> {
    use MotorField::{BackEmfConstant, Inertia, SupplyVoltage, TorqueConstant};
    let unlimited = || Some(f64::INFINITY);
    match p {
        Param::Motor(BackEmfConstant) => raw(p).or_else(|| raw(Param::Motor(TorqueConstant))),
        Param::Motor(SupplyVoltage)
        | Param::CurrentLimit
        | Param::SpeedLimit
        | Param::VelocityPid(PidField::IntegralLimit)
        | Param::PositionPid(PidField::IntegralLimit) => raw(p).or_else(unlimited),
        Param::Friction(f) => friction(f, &|f| raw(Param::Friction(f))),
        Param::FrictionModel(f) => friction(f, &|f| raw(Param::FrictionModel(f))),
        Param::Observer(ObserverField::NominalInertia) => {
            raw(p).or_else(|| raw(Param::Motor(Inertia)))
        }
        Param::Observer(ObserverField::NominalTorqueConstant) => {
            raw(p).or_else(|| raw(Param::Motor(TorqueConstant)))
        }
        _ => raw(p),
    }
}

/// A friction law's field: the negative direction follows the positive one,
/// the breakaway torque the Coulomb torque.
fn friction(f: FrictionField, raw: &impl Fn(FrictionField) -> Option<f64>) -> Option<f64> {
    use FrictionField::*;
    match f {
        Static => raw(Static).or_else(|| raw(Coulomb)),
        CoulombNegative => raw(CoulombNegative).or_else(|| raw(Coulomb)),
        StaticNegative => raw(StaticNegative)
            .or_else(|| raw(Static))
            .or_else(|| friction(CoulombNegative, raw)),
        ViscousNegative => raw(ViscousNegative).or_else(|| raw(Viscous)),
        _ => raw(f),
    }
}

/// Sets the resolved values in a motor's and a controller's parameters (a
/// missing value as NaN, which the core refuses naming the parameter).
pub fn apply(
    resolved: &[(Param, Option<f64>)],
    motor: &mut MotorParams,
    controller: &mut ControllerParams,
) {
    for &(p, value) in resolved {
        match (p, value) {
            (Param::Observer(ObserverField::ReactionCutoff), None) => {
                controller.reaction_cutoff = None
            }
            (p, v) => p.apply(motor, controller, v.unwrap_or(f64::NAN)),
        }
    }
}

/// `_native.resolve(config, params=None, motors=None)`: every parameter's value in a run.
///
/// `params` replaces config fields as in `simulate_batch` (a float, or one
/// value per motor of `motors`, default the first array's length); a parameter that follows an array of `params` is an
/// array too, the others are floats. `observer.reaction_cutoff` is the
/// RTOB's cutoff, the DOB's when the config leaves it `None`.
#[pyfunction]
#[pyo3(signature = (config, params = None, motors = None))]
pub fn resolve<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    params: Option<&Bound<'py, PyDict>>,
    motors: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let raw = Raw::read(config)?;
    let mut columns: Vec<(String, Vec<f64>)> = Vec::new();
    let mut constants: HashMap<String, f64> = HashMap::new();
    for (name, value) in params.into_iter().flat_map(|d| d.iter()) {
        let name: String = name.extract()?;
        if value.extract::<PyReadonlyArray1<'_, f64>>().is_ok() {
            let values = crate::owned(&format!("params[{name:?}]"), &value)?;
            columns.push((name, values));
        } else {
            constants.insert(name, value.extract::<f64>()?);
        }
    }
    // Without arrays every motor resolves alike: one stands for them all.
    let motors = match columns.first() {
        Some((_, v)) => motors.unwrap_or(v.len()),
        None => 1,
    };
    let broadcast: Vec<(String, Vec<f64>)> = constants
        .into_iter()
        .map(|(n, v)| (n, vec![v; motors]))
        .collect();
    let mut overrides = Overrides::new();
    let mut varying = Overrides::new();
    let nan = vec![f64::NAN; motors];
    for (name, values) in broadcast.iter().chain(&columns) {
        overrides
            .push(name, values, motors)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    for (name, _) in &columns {
        varying
            .push(name, &nan, motors)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    // A parameter varies when it follows an array: resolution only picks
    // fields, so one that follows a NaN override is NaN.
    let marked = raw.resolve(&|p| {
        overrides
            .value(0, p)
            .map(|v| varying.value(0, p).unwrap_or(v))
    });
    let out = PyDict::new(py);
    for (j, (p, mark)) in marked.iter().enumerate() {
        let name = PARAM_NAMES.get(j).copied().unwrap_or("?");
        // Motor m's value alone (never a table of every motor's parameters).
        let value = |m: usize| {
            let field = |q: Param| raw.get(q, &|q| overrides.value(m, q));
            match p {
                Param::Observer(ObserverField::ReactionCutoff) => {
                    resolved(*p, &field).or_else(|| field(Param::Observer(ObserverField::Cutoff)))
                }
                _ => resolved(*p, &field),
            }
        };
        if mark.is_some_and(f64::is_nan) || (mark.is_none() && varies_with_cutoff(*p, &varying)) {
            let column: Vec<f64> = (0..motors).map(|m| value(m).unwrap_or(f64::NAN)).collect();
            out.set_item(name, column.into_pyarray(py))?;
        } else {
            out.set_item(name, value(0))?;
        }
    }
    Ok(out)
}

/// `observer.reaction_cutoff` left `None` follows `observer.cutoff`.
fn varies_with_cutoff(p: Param, varying: &Overrides<'_>) -> bool {
    p == Param::Observer(ObserverField::ReactionCutoff)
        && varying
            .value(0, Param::Observer(ObserverField::Cutoff))
            .is_some()
}
