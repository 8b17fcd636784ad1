//! The control periods of a group, `R` registers of `M` motors each, in
//! packed instructions (the context of `pulp`'s token `S`: `V4` with
//! AVX-512, `V3` with AVX2): the kernel's arithmetic, operation for
//! operation the scalar core's (see the parent module's docs for what it
//! mirrors). One source for every width.

use stribeck_core::adaptation::{AdaptationConfig, AdaptationState};
use stribeck_core::blocks::{Command, Observers};
use stribeck_core::sensor::Measurement;
use stribeck_core::{ClosedLoopConfig, ControlMode, Lanes, MotorState, Number, Sample, StepInput};

use super::feed::{Feed, LaneReferences, PerLane, Shared, Track};
use super::low_speed::extended_step;
use super::plant::group_plant;
use super::{
    constant, Coefficients, GroupPlant, LanePlant, Out, PlantShape, Shape, Signals, Source, State,
    GROUP_SIZE,
};
use crate::metrics::{direction, LaneAccumulator, Reference};
use crate::record::{ColumnRecorder, Rows};
use crate::{Cancel, Field, GroupStop, Job};

/// A group's whole run.
pub(super) struct Kernel<'a, 'j, 'r, const M: usize, const R: usize> {
    pub(super) job: &'a Job<'j>,
    pub(super) reference: Reference,
    pub(super) shape: &'a Shape,
    pub(super) c: &'a [Coefficients<'a, M>; R],
    pub(super) plant: Option<&'a GroupPlant>,
    pub(super) configs: &'a [ClosedLoopConfig<f64>],
    pub(super) fields: &'a [Field],
    pub(super) rows: &'a mut [&'r mut [f64]],
    pub(super) cancel: &'a Cancel,
}

/// Each register's metrics, or why the group stopped.
type Output<const M: usize, const R: usize> = Result<[LaneAccumulator<M>; R], GroupStop>;

impl<const M: usize, const R: usize> Kernel<'_, '_, '_, M, R> {
    /// Runs the group: picks the instance of [`steps`] for its structure
    /// (the feed, the loop, the sensor and recording) and
    /// hands that instance alone to `pulp`, compiled with `S`'s features
    /// enabled (every call below it inlined). One context per instance keeps
    /// each a function of its own, whose stack frame is one instance's (all
    /// of them inlined into one context would need several MiB of stack in
    /// a debug build).
    pub(super) fn run<S: pulp::Simd>(self, simd: S) -> Output<M, R> {
        let Kernel {
            job,
            reference,
            shape,
            c,
            plant,
            configs,
            fields,
            rows,
            cancel,
        } = self;
        let a = (job, reference, shape, c, configs, fields, cancel, plant);
        // shared inputs (the common case) are broadcast as they always were; the
        // per-lane feed is a separate instance, so it costs them nothing
        if job.per_motor.is_empty() {
            by_shape(simd, a, rows, Shared::new(job.inputs))
        } else {
            by_shape(simd, a, rows, PerLane::<M, R>::new(job, configs.len()))
        }
    }
}

