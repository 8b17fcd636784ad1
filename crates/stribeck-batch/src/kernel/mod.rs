//! The lane-parallel `f64` kernel: [`GROUP_SIZE`] motors per group as
//! registers of lanes, one array per signal (structure of arrays), each
//! control period of a register one block of packed instructions over its
//! motors: with AVX-512 two registers of eight (`zmm`, the compares into
//! mask registers), with AVX2 four quads of four (`ymm`: `vmulpd`,
//! `vaddpd`, `vsubpd`, `vcmppd`, `vblendvpd`, `vmaxpd`/`vminpd`), one
//! register per signal: the core's [`Lanes`] compiled inside `pulp`'s
//! context for the level ([`SimdLevel`], the widest the CPU has unless the
//! job's `simd` limits it). The one source, `run`, is instantiated for
//! both widths. The
//! registers of a group are stepped one after the other within each period, so
//! their independent dependency chains overlap in the CPU. The only branches
//! in a period are on the group's structure (uniform across lanes), the
//! PID's common case (no lane at its output limit: the limited case's
//! selects are skipped, as the scalar step skips its branch) and the rare
//! fallback. The level is detected at run time through `pulp`'s safe tokens;
//! without AVX2 (or off x86-64) every group runs the scalar group loop, so the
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
//! [`Lanes`] of a register's motors, with configs gathered from the lanes' own
//! (`DobConfig::lanes`, ...). Each lane's operations are the `f64` step's,
//! in the same order, so the results are its to the bit. A group whose
//! controllers run a low-speed extension (the `"demand"` rule, the LuGre
//! observer, the `"reference"` rule under `dob_rtob`, adaptation of the
//! friction model) runs the core's extended step in lanes instead:
//! [`LowSpeedCompensation`] (the rule's `F_hat`, the one the RTOB removes,
//! the LuGre observer with each lane's own decay tables,
//! [`LugreObserverLanes`]) with the model's own or adapted magnitudes, and
//! the core's [`AdaptationLaw`] (each lane its own memory, band and speed,
//! its fit kept per lane and recorded as the core reports it), the
//! controller's bristle torque and the loop's demand kept per lane, one
//! SIMD call out of line
//! (`low_speed::extended_step`) that only the general instances make
//! (any sensor, and recording: whether a signal is recorded is a flag
//! there), so the common case's (the exact sensor, metrics only) keep
//! their registers.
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
//! register's controller, lanes side by side (`plant::GroupPlant`). The metrics'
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
//! whose configs is outside the fast case (scaled units; or configs of one
//! group that differ in mode, compensation, zero-speed rule, adaptation (on
//! or off), filter, sensor structure or the
//! plant's kind (whole period, substeps, LuGre), or of the lanes whose
//! plant steps together in the electrical model or the substeps: eight
//! for the static law, four if voltage-driven, all sixteen for LuGre) runs the
//! scalar group loop
//! (`Lane::run_group` of the scalar core) instead.
//! Tests check every motor bit for bit against [`ClosedLoopConfig::run`].

// without the `simd` feature the plan is never run (the scalar group loop takes every group)
#![cfg_attr(not(feature = "simd"), allow(dead_code, unused_imports))]

use plant::{GroupPlant, STATIC_LANES, VOLTAGE_LANES};
use stribeck_core::adaptation::{AdaptationConfig, AdaptationLaw};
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

/// Motors of one group: `R` registers of `M` lanes each, stepped one after
/// the other in each control period (so that their independent dependency
/// chains overlap in the CPU), four `ymm` registers of four `f64`s with
/// AVX2, two `zmm` registers of eight with AVX-512: the group, its plan and
/// its results are the same at every width.
pub const GROUP_SIZE: usize = 16;

/// The widest instructions a batch may run its groups with ([`crate::Job`]'s
/// `simd`); a CPU without them runs the widest it has below. The results
/// are the same bits at every level.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// The scalar group loop only (no kernel).
    Scalar,
    /// AVX2 (x86-64-v3): four motors per `ymm` register.
    Avx2,
    /// AVX-512 (x86-64-v4): eight motors per `zmm` register; the default,
    /// so that the CPU decides.
    #[default]
    Avx512,
}

