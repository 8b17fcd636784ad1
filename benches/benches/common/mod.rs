//! Set-up shared by the benchmarks and by `examples/step_cost.rs`: the
//! paper's Table I motor and the two scenarios built on it, for every number
//! type the controller runs in ([`Precision`]: `f32` and `f64` in SI units,
//! `Q24` per unit of the ranges below, as `precision="q"` builds it).
//!
//! - the velocity controller (mode `velocity`, compensation `dob_rtob`,
//!   Coulomb + viscous friction model) with one period of a test signal;
//! - the "free inertia" closed loop: ideal current source, controller mode
//!   `none`, compensation `dob_rtob`, a 0.01 N*m external-torque pulse for the
//!   first 0.1 s;
//! - the batch of free inertias ([`BatchScenario`]).

// Each target that includes this module uses a different part of it.
#![allow(dead_code)]

use stribeck_batch::{Job, MetricOptions, Overrides};
use stribeck_core::presets::{self, INERTIA, TORQUE_CONSTANT};
use stribeck_core::{
    AdaptationParams, ClosedLoopConfig, Compensation, ConfigError, ControlMode, ControllerConfig,
    ControllerInput, ControllerParams, Inputs, LowSpeed, Lugre, MotorConfig, MotorParams,
    PidParams, Sample, Scalar, Scaling, SensorConfig, SensorParams, Signal, VelocitySource, Q24,
};

/// Control period, s.
pub const TS: f64 = presets::TS;
/// Plant substeps per control period.
pub const SUBSTEPS: u32 = presets::SUBSTEPS;

/// Current limit, A (Table I preset: 2 A).
pub const CURRENT_LIMIT: f64 = 3.0;
/// Fixed-point speed range, rad/s (3000 rpm, `stribeck.Ranges` default).
pub const MAX_SPEED: f64 = 3000.0 * core::f64::consts::TAU / 60.0;
/// Fixed-point angle range, rad (100 revolutions, `stribeck.Ranges` default).
pub const MAX_ANGLE: f64 = 100.0 * core::f64::consts::TAU;

/// Control periods of the free-inertia run (10 s).
pub const FREE_INERTIA_STEPS: usize = 100_000;
/// External torque of the pulse, N*m.
pub const PULSE_TORQUE: f64 = 0.01;
/// Duration of the pulse, s.
pub const PULSE_DURATION: f64 = 0.1;

/// Length of a controller block (and period of the controller test signal).
pub const BLOCK: usize = 1024;

/// A number type the controller runs in, with the units it runs in.
pub trait Precision: Scalar {
    /// Name in benchmark ids and tables.
    const NAME: &'static str;
    /// The signals' units.
    fn scaling() -> Scaling;
}

impl Precision for f32 {
    const NAME: &'static str = "f32";
    fn scaling() -> Scaling {
        Scaling::SI
    }
}

impl Precision for f64 {
    const NAME: &'static str = "f64";
    fn scaling() -> Scaling {
        Scaling::SI
    }
}

impl Precision for Q24 {
    const NAME: &'static str = "q24";
    fn scaling() -> Scaling {
        Scaling::from_ranges(MAX_SPEED, MAX_ANGLE, CURRENT_LIMIT, TORQUE_CONSTANT)
            .unwrap_or_else(|e| panic!("Q7.24 scaling: {e}"))
    }
}

/// Controller on the Table I motor with DOB and RTOB at 200 rad/s and the
/// Table I friction as its model (zero-speed band 0.1 rad/s; Q7.24 needs at
/// least `MAX_SPEED / 4096`). The velocity PID puts the nominal velocity
/// loop at 100 rad/s (`Kp = Jn*100/Ktn`, integral corner at 20 rad/s); the
/// position PID is off and the current limit is [`CURRENT_LIMIT`].
pub fn controller_params(mode: ControlMode, compensation: Compensation) -> ControllerParams {
    let kp = INERTIA * 100.0 / TORQUE_CONSTANT;
    ControllerParams {
        velocity_pid: PidParams {
            kp,
            ki: kp * 20.0,
            kd: 0.0,
            derivative_filter: 0.0,
            integral_limit: 1.0,
        },
        position_pid: PidParams::off(),
        current_limit: CURRENT_LIMIT,
        ..presets::table1_controller(mode, compensation)
    }
}