fn by_shape<S: pulp::Simd, const M: usize, const R: usize, F: Feed<M>>(
    simd: S,
    a: Args<'_, '_, M, R>,
    rows: &mut [&mut [f64]],
    feed: F,
) -> Output<M, R> {
    use ControlMode::{None as Torque, Position, Velocity};
    use PlantShape::{Lugre, Period, Substeps};
    // a group whose models have no Stribeck bump runs an instance without
    // it, and a group whose plant takes substeps (static law or LuGre) an
    // instance of its own (with the substeps inlined in the same loop, the
    // whole-period step lost its registers: 49.9 instructions per
    // motor-step of the common case where 43.0 without them; they are now
    // one call, `group_plant`, in the substeps' instances only); the
    // substeps' groups always take the model's bump
    match (a.2.mode, a.2.plant, a.2.stribeck) {
        (Torque, Period, false) => {
            by_sensor::<false, false, false, false, S, M, R, F>(simd, a, rows, feed)
        }
        (Torque, Period, true) => {
            by_sensor::<false, false, true, false, S, M, R, F>(simd, a, rows, feed)
        }
        (Torque, Substeps | Lugre, _) => {
            by_sensor::<false, false, true, true, S, M, R, F>(simd, a, rows, feed)
        }
        (Velocity, Period, false) => {
            by_sensor::<true, false, false, false, S, M, R, F>(simd, a, rows, feed)
        }
        (Velocity, Period, true) => {
            by_sensor::<true, false, true, false, S, M, R, F>(simd, a, rows, feed)
        }
        (Velocity, Substeps | Lugre, _) => {
            by_sensor::<true, false, true, true, S, M, R, F>(simd, a, rows, feed)
        }
        (Position, Period, false) => {
            by_sensor::<true, true, false, false, S, M, R, F>(simd, a, rows, feed)
        }
        (Position, Period, true) => {
            by_sensor::<true, true, true, false, S, M, R, F>(simd, a, rows, feed)
        }
        (Position, Substeps | Lugre, _) => {
            by_sensor::<true, true, true, true, S, M, R, F>(simd, a, rows, feed)
        }
    }
}

/// [`by_shape`] after the loop and the model: the common case (the exact
/// sensor, its reading the plant's, and nothing recorded) or the general
/// instance (any sensor, a low-speed extension, recording: whether anything
/// is recorded is a flag there, so each shape compiles two instances, not
/// four: the kernel's build time is in its instances, and a recording's time
/// in its memory writes, to which the flag adds little: 7.7 instructions per
/// motor-step with four signals, callgrind).
fn by_sensor<
    const VELOCITY: bool,
    const POSITION: bool,
    const STRIBECK: bool,
    const SUBSTEPS: bool,
    S: pulp::Simd,
    const M: usize,
    const R: usize,
    F: Feed<M>,
>(
    simd: S,
    a: Args<'_, '_, M, R>,
    rows: &mut [&mut [f64]],
    feed: F,
) -> Output<M, R> {
    // (a low-speed extension takes the general instance: the common case's
    // then has no branch to it)
    let record = !a.5.is_empty();
    if a.2.sensor_is_exact() && !a.2.extended && !record {
        pulp::Simd::vectorize(
            simd,
            Instance::<VELOCITY, POSITION, false, STRIBECK, SUBSTEPS, S, M, R, F> {
                simd,
                a,
                rows,
                feed,
                record: false,
            },
        )
    } else {
        pulp::Simd::vectorize(
            simd,
            Instance::<VELOCITY, POSITION, true, STRIBECK, SUBSTEPS, S, M, R, F> {
                simd,
                a,
                rows,
                feed,
                record,
            },
        )
    }
}

/// One instance of [`steps`], as `pulp` runs it.
struct Instance<
    'a,
    'j,
    'r,
    'g,
    const VELOCITY: bool,
    const POSITION: bool,
    const SENSED: bool,
    const STRIBECK: bool,
    const SUBSTEPS: bool,
    S,
    const M: usize,
    const R: usize,
    F,
> {
    simd: S,
    a: Args<'a, 'j, M, R>,
    rows: &'g mut [&'r mut [f64]],
    feed: F,
    /// Whether anything is recorded (the general instance only: the
    /// common case's is `false`).
    record: bool,
}

impl<
        const VELOCITY: bool,
        const POSITION: bool,
        const SENSED: bool,
        const STRIBECK: bool,
        const SUBSTEPS: bool,
        S: pulp::Simd,
        const M: usize,
        const R: usize,
        F: Feed<M>,
    > pulp::WithSimd
    for Instance<'_, '_, '_, '_, VELOCITY, POSITION, SENSED, STRIBECK, SUBSTEPS, S, M, R, F>
{
    type Output = Output<M, R>;

    #[inline(always)]
    fn with_simd<T: pulp::Simd>(self, _: T) -> Output<M, R> {
        // the common case's `false` is a constant there, so it records nothing
        let record = SENSED && self.record;
        steps::<VELOCITY, POSITION, SENSED, STRIBECK, SUBSTEPS, S, M, R, F>(
            self.simd, self.a, self.rows, self.feed, record,
        )
    }
}

