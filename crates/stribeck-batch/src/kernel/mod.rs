//! The lane-parallel `f64` kernel: [`GROUP_SIZE`] motors per group as four quads
//! of [`MOTORS_PER_REGISTER`] lanes, one array per signal (structure of arrays), each
//! control period of a quad one block of packed AVX2 instructions over its
//! four motors (`vmulpd`, `vaddpd`, `vsubpd`, `vcmppd`, `vblendvpd`,
//! `vmaxpd`/`vminpd`, one `ymm` register per signal: the core's [`Lanes`]
//! compiled inside `pulp`'s AVX2 context). The
//! quads of a group are stepped one after the other within each period, so
//! their independent dependency chains overlap in the CPU. The only branches
//! in a period are on the group's structure (uniform across lanes), the
//! PID's common case (no lane at its output limit: the limited case's
//! selects are skipped, as the scalar step skips its branch) and the rare
//! fallback. AVX2 is detected at run time through `pulp`'s safe token;
//! without it (or off x86-64) every group runs the scalar group loop, so the
//! build stays portable and no `unsafe` is written here.
//!
//! # What it runs, and what it mirrors
//!
//! The controller is the core's own code: [`stribeck_core::blocks`] (the
//! DOB and the RTOB through the DOB's filter or its own, the compensation
//! choice, the velocity PID with clamping anti-windup or torque mode, and
//! the position PID around it, whose output limited to `speed_limit` plus
//! `omega_ref` is the velocity loop's reference) and the friction model
//! `F_hat`: [`StribeckModel::torque`], with each lane's own Stribeck bump
//! (`Tc + (Ts - Tc)*phi(|omega|)`, `phi` read from that lane's own 257-point
//! table, its own Stribeck velocity and exponent: a load per lane), or, in a
//! group none of whose models has a bump (a separate instance of the step),
//! `CoulombViscous::torque`, which never looks a table up; instantiated for
//! [`Lanes`] of four motors, with configs gathered from the lanes' own
//! (`DobConfig::lanes`, ...). Each lane's operations are the `f64` step's,
//! in the same order, so the results are its to the bit. A group whose
//! controllers run a low-speed extension (the `"demand"` rule, the LuGre
//! observer, the `"reference"` rule under `dob_rtob`) runs the core's
//! extended step in lanes instead: [`LowSpeedCompensation`] (the rule's
//! `F_hat`, the one the RTOB removes, the LuGre observer with each lane's
//! own decay tables, [`LugreObserverLanes`]), the controller's bristle
//! torque and the loop's demand kept per lane, one AVX2 call out of line
//! (`low_speed::extended_step`) that only the general sensor's instances
//! make, so the exact sensor's (the common case) keep their registers.
//!
//! So is the plant. For an ideal current source with Coulomb + viscous
//! friction it is [`IdealPeriod::step`] (gathered from each lane's
//! [`MotorConfig::ideal_plant`]), the whole-period step that
//! [`MotorConfig::step`] takes first, in its two cheap cases (sliding a whole
//! period one way, stuck at zero speed). For every other plant with the
//! static friction law (a Stribeck bump, a current lag, a voltage-driven
//! armature with or without its supply limit) it is the substeps themselves,
//! [`StaticPlant::step`] (gathered from each lane's
//! [`MotorConfig::static_plant`]; the lanes that step together share the
//! electrical model and the number of substeps), with no fallback. With LuGre friction
//! (ideal source or current lag) it is the core's implicit LuGre step,
//! [`LugrePlant::step`] ([`MotorConfig::lugre_plant`]), the bristle state
//! `z` kept per lane and recorded as `Sample.z` is (the state at the start
//! of the period), with no fallback either. These two run after every
//! quad's controller, quads side by side (`plant::GroupPlant`). The metrics'
//! per-sample terms are the core's too
//! (`crate::metrics::Running`, the scalar [`crate::Accumulator::record`]'s).
//! The rest mirrors [`ClosedLoopConfig::step`] lane by lane, in the same
//! order (Rust never contracts `a*b + c` into an FMA, and nothing here is
//! reassociated). The sensor is the core's too: [`SensorConfig::measure`]
//! in lanes ([`SensorConfig::lanes`]; the encoder's `floor` is
//! `stribeck_core::Real`'s, the same bits as `libm::floor`), with an encoder
//! or the exact angle, the true speed or the angle's difference, a speed
//! low-pass or none.
//!
//! Inputs shared by the motors are broadcast to every lane; when some input
//! has a row per motor ([`crate::MotorInputs`]), the group runs a separate
//! instance of the same step that reads each lane's own value, gathered a
//! block of steps at a time (`feed`), and follows each lane's own speed
//! reference in the metrics.
//!
//! A structural choice uniform across the group is a branch around the
//! lanes' code (mode, compensation, shared RTOB filter, `b_prev`, the
//! sensor's structure, whether some lane's model has a Stribeck bump,
//! whether every lane's plant is the same both ways, which skips the plant's
//! per-direction selects): the lanes' arithmetic is the same either way.
//!
//! # What falls back to the core
//!
//! A lane whose whole-period step is neither (a zero crossing to find, a
//! breakaway, a NaN) takes that one step through [`MotorConfig::step`]
//! itself, the exact scalar code, and rejoins the lanes. A group any of
//! whose configs is outside the fast case (adaptation of the friction
//! model; scaled units; or configs of one group that differ in mode,
//! compensation, zero-speed rule, filter, sensor structure or the
//! plant's kind (whole period, substeps, LuGre), or of the quads whose
//! plant steps together in the electrical model or the substeps: two quads
//! for the static law, one if voltage-driven, all four for LuGre) runs the
//! scalar group loop
//! (`Lane::run_group` of the scalar core) instead.
//! Tests check every motor bit for bit against [`ClosedLoopConfig::run`].

