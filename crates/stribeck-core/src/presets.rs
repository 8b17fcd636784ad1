//! The paper's Table I, built once: parameters for examples, tests and benchmarks.
//!
//! Every value is in SI units (kg*m^2, N*m/A, N*m, N*m*s/rad, rad/s, A, s).
//! From the table:
//!
//! | quantity | value | constant |
//! |---|---|---|
//! | inertia `J = Jn` | `9.1e-5 kg*m^2` | [`INERTIA`] |
//! | torque constant `Kt = Ktn` | `0.134 N*m/A` | [`TORQUE_CONSTANT`] |
//! | static friction, used as the Coulomb level `Tc` (`Ts = Tc`: no Stribeck peak) | `0.0043119 N*m` | [`COULOMB`] |
//! | viscous friction `B` (`2.1e-6 N*m/rpm`) | `2.00535e-5 N*m*s/rad` | [`VISCOUS`] |
//! | velocity PID `Kp`, `Ki`, `Kd` | `0.001 A/(rad/s)`, `0.0001 A/rad`, `0.00001 A*s/rad` | [`table1_pid`] |
//! | DOB and RTOB cutoff `g` | `200 rad/s` | [`OBSERVER_CUTOFF`] |
//!
//! Assumed, since the paper does not give them:
//!
//! - control period [`TS`] `= 1e-4 s` (10 kHz) with [`SUBSTEPS`] `= 10` plant substeps;
//! - an ideal current source ([`Electrical::IdealCurrent`], the paper's model);
//! - current limit [`CURRENT_LIMIT`] `= 2 A` (about 0.27 N*m, 60 times the friction);
//! - velocity-PID derivative filter `1 ms`, no integral limit;
//! - position PID `Kp = 10 (rad/s)/rad`, nothing else;
//! - zero-speed band of the controller's friction model [`ZERO_SPEED_BAND`] `= 0.1 rad/s`;
//! - observers discretised by zero-order hold ([`Method::Zoh`]);
//! - no speed limit, the friction model equal to the plant's friction,
//!   evaluated at the measured speed.
//!
//! # The Python twin
//!
//! `python/stribeck/presets.py::paper_table1` is the same parameter set for
//! the Python package; the two must agree, and a change to one is a change to
//! the other. What it calls `controller="none"`, `compensation="dob_rtob"`
//! (the free-inertia experiments, Figs. 10-13) is
//! `table1_controller(ControlMode::None, Compensation::DobRtob)` here.
//! [`hardware_realistic_motor`] is the motor of its `hardware_realistic()`;
//! [`lugre_table1_motor`] and [`lugre_table1_controller`] are its
//! `lugre_table1()` (a pytest compares [`lugre_table1_friction`] field by field).
//! Both compute `B` from the table's `2.1e-6 N*m/rpm` the same way
//! (`2.1e-6 / (2*pi/60)` = `2.00535e-5 N*m*s/rad`, the same bits).
//!
//! A file that needs other values starts from a preset with struct update
//! syntax:
//!
//! ```
//! use stribeck_core::{presets, Compensation, ControlMode, ControllerParams};
//!
//! let params = ControllerParams {
//!     current_limit: 3.0,
//!     ..presets::table1_controller(ControlMode::Velocity, Compensation::DobRtob)
//! };
//! assert_eq!(params.observer, presets::table1_observer());
//! ```

use core::f64::consts::TAU;

use crate::controller::{Compensation, ControlMode, ControllerParams};
use crate::dob::ObserverParams;
use crate::friction::{DirectionFriction, FrictionParams, Lugre};
use crate::low_speed::LowSpeed;
use crate::lowpass::Method;
use crate::motor::{Electrical, MotorParams};
use crate::pid::PidParams;

