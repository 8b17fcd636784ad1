//! What the fuzz targets share: a reader that turns fuzz bytes into values
//! (every f64 bit pattern reachable, the hostile ones often), configs built
//! from it, and the "no NaN, no infinity anywhere in this state" check.
//!
//! Fuzz inputs past their end read as zeros, so every prefix of an input is
//! an input too and libFuzzer's truncations stay meaningful.
#![allow(clippy::indexing_slicing)]

use core::fmt::{self, Write};

use stribeck_core::presets::{self, CURRENT_LIMIT, TS};
use stribeck_core::{
    AdaptationParams, Compensation, ControlMode, ControllerParams, DirectionFriction,
    FrictionParams, LowSpeed, Lugre, Method, PidParams, Scaling,
};

/// Values that break arithmetic: NaN, both infinities, signed zeros, the
/// subnormal range, the edges of f64 and of f32 and of Q7.24 (128).
pub const HOSTILE: [f64; 20] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    2.2e-308,
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    f32::MAX as f64,
    f32::MIN_POSITIVE as f64,
    3.4e39,
    1.157_920_892_373_162e77,
    128.0,
    -128.0,
    127.999_999_94,
    1e-300,
];

/// A cursor over fuzz bytes.
pub struct Reader<'a> {
    data: &'a [u8],
}

impl<'a> Reader<'a> {
    /// Reads `data` from its start.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    /// Whether every byte has been read.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The next byte (0 past the end).
    pub fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    /// The next `N` bytes, zero-padded.
    pub fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        for b in &mut out {
            *b = self.byte();
        }
        out
    }

    /// A bool.
    pub fn flag(&mut self) -> bool {
        self.byte() & 1 == 1
    }

    /// One of `choices` (the first past the end).
    pub fn pick<T: Copy>(&mut self, choices: &[T]) -> T {
        choices[self.byte() as usize % choices.len()]
    }

    /// A u32 from raw bytes.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.bytes())
    }

    /// Any f64: a tag byte picks raw bits (every pattern, NaN payloads and
    /// subnormals included), a hostile value, or a signed decimal magnitude
    /// from 1e-12 to 1e12 (where configs are valid, so builders get past
    /// their first check).
    pub fn any_f64(&mut self) -> f64 {
        match self.byte() % 4 {
            0 => f64::from_bits(u64::from_le_bytes(self.bytes())),
            1 => self.pick(&HOSTILE),
            _ => self.decimal(12),
        }
    }

    /// `+-m * 10^e` with `m` in [0, 1) from two bytes, `|e| <= decades`.
    pub fn decimal(&mut self, decades: i32) -> f64 {
        let [lo, hi, e] = self.bytes::<3>();
        let mantissa = u16::from_le_bytes([lo, hi & 0x7f]) as f64 / 32768.0;
        let sign = if hi & 0x80 != 0 { -1.0 } else { 1.0 };
        let exponent = (e as i32 % (2 * decades + 1)) - decades;
        sign * mantissa * 10f64.powi(exponent)
    }

    /// A positive factor `10^(k/4)`, `k` in -8..=8 (0.01 ... 100).
    pub fn factor(&mut self) -> f64 {
        10f64.powf((self.byte() % 17) as f64 / 4.0 - 2.0)
    }

    /// Friction parameters with every field arbitrary.
    pub fn any_friction(&mut self) -> FrictionParams {
        let mut direction = || DirectionFriction {
            coulomb: self.any_f64(),
            breakaway: self.any_f64(),
            viscous: self.any_f64(),
        };
        let (positive, negative) = (direction(), direction());
        FrictionParams {
            positive,
            negative,
            stribeck_velocity: self.any_f64(),
            stribeck_exponent: self.any_f64(),
            lugre: self.flag().then(|| Lugre {
                bristle_stiffness: self.any_f64(),
                bristle_damping: self.any_f64(),
            }),
        }
    }

    /// PID gains with every field arbitrary.
    pub fn any_pid(&mut self) -> PidParams {
        PidParams {
            kp: self.any_f64(),
            ki: self.any_f64(),
            kd: self.any_f64(),
            derivative_filter: self.any_f64(),
            integral_limit: self.any_f64(),
        }
    }

    /// The discretisation method.
    pub fn method(&mut self) -> Method {
        self.pick(&[Method::Zoh, Method::Bilinear, Method::BackwardDiff])
    }

    /// Controller parameters with every field arbitrary.
    pub fn any_controller(&mut self) -> ControllerParams {
        let base = presets::table1_controller(self.mode(), self.compensation());
        ControllerParams {
            velocity_pid: self.any_pid(),
            position_pid: self.any_pid(),
            observer: stribeck_core::ObserverParams {
                nominal_inertia: self.any_f64(),
                nominal_torque_constant: self.any_f64(),
                cutoff: self.any_f64(),
                method: self.method(),
            },
            reaction_cutoff: self.flag().then(|| self.any_f64()),
            friction_model: self.any_friction(),
            zero_speed_band: self.any_f64(),
            friction_from_reference: self.flag(),
            low_speed: self.low_speed(),
            demand_band: self.flag().then(|| self.any_f64()),
            adaptation: self.flag().then(|| AdaptationParams {
                memory: self.any_f64(),
                band: self.any_f64(),
                speed: self.any_f64(),
            }),
            current_limit: self.any_f64(),
            speed_limit: self.any_f64(),
            ..base
        }
    }

    /// A loop mode.
    pub fn mode(&mut self) -> ControlMode {
        self.pick(&[
            ControlMode::None,
            ControlMode::Velocity,
            ControlMode::Position,
        ])
    }

    /// A compensation.
    pub fn compensation(&mut self) -> Compensation {
        self.pick(&[
            Compensation::None,
            Compensation::Model,
            Compensation::Dob,
            Compensation::DobRtob,
            Compensation::Lugre,
        ])
    }

    /// A low-speed rule.
    pub fn low_speed(&mut self) -> LowSpeed {
        self.pick(&[LowSpeed::Ramp, LowSpeed::Reference, LowSpeed::Demand])
    }

    /// A controller a user could configure: Table I (or its LuGre twin) in
    /// any mode, compensation and low-speed rule, with gains, cutoffs,
    /// limits and the friction model moved by factors of up to 100, a
    /// Stribeck bump of any exponent, and adaptation sometimes on.
    pub fn plausible_controller(&mut self) -> ControllerParams {
        let (mode, compensation) = (self.mode(), self.compensation());
        let mut p = if self.flag() {
            presets::lugre_table1_controller(mode, compensation)
        } else {
            presets::table1_controller(mode, compensation)
        };
        p.low_speed = self.low_speed();
        p.friction_from_reference = self.byte() & 3 == 0;
        p.observer.method = self.method();
        p.observer.cutoff *= self.factor().min(5.0);
        // None shares the DOB's filter; Some(1.0) is a filter of its own at the same cutoff.
        p.reaction_cutoff = self
            .pick(&[None, Some(1.0), Some(0.25), Some(2.0)])
            .map(|r| p.observer.cutoff * r);
        p.observer.nominal_inertia *= self.factor();
        p.velocity_pid.kp *= self.factor();
        p.velocity_pid.ki *= self.factor();
        p.velocity_pid.kd *= self.pick(&[0.0, 1.0, 10.0]);
        p.velocity_pid.derivative_filter *= self.pick(&[0.0, 1.0, 0.1]);
        p.velocity_pid.integral_limit = self.pick(&[f64::INFINITY, 0.5, 2.0]);
        p.position_pid.ki = self.pick(&[0.0, 1.0, 10.0]);
        p.position_pid.kd = self.pick(&[0.0, 0.01]);
        p.current_limit = self.pick(&[CURRENT_LIMIT, 0.5, f64::INFINITY]);
        p.speed_limit = self.pick(&[f64::INFINITY, 50.0, 300.0]);
        if self.flag() {
            let d = &mut p.friction_model.positive;
            d.breakaway = d.coulomb * (1.0 + self.factor());
            p.friction_model.negative.breakaway = d.breakaway;
            p.friction_model.stribeck_exponent = self.pick(&[0.5, 1.0, 2.0, 3.3, 4.0]);
            p.friction_model.stribeck_velocity = self.factor();
        }
        p.friction_model.positive.coulomb *= self.factor();
        p.zero_speed_band *= self.factor();
        if self.byte() & 3 == 0 {
            p.adaptation = Some(AdaptationParams {
                memory: 0.5 * self.factor(),
                band: 0.1,
                speed: 0.5 * self.factor().max(0.5),
            });
        }
        if self.flag() {
            p.demand_band = Some(0.01 * self.factor());
        }
        p
    }
}

