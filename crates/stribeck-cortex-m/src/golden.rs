//! The golden files, read in place: no allocation, text from `include_bytes!`.
//!
//! The format is the one `tests/golden/regenerate.py` writes and
//! `tests/golden.rs` reads: `key = value` parameter lines (SI units), the
//! line `omega omega_ref`, one input row per period; output files with the
//! column line `current i d tau_dis_hat tau_ext_hat`, raw `i32` bits (Q7.24)
//! or `f32` bit patterns in hex.

use stribeck_core::{
    AdaptationParams, Compensation, ControlMode, ControllerParams, DirectionFriction,
    FrictionParams, LowSpeed, Lugre, Method, ObserverParams, PidParams, Scaling,
};

/// What can be wrong with a golden file.
#[derive(Debug)]
pub enum Bad {
    /// Not UTF-8.
    Text,
    /// A parameter is missing or does not parse.
    Parameter(&'static str),
    /// A data row does not parse.
    Row(usize),
    /// The core refused the config.
    Config(stribeck_core::ConfigError),
}

impl core::fmt::Display for Bad {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Text => write!(f, "a file is not UTF-8"),
            Self::Parameter(key) => write!(f, "parameter {key} is missing or does not parse"),
            Self::Row(k) => write!(f, "row {k} does not parse, or the files differ in length"),
            Self::Config(e) => write!(f, "the config is refused: {e}"),
        }
    }
}

/// One folder of golden vectors.
pub struct Case {
    /// Its name.
    pub name: &'static str,
    /// `inputs.txt`.
    pub inputs: &'static str,
    /// `q24.txt`.
    pub q24: &'static str,
    /// `f32.txt`.
    pub f32: &'static str,
}

