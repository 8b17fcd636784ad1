//! The Rust twins of the Python presets, for the tests that hold the two
//! equal (the presets are written once per language: the core cannot import
//! Python, and the Python docs spell each value out).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use stribeck_core::presets::{table1_controller, table1_motor, SUBSTEPS, TS};
use stribeck_core::{Compensation, ControlMode};

use crate::config::parse;

/// Where `config` (the Python `presets.paper_table1()`, or any config) differs
/// from the core's Table I (`table1_motor`, `table1_controller` in its mode
/// and compensation, `TS`, `SUBSTEPS`): one line per differing part, both
/// values shown; empty when they agree exactly. Compared after the Python
/// defaults are resolved, as a run would see them.
#[pyfunction]
pub fn table1_differences(config: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let parsed = parse(config)?;
    let (python, rust) = (
        &parsed.controller,
        table1_controller(ControlMode::None, Compensation::DobRtob),
    );
    let mut out = Vec::new();
    let mut differ = |name: &str, a: String, b: String| {
        if a != b {
            out.push(format!("{name}: Python {a}, Rust {b}"));
        }
    };
    macro_rules! compare {
        ($($name:literal => $a:expr, $b:expr;)*) => {
            $(differ($name, format!("{:?}", $a), format!("{:?}", $b));)*
        };
    }
    compare! {
        "motor" => parsed.motor, table1_motor();
        "ts" => parsed.ts, TS;
        "substeps" => parsed.substeps, SUBSTEPS;
        "controller" => python.mode, rust.mode;
        "compensation" => python.compensation, rust.compensation;
        "velocity_pid" => python.velocity_pid, rust.velocity_pid;
        "position_pid" => python.position_pid, rust.position_pid;
        "observer" => python.observer, rust.observer;
        "observer.reaction_cutoff" => python.reaction_cutoff, rust.reaction_cutoff;
        "friction_model" => python.friction_model, rust.friction_model;
        "friction.zero_speed_band" => python.zero_speed_band, rust.zero_speed_band;
        "friction_from_reference" => python.friction_from_reference, rust.friction_from_reference;
        "low_speed" => python.low_speed, rust.low_speed;
        "demand_band" => python.demand_band, rust.demand_band;
        "adaptation" => python.adaptation, rust.adaptation;
        "current_limit" => python.current_limit, rust.current_limit;
        "speed_limit" => python.speed_limit, rust.speed_limit;
    }
    Ok(out)
}

/// The Rust twin of `presets.lugre_table1()`'s friction (for the test that
/// the two agree), in the names of `stribeck.Friction`.
#[pyfunction]
pub fn lugre_table1_friction(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let f = stribeck_core::presets::lugre_table1_friction();
    let out = PyDict::new(py);
    out.set_item("coulomb", f.positive.coulomb)?;
    out.set_item("static", f.positive.breakaway)?;
    out.set_item("viscous", f.positive.viscous)?;
    out.set_item("coulomb_negative", f.negative.coulomb)?;
    out.set_item("static_negative", f.negative.breakaway)?;
    out.set_item("viscous_negative", f.negative.viscous)?;
    out.set_item("stribeck_velocity", f.stribeck_velocity)?;
    out.set_item("stribeck_exponent", f.stribeck_exponent)?;
    if let Some(l) = f.lugre {
        out.set_item("bristle_stiffness", l.bristle_stiffness)?;
        out.set_item("bristle_damping", l.bristle_damping)?;
    }
    Ok(out)
}
