//! The control period of a quad of motors in packed AVX2 (`pulp`'s `V3`
//! token): the kernel's arithmetic, operation for operation the scalar
//! core's (see the parent module's docs for what it mirrors).

use pulp::x86::V3;
use stribeck_core::blocks::{Command, Observers};
use stribeck_core::{ClosedLoopConfig, Lanes, MotorState, Number, StepInput};

use super::feed::{Feed, LaneReferences, PerLane, Shared, Track};
use super::{
    constant, Coefficients, Dir, Out, RegisterValues, Shape, Signals, Source, State, GROUP_SIZE,
    MOTORS_PER_REGISTER, REGISTERS_PER_GROUP,
};
use crate::lanes::{Load, X, XM};

// The kernel's quads are the lanes' registers.
const _: () = assert!(crate::lanes::MOTORS_PER_REGISTER == MOTORS_PER_REGISTER);
use crate::metrics::{LaneAccumulator, Reference};
use crate::record::{ColumnRecorder, Rows};
use crate::{Cancel, Field, GroupStop, Job};

#[inline(always)]
fn load2(k: V3, m: &[[RegisterValues; 2]; 2]) -> [[X; 2]; 2] {
    [
        [k.load(&m[0][0]), k.load(&m[0][1])],
        [k.load(&m[1][0]), k.load(&m[1][1])],
    ]
}

#[inline(always)]
fn select2(
    k: V3,
    first: XM,
    a: &[[RegisterValues; 2]; 2],
    b: &[[RegisterValues; 2]; 2],
) -> [[X; 2]; 2] {
    let [a, b] = [load2(k, a), load2(k, b)];
    [
        [
            X::select(first, a[0][0], b[0][0]),
            X::select(first, a[0][1], b[0][1]),
        ],
        [
            X::select(first, a[1][0], b[1][0]),
            X::select(first, a[1][1], b[1][1]),
        ],
    ]
}

#[inline(always)]
fn pick(k: V3, d: &Dir, positive: XM) -> X {
    X::select(positive, k.load(&d.pos), k.load(&d.neg))
}

/// A group's whole run, handed to `pulp` so that it is compiled with the
/// AVX2 features enabled (every call below it is inlined).
pub(super) struct Kernel<'a, 'j, 'r> {
    pub(super) simd: V3,
    pub(super) job: &'a Job<'j>,
    pub(super) reference: Reference,
    pub(super) shape: &'a Shape,
    pub(super) c: &'a [Coefficients; REGISTERS_PER_GROUP],
    pub(super) configs: &'a [ClosedLoopConfig<f64>],
    pub(super) fields: &'a [Field],
    pub(super) rows: &'a mut [&'r mut [f64]],
    pub(super) cancel: &'a Cancel,
}