/// The text of an included file.
pub fn text(bytes: &'static [u8]) -> Result<&'static str, Bad> {
    core::str::from_utf8(bytes).map_err(|_| Bad::Text)
}

/// A word that names nothing the core knows is a bad parameter.
fn parsed<V>(key: &'static str, value: Option<V>) -> Result<V, Bad> {
    value.ok_or(Bad::Parameter(key))
}

fn data_lines(text: &str) -> impl Iterator<Item = &str> {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
}

impl Case {
    /// The value of parameter `key`, if the file has it.
    fn optional(&self, key: &str) -> Option<&'static str> {
        data_lines(self.inputs)
            .take_while(|l| *l != "omega omega_ref")
            .filter_map(|l| l.split_once('='))
            .find(|(k, _)| k.trim() == key)
            .map(|(_, v)| v.trim())
    }

    fn word(&self, key: &'static str) -> Result<&'static str, Bad> {
        self.optional(key).ok_or(Bad::Parameter(key))
    }

    fn real(&self, key: &'static str) -> Result<f64, Bad> {
        self.word(key)?.parse().map_err(|_| Bad::Parameter(key))
    }

    fn pid(&self, keys: [&'static str; 5]) -> Result<PidParams, Bad> {
        Ok(PidParams {
            kp: self.real(keys[0])?,
            ki: self.real(keys[1])?,
            kd: self.real(keys[2])?,
            derivative_filter: self.real(keys[3])?,
            integral_limit: self.real(keys[4])?,
        })
    }

    /// The controller's parameters and control period, s.
    pub fn params(&self) -> Result<(ControllerParams, f64), Bad> {
        let direction = |c, s, v| -> Result<DirectionFriction, Bad> {
            Ok(DirectionFriction {
                coulomb: self.real(c)?,
                breakaway: self.real(s)?,
                viscous: self.real(v)?,
            })
        };
        let lugre = match self.optional("friction_model.model") {
            Some(_) => Some(Lugre {
                bristle_stiffness: self.real("friction_model.bristle_stiffness")?,
                bristle_damping: self.real("friction_model.bristle_damping")?,
            }),
            None => None,
        };
        let adaptation = match self.optional("adaptation.memory") {
            Some(_) => Some(AdaptationParams {
                memory: self.real("adaptation.memory")?,
                band: self.real("adaptation.band")?,
                speed: self.real("adaptation.speed")?,
            }),
            None => None,
        };
        let demand_band = match self.optional("demand_band") {
            Some(_) => Some(self.real("demand_band")?),
            None => None,
        };
        let params = ControllerParams {
            mode: parsed("controller", ControlMode::parse(self.word("controller")?))?,
            compensation: parsed(
                "compensation",
                Compensation::parse(self.word("compensation")?),
            )?,
            velocity_pid: self.pid([
                "velocity_pid.kp",
                "velocity_pid.ki",
                "velocity_pid.kd",
                "velocity_pid.derivative_filter",
                "velocity_pid.integral_limit",
            ])?,
            position_pid: self.pid([
                "position_pid.kp",
                "position_pid.ki",
                "position_pid.kd",
                "position_pid.derivative_filter",
                "position_pid.integral_limit",
            ])?,
            observer: ObserverParams {
                nominal_inertia: self.real("observer.nominal_inertia")?,
                nominal_torque_constant: self.real("observer.nominal_torque_constant")?,
                cutoff: self.real("observer.cutoff")?,
                method: parsed(
                    "observer.method",
                    Method::parse(self.word("observer.method")?),
                )?,
            },
            // 0: None, the DOB's filter (the file's and the C ABI's encoding)
            reaction_cutoff: Some(self.real("observer.reaction_cutoff")?).filter(|r| *r != 0.0),
            friction_model: FrictionParams {
                positive: direction(
                    "friction_model.coulomb",
                    "friction_model.static",
                    "friction_model.viscous",
                )?,
                negative: direction(
                    "friction_model.coulomb_negative",
                    "friction_model.static_negative",
                    "friction_model.viscous_negative",
                )?,
                stribeck_velocity: self.real("friction_model.stribeck_velocity")?,
                stribeck_exponent: self.real("friction_model.stribeck_exponent")?,
                lugre,
            },
            zero_speed_band: self.real("friction_model.zero_speed_band")?,
            friction_from_reference: self.word("friction_from_reference")? == "true",
            low_speed: parsed(
                "low_speed",
                LowSpeed::parse(self.optional("low_speed").unwrap_or("ramp")),
            )?,
            demand_band,
            adaptation,
            current_limit: self.real("current_limit")?,
            speed_limit: self.real("speed_limit")?,
        };
        Ok((params, self.real("ts")?))
    }

    /// The Q7.24 units, as `precision="q"` builds them.
    pub fn q_scaling(&self) -> Result<Scaling, Bad> {
        Scaling::from_ranges(
            self.real("ranges.speed")?,
            self.real("ranges.position")?,
            self.real("current_limit")?,
            self.real("observer.nominal_torque_constant")?,
        )
        .map_err(Bad::Config)
    }

    /// The `(omega, omega_ref)` rows, rad/s.
    pub fn rows(&self) -> impl Iterator<Item = Result<(f64, f64), Bad>> {
        data_lines(self.inputs)
            .skip_while(|l| *l != "omega omega_ref")
            .skip(1)
            .enumerate()
            .map(|(k, l)| {
                let mut v = l.split_whitespace().map(str::parse::<f64>);
                match (v.next(), v.next()) {
                    (Some(Ok(omega)), Some(Ok(omega_ref))) => Ok((omega, omega_ref)),
                    _ => Err(Bad::Row(k)),
                }
            })
    }
}

/// The rows of an output file as raw bits (`hex`: f32 patterns; else decimal i32).
pub fn outputs(text: &'static str, hex: bool) -> impl Iterator<Item = Result<[u32; 5], Bad>> {
    data_lines(text)
        .skip_while(|l| !l.starts_with("current"))
        .skip(1)
        .enumerate()
        .map(move |(k, l)| {
            let mut row = [0u32; 5];
            let mut values = l.split_whitespace();
            for slot in row.iter_mut() {
                let v = values.next().ok_or(Bad::Row(k))?;
                *slot = if hex {
                    u32::from_str_radix(v, 16).map_err(|_| Bad::Row(k))?
                } else {
                    v.parse::<i32>().map_err(|_| Bad::Row(k))? as u32
                };
            }
            Ok(row)
        })
}