/// The benchmarked controller: mode `velocity`, compensation `dob_rtob`
/// (the velocity loop a PI, as [`controller_params`] has it).
pub fn velocity_controller<T: Precision>() -> ControllerConfig<T> {
    let params = controller_params(ControlMode::Velocity, Compensation::DobRtob);
    ControllerConfig::new_scaled(&params, TS, T::scaling())
        .unwrap_or_else(|e| panic!("velocity controller: {e}"))
}

/// The same with a filtered derivative in the velocity loop
/// (`Kd = Kp * 1 ms`, `tau_d = 0.5 ms`), for the cost of a full PID.
pub fn velocity_pid_controller<T: Precision>() -> ControllerConfig<T> {
    let mut params = controller_params(ControlMode::Velocity, Compensation::DobRtob);
    params.velocity_pid.kd = params.velocity_pid.kp * 1e-3;
    params.velocity_pid.derivative_filter = 5e-4;
    ControllerConfig::new_scaled(&params, TS, T::scaling())
        .unwrap_or_else(|e| panic!("velocity PID controller: {e}"))
}

/// The low-speed extensions on [`controller_params`] (velocity loop): a
/// Stribeck model (`Ts = 6.5 mN*m`, `omega_s = 1 rad/s`) with
/// `"demand"` = model compensation under the demand rule, `"lugre"` = the
/// LuGre observer (sigma0 = 65 N*m/rad) under the same rule, `"adapt"` =
/// `"demand"` with online adaptation (memory 0.5 s, basis 0.1..10 rad/s).
pub fn low_speed_controller<T: Precision>(kind: &str) -> ControllerConfig<T> {
    let mut params = controller_params(ControlMode::Velocity, Compensation::Model);
    let model = &mut params.friction_model;
    model.positive.breakaway = 0.0065;
    model.negative.breakaway = 0.0065;
    params.low_speed = LowSpeed::Demand;
    match kind {
        "lugre" => {
            params.compensation = Compensation::Lugre;
            params.friction_model.lugre = Some(Lugre {
                bristle_stiffness: 65.0,
                bristle_damping: 0.077,
            });
        }
        "adapt" => {
            params.adaptation = Some(AdaptationParams {
                memory: 0.5,
                band: 0.1,
                speed: 10.0,
            });
        }
        _ => {}
    }
    ControllerConfig::new_scaled(&params, TS, T::scaling())
        .unwrap_or_else(|e| panic!("{kind} controller: {e}"))
}

/// One period ([`BLOCK`] samples) of the controller's test signal: a 10 rad/s
/// sine as speed reference, measured with 8 samples of lag; zero mean error,
/// so the integrator stays bounded however many periods are run. In the
/// units of `config`.
pub fn velocity_inputs<T: Scalar>(config: &ControllerConfig<T>) -> Vec<ControllerInput<T>> {
    let w = core::f64::consts::TAU / BLOCK as f64;
    let mut theta = 0.0;
    (0..BLOCK)
        .map(|k| {
            let omega_ref = 10.0 * (w * k as f64).sin();
            let omega = 10.0 * (w * (k as f64 - 8.0)).sin();
            theta += omega * TS;
            config.input_from_si(omega, theta, omega_ref, 0.0)
        })
        .collect()
}

/// The free-inertia loop: Table I plant with [`SUBSTEPS`] substeps, ideal
/// sensor, controller mode `none` with compensation `dob_rtob`.
pub fn free_inertia<T: Precision>() -> ClosedLoopConfig<T> {
    let params = controller_params(ControlMode::None, Compensation::DobRtob);
    ClosedLoopConfig {
        motor: MotorConfig::new(presets::table1_motor(), TS, SUBSTEPS)
            .unwrap_or_else(|e| panic!("free-inertia motor: {e}")),
        sensor: SensorConfig::new(&SensorParams::default(), TS)
            .unwrap_or_else(|e| panic!("free-inertia sensor: {e}")),
        controller: ControllerConfig::new_scaled(&params, TS, T::scaling())
            .unwrap_or_else(|e| panic!("free-inertia controller: {e}")),
    }
}

