//! A firmware-like loop: the Q7.24 controller in a timer ISR, against simulated hardware.
//!
//! ```text
//! cargo run --release -p stribeck-core --example firmware
//! ```
//!
//! The firmware side ([`Drive`]) only knows three peripherals, as traits:
//! an [`Encoder`] (a free-running counter), a [`CurrentDriver`] (the current
//! loop's setpoint) and a [`Timer`] (the control period). At start-up
//! [`Drive::start`] builds the controller once from physical parameters (f64
//! math, checks) and precomputes every factor the ISR needs; [`Drive::tick`],
//! called once per period, then only
//!
//! 1. reads the counter and takes the difference to the last reading
//!    (wrapping), the angle as an accumulated count;
//! 2. converts both to per-unit Q7.24 by one `i64` multiply and shift each
//!    (no division);
//! 3. steps [`ControllerConfig::<Q24>::step`];
//! 4. writes the per-unit command to the driver.
//!
//! A new config (other gains, say) is built outside the ISR and handed over
//! with [`Drive::configure`]; the tick picks it up before its next step and
//! keeps the state, so the command does not jump (the PID stores its integral
//! in output units, the observers their filter outputs).
//!
//! The simulated hardware ([`Bench`]) is the core's plant: the Table I motor
//! (`J = 9.1e-5 kg*m^2`, `Kt = Ke = 0.134`, `R = 1.9 ohm`, `L = 0.6 mH`,
//! [`presets::hardware_realistic_motor`])
//! under a PI current loop of 1 kHz bandwidth saturating at a 24 V supply,
//! Table I friction, a 2^17 counts/rev encoder, seeded current noise (5 mA rms,
//! uniform) and a preloaded setpoint register, so a command written during
//! period `k` takes effect at the update event that starts period `k+1` (one
//! sample of computation delay, as on a timer-synchronised PWM).
//!
//! The run: the paper's pulse scenario (torque mode, `dob_rtob`, 0.01 N*m for
//! 0.1 s, the rotor should keep `impulse/J`), then a velocity loop whose PID
//! gains are swapped mid-run.

use core::cell::RefCell;
use core::f64::consts::TAU;

use stribeck_core::presets::{self, INERTIA, TORQUE_CONSTANT};
use stribeck_core::{
    Compensation, ConfigError, ControlMode, ControllerConfig, ControllerInput, ControllerParams,
    ControllerState, MotorConfig, MotorState, Number, PidParams, Scalar, Scaling, Q24,
};

// ---------------------------------------------------------------------------
// The peripherals, as the firmware sees them.

/// A quadrature encoder's free-running counter.
pub trait Encoder {
    /// Counts since power-up, wrapping at `2^32`.
    fn counts(&mut self) -> u32;
}

/// The setpoint of the drive's current loop.
pub trait CurrentDriver {
    /// The current setpoint per unit of the current limit (`1.0` = the limit,
    /// Q7.24); takes effect at the next timer update event.
    fn set_current(&mut self, per_unit: Q24);
}

/// The control-period timer.
pub trait Timer {
    /// Waits for the next update event (the start of a control period);
    /// returns the number of periods since start-up.
    fn wait_for_period(&mut self) -> u32;
}

// ---------------------------------------------------------------------------
// The firmware.

/// `round(counts * factor * 2^-shift)` in Q7.24 bits: one `i64` multiply and
/// a shift, the factor precomputed with as many bits as an `i32` holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CountScale {
    factor: i64,
    shift: u32,
}

impl CountScale {
    /// Q7.24 value per count `per_unit_per_count` (per-unit signal per count);
    /// `None` if it is not finite, not positive, or too large for Q7.24.
    pub fn new(per_unit_per_count: f64) -> Option<Self> {
        let bits_per_count = per_unit_per_count * (1u64 << 24) as f64;
        if !(bits_per_count.is_finite() && bits_per_count > 0.0 && bits_per_count < 2.0e9) {
            return None;
        }
        // The largest shift that leaves the factor an i32 (31 bits of it used).
        let mut shift = 0;
        while shift < 40 && bits_per_count * ((1u64 << (shift + 1)) as f64) < i32::MAX as f64 {
            shift += 1;
        }
        Some(Self {
            factor: libm::round(bits_per_count * (1u64 << shift) as f64) as i64,
            shift,
        })
    }