use plant::GroupPlant;
use stribeck_core::dob::DobState;
use stribeck_core::friction::{LaneShapes, StribeckModel};
use stribeck_core::lanes::all_of;
use stribeck_core::low_speed::{DemandRule, LowSpeed};
use stribeck_core::lugre_observer::LugreObserverLanes;
use stribeck_core::motor::{IdealPeriod, LugrePlant, StaticPlant};
use stribeck_core::sensor::SensorState;
use stribeck_core::{
    ClosedLoopConfig, Compensation, ControlMode, DobConfig, Lanes, PidConfig, PidState, RtobConfig,
    Scaling, SensorConfig, VelocitySource,
};

#[cfg(doc)]
use stribeck_core::{blocks::LowSpeedCompensation, MotorConfig};

use crate::metrics::{LaneAccumulator, Metrics, Reference};
use crate::{Cancel, Field, GroupStop, Job};

/// Motors of one `ymm` register: one lane each, one register per signal.
pub const MOTORS_PER_REGISTER: usize = 4;

/// A register's lanes in memory: one `f64` per motor.
pub(crate) type RegisterValues = [f64; MOTORS_PER_REGISTER];

/// Registers of a group, stepped one after the other in each control period
/// (so that their independent dependency chains overlap in the CPU, each
/// within the 16 `ymm` registers).
const REGISTERS_PER_GROUP: usize = 4;

/// Motors of one group.
pub const GROUP_SIZE: usize = MOTORS_PER_REGISTER * REGISTERS_PER_GROUP;

/// What every motor of a group shares: the structure of the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Shape {
    /// The loop closed (the same for every lane).
    mode: ControlMode,
    /// The sensor's structure (`SensorConfig::structure`: encoder, speed
    /// source, low-pass, computation delay).
    sensor: (bool, VelocitySource, bool, bool),
    compensation: Compensation,
    friction_from_reference: bool,
    /// The zero-speed rule of the controllers' model.
    low_speed: LowSpeed,
    /// The controllers run a low-speed extension (`is_extended`: the
    /// demand rule, the LuGre observer, the reference rule under
    /// `dob_rtob`): their observers and compensation are the core's
    /// extended step's (`low_speed::extended_step`).
    extended: bool,
    rtob_shares_dob_filter: bool,
    previous_input: bool,
    /// How the plant is stepped.
    plant: PlantShape,
    /// Every lane's plant has the same whole-period discretisation both
    /// ways (no selects; [`PlantShape::Period`] only).
    symmetric: bool,
    /// Some lane's friction model has a Stribeck bump (else the model is
    /// Coulomb + viscous throughout, its shape never looked up).
    stribeck: bool,
}