/// External torque of the free-inertia run, one value per control period:
/// [`PULSE_TORQUE`] during the first [`PULSE_DURATION`], then 0.
///
/// Starts from `vec![0.0; steps]` (zeroed pages from the allocator), so its
/// cost does not grow with `steps` beyond the pulse itself.
pub fn pulse(steps: usize) -> Vec<f64> {
    let mut tau = vec![0.0; steps];
    let on = (PULSE_DURATION / TS).round() as usize;
    for v in tau.iter_mut().take(on) {
        *v = PULSE_TORQUE;
    }
    tau
}

/// Preallocated recording of a closed-loop run.
pub struct Recording {
    /// True speed, rad/s.
    pub omega: Vec<f64>,
    /// True angle, rad.
    pub theta: Vec<f64>,
    /// Current command, A.
    pub i_ref: Vec<f64>,
    /// RTOB estimate of the external torque, N*m.
    pub tau_ext_hat: Vec<f64>,
}

impl Recording {
    /// Room for `steps` samples.
    pub fn new(steps: usize) -> Self {
        Self {
            omega: vec![0.0; steps],
            theta: vec![0.0; steps],
            i_ref: vec![0.0; steps],
            tau_ext_hat: vec![0.0; steps],
        }
    }

    /// Stores sample `k` (the `record` closure of `ClosedLoopConfig::run`).
    #[inline(always)]
    pub fn store(&mut self, k: usize, s: &Sample) {
        self.omega[k] = s.omega;
        self.theta[k] = s.theta;
        self.i_ref[k] = s.i_ref;
        self.tau_ext_hat[k] = s.tau_ext_hat;
    }
}

/// The batch scenario of `benches/batch.rs` and `examples/batch_throughput.rs`
/// (and of `benches/batch.py`): the free inertia in `f64` (Table I, ideal
/// current source, 10 substeps, torque mode with DOB + RTOB), a
/// [`PULSE_TORQUE`] pulse over [0.1, 0.2) s, the inertia (and the observers'
/// nominal inertia) spread over +-20 % across the motors, metrics only.
pub struct BatchScenario {
    motor: MotorParams,
    controller: ControllerParams,
    inertia: Vec<f64>,
    /// The pulse, N*m, one value per step.
    pub tau_ext: Vec<f64>,
    /// The velocity loop's reference, rad/s, one value per step (`None`: torque mode).
    omega_ref: Option<Vec<f64>>,
    sensor: SensorParams,
    motors: usize,
    steps: usize,
}

impl BatchScenario {
    /// `motors` motors over `steps` control periods.
    pub fn new(motors: usize, steps: usize) -> Self {
        let off = PidParams::off();
        let controller = ControllerParams {
            velocity_pid: off,
            position_pid: off,
            ..presets::table1_controller(ControlMode::None, Compensation::DobRtob)
        };
        let inertia = (0..motors)
            .map(|m| INERTIA * (0.8 + 0.4 * m as f64 / motors.max(1) as f64))
            .collect();
        let start = (0.1 / TS).round() as usize;
        let end = (0.2 / TS).round() as usize;
        let tau_ext = (0..steps)
            .map(|k| {
                if (start..end).contains(&k) {
                    PULSE_TORQUE
                } else {
                    0.0
                }
            })
            .collect();
        Self {
            motor: presets::table1_motor(),
            controller,
            inertia,
            tau_ext,
            omega_ref: None,
            sensor: SensorParams::default(),
            motors,
            steps,
        }
    }

