//! Per-motor parameters: one named parameter, one value per motor.
//!
//! Names are the dotted paths of the Python `stribeck.Config`
//! (`"motor.inertia"`, `"friction.coulomb"`, `"observer.cutoff"`, ...). Each
//! names the *resolved* value a run uses: `"friction.static"` is the positive
//! breakaway torque, `"observer.nominal_inertia"` the `Jn` the observers use,
//! whatever the config left to defaults. Whether one parameter follows
//! another (e.g. `Jn = J` when the config gives no nominal inertia) is decided
//! by the caller, which then overrides both (the Python binding resolves
//! those defaults per motor: `crates/stribeck-py/src/resolve.rs`).
//!
//! Parameters of the electrical model that the config's model does not use
//! (the armature resistance of an ideal current source, say) are ignored, as
//! a single run ignores them.

use stribeck_core::{ControllerParams, DirectionFriction, Electrical, FrictionParams, MotorParams};

/// A parameter that can differ from motor to motor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// `motor.*`: the plant's motor.
    Motor(MotorField),
    /// `friction.*`: the plant's true friction.
    Friction(FrictionField),
    /// `friction_model.*`: the controller's friction model `F_hat`.
    FrictionModel(FrictionField),
    /// `friction_model.zero_speed_band`, rad/s.
    ZeroSpeedBand,
    /// `observer.*`.
    Observer(ObserverField),
    /// `velocity_pid.*`.
    VelocityPid(PidField),
    /// `position_pid.*`.
    PositionPid(PidField),
    /// `current_limit`, A.
    CurrentLimit,
    /// `speed_limit`, rad/s.
    SpeedLimit,
}

/// A field of the motor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotorField {
    /// `J`, kg*m^2.
    Inertia,
    /// `Kt`, N*m/A.
    TorqueConstant,
    /// Current-loop time constant, s (`"lag"`).
    CurrentTimeConstant,
    /// `R`, ohm (`"voltage"`).
    Resistance,
    /// `L`, H (`"voltage"`).
    Inductance,
    /// `Ke`, V*s/rad (`"voltage"`).
    BackEmfConstant,
    /// Current-loop bandwidth, rad/s (`"voltage"`).
    CurrentLoopBandwidth,
    /// Supply voltage, V (`"voltage"`).
    SupplyVoltage,
}

/// A field of a friction law (per direction where it applies).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionField {
    /// Coulomb `Tc`, N*m, `omega > 0`.
    Coulomb,
    /// Breakaway `Ts`, N*m, `omega > 0`.
    Static,
    /// Viscous `B`, N*m*s/rad, `omega > 0`.
    Viscous,
    /// The same three for `omega < 0`.
    CoulombNegative,
    /// Breakaway, `omega < 0`.
    StaticNegative,
    /// Viscous, `omega < 0`.
    ViscousNegative,
    /// `omega_s`, rad/s.
    StribeckVelocity,
    /// `delta`.
    StribeckExponent,
}

/// A field of the observers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObserverField {
    /// DOB cutoff, rad/s.
    Cutoff,
    /// RTOB cutoff, rad/s.
    ReactionCutoff,
    /// `Jn`, kg*m^2.
    NominalInertia,
    /// `Ktn`, N*m/A.
    NominalTorqueConstant,
}

/// A field of a PID.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PidField {
    /// `kp`.
    Kp,
    /// `ki`, 1/s.
    Ki,
    /// `kd`, s.
    Kd,
    /// Derivative filter, s.
    DerivativeFilter,
    /// Integral limit (output units).
    IntegralLimit,
}

const FRICTION_FIELDS: [(&str, FrictionField); 8] = [
    ("coulomb", FrictionField::Coulomb),
    ("static", FrictionField::Static),
    ("viscous", FrictionField::Viscous),
    ("coulomb_negative", FrictionField::CoulombNegative),
    ("static_negative", FrictionField::StaticNegative),
    ("viscous_negative", FrictionField::ViscousNegative),
    ("stribeck_velocity", FrictionField::StribeckVelocity),
    ("stribeck_exponent", FrictionField::StribeckExponent),
];