/// The scaling `precision="q"` builds for `params` (as the Python face does).
pub fn q_scaling(params: &ControllerParams) -> Scaling {
    let limit = if params.current_limit.is_finite() {
        params.current_limit
    } else {
        CURRENT_LIMIT
    };
    Scaling::from_ranges(
        3000.0 * core::f64::consts::TAU / 60.0,
        100.0 * core::f64::consts::TAU,
        limit,
        params.observer.nominal_torque_constant,
    )
    .unwrap_or(Scaling::SI)
}

/// The control period the targets use.
pub const PERIOD: f64 = TS;

/// Scans a `Debug` rendering for the words `NaN` and `inf` (as whole
/// words, so a field named `information` does not count), without allocating.
#[derive(Default)]
struct Scan {
    /// The word being read, if it is at most 3 bytes long so far.
    word: [u8; 3],
    len: usize,
    bad: Option<&'static str>,
}

impl Scan {
    fn end_word(&mut self) {
        match &self.word[..self.len.min(3)] {
            b"NaN" if self.len == 3 => self.bad = Some("NaN"),
            b"inf" if self.len == 3 => self.bad = Some("inf"),
            _ => {}
        }
        self.len = 0;
    }
}

impl Write for Scan {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        // Words can straddle two writes: the state carries over.
        for &b in s.as_bytes() {
            if b.is_ascii_alphanumeric() || b == b'_' {
                if self.len < 3 {
                    self.word[self.len] = b;
                }
                self.len = self.len.saturating_add(1);
            } else {
                self.end_word();
            }
        }
        Ok(())
    }
}

/// `Some("NaN")` or `Some("inf")` if any float inside `value` is one.
pub fn non_finite(value: &impl fmt::Debug) -> Option<&'static str> {
    let mut scan = Scan::default();
    let _ = write!(scan, "{value:?}");
    scan.end_word();
    scan.bad
}