/// How a group's plant is stepped (the same for every lane).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PlantShape {
    /// Ideal current source with Coulomb + viscous friction: the core's
    /// whole-period step, its substeps in the scalar core where that is
    /// not done.
    Period,
    /// Any other plant with the static friction law: the core's substeps.
    Substeps,
    /// LuGre friction (ideal source or current lag): the core's LuGre
    /// plant, its bristle state `z` kept per lane.
    Lugre,
}

/// A quad's plant, in lanes: the core's own whole-period step, or a part
/// of the group's [`GroupPlant`].
#[derive(Clone, Copy, Debug)]
// One per quad, never moved in the loop: the size difference is harmless.
#[allow(clippy::large_enum_variant)]
enum LanePlant {
    Period(IdealPeriod<L>),
    Group,
}

impl Shape {
    /// Whether the sensor passes the plant through (no encoder, the true
    /// speed, no low-pass, no computation delay).
    fn sensor_is_exact(&self) -> bool {
        self.sensor == (false, VelocitySource::Ideal, false, false)
    }

    /// Whether commands reach the plant one period late.
    fn delayed(&self) -> bool {
        self.sensor.3
    }
}

/// A register's lanes as the core's lane number.
type L = Lanes<MOTORS_PER_REGISTER>;

/// Per-lane coefficients, read off each lane's config.
#[derive(Clone, Copy, Debug)]
struct Coefficients<'c> {
    sensor: SensorConfig<L>,
    // the controller's blocks, in lanes (the core's own step functions)
    dob: DobConfig<L>,
    rtob: RtobConfig<L>,
    model: StribeckModel<L, LaneShapes<'c, MOTORS_PER_REGISTER>>,
    velocity_pid: PidConfig<L>,
    position_pid: PidConfig<L>,
    speed_limit: L,
    inv_kt: L,
    limit: L,
    // the low-speed extensions (each present in every lane or in none)
    demand: Option<DemandRule<L>>,
    lugre: Option<LugreObserverLanes<'c, MOTORS_PER_REGISTER>>,
    // the plant (the core's)
    plant: LanePlant,
}