const PID_FIELDS: [(&str, PidField); 5] = [
    ("kp", PidField::Kp),
    ("ki", PidField::Ki),
    ("kd", PidField::Kd),
    ("derivative_filter", PidField::DerivativeFilter),
    ("integral_limit", PidField::IntegralLimit),
];

/// Every name [`Param::parse`] accepts, in a fixed order.
pub const NAMES: [&str; 41] = [
    "motor.inertia",
    "motor.torque_constant",
    "motor.current_time_constant",
    "motor.resistance",
    "motor.inductance",
    "motor.back_emf_constant",
    "motor.current_loop_bandwidth",
    "motor.supply_voltage",
    "friction.coulomb",
    "friction.static",
    "friction.viscous",
    "friction.coulomb_negative",
    "friction.static_negative",
    "friction.viscous_negative",
    "friction.stribeck_velocity",
    "friction.stribeck_exponent",
    "friction_model.coulomb",
    "friction_model.static",
    "friction_model.viscous",
    "friction_model.coulomb_negative",
    "friction_model.static_negative",
    "friction_model.viscous_negative",
    "friction_model.stribeck_velocity",
    "friction_model.stribeck_exponent",
    "friction_model.zero_speed_band",
    "observer.cutoff",
    "observer.reaction_cutoff",
    "observer.nominal_inertia",
    "observer.nominal_torque_constant",
    "velocity_pid.kp",
    "velocity_pid.ki",
    "velocity_pid.kd",
    "velocity_pid.derivative_filter",
    "velocity_pid.integral_limit",
    "position_pid.kp",
    "position_pid.ki",
    "position_pid.kd",
    "position_pid.derivative_filter",
    "position_pid.integral_limit",
    "current_limit",
    "speed_limit",
];

fn lookup<F: Copy>(table: &[(&str, F)], name: &str) -> Option<F> {
    table.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
}

impl Param {
    /// The parameter of a dotted name (one of [`NAMES`]).
    pub fn parse(name: &str) -> Option<Self> {
        // a top-level field has no group: ".current_limit" is no name
        let Some((group, field)) = name.split_once('.') else {
            return match name {
                "current_limit" => Some(Self::CurrentLimit),
                "speed_limit" => Some(Self::SpeedLimit),
                _ => None,
            };
        };
        match group {
            "motor" => {
                use MotorField::*;
                let table = [
                    ("inertia", Inertia),
                    ("torque_constant", TorqueConstant),
                    ("current_time_constant", CurrentTimeConstant),
                    ("resistance", Resistance),
                    ("inductance", Inductance),
                    ("back_emf_constant", BackEmfConstant),
                    ("current_loop_bandwidth", CurrentLoopBandwidth),
                    ("supply_voltage", SupplyVoltage),
                ];
                lookup(&table, field).map(Self::Motor)
            }
            "friction" => lookup(&FRICTION_FIELDS, field).map(Self::Friction),
            "friction_model" if field == "zero_speed_band" => Some(Self::ZeroSpeedBand),
            "friction_model" => lookup(&FRICTION_FIELDS, field).map(Self::FrictionModel),
            "observer" => {
                use ObserverField::*;
                let table = [
                    ("cutoff", Cutoff),
                    ("reaction_cutoff", ReactionCutoff),
                    ("nominal_inertia", NominalInertia),
                    ("nominal_torque_constant", NominalTorqueConstant),
                ];
                lookup(&table, field).map(Self::Observer)
            }
            "velocity_pid" => lookup(&PID_FIELDS, field).map(Self::VelocityPid),
            "position_pid" => lookup(&PID_FIELDS, field).map(Self::PositionPid),
            _ => None,
        }
    }