impl SimdLevel {
    /// Every level, narrowest first.
    pub const ALL: [Self; 3] = [Self::Scalar, Self::Avx2, Self::Avx512];

    /// Parses `"scalar" | "avx2" | "avx512"`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == name)
    }

    /// The level's name, as [`SimdLevel::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Scalar => "scalar",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
        }
    }

    /// The widest level this CPU runs (detected once, at run time).
    pub fn available() -> Self {
        #[cfg(all(target_arch = "x86_64", feature = "simd"))]
        {
            if pulp::x86::V4::is_available() {
                return Self::Avx512;
            }
            if pulp::x86::V3::is_available() {
                return Self::Avx2;
            }
        }
        Self::Scalar
    }

    /// The level a batch limited to `self` runs at on this CPU.
    pub fn on_this_cpu(self) -> Self {
        self.min(Self::available())
    }
}

/// A register's lanes in memory: one `f64` per motor.
pub(crate) type RegisterValues<const M: usize> = [f64; M];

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
    /// `dob_rtob`, adaptation): their observers and compensation are the
    /// core's extended step's (`low_speed::extended_step`).
    extended: bool,
    /// The controllers adapt their friction model's Coulomb and viscous terms.
    adapts: bool,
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

/// A register's plant, in lanes: the core's own whole-period step, or a part
/// of the group's [`GroupPlant`].
#[derive(Clone, Copy, Debug)]
// One per register, never moved in the loop: the size difference is harmless.
#[allow(clippy::large_enum_variant)]
enum LanePlant<const M: usize> {
    Period(IdealPeriod<Lanes<M>>),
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

/// Per-lane coefficients, read off each lane's config.
#[derive(Clone, Copy, Debug)]
struct Coefficients<'c, const M: usize> {
    sensor: SensorConfig<Lanes<M>>,
    // the controller's blocks, in lanes (the core's own step functions)
    dob: DobConfig<Lanes<M>>,
    rtob: RtobConfig<Lanes<M>>,
    model: StribeckModel<Lanes<M>, LaneShapes<'c, M>>,
    velocity_pid: PidConfig<Lanes<M>>,
    position_pid: PidConfig<Lanes<M>>,
    speed_limit: Lanes<M>,
    inv_kt: Lanes<M>,
    limit: Lanes<M>,
    // the low-speed extensions (each present in every lane or in none)
    demand: Option<DemandRule<Lanes<M>>>,
    lugre: Option<LugreObserverLanes<'c, M>>,
    /// The adaptation's law in lanes, and each lane's own config (which
    /// turns its fit into the recorded SI estimates).
    adaptation: Option<(AdaptationLaw<Lanes<M>>, [&'c AdaptationConfig<f64>; M])>,
    // the plant (the core's)
    plant: LanePlant<M>,
}

/// The shape and coefficients of a group, in `R` registers of `M` lanes,
/// or `None` if a config is outside the fast case (see the module docs).
/// Lanes beyond `configs.len()` repeat the last config.
fn plan<const M: usize, const R: usize>(
    configs: &[ClosedLoopConfig<f64>],
) -> Option<(Shape, [Coefficients<'_, M>; R], Option<GroupPlant>)> {
    const { assert!(M * R == GROUP_SIZE) };
    let first = configs.first()?;
    let shape_of = |c: &ClosedLoopConfig<f64>| -> Option<Shape> {
        let k = &c.controller;
        let period = c.motor.ideal_plant();
        let previous_input = k.dob().uses_previous_input;
        let fast =
            *k.scaling() == Scaling::SI && k.rtob().observer.uses_previous_input == previous_input;
        fast.then_some(Shape {
            mode: k.mode(),
            sensor: c.sensor.structure(),
            compensation: k.compensation(),
            friction_from_reference: k.friction_from_reference(),
            low_speed: k.low_speed(),
            extended: k.is_extended(),
            adapts: k.adapts(),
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
    let registers = every(|q| coefficients::<M>(q, &lane, shape.plant))?;
    let group = match shape.plant {
        PlantShape::Period => None,
        PlantShape::Substeps if voltage_driven(configs) => {
            let plant = |q: usize| {
                let each: [&ClosedLoopConfig<f64>; VOLTAGE_LANES] =
                    core::array::from_fn(|j| lane(VOLTAGE_LANES * q + j));
                StaticPlant::lanes(&all_of(&each, |c| c.motor.static_plant())?)
            };
            Some(GroupPlant::Voltage(every(plant)?))
        }
        PlantShape::Substeps => {
            // the plant of lanes 8p to 8p + 7
            let plant = |p: usize| {
                let each: [&ClosedLoopConfig<f64>; STATIC_LANES] =
                    core::array::from_fn(|j| lane(STATIC_LANES * p + j));
                StaticPlant::lanes(&all_of(&each, |c| c.motor.static_plant())?)
            };
            Some(GroupPlant::Static(every(plant)?))
        }
        PlantShape::Lugre => {
            let each: [&ClosedLoopConfig<f64>; GROUP_SIZE] = core::array::from_fn(lane);
            let plant = LugrePlant::lanes(&all_of(&each, |c| c.motor.lugre_plant())?)?;
            Some(GroupPlant::Lugre(plant))
        }
    };
    Some((shape, registers, group))
}

/// `[part(0), ..., part(N - 1)]` if every part is there.
fn every<T, const N: usize>(part: impl FnMut(usize) -> Option<T>) -> Option<[T; N]> {
    let parts: Option<Vec<T>> = (0..N).map(part).collect();
    parts?.try_into().ok()
}

/// Whether some config's plant is voltage-driven.
fn voltage_driven(configs: &[ClosedLoopConfig<f64>]) -> bool {
    configs.iter().any(|c| {
        c.motor
            .static_plant()
            .is_some_and(StaticPlant::is_voltage_driven)
    })
}

/// The coefficients of register `q`; `lane(l)` is the config of lane `l`
/// of the group (`None` if its plants cannot share lanes).
fn coefficients<'c, const M: usize>(
    q: usize,
    lane: &dyn Fn(usize) -> &'c ClosedLoopConfig<f64>,
    plant: PlantShape,
) -> Option<Coefficients<'c, M>> {
    let v = |f: &dyn Fn(&ClosedLoopConfig<f64>) -> f64| -> RegisterValues<M> {
        core::array::from_fn(|j| f(lane(q * M + j)))
    };
    let each: [&ClosedLoopConfig<f64>; M] = core::array::from_fn(|j| lane(q * M + j));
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
    let adaptation = lanes_of(&controllers, |k| k.adaptation())?
        .map(|each| (AdaptationLaw::lanes(&each.map(|a| a.law())), each));
    Some(Coefficients {
        demand,
        adaptation,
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
fn lanes_of<'c, C, R: ?Sized, const M: usize>(
    each: &[&'c C; M],
    part: impl Fn(&'c C) -> Option<&'c R>,
) -> Option<Option<[&'c R; M]>> {
    match all_of(each, |c| part(c)) {
        Some(all) => Some(Some(all)),
        None if each.iter().all(|c| part(c).is_none()) => Some(None),
        None => None,
    }
}

/// The loop's memory for the lanes.
#[derive(Clone, Copy, Debug)]
struct State<const M: usize> {
    theta: RegisterValues<M>,
    omega: RegisterValues<M>,
    /// `i[k-1]`, the last command after saturation.
    current: RegisterValues<M>,
    /// The plant's armature current and current-loop integral (with a
    /// current lag or a voltage-driven motor).
    armature_current: RegisterValues<M>,
    current_integral: RegisterValues<M>,
    /// The LuGre bristle state `z`, rad (LuGre plants only).
    z: RegisterValues<M>,
    /// The controller's LuGre observer's bristle torque (its
    /// `LugreObserverState`), N*m, and the loop's demand `p + i + d` of
    /// the last period, A (the `"demand"` rule's input).
    bristle: RegisterValues<M>,
    demand: RegisterValues<M>,
    /// The current and the load torque the group's plant is driven with
    /// over this period (a [`GroupPlant`] only).
    drive: RegisterValues<M>,
    load: RegisterValues<M>,
    /// With a computation delay: the command applied over this period (the
    /// one before `current`), and the one to apply over the next.
    applied: RegisterValues<M>,
    pending: RegisterValues<M>,
    sensor: SensorState<Lanes<M>>,
    dob: DobState<Lanes<M>>,
    rtob: DobState<Lanes<M>>,
    pid: PidState<Lanes<M>>,
    position_pid: PidState<Lanes<M>>,
}

impl<const M: usize> Default for State<M> {
    fn default() -> Self {
        let zero = [0.0; M];
        Self {
            theta: zero,
            omega: zero,
            current: zero,
            armature_current: zero,
            current_integral: zero,
            z: zero,
            bristle: zero,
            demand: zero,
            drive: zero,
            load: zero,
            applied: zero,
            pending: zero,
            sensor: Default::default(),
            dob: Default::default(),
            rtob: Default::default(),
            pid: Default::default(),
            position_pid: Default::default(),
        }
    }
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
    /// The adapted friction estimate after the step (adapting groups only).
    CoulombHat,
    CoulombHatNegative,
    ViscousHat,
    ViscousHatNegative,
}

impl Out {
    /// How many there are.
    const COUNT: usize = Out::ViscousHatNegative as usize + 1;

    /// The adapted estimates, each with its field.
    const ESTIMATES: [(Out, Field); 4] = [
        (Out::CoulombHat, Field::CoulombHat),
        (Out::CoulombHatNegative, Field::CoulombHatNegative),
        (Out::ViscousHat, Field::ViscousHat),
        (Out::ViscousHatNegative, Field::ViscousHatNegative),
    ];
}

/// A step's outputs, for the recording: one register of lanes per [`Out`].
#[derive(Clone, Copy, Debug)]
struct Signals<const M: usize>([RegisterValues<M>; Out::COUNT]);

impl<const M: usize> Default for Signals<M> {
    fn default() -> Self {
        Self([[0.0; M]; Out::COUNT])
    }
}

impl<const M: usize> Signals<M> {
    #[inline(always)]
    fn set(&mut self, out: Out, values: RegisterValues<M>) {
        self.0[out as usize] = values;
    }

    #[inline(always)]
    fn slot(&mut self, out: Out) -> &mut RegisterValues<M> {
        &mut self.0[out as usize]
    }

    #[inline(always)]
    fn get(&self, out: Out) -> &RegisterValues<M> {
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
    /// Where `field` is found in a group whose loop is `mode` (whose plant
    /// has LuGre friction: `lugre`; whose controllers adapt: `adapts`).
    fn of(field: Field, mode: ControlMode, lugre: bool, adapts: bool) -> Self {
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
            Field::CoulombHat if adapts => Source::Out(Out::CoulombHat),
            Field::CoulombHatNegative if adapts => Source::Out(Out::CoulombHatNegative),
            Field::ViscousHat if adapts => Source::Out(Out::ViscousHat),
            Field::ViscousHatNegative if adapts => Source::Out(Out::ViscousHatNegative),
            Field::CoulombHat
            | Field::CoulombHatNegative
            | Field::ViscousHat
            | Field::ViscousHatNegative
            | Field::Z => Source::Constant,
        }
    }
}

/// The per-lane values of a [`Source::Constant`] signal: unless `adapts`,
/// a lane's friction estimate is the model's own terms and, unless `lugre`,
/// its plant has no bristle state (`z = 0`).
fn constant(
    configs: &[ClosedLoopConfig<f64>],
    field: Field,
    lugre: bool,
    adapts: bool,
) -> Option<Vec<f64>> {
    let estimate = |c: &ClosedLoopConfig<f64>| {
        let sample = stribeck_core::Sample::default()
            .with_friction_estimate(&c.controller.friction_estimate(&Default::default()));
        sample.get(field)
    };
    (Source::of(field, ControlMode::None, lugre, adapts) == Source::Constant)
        .then(|| configs.iter().map(estimate).collect())
}

/// Whether a group of these configs (at most [`GROUP_SIZE`]) is taken
/// through the lane-parallel kernel on this CPU, rather than through the
/// scalar group loop (for tests and diagnostics; the results are the same).
pub fn takes(configs: &[ClosedLoopConfig<f64>]) -> bool {
    takes_at(configs, SimdLevel::default())
}

/// [`takes`] for a batch limited to `limit` ([`crate::Job`]'s `simd`).
pub fn takes_at(configs: &[ClosedLoopConfig<f64>], limit: SimdLevel) -> bool {
    configs.len() <= GROUP_SIZE
        && match limit.on_this_cpu() {
            SimdLevel::Scalar => false,
            SimdLevel::Avx2 => plan::<4, 4>(configs).is_some(),
            SimdLevel::Avx512 => plan::<8, 2>(configs).is_some(),
        }
}

/// Whether this CPU runs the kernel (x86-64 with AVX2 or AVX-512).
pub fn available() -> bool {
    SimdLevel::available() > SimdLevel::Scalar
}

/// A group's batch, inputs and outputs, for [`run_group`].
type Group<'a, 'j> = (
    &'a Job<'j>,
    Reference,
    &'a [ClosedLoopConfig<f64>],
    &'a [Field],
);

/// The results of a group (or `None`: the scalar group loop must run it).
type GroupRun = Option<Result<[Metrics; GROUP_SIZE], GroupStop>>;

/// Runs the fast kernel on a group at the widest level the CPU and the
/// job's `simd` allow, if the group's configs allow it (else `None`,
/// nothing done). `rows[j]` is the group's part of field `j`.
/// Like the scalar group loop it checks `cancel` and the lanes' finiteness
/// once per chunk of steps ([`crate::guard`]), outside the packed arithmetic.
pub(crate) fn run_group(
    job: &Job<'_>,
    reference: Reference,
    configs: &[ClosedLoopConfig<f64>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
    cancel: &Cancel,
) -> GroupRun {
    let group = (job, reference, configs, fields);
    #[cfg(all(target_arch = "x86_64", feature = "simd"))]
    {
        match job.simd.on_this_cpu() {
            SimdLevel::Avx512 => run_at::<8, 2, _>(pulp::x86::V4::try_new()?, group, rows, cancel),
            SimdLevel::Avx2 => run_at::<4, 4, _>(pulp::x86::V3::try_new()?, group, rows, cancel),
            SimdLevel::Scalar => None,
        }
    }
    #[cfg(not(all(target_arch = "x86_64", feature = "simd")))]
    {
        let _ = (group, rows, cancel, plan::<4, 4>);
        None
    }
}

/// [`run_group`] in `R` registers of `M` lanes, in the context of `simd`.
#[cfg(all(target_arch = "x86_64", feature = "simd"))]
fn run_at<const M: usize, const R: usize, S: pulp::Simd>(
    simd: S,
    (job, reference, configs, fields): Group<'_, '_>,
    rows: &mut [&mut [f64]],
    cancel: &Cancel,
) -> GroupRun {
    let (shape, coefficients, group) = plan::<M, R>(configs)?;
    let kernel = run::Kernel {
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
        let (q, j) = (l / M, l % M);
        let a = acc.get(q).copied().unwrap_or_else(LaneAccumulator::new);
        a.finish(j, job.steps, job.metrics, job.reference_of(l, reference))
    })))
}

#[cfg(all(target_arch = "x86_64", feature = "simd"))]
mod feed;
#[cfg(all(target_arch = "x86_64", feature = "simd"))]
mod low_speed;
mod plant;
#[cfg(all(target_arch = "x86_64", feature = "simd"))]
mod run;