/// The shape and coefficients of a group, or `None` if a config is outside
/// the fast case (see the module docs). RegisterValues beyond `configs.len()` repeat
/// the last config.
fn plan(
    configs: &[ClosedLoopConfig<f64>],
) -> Option<(
    Shape,
    [Coefficients<'_>; REGISTERS_PER_GROUP],
    Option<GroupPlant>,
)> {
    let first = configs.first()?;
    let shape_of = |c: &ClosedLoopConfig<f64>| -> Option<Shape> {
        let k = &c.controller;
        let period = c.motor.ideal_plant();
        let previous_input = k.dob().uses_previous_input;
        let fast = !k.adapts()
            && *k.scaling() == Scaling::SI
            && k.rtob().observer.uses_previous_input == previous_input;
        fast.then_some(Shape {
            mode: k.mode(),
            sensor: c.sensor.structure(),
            compensation: k.compensation(),
            friction_from_reference: k.friction_from_reference(),
            low_speed: k.low_speed(),
            extended: k.is_extended(),
            rtob_shares_dob_filter: k.rtob_shares_dob_filter(),
            previous_input,
            plant: match (period, c.motor.lugre_plant()) {
                (Some(_), _) => PlantShape::Period,
                (None, Some(_)) => PlantShape::Lugre,
                (None, None) => PlantShape::Substeps,
            },
            symmetric: period.map_or(true, IdealPeriod::is_symmetric),
            stribeck: k.friction_model().has_stribeck,
        })
    };
    let shape = shape_of(first)?;
    let (mut symmetric, mut stribeck) = (true, false);
    for c in configs {
        let other = shape_of(c)?;
        if (Shape {
            symmetric: shape.symmetric,
            stribeck: shape.stribeck,
            ..other
        }) != shape
        {
            return None;
        }
        symmetric &= other.symmetric;
        stribeck |= other.stribeck;
    }
    let shape = Shape {
        symmetric,
        stribeck,
        ..shape
    };
    let lane = |l: usize| configs.get(l).or(configs.last()).unwrap_or(first);
    let [a, b, c, d] = [0, 1, 2, 3].map(|q| coefficients(q, &lane, shape.plant));
    let group = match shape.plant {
        PlantShape::Period => None,
        PlantShape::Substeps if voltage_driven(configs) => {
            let plant = |q: usize| {
                let each: [&ClosedLoopConfig<f64>; MOTORS_PER_REGISTER] =
                    core::array::from_fn(|j| lane(MOTORS_PER_REGISTER * q + j));
                StaticPlant::lanes(&all_of(&each, |c| c.motor.static_plant())?)
            };
            let [a, b, c, d] = [0, 1, 2, 3].map(plant);
            Some(GroupPlant::Voltage([a?, b?, c?, d?]))
        }
        PlantShape::Substeps => {
            // the plant of quads 2p and 2p + 1
            let plant = |p: usize| {
                let each: [&ClosedLoopConfig<f64>; 2 * MOTORS_PER_REGISTER] =
                    core::array::from_fn(|j| lane(2 * MOTORS_PER_REGISTER * p + j));
                StaticPlant::lanes(&all_of(&each, |c| c.motor.static_plant())?)
            };
            let [a, b] = [0, 1].map(plant);
            Some(GroupPlant::Static([a?, b?]))
        }
        PlantShape::Lugre => {
            let each: [&ClosedLoopConfig<f64>; GROUP_SIZE] = core::array::from_fn(lane);
            let plant = LugrePlant::lanes(&all_of(&each, |c| c.motor.lugre_plant())?)?;
            Some(GroupPlant::Lugre(plant))
        }
    };
    Some((shape, [a?, b?, c?, d?], group))
}

/// Whether some config's plant is voltage-driven.
fn voltage_driven(configs: &[ClosedLoopConfig<f64>]) -> bool {
    configs.iter().any(|c| {
        c.motor
            .static_plant()
            .is_some_and(StaticPlant::is_voltage_driven)
    })
}

/// The coefficients of quad `q`; `lane(l)` is the config of lane `l` of
/// the group (`None` if its plants cannot share lanes).
fn coefficients<'c>(
    q: usize,
    lane: &dyn Fn(usize) -> &'c ClosedLoopConfig<f64>,
    plant: PlantShape,
) -> Option<Coefficients<'c>> {
    let v = |f: &dyn Fn(&ClosedLoopConfig<f64>) -> f64| -> RegisterValues {
        core::array::from_fn(|j| f(lane(q * MOTORS_PER_REGISTER + j)))
    };
    let each: [&ClosedLoopConfig<f64>; MOTORS_PER_REGISTER] =
        core::array::from_fn(|j| lane(q * MOTORS_PER_REGISTER + j));
    let controllers = each.map(|c| &c.controller);
    let plant = match plant {
        PlantShape::Period => LanePlant::Period(IdealPeriod::lanes(&all_of(&each, |c| {
            c.motor.ideal_plant()
        })?)),
        PlantShape::Substeps | PlantShape::Lugre => LanePlant::Group,
    };
    let demand = lanes_of(&controllers, |k| k.demand_rule())?.map(|rules| DemandRule {
        gain: [
            Lanes::gather(&rules, |r| r.gain[0]),
            Lanes::gather(&rules, |r| r.gain[1]),
        ],
    });
    let lugre = lanes_of(&controllers, |k| k.lugre_observer())?;
    Some(Coefficients {
        demand,
        lugre: lugre.as_ref().map(LugreObserverLanes::new),
        sensor: SensorConfig::lanes(&each.map(|c| &c.sensor)),
        dob: DobConfig::lanes(&controllers.map(|k| k.dob())),
        rtob: RtobConfig::lanes(&controllers.map(|k| k.rtob())),
        model: StribeckModel::lanes(&controllers.map(|k| k.friction_model())),
        velocity_pid: PidConfig::lanes(&controllers.map(|k| k.velocity_pid())),
        position_pid: PidConfig::lanes(&controllers.map(|k| k.position_pid())),
        speed_limit: Lanes(v(&|c| c.controller.speed_limit())),
        inv_kt: Lanes(v(&|c| c.controller.inv_torque_constant())),
        limit: Lanes(v(&|c| c.controller.current_limit())),
        plant,
    })
}