    /// `counts` in Q7.24, rounded half up, saturated.
    #[inline(always)]
    pub fn apply(&self, counts: i32) -> Q24 {
        let half = (1i64 << self.shift) >> 1;
        let wide = (counts as i64 * self.factor + half) >> self.shift;
        Q24::from_bits(wide.clamp(i32::MIN as i64, i32::MAX as i64) as i32)
    }

    /// The Q7.24 value of one count, as `f64`.
    pub fn per_count(&self) -> f64 {
        self.factor as f64 / (1u64 << self.shift) as f64 / (1u64 << 24) as f64
    }
}

/// What the drive is built from at start-up, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// The controller.
    pub controller: ControllerParams,
    /// Control period, s.
    pub ts: f64,
    /// Encoder counts per revolution.
    pub counts_per_revolution: u32,
    /// Largest speed, rad/s, and angle, rad: the per-unit bases of Q7.24.
    pub max_speed: f64,
    /// See `max_speed`.
    pub max_angle: f64,
}

/// The firmware: peripherals, controller, and the factors the ISR uses.
pub struct Drive<E, D> {
    encoder: E,
    driver: D,
    controller: ControllerConfig<Q24>,
    state: ControllerState<Q24>,
    /// A config handed over by the main context, taken by the next tick.
    pending: Option<ControllerConfig<Q24>>,
    /// Per-unit speed per count of difference over one period.
    speed_per_count: CountScale,
    /// Per-unit angle per count.
    angle_per_count: CountScale,
    last_counts: u32,
    position_counts: i32,
    /// Per-unit speed and angle references.
    omega_ref: Q24,
    theta_ref: Q24,
}

impl<E: Encoder, D: CurrentDriver> Drive<E, D> {
    /// Builds the controller (all checks, all f64 math) and the ISR's factors;
    /// reads the encoder once so the first tick sees no speed.
    pub fn start(mut encoder: E, driver: D, params: &DriveParams) -> Result<Self, ConfigError> {
        let scaling = Self::scaling(params)?;
        let controller = ControllerConfig::new_scaled(&params.controller, params.ts, scaling)?;
        let counts = params.counts_per_revolution as f64;
        let radians_per_count = TAU / counts;
        let bad_encoder = || {
            ConfigError::new(
                "counts_per_revolution",
                counts,
                "> 0, with one count per period within the per-unit range",
            )
        };
        let speed_per_count = CountScale::new(radians_per_count / params.ts / scaling.omega)
            .ok_or_else(bad_encoder)?;
        let angle_per_count =
            CountScale::new(radians_per_count / scaling.theta).ok_or_else(bad_encoder)?;
        let last_counts = encoder.counts();
        Ok(Self {
            encoder,
            driver,
            controller,
            state: ControllerState::default(),
            pending: None,
            speed_per_count,
            angle_per_count,
            last_counts,
            position_counts: 0,
            omega_ref: Q24::ZERO,
            theta_ref: Q24::ZERO,
        })
    }

    /// The per-unit bases: speed and angle ranges, the current limit, and
    /// torque at the current limit.
    pub fn scaling(params: &DriveParams) -> Result<Scaling, ConfigError> {
        Scaling::from_ranges(
            params.max_speed,
            params.max_angle,
            params.controller.current_limit,
            params.controller.observer.nominal_torque_constant,
        )
    }

    /// Hands over a new config (built outside the ISR); the next tick uses it
    /// with the present state. The state is in per-unit signals, so the new
    /// config must have the same bases (the ranges, current limit and
    /// torque constant); a config with others is refused.
    pub fn configure(&mut self, config: ControllerConfig<Q24>) -> Result<(), ConfigError> {
        if config.scaling() != self.controller.scaling() {
            return Err(ConfigError::new(
                "scaling",
                config.scaling().omega,
                "the per-unit bases of the running config (same ranges, current limit and Ktn)",
            ));
        }
        self.pending = Some(config);
        Ok(())
    }

    /// Sets the references in SI units (main context, not the ISR).
    pub fn set_reference(&mut self, omega_ref: f64, theta_ref: f64) {
        let r = self
            .controller
            .input_from_si(0.0, 0.0, omega_ref, theta_ref);
        self.omega_ref = r.omega_ref;
        self.theta_ref = r.theta_ref;
    }