type Args<'a, 'j, const M: usize, const R: usize> = (
    &'a Job<'j>,
    Reference,
    &'a Shape,
    &'a [Coefficients<'a, M>; R],
    &'a [ClosedLoopConfig<f64>],
    &'a [Field],
    &'a Cancel,
    Option<&'a GroupPlant>,
);

/// Every control period of the group, the registers one after the other in
/// each; after each chunk of periods, the cancel flag and the lanes'
/// finiteness (see [`crate::guard`]).
#[inline(always)]
fn steps<
    const VELOCITY: bool,
    const POSITION: bool,
    const SENSED: bool,
    const STRIBECK: bool,
    const SUBSTEPS: bool,
    S: pulp::Simd,
    const M: usize,
    const R: usize,
    F: Feed<M>,
>(
    simd: S,
    (job, reference, shape, c, configs, fields, cancel, plant): Args<'_, '_, M, R>,
    rows: &mut [&mut [f64]],
    mut feed: F,
    record: bool,
) -> Output<M, R> {
    let steps = job.steps;
    let mut state = [State::<M>::default(); R];
    let mut acc = [LaneAccumulator::<M>::new(); R];
    let mut signals = [Signals::<M>::default(); R];
    // (apart from `state`: only the extended step's call sees it)
    let mut adaptation = [AdaptationState::<Lanes<M>>::default(); R];
    let r = reference.value;
    let band = job.metrics.settling_band * r.abs();
    // a reference per motor (only with per-lane inputs): each lane's, for the metrics
    let lane_references = (F::PER_LANE && job.per_motor.omega_ref.is_some())
        .then(|| LaneReferences::new(job, reference, configs.len()));
    let substeps = configs
        .iter()
        .map(|c| c.motor.substeps())
        .max()
        .unwrap_or(1);
    let chunk = crate::guard::chunk(substeps, configs.len());
    let lugre = shape.plant == PlantShape::Lugre;
    let sources: Vec<Source> = fields
        .iter()
        .map(|f| Source::of(*f, shape.mode, lugre, shape.adapts))
        .collect();
    let rows = Rows::new(fields, rows, configs.len(), steps);
    let mut recorder = ColumnRecorder::<GROUP_SIZE>::new(rows, |field| {
        constant(configs, field, lugre, shape.adapts)
    });
    let mut from = 0;
    while from < steps {
        let to = steps.min(from.saturating_add(chunk));
        for n in from..to {
            feed.seek(n);
            if n + 1 == steps || job.metrics.at == Some(n) {
                for (a, s) in acc.iter_mut().zip(&state) {
                    if n + 1 == steps {
                        a.final_omega = s.omega;
                        a.final_theta = s.theta;
                    }
                    if job.metrics.at == Some(n) {
                        a.omega_at = s.omega;
                    }
                }
            }
            // once per step, as the registers share it (or index it: one reference per lane)
            let track = match &lane_references {
                Some(refs) => Track::Lanes(refs, n),
                None if n >= reference.from && r != 0.0 => Track::Shared(r, band, n as i64),
                None => Track::Off,
            };
            let mut need = 0;
            for q in 0..R {
                let (Some(c), Some(st), Some(ad), Some(ac), Some(sg)) = (
                    c.get(q),
                    state.get_mut(q),
                    adaptation.get_mut(q),
                    acc.get_mut(q),
                    signals.get_mut(q),
                ) else {
                    continue;
                };
                let inputs = (&feed, q);
                need |= step::<VELOCITY, POSITION, SENSED, STRIBECK, SUBSTEPS, S, M, R, F>(
                    simd,
                    shape,
                    c,
                    (st, ad),
                    ac,
                    (sg, record),
                    inputs,
                    track,
                ) << (q * M);
            }
            if SUBSTEPS {
                if let Some(plant) = plant {
                    group_plant(simd, plant, &mut state, &mut signals, record);
                }
            }
            if need != 0 {
                fall_back(configs, &mut state, &mut signals, &feed, need);
            }
            if record {
                buffer(&mut recorder, &sources, &signals, &feed);
            }
        }
        if record {
            recorder.flush();
        }
        if let Some(lane) = (0..configs.len()).position(|l| {
            let (q, j) = (l / M, l % M);
            let bounded = crate::guard::bounded;
            state
                .get(q)
                .is_some_and(|s| !(bounded(s.theta[j]) && bounded(s.omega[j])))
        }) {
            return Err(GroupStop::Diverged { lane, by: to });
        }
        if cancel.requested() {
            return Err(GroupStop::Cancelled);
        }
        from = to;
    }
    Ok(acc)
}