/// Rotor inertia `J` (and the observers' nominal `Jn`), kg*m^2.
pub const INERTIA: f64 = 9.1e-5;
/// Torque constant `Kt` (and the observers' nominal `Ktn`), N*m/A.
pub const TORQUE_CONSTANT: f64 = 0.134;
/// Coulomb friction `Tc` (the table's static friction), N*m.
pub const COULOMB: f64 = 0.0043119;
/// Viscous friction `B`, N*m*s/rad (the table's `2.1e-6 N*m/rpm`).
pub const VISCOUS: f64 = 2.1e-6 / (core::f64::consts::TAU / 60.0);
/// Cutoff of the DOB and of the RTOB, rad/s.
pub const OBSERVER_CUTOFF: f64 = 200.0;
/// `omega_eps` of the controller's friction model, rad/s.
pub const ZERO_SPEED_BAND: f64 = 0.1;
/// Current limit of the controller, A.
pub const CURRENT_LIMIT: f64 = 2.0;
/// Control period, s.
pub const TS: f64 = 1e-4;
/// Plant substeps per control period.
pub const SUBSTEPS: u32 = 10;

/// Table I friction: Coulomb [`COULOMB`] + viscous [`VISCOUS`], alike in both
/// directions, breakaway equal to Coulomb.
pub fn table1_friction() -> FrictionParams {
    FrictionParams::coulomb_viscous(COULOMB, VISCOUS)
}

/// Table I motor, [`INERTIA`] and [`TORQUE_CONSTANT`], driven by an ideal
/// current source, with [`table1_friction`].
pub fn table1_motor() -> MotorParams {
    MotorParams {
        inertia: INERTIA,
        torque_constant: TORQUE_CONSTANT,
        electrical: Electrical::IdealCurrent,
        friction: table1_friction(),
    }
}

/// [`table1_motor`] on a voltage-driven armature, as on a real bench:
/// `R = 1.9 ohm`, `L = 0.6 mH`, `Ke = Kt = 0.134 V*s/rad`, a PI current loop
/// of 1 kHz bandwidth (`2*pi*1000 rad/s`) whose output saturates at a 24 V
/// supply. The motor of the Python `presets.hardware_realistic()`.
pub fn hardware_realistic_motor() -> MotorParams {
    MotorParams {
        electrical: Electrical::Voltage {
            resistance: 1.9,
            inductance: 0.6e-3,
            back_emf_constant: TORQUE_CONSTANT,
            current_loop_bandwidth: TAU * 1000.0,
            supply_voltage: 24.0,
        },
        ..table1_motor()
    }
}

/// Breakaway (static) friction of the LuGre preset, N*m (Table I's Coulomb
/// level [`COULOMB`] plus a 50 % Stribeck peak).
pub const LUGRE_STATIC: f64 = 6.5e-3;
/// Stribeck velocity `omega_s` of the LuGre preset, rad/s.
pub const LUGRE_STRIBECK_VELOCITY: f64 = 1.0;
/// Pre-sliding displacement at breakaway `Ts/sigma0` of the LuGre preset, rad.
pub const PRESLIDING_DISPLACEMENT: f64 = 1e-4;
/// Damping ratio of the LuGre preset's bristle mode `sqrt(sigma0/J)`.
pub const BRISTLE_DAMPING_RATIO: f64 = 0.5;

/// Table I's motor with LuGre dynamic friction (the Python
/// `presets.lugre_table1()`; see its docstring for the reasoning):
/// Stribeck law `Tc =` [`COULOMB`], `Ts =` [`LUGRE_STATIC`],
/// `omega_s =` [`LUGRE_STRIBECK_VELOCITY`], `delta = 2`, `B =` [`VISCOUS`],
/// alike both ways; `sigma0 = Ts/`[`PRESLIDING_DISPLACEMENT`] `= 65 N*m/rad`,
/// `sigma1 = 2*`[`BRISTLE_DAMPING_RATIO`]`*sqrt(sigma0*J) = 0.0769 N*m*s/rad`.
pub fn lugre_table1_friction() -> FrictionParams {
    let d = DirectionFriction {
        coulomb: COULOMB,
        breakaway: LUGRE_STATIC,
        viscous: VISCOUS,
    };
    let sigma0 = LUGRE_STATIC / PRESLIDING_DISPLACEMENT;
    FrictionParams {
        positive: d,
        negative: d,
        stribeck_velocity: LUGRE_STRIBECK_VELOCITY,
        stribeck_exponent: 2.0,
        lugre: Some(Lugre {
            bristle_stiffness: sigma0,
            bristle_damping: 2.0 * BRISTLE_DAMPING_RATIO * libm::sqrt(sigma0 * INERTIA),
        }),
    }
}