impl pulp::WithSimd for Kernel<'_, '_, '_> {
    type Output = Result<[LaneAccumulator<MOTORS_PER_REGISTER>; REGISTERS_PER_GROUP], GroupStop>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
        let Kernel {
            simd,
            job,
            reference,
            shape,
            c,
            configs,
            fields,
            rows,
            cancel,
        } = self;
        run(
            simd, job, reference, shape, c, configs, fields, rows, cancel,
        )
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run(
    k: V3,
    job: &Job<'_>,
    reference: Reference,
    shape: &Shape,
    c: &[Coefficients; REGISTERS_PER_GROUP],
    configs: &[ClosedLoopConfig<f64>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
    cancel: &Cancel,
) -> Result<[LaneAccumulator<MOTORS_PER_REGISTER>; REGISTERS_PER_GROUP], GroupStop> {
    let a = (k, job, reference, shape, c, configs, fields, cancel);
    // shared inputs (the common case) are broadcast as they always were; the
    // per-lane feed is a separate instance, so it costs them nothing
    if job.per_motor.is_empty() {
        by_shape(a, rows, Shared::new(job.inputs))
    } else {
        by_shape(a, rows, PerLane::new(job, configs.len()))
    }
}

#[inline(always)]
fn by_shape<F: Feed>(
    a: Args<'_, '_>,
    rows: &mut [&mut [f64]],
    feed: F,
) -> Result<[LaneAccumulator<MOTORS_PER_REGISTER>; REGISTERS_PER_GROUP], GroupStop> {
    match (a.3.velocity_loop, !a.6.is_empty()) {
        (false, false) => steps::<false, false, F>(a, rows, feed),
        (false, true) => steps::<false, true, F>(a, rows, feed),
        (true, false) => steps::<true, false, F>(a, rows, feed),
        (true, true) => steps::<true, true, F>(a, rows, feed),
    }
}

type Args<'a, 'j> = (
    V3,
    &'a Job<'j>,
    Reference,
    &'a Shape,
    &'a [Coefficients; REGISTERS_PER_GROUP],
    &'a [ClosedLoopConfig<f64>],
    &'a [Field],
    &'a Cancel,
);

/// Every control period of the group, the quads one after the other in
/// each; after each chunk of periods, the cancel flag and the lanes'
/// finiteness (see [`crate::guard`]).
#[inline(always)]
fn steps<const VELOCITY: bool, const RECORD: bool, F: Feed>(
    (k, job, reference, shape, c, configs, fields, cancel): Args<'_, '_>,
    rows: &mut [&mut [f64]],
    mut feed: F,
) -> Result<[LaneAccumulator<MOTORS_PER_REGISTER>; REGISTERS_PER_GROUP], GroupStop> {
    let steps = job.steps;
    let mut state = [State::default(); REGISTERS_PER_GROUP];
    let mut acc = [LaneAccumulator::<MOTORS_PER_REGISTER>::new(); REGISTERS_PER_GROUP];
    let mut signals = [Signals::default(); REGISTERS_PER_GROUP];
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
    let sources: Vec<Source> = fields.iter().map(|f| Source::of(*f)).collect();
    let rows = Rows::new(fields, rows, configs.len(), steps);
    let mut recorder = ColumnRecorder::<GROUP_SIZE>::new(rows, |field| constant(configs, field));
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
            // once per step, as the quads share it (or index it: one reference per lane)
            let track = match &lane_references {
                Some(refs) => Track::Lanes(refs, n),
                None if n >= reference.from && r != 0.0 => Track::Shared(r, band, n as i64),
                None => Track::Off,
            };
            let mut need = 0;
            for q in 0..REGISTERS_PER_GROUP {
                let (Some(c), Some(st), Some(ac), Some(sg)) = (
                    c.get(q),
                    state.get_mut(q),
                    acc.get_mut(q),
                    signals.get_mut(q),
                ) else {
                    continue;
                };
                let inputs = (&feed, q);
                let bits = step::<VELOCITY, RECORD, F>(k, shape, c, st, ac, sg, inputs, track);
                need |= bits << (q * MOTORS_PER_REGISTER);
            }
            if need != 0 {
                fall_back(configs, &mut state, &mut signals, &feed, need);
            }
            if RECORD {
                record(&mut recorder, &sources, &signals, &feed);
            }
        }
        if RECORD {
            recorder.flush();
        }
        if let Some(lane) = (0..configs.len()).position(|l| {
            let (q, j) = (l / MOTORS_PER_REGISTER, l % MOTORS_PER_REGISTER);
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

/// One control period of every lane; returns the lanes (as bits) whose
/// plant step must be taken by the core, their theta and omega left as
/// they were.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn step<const VELOCITY: bool, const RECORD: bool, F: Feed>(
    k: V3,
    shape: &Shape,
    c: &Coefficients,
    s: &mut State,
    acc: &mut LaneAccumulator<MOTORS_PER_REGISTER>,
    out: &mut Signals,
    (input, q): (&F, usize),
    track: Track<'_>,
) -> u32 {
    let zero = k.splat(0.0);
    let (theta, omega) = (k.load(&s.theta), k.load(&s.omega));
    // sensor: exact angle, true speed plus its noise
    let w = omega + input.velocity_noise(k, q);
    // the controller: the core's blocks, in lanes
    let lanes = |x: X| Lanes(x.get());
    let measured = lanes(w);
    let observers = Observers {
        dob: &c.dob,
        rtob: &c.rtob,
        shared_filter: shape.rtob_shares_dob_filter,
        previous_input: shape.previous_input,
    };
    let current = Lanes(s.current);
    let dis = observers.disturbance(&mut s.dob, current, measured);
    let friction = c.model.torque(measured);
    let ext = observers.reaction(&mut s.rtob, current, measured, friction, dis);
    let from_reference = shape.friction_from_reference;
    let at_reference = || c.model.torque(lanes(input.omega_ref(k, q)));
    let torque = (shape.compensation).torque([dis, ext], friction, from_reference, at_reference);
    let command = Command {
        pid: &c.velocity_pid,
        inv_torque_constant: c.inv_kt,
        current_limit: c.limit,
        velocity: VELOCITY,
        derivative: c.velocity_pid.has_derivative(),
    };
    let reference = if VELOCITY {
        lanes(input.omega_ref(k, q))
    } else {
        Lanes::ZERO
    };
    let (comp, pid) = command.step(&mut s.pid, measured, reference, torque);
    if RECORD {
        out.set(Out::P, pid.p.0);
        out.set(Out::I, pid.i.0);
        out.set(Out::D, pid.d.0);
    }
    let [dis, ext] = [dis, ext].map(|e| k.load(&e.0));
    let cmd = k.load(&pid.total.0);
    // metrics of sample k (the state at t, what is applied over the period)
    let e = ext - input.tau_ext(k, q);
    acc.peak_omega = k.load(&acc.peak_omega).peak(omega.abs()).get();
    acc.error_squares = (k.load(&acc.error_squares) + e * e).get();
    acc.rtob_peak = k.load(&acc.rtob_peak).peak(e.abs()).get();
    acc.peak_current = k.load(&acc.peak_current).peak(cmd.abs()).get();
    match track {
        Track::Off => {}
        Track::Shared(r, band, n) => {
            let off = omega - k.splat(r);
            let signed = if r > 0.0 { off } else { -off };
            acc.excess = k.load(&acc.excess).peak(signed).get();
            let outside = off.abs().gt(k.splat(band)).bits();
            for (l, last) in acc.last_outside.iter_mut().enumerate() {
                if outside & (1 << l) != 0 {
                    *last = n;
                }
            }
        }
        Track::Lanes(refs, n) => refs.quad(q).track(k, acc, omega, n),
    }
    // plant: stuck at zero, or a whole period sliding one way (the torque
    // read again rather than kept live in a register across the metrics)
    let tau = input.tau_ext(k, q);
    let i = cmd + input.current_noise(k, q);
    let drive = k.load(&c.kt) * i + tau;
    // direction(drive): `drive >= 0` is the positive direction
    let breakaway = if shape.symmetric {
        k.load(&c.breakaway.pos)
    } else {
        pick(k, &c.breakaway, drive.ge(zero))
    };
    let stuck = omega.eq(zero) & breakaway.gt(zero) & drive.abs().le(breakaway);
    // kinetic(omega): `omega >= 0` positive; slide_whole_period: `omega > 0`
    // forward (the same for the omega != 0 that can slide)
    let positive = omega.ge(zero);
    let coulomb = if shape.symmetric {
        k.load(&c.coulomb.pos)
    } else {
        pick(k, &c.coulomb, positive)
    };
    let kinetic = X::select(positive, coulomb, -coulomb);
    let u = tau - kinetic;
    let (p, q) = (&c.forward, &c.backward);
    let (phi, gamma, viscous) = if shape.symmetric {
        (load2(k, &p.phi), load2(k, &p.gamma), k.load(&c.viscous.pos))
    } else {
        let forward = omega.gt(zero);
        (
            select2(k, forward, &p.phi, &q.phi),
            select2(k, forward, &p.gamma, &q.gamma),
            pick(k, &c.viscous, forward),
        )
    };
    let gu0 = gamma[0][0] * i + gamma[0][1] * u;
    let gu1 = gamma[1][0] * i + gamma[1][1] * u;
    let theta_next = (gu0 + phi[0][0] * theta) + phi[0][1] * omega;
    let omega_next = (gu1 + phi[1][0] * theta) + phi[1][1] * omega;
    let slides = (omega_next * omega).gt(zero);
    s.theta = X::select(slides, theta_next, theta).get();
    s.omega = X::select(slides, omega_next, X::select(stuck, zero, omega)).get();
    s.current = cmd.get();
    if RECORD {
        let friction = X::select(slides, kinetic + viscous * omega, drive);
        out.set(Out::TauFric, friction.get());
        out.set(Out::Theta, theta.get());
        out.set(Out::Omega, omega.get());
        out.set(Out::OmegaMeas, w.get());
        out.set(Out::IRef, cmd.get());
        out.set(Out::Current, i.get());
        out.set(Out::TauDisHat, dis.get());
        out.set(Out::TauExtHat, ext.get());
        out.set(Out::Compensation, comp.0);
    }
    (!(slides | stuck)).bits()
}

/// The plant step of the lanes in `need`, by the core's own code.
#[inline(never)]
#[cold]
fn fall_back(
    configs: &[ClosedLoopConfig<f64>],
    states: &mut [State; REGISTERS_PER_GROUP],
    signals: &mut [Signals; REGISTERS_PER_GROUP],
    feed: &impl Feed,
    need: u32,
) {
    for l in 0..GROUP_SIZE {
        if need & (1 << l) == 0 {
            continue;
        }
        let (q, j) = (l / MOTORS_PER_REGISTER, l % MOTORS_PER_REGISTER);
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
            ..MotorState::default()
        };
        let input = feed.lane(l);
        let applied = s.current[j] + input.current_noise;
        let plant = config.motor.step(&mut motor, applied, input.tau_ext);
        s.theta[j] = motor.theta;
        s.omega[j] = motor.omega;
        if let Some(friction) = out
            .0
            .get_mut(Out::TauFric as usize)
            .and_then(|r| r.get_mut(j))
        {
            *friction = plant.friction;
        }
    }
}

/// Buffers the recorded signals of the step just taken: per signal, a
/// register per quad (lanes beyond the group's motors are not written out).
#[inline(always)]
fn record(
    recorder: &mut ColumnRecorder<'_, '_, GROUP_SIZE>,
    sources: &[Source],
    signals: &[Signals; REGISTERS_PER_GROUP],
    feed: &impl Feed,
) {
    let slot = recorder.open_step();
    for (c, source) in sources.iter().enumerate() {
        let Some(lanes) = recorder.lanes_mut(c, slot) else {
            continue;
        };
        match *source {
            Source::Out(out) => {
                for (quad, sig) in lanes.chunks_exact_mut(MOTORS_PER_REGISTER).zip(signals) {
                    quad.copy_from_slice(sig.get(out));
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
fn fill<F: Feed>(lanes: &mut [f64; GROUP_SIZE], feed: &F, of: impl Fn(&StepInput) -> f64) {
    if F::PER_LANE {
        for (l, value) in lanes.iter_mut().enumerate() {
            *value = of(&feed.lane(l));
        }
    } else {
        *lanes = [of(&feed.lane(0)); GROUP_SIZE];
    }
}