/// One control period of every lane; returns the lanes whose plant step
/// is done (elsewhere the core must take it, theta and omega left as
/// they were).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn step<
    const VELOCITY: bool,
    const POSITION: bool,
    const SENSED: bool,
    const STRIBECK: bool,
    const SUBSTEPS: bool,
    S: pulp::Simd,
    const M: usize,
    const R: usize,
    F: Feed<M>,
>(
    simd: S,
    shape: &Shape,
    c: &Coefficients<'_, M>,
    (s, adaptation): (&mut State<M>, &mut AdaptationState<Lanes<M>>),
    acc: &mut LaneAccumulator<M>,
    (out, record): (&mut Signals<M>, bool),
    (input, q): (&F, usize),
    track: Track<'_, M, R>,
) -> u32 {
    let (theta, omega) = (Lanes(s.theta), Lanes(s.omega));
    // the sensor (the core's, in lanes): encoder, speed source, low-pass, noise
    let noise = input.velocity_noise(q);
    let reading = if SENSED {
        c.sensor.measure(&mut s.sensor, theta, omega, noise)
    } else {
        Measurement::exact(theta, omega, noise)
    };
    let measured = reading.omega;
    // the controller: the core's blocks, in lanes
    let theta_measured = reading.theta;
    let (dis, ext, speed_command, (comp, pid)) = if SENSED && shape.extended {
        let speed_command = speed_command::<POSITION, M, F>(c, s, (input, q), theta_measured);
        let reference = if VELOCITY {
            speed_command
        } else {
            Lanes::<M>::ZERO
        };
        let speeds = [measured, speed_command, reference];
        let command = command::<VELOCITY, M>(c);
        let adapting = c
            .adaptation
            .as_ref()
            .map(|(law, _)| (law, &mut *adaptation));
        let (estimates, step) = extended_step(simd, shape, c, &command, s, adapting, &speeds);
        if record {
            if let Some((_, each)) = &c.adaptation {
                record_estimates(out, each, adaptation);
            }
        }
        (estimates[0], estimates[1], speed_command, step)
    } else {
        let observers = Observers {
            dob: &c.dob,
            rtob: &c.rtob,
            shared_filter: shape.rtob_shares_dob_filter,
            previous_input: shape.previous_input,
        };
        let current = Lanes(s.current);
        let dis = observers.disturbance(&mut s.dob, current, measured);
        let friction = model::<STRIBECK, M>(c, measured);
        let ext = observers.reaction(&mut s.rtob, current, measured, friction, dis);
        let speed_command = speed_command::<POSITION, M, F>(c, s, (input, q), theta_measured);
        let from_reference = shape.friction_from_reference;
        let at_reference = || model::<STRIBECK, M>(c, speed_command);
        let torque =
            (shape.compensation).torque([dis, ext], friction, from_reference, at_reference);
        let reference = if VELOCITY {
            speed_command
        } else {
            Lanes::<M>::ZERO
        };
        let step = command::<VELOCITY, M>(c).step(&mut s.pid, measured, reference, torque);
        (dis, ext, speed_command, step)
    };
    if record {
        out.set(Out::P, pid.p.0);
        out.set(Out::I, pid.i.0);
        out.set(Out::D, pid.d.0);
        if POSITION {
            out.set(Out::SpeedCommand, speed_command.0);
        }
    }
    let cmd = pid.total;
    // metrics of sample k (the state at t, what is applied over the period)
    acc.running.record(omega, ext - input.tau_ext(q), cmd);
    match track {
        Track::Off => {}
        Track::Shared(r, band, n) => {
            let [r, sign, band] = [r, direction(r), band].map(Lanes::splat);
            let outside = acc.running.track(omega, r, sign, band);
            for (last, outside) in acc.last_outside.iter_mut().zip(outside.flags()) {
                if outside {
                    *last = n;
                }
            }
        }
        Track::Lanes(refs, n) => refs.register(q).track(acc, omega, n),
    }
    // plant: the core's whole-period step (the torque read again rather
    // than kept live in a register across the metrics)
    let tau = input.tau_ext(q);
    // what reaches the plant: this period's command, or with a computation
    // delay the last one (`ClosedLoopConfig::step`'s `pending_current`)
    let applied = if SENSED && shape.delayed() {
        s.applied = core::mem::replace(&mut s.pending, cmd.0);
        Lanes(s.applied)
    } else {
        cmd
    };
    let i = applied + input.current_noise(q);
    let (plant, need) = match &c.plant {
        LanePlant::Period(period) => {
            let p = period.step([theta, omega], i, tau, shape.symmetric);
            // (the bits of flags take a dozen instructions: only where needed)
            let need = if p.all_done { 0 } else { (!p.done).bits() };
            ([p.theta, p.omega, p.friction, i], need)
        }
        // the group's plant, after every register's controller (see `group_plant`)
        LanePlant::Group if SUBSTEPS => {
            (s.drive, s.load) = (i.0, tau.0);
            ([theta, omega, Lanes::<M>::ZERO, i], 0)
        }
        // the plan gives the group's plant to the SUBSTEPS instances only
        // (here its code would cost the whole-period step its registers):
        // should it come here, every lane takes the core's own step
        LanePlant::Group => ([theta, omega, Lanes::<M>::ZERO, i], (1 << M) - 1),
    };
    let [theta_next, omega_next, friction, current] = plant;
    s.theta = theta_next.0;
    s.omega = omega_next.0;
    s.current = cmd.0;
    if record {
        out.set(Out::TauFric, friction.0);
        out.set(Out::Theta, theta.0);
        out.set(Out::Omega, omega.0);
        out.set(Out::ThetaMeas, reading.theta.0);
        out.set(Out::OmegaMeas, measured.0);
        out.set(Out::IRef, cmd.0);
        out.set(Out::Current, current.0);
        out.set(Out::TauDisHat, dis.0);
        out.set(Out::TauExtHat, ext.0);
        out.set(Out::Compensation, comp.0);
    }
    need
}