    /// The parameter's position in [`NAMES`] (the field enums list their
    /// variants in that order; a test holds them to it).
    pub fn index(self) -> usize {
        match self {
            Self::Motor(f) => f as usize,
            Self::Friction(f) => 8 + f as usize,
            Self::FrictionModel(f) => 16 + f as usize,
            Self::ZeroSpeedBand => 24,
            Self::Observer(f) => 25 + f as usize,
            Self::VelocityPid(f) => 29 + f as usize,
            Self::PositionPid(f) => 34 + f as usize,
            Self::CurrentLimit => 39,
            Self::SpeedLimit => 40,
        }
    }

    /// Whether the parameter belongs to the plant (else to the controller).
    pub fn is_plant(self) -> bool {
        matches!(self, Self::Motor(_) | Self::Friction(_))
    }

    /// Sets the parameter to `value` in a motor's and a controller's parameters.
    pub fn apply(self, motor: &mut MotorParams, controller: &mut ControllerParams, value: f64) {
        match self {
            Self::Motor(f) => set_motor(motor, f, value),
            Self::Friction(f) => set_friction(&mut motor.friction, f, value),
            Self::FrictionModel(f) => set_friction(&mut controller.friction_model, f, value),
            Self::ZeroSpeedBand => controller.zero_speed_band = value,
            Self::Observer(f) => match f {
                ObserverField::Cutoff => controller.observer.cutoff = value,
                ObserverField::ReactionCutoff => controller.reaction_cutoff = Some(value),
                ObserverField::NominalInertia => controller.observer.nominal_inertia = value,
                ObserverField::NominalTorqueConstant => {
                    controller.observer.nominal_torque_constant = value
                }
            },
            Self::VelocityPid(f) => set_pid(&mut controller.velocity_pid, f, value),
            Self::PositionPid(f) => set_pid(&mut controller.position_pid, f, value),
            Self::CurrentLimit => controller.current_limit = value,
            Self::SpeedLimit => controller.speed_limit = value,
        }
    }
}

fn set_motor(motor: &mut MotorParams, field: MotorField, value: f64) {
    use MotorField::*;
    match (field, &mut motor.electrical) {
        (Inertia, _) => motor.inertia = value,
        (TorqueConstant, _) => motor.torque_constant = value,
        (CurrentTimeConstant, Electrical::CurrentLag { time_constant }) => *time_constant = value,
        (Resistance, Electrical::Voltage { resistance, .. }) => *resistance = value,
        (Inductance, Electrical::Voltage { inductance, .. }) => *inductance = value,
        (
            BackEmfConstant,
            Electrical::Voltage {
                back_emf_constant, ..
            },
        ) => *back_emf_constant = value,
        (
            CurrentLoopBandwidth,
            Electrical::Voltage {
                current_loop_bandwidth,
                ..
            },
        ) => *current_loop_bandwidth = value,
        (SupplyVoltage, Electrical::Voltage { supply_voltage, .. }) => *supply_voltage = value,
        _ => {} // not used by this electrical model
    }
}

fn set_friction(friction: &mut FrictionParams, field: FrictionField, value: f64) {
    use FrictionField::*;
    let (d, which): (&mut DirectionFriction, _) = match field {
        Coulomb | Static | Viscous => (&mut friction.positive, field),
        CoulombNegative => (&mut friction.negative, Coulomb),
        StaticNegative => (&mut friction.negative, Static),
        ViscousNegative => (&mut friction.negative, Viscous),
        StribeckVelocity => return friction.stribeck_velocity = value,
        StribeckExponent => return friction.stribeck_exponent = value,
    };
    match which {
        Coulomb => d.coulomb = value,
        Static => d.breakaway = value,
        _ => d.viscous = value,
    }
}

fn set_pid(pid: &mut stribeck_core::PidParams, field: PidField, value: f64) {
    match field {
        PidField::Kp => pid.kp = value,
        PidField::Ki => pid.ki = value,
        PidField::Kd => pid.kd = value,
        PidField::DerivativeFilter => pid.derivative_filter = value,
        PidField::IntegralLimit => pid.integral_limit = value,
    }
}