    /// The same in a velocity loop (Table I's PID, following a 10 rad/s step
    /// from rest) with model compensation under the `"demand"` rule, as
    /// `benches/batch_modes.py`'s row: a low-speed extension in the kernel.
    pub fn with_demand_rule(mut self) -> Self {
        let table1 = presets::table1_controller(ControlMode::Velocity, Compensation::Model);
        self.controller.mode = ControlMode::Velocity;
        self.controller.compensation = Compensation::Model;
        self.controller.velocity_pid = table1.velocity_pid;
        self.controller.low_speed = LowSpeed::Demand;
        self.omega_ref = Some(vec![10.0; self.steps]);
        self
    }

    /// The same with a Stribeck bump in the controller's friction model
    /// (`Ts = 1.5 Tc`, `omega_s = 5 rad/s`, exponent 2: the speed after the
    /// pulse within its table); the plant's friction stays Coulomb + viscous.
    pub fn with_stribeck_model(mut self) -> Self {
        let model = &mut self.controller.friction_model;
        for d in [&mut model.positive, &mut model.negative] {
            d.breakaway = 1.5 * d.coulomb;
        }
        model.stribeck_velocity = 5.0;
        self
    }

    /// The same with a Stribeck bump in the plant and the controller's model
    /// (breakaway 1.5 times Coulomb both ways), as `benches/batch_modes.py`'s
    /// Stribeck row: the plant then takes its substeps.
    pub fn with_stribeck_plant(mut self) -> Self {
        for d in [
            &mut self.motor.friction.positive,
            &mut self.motor.friction.negative,
        ] {
            d.breakaway = 1.5 * d.coulomb;
        }
        self.with_stribeck_model()
    }

    /// The same with LuGre friction in the plant
    /// ([`presets::lugre_table1_friction`]: the Stribeck law of Table I's
    /// LuGre preset with `sigma0 = 65 N*m/rad`, `sigma1 = 0.077 N*m*s/rad`);
    /// the controller (and its model) unchanged.
    pub fn with_lugre_plant(mut self) -> Self {
        self.motor.friction = presets::lugre_table1_friction();
        self
    }

    /// The same measured by a 4096-count encoder, the speed its angle's
    /// difference, as `benches/batch_modes.py`'s row: the kernel's general
    /// instance (a sensor model), without a low-speed extension.
    pub fn with_encoder(mut self) -> Self {
        self.sensor = SensorParams {
            counts_per_revolution: 4096,
            velocity: VelocitySource::Difference,
            ..SensorParams::default()
        };
        self
    }

    /// The job on `threads` threads.
    pub fn job(&self, threads: usize) -> Job<'_> {
        Job {
            motors: self.motors,
            steps: self.steps,
            inputs: Inputs {
                tau_ext: Signal::Series(&self.tau_ext),
                omega_ref: self
                    .omega_ref
                    .as_deref()
                    .map_or(Inputs::default().omega_ref, Signal::Series),
                ..Inputs::default()
            },
            per_motor: Default::default(),
            metrics: MetricOptions {
                ts: TS,
                ..MetricOptions::default()
            },
            threads,
            on_divergence: stribeck_batch::OnDivergence::Stop,
            simd: stribeck_batch::SimdLevel::default(),
        }
    }

    /// The per-motor parameters, by name as `simulate_batch(params=...)` takes them.
    pub fn overrides(&self) -> Overrides<'_> {
        let mut overrides = Overrides::new();
        for name in ["motor.inertia", "observer.nominal_inertia"] {
            overrides
                .push(name, &self.inertia, self.motors)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        overrides
    }

    /// Motor `m`'s config with `overrides` applied (built inside the
    /// measured call, as `simulate_batch` does).
    pub fn build(
        &self,
        overrides: &Overrides<'_>,
        m: usize,
    ) -> Result<ClosedLoopConfig<f64>, ConfigError> {
        let (mut motor, mut controller) = (self.motor, self.controller);
        overrides.apply(m, &mut motor, &mut controller);
        Ok(ClosedLoopConfig {
            motor: MotorConfig::new(motor, TS, SUBSTEPS)?,
            sensor: SensorConfig::new(&self.sensor, TS)?,
            controller: ControllerConfig::new(&controller, TS)?,
        })
    }
}