/// The friction estimates of adapting lanes after their step, each lane's
/// fit in SI units by its own config (the core's `friction_estimate`).
#[inline(never)]
fn record_estimates<const M: usize>(
    out: &mut Signals<M>,
    each: &[&AdaptationConfig<f64>; M],
    state: &AdaptationState<Lanes<M>>,
) {
    for (j, config) in each.iter().enumerate() {
        let sample =
            Sample::default().with_friction_estimate(&config.adapted_line(&state.line_of(j)));
        for (o, field) in Out::ESTIMATES {
            if let Some(slot) = out.slot(o).get_mut(j) {
                *slot = sample.get(field);
            }
        }
    }
}

/// How register `c` forms its command (torque mode unless `VELOCITY`).
#[inline(always)]
fn command<'a, const VELOCITY: bool, const M: usize>(
    c: &'a Coefficients<'_, M>,
) -> Command<'a, Lanes<M>> {
    Command {
        pid: &c.velocity_pid,
        inv_torque_constant: c.inv_kt,
        current_limit: c.limit,
        velocity: VELOCITY,
        derivative: c.velocity_pid.has_derivative(),
    }
}

/// The speed the velocity loop follows: `omega_ref`, plus the position
/// loop's output (from the measured angle `theta`) in position mode.
#[inline(always)]
fn speed_command<const POSITION: bool, const M: usize, F: Feed<M>>(
    c: &Coefficients<'_, M>,
    s: &mut State<M>,
    (input, q): (&F, usize),
    theta: Lanes<M>,
) -> Lanes<M> {
    if POSITION {
        let pid = c.position_pid.step(
            &mut s.position_pid,
            input.theta_ref(q),
            theta,
            input.omega_ref(q),
            c.speed_limit,
        );
        pid.total
    } else {
        input.omega_ref(q)
    }
}