/// Named parameters with one value per motor, borrowed from the caller.
#[derive(Clone, Debug, Default)]
pub struct Overrides<'a> {
    entries: Vec<(Param, &'a [f64])>,
}

/// Why a parameter cannot be overridden.
#[derive(Clone, Debug, PartialEq)]
pub enum OverrideError {
    /// Not one of [`NAMES`].
    Unknown(String),
    /// Not one value per motor.
    Length {
        /// The parameter.
        name: String,
        /// Values given.
        len: usize,
        /// Motors.
        motors: usize,
    },
}

impl core::fmt::Display for OverrideError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Unknown(name) => write!(
                f,
                "params has an unknown parameter {name:?}: must be one of {}",
                NAMES.join(", ")
            ),
            Self::Length { name, len, motors } => write!(
                f,
                "params[{name:?}] has {len} values: must have one per motor ({motors})"
            ),
        }
    }
}

impl std::error::Error for OverrideError {}

impl<'a> Overrides<'a> {
    /// No overrides.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `name` with `values[m]` for motor `m`; `values` must have `motors` values.
    pub fn push(
        &mut self,
        name: &str,
        values: &'a [f64],
        motors: usize,
    ) -> Result<(), OverrideError> {
        let param = Param::parse(name).ok_or_else(|| OverrideError::Unknown(name.into()))?;
        if values.len() != motors {
            return Err(OverrideError::Length {
                name: name.into(),
                len: values.len(),
                motors,
            });
        }
        self.entries.push((param, values));
        Ok(())
    }

    /// Whether nothing is overridden.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Motor `m`'s value of `param`, if it is overridden (the last push wins, as in [`Self::apply`]).
    pub fn value(&self, m: usize, param: Param) -> Option<f64> {
        let (_, values) = self.entries.iter().rev().find(|(p, _)| *p == param)?;
        values.get(m).copied()
    }

    /// Whether any plant parameter varies (else the nominal plant can be shared).
    pub fn touches_plant(&self) -> bool {
        self.entries.iter().any(|(p, _)| p.is_plant())
    }

    /// Whether any controller parameter varies.
    pub fn touches_controller(&self) -> bool {
        self.entries.iter().any(|(p, _)| !p.is_plant())
    }

    /// Sets every parameter to its value for motor `m` (in the order pushed).
    pub fn apply(&self, m: usize, motor: &mut MotorParams, controller: &mut ControllerParams) {
        for (param, values) in &self.entries {
            if let Some(&v) = values.get(m) {
                param.apply(motor, controller, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_and_nothing_else() {
        for (k, name) in NAMES.iter().enumerate() {
            assert_eq!(Param::parse(name).map(Param::index), Some(k), "{name}");
        }
        for bad in [
            "motor",
            "motor.",
            "friction.zero_speed_band",
            "sensor.seed",
            "",
            "ts",
            // the fuzzer's find: a top-level name behind an empty group
            ".current_limit",
            ".speed_limit",
        ] {
            assert!(Param::parse(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn a_motor_reads_the_last_value_pushed() {
        let (first, second) = ([1.0, 2.0], [3.0, 4.0]);
        let mut o = Overrides::new();
        assert!(o.is_empty());
        o.push("motor.inertia", &first, 2).unwrap();
        o.push("motor.inertia", &second, 2).unwrap();
        let inertia = Param::parse("motor.inertia").unwrap();
        assert_eq!(o.value(1, inertia), Some(4.0));
        assert_eq!(o.value(2, inertia), None, "no motor 2");
        assert_eq!(o.value(0, Param::CurrentLimit), None);
        assert!(!o.is_empty());
    }

    #[test]
    fn unknown_names_list_the_allowed_ones() {
        let mut o = Overrides::new();
        let e = o.push("motor.mass", &[1.0], 1).unwrap_err().to_string();
        assert!(e.contains("motor.mass") && e.contains("motor.inertia, motor.torque_constant"));
        let e = o.push("motor.inertia", &[1.0], 2).unwrap_err().to_string();
        assert!(e.contains("1 values") && e.contains("(2)"), "{e}");
    }
}