/// `Some(part of each lane)` if every lane has `part`, `Some(None)` if
/// none has, `None` (the group falls back) if some have it.
#[allow(clippy::option_option)] // three cases, each with its own meaning
fn lanes_of<'c, C, R: ?Sized>(
    each: &[&'c C; MOTORS_PER_REGISTER],
    part: impl Fn(&'c C) -> Option<&'c R>,
) -> Option<Option<[&'c R; MOTORS_PER_REGISTER]>> {
    match all_of(each, |c| part(c)) {
        Some(all) => Some(Some(all)),
        None if each.iter().all(|c| part(c).is_none()) => Some(None),
        None => None,
    }
}

/// The loop's memory for the lanes.
#[derive(Clone, Copy, Debug, Default)]
struct State {
    theta: RegisterValues,
    omega: RegisterValues,
    /// `i[k-1]`, the last command after saturation.
    current: RegisterValues,
    /// The plant's armature current and current-loop integral (with a
    /// current lag or a voltage-driven motor).
    armature_current: RegisterValues,
    current_integral: RegisterValues,
    /// The LuGre bristle state `z`, rad (LuGre plants only).
    z: RegisterValues,
    /// The controller's LuGre observer's bristle torque (its
    /// `LugreObserverState`), N*m, and the loop's demand `p + i + d` of
    /// the last period, A (the `"demand"` rule's input).
    bristle: RegisterValues,
    demand: RegisterValues,
    /// The current and the load torque the group's plant is driven with
    /// over this period (a [`GroupPlant`] only).
    drive: RegisterValues,
    load: RegisterValues,
    /// With a computation delay: the command applied over this period (the
    /// one before `current`), and the one to apply over the next.
    applied: RegisterValues,
    pending: RegisterValues,
    sensor: SensorState<L>,
    dob: DobState<L>,
    rtob: DobState<L>,
    pid: PidState<L>,
    position_pid: PidState<L>,
}

/// A kernel output recorded per step: an index into [`Signals`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Out {
    Theta,
    ThetaMeas,
    Omega,
    OmegaMeas,
    IRef,
    Current,
    TauDisHat,
    TauExtHat,
    TauFric,
    P,
    I,
    D,
    Compensation,
    /// The position loop's speed command.
    SpeedCommand,
    /// The LuGre bristle state at the start of the period.
    Z,
}

/// A step's outputs, for the recording: one register of lanes per [`Out`].
#[derive(Clone, Copy, Debug, Default)]
struct Signals([RegisterValues; 15]);

impl Signals {
    #[inline(always)]
    fn set(&mut self, out: Out, values: RegisterValues) {
        self.0[out as usize] = values;
    }

    #[inline(always)]
    fn slot(&mut self, out: Out) -> &mut RegisterValues {
        &mut self.0[out as usize]
    }

    #[inline(always)]
    fn get(&self, out: Out) -> &RegisterValues {
        &self.0[out as usize]
    }
}

/// Where the kernel finds a recorded signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    /// An output of the step.
    Out(Out),
    /// An input of the step, the same for every lane.
    TauExt,
    /// See [`Source::TauExt`].
    OmegaRef,
    /// A value each lane keeps over the run (see [`constant`]).
    Constant,
}