/// The controller's `F_hat(omega)`, with the Stribeck bump only in a group
/// where some lane's model has one ([`Shape`]'s `stribeck`).
#[inline(always)]
fn model<const STRIBECK: bool, const M: usize>(
    c: &Coefficients<'_, M>,
    omega: Lanes<M>,
) -> Lanes<M> {
    if STRIBECK {
        c.model.torque(omega)
    } else {
        c.model.coulomb_viscous.torque(omega)
    }
}

/// The plant step of the lanes in `need`, by the core's own code.
#[inline(never)]
#[cold]
fn fall_back<const M: usize, const R: usize>(
    configs: &[ClosedLoopConfig<f64>],
    states: &mut [State<M>; R],
    signals: &mut [Signals<M>; R],
    feed: &impl Feed<M>,
    need: u32,
) {
    for l in 0..GROUP_SIZE {
        if need & (1 << l) == 0 {
            continue;
        }
        let (q, j) = (l / M, l % M);
        let (Some(config), Some(s), Some(out)) = (
            configs.get(l).or(configs.last()),
            states.get_mut(q),
            signals.get_mut(q),
        ) else {
            continue;
        };
        let mut motor = MotorState {
            theta: s.theta[j],
            omega: s.omega[j],
            current: s.armature_current[j],
            current_error_integral: s.current_integral[j],
            z: s.z[j],
        };
        let input = feed.lane(l);
        let command = if config.sensor.computation_delay() {
            s.applied[j]
        } else {
            s.current[j]
        };
        let applied = command + input.current_noise;
        let plant = config.motor.step(&mut motor, applied, input.tau_ext);
        s.theta[j] = motor.theta;
        s.omega[j] = motor.omega;
        s.armature_current[j] = motor.current;
        s.current_integral[j] = motor.current_error_integral;
        s.z[j] = motor.z;
        for (field, value) in [
            (Out::TauFric, plant.friction),
            (Out::Current, plant.current),
        ] {
            if let Some(slot) = out.0.get_mut(field as usize).and_then(|r| r.get_mut(j)) {
                *slot = value;
            }
        }
    }
}

/// Buffers the recorded signals of the step just taken: per signal, a
/// register of lanes each (lanes beyond the group's motors are not written out).
#[inline(always)]
fn buffer<const M: usize, const R: usize>(
    recorder: &mut ColumnRecorder<'_, '_, GROUP_SIZE>,
    sources: &[Source],
    signals: &[Signals<M>; R],
    feed: &impl Feed<M>,
) {
    let slot = recorder.open_step();
    for (c, source) in sources.iter().enumerate() {
        let Some(lanes) = recorder.lanes_mut(c, slot) else {
            continue;
        };
        match *source {
            Source::Out(out) => {
                for (register, sig) in lanes.chunks_exact_mut(M).zip(signals) {
                    register.copy_from_slice(sig.get(out));
                }
            }
            Source::TauExt => fill(lanes, feed, |i| i.tau_ext),
            Source::OmegaRef => fill(lanes, feed, |i| i.omega_ref),
            Source::Constant => {}
        }
    }
}

/// An input as a recorded signal: each lane's own, or the shared value once.
#[inline(always)]
fn fill<const M: usize, F: Feed<M>>(
    lanes: &mut [f64; GROUP_SIZE],
    feed: &F,
    of: impl Fn(&StepInput) -> f64,
) {
    if F::PER_LANE {
        for (l, value) in lanes.iter_mut().enumerate() {
            *value = of(&feed.lane(l));
        }
    } else {
        *lanes = [of(&feed.lane(0)); GROUP_SIZE];
    }
}