    /// The ISR: read the encoder, step the controller, write the command.
    /// Integer and Q7.24 arithmetic only; no division, no allocation.
    #[inline]
    pub fn tick(&mut self) -> Q24 {
        if let Some(config) = self.pending.take() {
            self.controller = config;
        }
        let counts = self.encoder.counts();
        // Two's complement: the difference is right across the counter's wrap.
        let delta = counts.wrapping_sub(self.last_counts) as i32;
        self.last_counts = counts;
        self.position_counts = self.position_counts.saturating_add(delta);
        let input = ControllerInput {
            omega: self.speed_per_count.apply(delta),
            theta: self.angle_per_count.apply(self.position_counts),
            omega_ref: self.omega_ref,
            theta_ref: self.theta_ref,
        };
        let command = self.controller.step(&mut self.state, &input).current;
        self.driver.set_current(command);
        command
    }

    /// The config in use.
    pub fn controller(&self) -> &ControllerConfig<Q24> {
        &self.controller
    }
}

// ---------------------------------------------------------------------------
// The simulated hardware.

/// The Table I motor on a voltage-driven current loop, with its encoder,
/// setpoint register and an external torque, advanced one period per timer event.
pub struct Bench {
    motor: MotorConfig,
    state: MotorState,
    counts_per_radian: f64,
    /// Amperes per per-unit of command (the current limit).
    amps_per_unit: f64,
    /// Setpoint written by the firmware in this period, A.
    preload: f64,
    /// Setpoint the current loop follows in this period, A.
    active: f64,
    /// External torque over each period, N*m, from the period's index.
    tau_ext: fn(u32) -> f64,
    /// Half-width of the uniform current noise, A.
    noise: f64,
    rng: u64,
    period: u32,
}

impl Bench {
    /// The bench for control period `ts` with the given external torque.
    pub fn new(
        ts: f64,
        counts_per_revolution: u32,
        amps_per_unit: f64,
        tau_ext: fn(u32) -> f64,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            motor: MotorConfig::new(presets::hardware_realistic_motor(), ts, 10)?,
            state: MotorState::default(),
            counts_per_radian: counts_per_revolution as f64 / TAU,
            amps_per_unit,
            preload: 0.0,
            active: 0.0,
            tau_ext,
            noise: 5e-3 * libm::sqrt(3.0),
            rng: 0x2545_f491_4f6c_dd1d,
            period: 0,
        })
    }

    /// Uniform in `[-1, 1)`, xorshift64 (seeded, the same on every machine).
    fn uniform(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// The true speed, rad/s.
    pub fn omega(&self) -> f64 {
        self.state.omega
    }
}

/// The bench's encoder.
pub struct SimEncoder<'a>(pub &'a RefCell<Bench>);
/// The bench's current-loop setpoint.
pub struct SimDriver<'a>(pub &'a RefCell<Bench>);
/// The bench's period timer: each event advances the plant by one period.
pub struct SimTimer<'a>(pub &'a RefCell<Bench>);

impl Encoder for SimEncoder<'_> {
    fn counts(&mut self) -> u32 {
        let bench = self.0.borrow();
        // floor to whole counts, two's complement below zero, as a counter wraps
        libm::floor(bench.state.theta * bench.counts_per_radian) as i64 as u32
    }
}

impl CurrentDriver for SimDriver<'_> {
    fn set_current(&mut self, per_unit: Q24) {
        let mut bench = self.0.borrow_mut();
        bench.preload = per_unit.to_f64() * bench.amps_per_unit;
    }
}

impl Timer for SimTimer<'_> {
    fn wait_for_period(&mut self) -> u32 {
        let mut bench = self.0.borrow_mut();
        let b = &mut *bench;
        let noise = b.noise * b.uniform();
        let tau = (b.tau_ext)(b.period);
        b.motor.step(&mut b.state, b.active + noise, tau);
        // the update event: the preloaded setpoint becomes active
        b.active = b.preload;
        b.period += 1;
        b.period
    }
}

// ---------------------------------------------------------------------------
// The scenarios.