/// [`table1_motor`] with [`lugre_table1_friction`].
pub fn lugre_table1_motor() -> MotorParams {
    MotorParams {
        friction: lugre_table1_friction(),
        ..table1_motor()
    }
}

/// [`table1_controller`] whose friction model is [`lugre_table1_friction`].
pub fn lugre_table1_controller(mode: ControlMode, compensation: Compensation) -> ControllerParams {
    ControllerParams {
        friction_model: lugre_table1_friction(),
        ..table1_controller(mode, compensation)
    }
}

/// Nominal plant = Table I ([`INERTIA`], [`TORQUE_CONSTANT`]), cutoff
/// [`OBSERVER_CUTOFF`], zero-order hold.
pub fn table1_observer() -> ObserverParams {
    ObserverParams {
        nominal_inertia: INERTIA,
        nominal_torque_constant: TORQUE_CONSTANT,
        cutoff: OBSERVER_CUTOFF,
        method: Method::Zoh,
    }
}

/// Table I velocity PID, rad/s in, A out: `Kp = 0.001 A/(rad/s)`,
/// `Ki = 0.0001 A/rad`, `Kd = 0.00001 A*s/rad`, derivative filter 1 ms, no
/// integral limit.
pub fn table1_pid() -> PidParams {
    PidParams {
        kp: 0.001,
        ki: 0.0001,
        kd: 0.00001,
        derivative_filter: 1e-3,
        integral_limit: f64::INFINITY,
    }
}

/// The Table I controller closing `mode` with `compensation`: velocity PID
/// [`table1_pid`], position PID `Kp = 10 (rad/s)/rad` (nothing else),
/// observers [`table1_observer`] with the RTOB at [`OBSERVER_CUTOFF`] too,
/// friction model [`table1_friction`] with [`ZERO_SPEED_BAND`] evaluated at
/// the measured speed, current limit [`CURRENT_LIMIT`], no speed limit.
pub fn table1_controller(mode: ControlMode, compensation: Compensation) -> ControllerParams {
    ControllerParams {
        mode,
        compensation,
        velocity_pid: table1_pid(),
        position_pid: PidParams {
            kp: 10.0,
            ..PidParams::off()
        },
        observer: table1_observer(),
        reaction_cutoff: None,
        friction_model: table1_friction(),
        zero_speed_band: ZERO_SPEED_BAND,
        friction_from_reference: false,
        low_speed: LowSpeed::Ramp,
        demand_band: None,
        adaptation: None,
        current_limit: CURRENT_LIMIT,
        speed_limit: f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ControllerConfig, MotorConfig, Q24};

    #[test]
    fn every_preset_builds() {
        let motor = MotorConfig::new(table1_motor(), TS, SUBSTEPS);
        assert!(motor.is_ok());
        assert!(MotorConfig::new(hardware_realistic_motor(), TS, SUBSTEPS).is_ok());
        assert!(MotorConfig::new(lugre_table1_motor(), TS, SUBSTEPS).is_ok());
        let lugre = lugre_table1_controller(ControlMode::None, Compensation::DobRtob);
        assert!(ControllerConfig::<f64>::new(&lugre, TS).is_ok());
        for mode in [
            ControlMode::None,
            ControlMode::Velocity,
            ControlMode::Position,
        ] {
            let params = table1_controller(mode, Compensation::DobRtob);
            assert!(ControllerConfig::<f64>::new(&params, TS).is_ok());
            let scaling = crate::Scaling::from_ranges(
                3000.0 * TAU / 60.0,
                100.0 * TAU,
                CURRENT_LIMIT,
                TORQUE_CONSTANT,
            );
            let q = scaling.and_then(|s| ControllerConfig::<Q24>::new_scaled(&params, TS, s));
            assert!(q.is_ok(), "{q:?}");
        }
    }
}