impl Source {
    /// Where `field` is found in a group whose loop is `mode` (and whose
    /// plant has LuGre friction: `lugre`).
    fn of(field: Field, mode: ControlMode, lugre: bool) -> Self {
        match field {
            Field::Theta => Source::Out(Out::Theta),
            Field::ThetaMeas => Source::Out(Out::ThetaMeas),
            Field::Omega => Source::Out(Out::Omega),
            Field::OmegaMeas => Source::Out(Out::OmegaMeas),
            Field::IRef => Source::Out(Out::IRef),
            Field::Current => Source::Out(Out::Current),
            Field::TauDisHat => Source::Out(Out::TauDisHat),
            Field::TauExtHat => Source::Out(Out::TauExtHat),
            Field::TauFric => Source::Out(Out::TauFric),
            Field::P => Source::Out(Out::P),
            Field::I => Source::Out(Out::I),
            Field::D => Source::Out(Out::D),
            Field::Compensation => Source::Out(Out::Compensation),
            // the velocity loop follows the reference as given, or the
            // position loop's command
            Field::TauExt => Source::TauExt,
            Field::OmegaRef if mode == ControlMode::Position => Source::Out(Out::SpeedCommand),
            Field::OmegaRef => Source::OmegaRef,
            Field::Z if lugre => Source::Out(Out::Z),
            Field::CoulombHat
            | Field::CoulombHatNegative
            | Field::ViscousHat
            | Field::ViscousHatNegative
            | Field::Z => Source::Constant,
        }
    }
}

/// The per-lane values of a [`Source::Constant`] signal: a kernel lane
/// adapts nothing (its friction estimate is the model's own terms) and,
/// unless `lugre`, its plant has no bristle state (`z = 0`).
fn constant(configs: &[ClosedLoopConfig<f64>], field: Field, lugre: bool) -> Option<Vec<f64>> {
    let estimate = |c: &ClosedLoopConfig<f64>| {
        let sample = stribeck_core::Sample::default()
            .with_friction_estimate(&c.controller.friction_estimate(&Default::default()));
        sample.get(field)
    };
    (Source::of(field, ControlMode::None, lugre) == Source::Constant)
        .then(|| configs.iter().map(estimate).collect())
}

/// Whether a group of these configs (at most [`GROUP_SIZE`]) is taken
/// through the lane-parallel kernel on this CPU, rather than through the
/// scalar group loop (for tests and diagnostics; the results are the same).
pub fn takes(configs: &[ClosedLoopConfig<f64>]) -> bool {
    configs.len() <= GROUP_SIZE && available() && plan(configs).is_some()
}

/// Whether this CPU runs the kernel (x86-64 with AVX2).
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        pulp::x86::V3::is_available()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Runs the fast kernel on a group if the CPU and the group's configs allow
/// it (else `None`, nothing done). `rows[j]` is the group's part of field `j`.
/// Like the scalar group loop it checks `cancel` and the lanes' finiteness
/// once per chunk of steps ([`crate::guard`]), outside the packed arithmetic.
pub(crate) fn run_group(
    job: &Job<'_>,
    reference: Reference,
    configs: &[ClosedLoopConfig<f64>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
    cancel: &Cancel,
) -> Option<Result<[Metrics; GROUP_SIZE], GroupStop>> {
    #[cfg(target_arch = "x86_64")]
    {
        let simd = pulp::x86::V3::try_new()?;
        let (shape, coefficients, group) = plan(configs)?;
        let kernel = avx2::Kernel {
            job,
            reference,
            shape: &shape,
            c: &coefficients,
            plant: group.as_ref(),
            configs,
            fields,
            rows,
            cancel,
        };
        let acc = match kernel.run(simd) {
            Ok(acc) => acc,
            Err(stop) => return Some(Err(stop)),
        };
        Some(Ok(core::array::from_fn(|l| {
            let (q, j) = (l / MOTORS_PER_REGISTER, l % MOTORS_PER_REGISTER);
            let a = acc.get(q).copied().unwrap_or_else(LaneAccumulator::new);
            a.finish(j, job.steps, job.metrics, job.reference_of(l, reference))
        })))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (job, reference, configs, fields, rows, cancel, plan);
        None
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod feed;
#[cfg(target_arch = "x86_64")]
mod low_speed;
mod plant;