/// Control period, s.
pub const TS: f64 = 1e-4;
/// Encoder resolution, counts/rev.
pub const COUNTS: u32 = 1 << 17;
/// The paper's pulse: torque, N*m, and duration, periods.
pub const PULSE: (f64, u32) = (0.01, 1000);
/// Table I controller with DOB + RTOB at 200 rad/s and a 2 A limit
/// ([`presets::table1_controller`]), `velocity_pid` in both loops.
pub fn drive_params(mode: ControlMode, velocity_pid: PidParams) -> DriveParams {
    DriveParams {
        controller: ControllerParams {
            velocity_pid,
            position_pid: velocity_pid,
            ..presets::table1_controller(mode, Compensation::DobRtob)
        },
        ts: TS,
        counts_per_revolution: COUNTS,
        max_speed: 3000.0 * TAU / 60.0,
        max_angle: 100.0 * TAU,
    }
}

/// A velocity PID with its loop at `bandwidth` rad/s on Table I.
pub fn velocity_pid(bandwidth: f64, integral_corner: f64) -> PidParams {
    let kp = INERTIA * bandwidth / TORQUE_CONSTANT;
    PidParams {
        kp,
        ki: kp * integral_corner,
        kd: 0.0,
        derivative_filter: 0.0,
        integral_limit: 1.0,
    }
}

/// A constant load of 20 mN*m against the motion (DOB + RTOB leave external
/// torque to the PID by design, so its integrator holds it).
fn load(_: u32) -> f64 {
    -0.02
}

fn pulse(period: u32) -> f64 {
    if period < PULSE.1 {
        PULSE.0
    } else {
        0.0
    }
}

/// Result of the pulse scenario.
#[derive(Clone, Copy, Debug)]
pub struct PulseRun {
    /// `impulse/J`, rad/s.
    pub expected: f64,
    /// True speed at the end, rad/s.
    pub final_speed: f64,
    /// Speed from the encoder over the last 0.1 s, rad/s.
    pub measured_speed: f64,
}

/// The paper's pulse (Figs. 10-11) in torque mode with `dob_rtob`, `periods` long.
pub fn pulse_scenario(periods: u32) -> Result<PulseRun, ConfigError> {
    let params = drive_params(ControlMode::None, velocity_pid(100.0, 20.0));
    let bench = RefCell::new(Bench::new(
        TS,
        COUNTS,
        params.controller.current_limit,
        pulse,
    )?);
    let mut drive = Drive::start(SimEncoder(&bench), SimDriver(&bench), &params)?;
    let mut timer = SimTimer(&bench);
    let window = 1000; // periods
    let mut start_counts = 0;
    for k in 0..periods {
        if k + window == periods {
            start_counts = SimEncoder(&bench).counts();
        }
        drive.tick();
        timer.wait_for_period();
    }
    let delta = SimEncoder(&bench).counts().wrapping_sub(start_counts) as i32;
    let impulse = PULSE.0 * PULSE.1 as f64 * TS;
    let final_speed = bench.borrow().omega();
    Ok(PulseRun {
        expected: impulse / INERTIA,
        final_speed,
        measured_speed: delta as f64 * TAU / COUNTS as f64 / (window as f64 * TS),
    })
}

/// Result of the gain swap.
#[derive(Clone, Copy, Debug)]
pub struct SwapRun {
    /// Commands (A) of the last tick before the swap and of the first after it.
    pub around_swap: (f64, f64),
    /// Largest tick-to-tick change of the command over the 0.1 s before the
    /// swap, A (encoder quantisation: one count per period is 0.48 rad/s).
    pub largest_change_before: f64,
    /// The same over the 0.1 s after it, A.
    pub largest_change_after: f64,
    /// What the first tick after the swap would have commanded without the
    /// swap (the swap's own effect is `Delta Kp * e` of that tick), A.
    pub unswapped_command: f64,
    /// What the first tick after the swap would have commanded had the state
    /// been reset with the new config (the bump a non-bumpless swap causes), A.
    pub reset_command: f64,
    /// True speed at the swap and at the end, rad/s.
    pub speed: (f64, f64),
}

/// A velocity loop at 20 rad/s against a constant 20 mN*m load; at 0.5 s its
/// gains change from a 100 rad/s loop to a 150 rad/s loop with twice the
/// integral corner (`Ki` three times as large).
pub fn swap_scenario() -> Result<SwapRun, ConfigError> {
    let (before, after) = (velocity_pid(100.0, 20.0), velocity_pid(150.0, 40.0));
    let params = drive_params(ControlMode::Velocity, before);
    let new_params = drive_params(ControlMode::Velocity, after);
    let bench = RefCell::new(Bench::new(
        TS,
        COUNTS,
        params.controller.current_limit,
        load,
    )?);
    let mut drive = Drive::start(SimEncoder(&bench), SimDriver(&bench), &params)?;
    let mut timer = SimTimer(&bench);
    drive.set_reference(20.0, 0.0);
    // Built in the main context, before it is needed: f64 math, checks.
    let faster = ControllerConfig::new_scaled(
        &new_params.controller,
        TS,
        Drive::<SimEncoder, SimDriver>::scaling(&new_params)?,
    )?;
    let amps = |q: Q24| q.to_f64() * params.controller.current_limit;
    let (swap_at, window) = (5000, 1000);
    let mut last = 0.0;
    let mut run = SwapRun {
        around_swap: (0.0, 0.0),
        largest_change_before: 0.0,
        largest_change_after: 0.0,
        unswapped_command: 0.0,
        reset_command: 0.0,
        speed: (0.0, 0.0),
    };
    for k in 0..swap_at + window {
        if k == swap_at {
            // (The scenario peeks at the drive's internals to measure; firmware would not.)
            run.speed.0 = bench.borrow().omega();
            // For comparison: the new config on a fresh state, with the input
            // the next tick will see (the bump a swap that resets would cause).
            let delta = SimEncoder(&bench).counts().wrapping_sub(drive.last_counts) as i32;
            let input = ControllerInput {
                omega: drive.speed_per_count.apply(delta),
                omega_ref: drive.omega_ref,
                ..ControllerInput::default()
            };
            let mut fresh = ControllerState::default();
            run.reset_command = amps(faster.step(&mut fresh, &input).current);
            // and what the old config would have commanded (no swap at all)
            let mut kept = drive.state;
            run.unswapped_command = amps(drive.controller.step(&mut kept, &input).current);
            drive.configure(faster)?;
        }
        let command = amps(drive.tick());
        timer.wait_for_period();
        let change = (command - last).abs();
        if k == swap_at - 1 {
            run.around_swap.0 = command;
        } else if k == swap_at {
            run.around_swap.1 = command;
        } else if (swap_at - window..swap_at).contains(&k) {
            run.largest_change_before = run.largest_change_before.max(change);
        } else if k > swap_at {
            run.largest_change_after = run.largest_change_after.max(change);
        }
        last = command;
    }
    run.speed.1 = bench.borrow().omega();
    Ok(run)
}

fn main() -> Result<(), ConfigError> {
    let pulse = pulse_scenario(20_000)?;
    println!("firmware loop: Q7.24 controller in tick(), simulated Table I bench");
    println!("  (voltage-driven, 1 kHz current loop, 24 V, 2^17 counts/rev, 5 mA noise, one-sample delay)");
    println!("pulse 0.01 N*m for 0.1 s, torque mode, dob_rtob, 2 s:");
    println!(
        "  impulse/J                     {:8.4} rad/s",
        pulse.expected
    );
    println!(
        "  final speed (true)            {:8.4} rad/s ({:.1} % of impulse/J)",
        pulse.final_speed,
        100.0 * pulse.final_speed / pulse.expected
    );
    println!(
        "  speed from the encoder, 0.1 s {:8.4} rad/s",
        pulse.measured_speed
    );
    let swap = swap_scenario()?;
    println!("velocity loop at 20 rad/s, 20 mN*m load, PID swapped at 0.5 s (100 -> 150 rad/s loop, Ki x3):");
    println!(
        "  command before / after swap   {:+.4} A / {:+.4} A (step {:.4} A)",
        swap.around_swap.0,
        swap.around_swap.1,
        (swap.around_swap.1 - swap.around_swap.0).abs()
    );
    println!(
        "  largest tick-to-tick step     {:.4} A before, {:.4} A after the swap",
        swap.largest_change_before, swap.largest_change_after
    );
    println!(
        "  without the swap              {:+.4} A (the swap moved it by {:.4} A)",
        swap.unswapped_command,
        (swap.around_swap.1 - swap.unswapped_command).abs()
    );
    println!(
        "  with a reset state instead    {:+.4} A (a bump of {:.4} A)",
        swap.reset_command,
        (swap.reset_command - swap.around_swap.0).abs()
    );
    println!(
        "  speed at the swap / at 0.6 s  {:.4} / {:.4} rad/s",
        swap.speed.0, swap.speed.1
    );
    Ok(())
}
