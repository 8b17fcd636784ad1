//! The lane-parallel `f64` kernel: [`WIDTH`] motors per group, one array per
//! signal (structure of arrays), every step a sequence of short loops over
//! the lanes that compile to packed instructions (`vmulpd`, `vaddpd`,
//! `vblendvpd`, `vmaxpd`, ... with AVX2, chosen at run time; SSE2 otherwise).
//!
//! # What it mirrors
//!
//! It performs, lane by lane, the very floating-point operations of
//! [`ClosedLoopConfig::step`] in the same order (Rust never contracts `a*b + c`
//! into an FMA, and nothing here is reassociated), so each motor's trajectory
//! is bit-identical to a single run of its config:
//!
//! - `sensor::SensorConfig::measure` for an exact sensor
//!   ([`SensorConfig::is_exact`]): `theta_meas = theta`, `omega_meas = omega + n_omega`;
//! - `compensator::ControllerConfig::step` (via `observe`) in SI units for
//!   `controller = none | velocity` and every compensation:
//!   `dob::DobConfig::{filter, smooth}` (`u = Ktn*i[k-1] + c*omega`,
//!   `y = a*y + b_now*u (+ b_prev*u[k-1])`, `tau_dis_hat = y - c*omega`), the
//!   RTOB through the DOB's filter (`g/(s+g) F_hat - tau_dis_hat`) or its own
//!   (`-(y_r - c_r*omega)` with `F_hat` removed from its input),
//!   `friction::FrictionModel::torque` without a Stribeck bump
//!   (`sat((omega*g0)*g1)*Tc_d + B_d*omega`), `Scalar::clamp_to` (two
//!   selects), and `pid::PidConfig::step` (clamping anti-windup);
//! - `motor::MotorConfig::step` for an ideal current source with Coulomb +
//!   viscous friction ([`MotorConfig::ideal_period`]) in its two cheap cases:
//!   sliding a whole period in one exact step when the speed keeps its sign
//!   (`slide_whole_period`: `next[r] = (g[r][0]*i + g[r][1]*(tau - Tc_d)) +
//!   phi[r][0]*theta + phi[r][1]*omega`), and staying stuck at zero speed
//!   while `|Kt*i + tau|` does not exceed the breakaway torque (`substep`);
//! - [`crate::Accumulator::record`] for the metrics.
//!
//! # What falls back to the core
//!
//! A lane whose plant step is neither (a zero crossing to find, a breakaway,
//! a NaN) takes that one step through [`MotorConfig::step`] itself, the
//! exact scalar code, and rejoins the lanes. A group any of whose configs is
//! outside the fast case (another electrical model, Stribeck friction in the
//! plant or the model, an encoder, a speed difference or filter, a
//! computation delay, scaled units, position mode, or configs of one group
//! that differ in mode, compensation or filter structure) runs the scalar
//! group loop of [`crate::run_group`] instead. Tests check every motor bit
//! for bit against [`ClosedLoopConfig::run`].

use multiversion::multiversion;
use stribeck_core::motor::PeriodStep;
use stribeck_core::{
    ClosedLoopConfig, Compensation, ControlMode, MotorState, Sample, Scaling, StepInput,
};

#[cfg(doc)]
use stribeck_core::{MotorConfig, SensorConfig};

use crate::lanes::{F, M};
use crate::metrics::{LaneAccumulator, Metrics, Reference};
use crate::{Field, Job};

/// Motors of one group (two `ymm` registers per signal with AVX2).
pub const WIDTH: usize = 8;

/// What every motor of a group shares: the structure of the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Shape {
    velocity_loop: bool,
    compensation: Compensation,
    friction_from_reference: bool,
    rtob_shares_dob_filter: bool,
    dob_previous_input: bool,
    rtob_previous_input: bool,
    /// Every lane's plant has the same discretisation both ways (no selects).
    symmetric: bool,
}

/// A per-direction coefficient: `pos` for the positive direction (or `omega > 0`).
#[derive(Clone, Copy, Debug, Default)]
struct Dir {
    pos: F,
    neg: F,
}

impl Dir {
    #[inline(always)]
    fn pick(&self, positive: M) -> F {
        F::select(positive, self.pos, self.neg)
    }
}

/// The whole-period plant step of each lane, one direction.
#[derive(Clone, Copy, Debug, Default)]
struct Period {
    phi: [[F; 2]; 2],
    gamma: [[F; 2]; 2],
}

/// Per-lane coefficients, read off each lane's config.
#[derive(Clone, Copy, Debug, Default)]
struct Coefficients {
    // DOB
    a: F,
    b_now: F,
    b_prev: F,
    ktn: F,
    pseudo: F,
    // RTOB with its own filter
    ra: F,
    rb_now: F,
    rb_prev: F,
    rktn: F,
    rpseudo: F,
    // friction model F_hat
    model_coulomb: Dir,
    model_viscous: Dir,
    ramp0: F,
    ramp1: F,
    // command
    inv_kt: F,
    limit: F,
    // velocity PID
    kp: F,
    ki_ts: F,
    alpha: F,
    beta: F,
    integral_limit: F,
    // plant
    kt: F,
    breakaway: Dir,
    coulomb: Dir,
    viscous: Dir,
    forward: Period,
    backward: Period,
}

/// The shape and coefficients of a group, or `None` if a config is outside
/// the fast case (see the module docs). Lanes beyond `configs.len()` repeat
/// the last config.
fn plan(configs: &[ClosedLoopConfig<f64>]) -> Option<(Shape, Coefficients)> {
    let first = configs.first()?;
    let shape_of = |c: &ClosedLoopConfig<f64>| -> Option<Shape> {
        let k = &c.controller;
        let velocity_loop = match k.mode() {
            ControlMode::None => false,
            ControlMode::Velocity => true,
            ControlMode::Position => return None,
        };
        let [forward, backward] = c.motor.ideal_period()?;
        let fast =
            c.sensor.is_exact() && *k.scaling() == Scaling::SI && !k.rtob().friction.has_stribeck;
        let f = c.motor.params().friction;
        fast.then_some(Shape {
            velocity_loop,
            compensation: k.compensation(),
            friction_from_reference: k.friction_from_reference(),
            rtob_shares_dob_filter: k.rtob_shares_dob_filter(),
            dob_previous_input: k.dob().uses_previous_input,
            rtob_previous_input: k.rtob().observer.uses_previous_input,
            symmetric: forward == backward && f.positive == f.negative,
        })
    };
    let shape = shape_of(first)?;
    let mut symmetric = true;
    for c in configs {
        let other = shape_of(c)?;
        if (Shape {
            symmetric: shape.symmetric,
            ..other
        }) != shape
        {
            return None;
        }
        symmetric &= other.symmetric;
    }
    let shape = Shape { symmetric, ..shape };
    let lane = |l: usize| configs.get(l).or(configs.last()).unwrap_or(first);
    let v = |f: &dyn Fn(&ClosedLoopConfig<f64>) -> f64| F::from_fn(|l| f(lane(l)));
    let mut periods = [[PeriodStep {
        phi: [[0.0; 2]; 2],
        gamma: [[0.0; 2]; 2],
    }; 2]; WIDTH];
    for (l, p) in periods.iter_mut().enumerate() {
        *p = lane(l).motor.ideal_period()?;
    }
    let period = |d: usize| {
        let at = |m: &dyn Fn(&PeriodStep) -> [[f64; 2]; 2], r: usize, col: usize| {
            F::from_fn(|l| {
                periods
                    .get(l)
                    .and_then(|p| p.get(d))
                    .and_then(|s| m(s).get(r).and_then(|row| row.get(col)).copied())
                    .unwrap_or(f64::NAN)
            })
        };
        let matrix = |m: &dyn Fn(&PeriodStep) -> [[f64; 2]; 2]| {
            [[at(m, 0, 0), at(m, 0, 1)], [at(m, 1, 0), at(m, 1, 1)]]
        };
        Period {
            phi: matrix(&|s| s.phi),
            gamma: matrix(&|s| s.gamma),
        }
    };
    let model = |c: &ClosedLoopConfig<f64>| c.controller.rtob().friction;
    let plant = |c: &ClosedLoopConfig<f64>| c.motor.params().friction;
    let coefficients = Coefficients {
        a: v(&|c| c.controller.dob().a),
        b_now: v(&|c| c.controller.dob().b_now),
        b_prev: v(&|c| c.controller.dob().b_prev),
        ktn: v(&|c| c.controller.dob().torque_constant),
        pseudo: v(&|c| c.controller.dob().pseudo_gain),
        ra: v(&|c| c.controller.rtob().observer.a),
        rb_now: v(&|c| c.controller.rtob().observer.b_now),
        rb_prev: v(&|c| c.controller.rtob().observer.b_prev),
        rktn: v(&|c| c.controller.rtob().observer.torque_constant),
        rpseudo: v(&|c| c.controller.rtob().observer.pseudo_gain),
        model_coulomb: Dir {
            pos: v(&|c| model(c).positive.coulomb),
            neg: v(&|c| model(c).negative.coulomb),
        },
        model_viscous: Dir {
            pos: v(&|c| model(c).positive.viscous),
            neg: v(&|c| model(c).negative.viscous),
        },
        ramp0: v(&|c| model(c).ramp_gain[0]),
        ramp1: v(&|c| model(c).ramp_gain[1]),
        inv_kt: v(&|c| c.controller.inv_torque_constant()),
        limit: v(&|c| c.controller.current_limit()),
        kp: v(&|c| c.controller.velocity_pid().kp),
        ki_ts: v(&|c| c.controller.velocity_pid().ki_ts),
        alpha: v(&|c| c.controller.velocity_pid().alpha),
        beta: v(&|c| c.controller.velocity_pid().beta),
        integral_limit: v(&|c| c.controller.velocity_pid().integral_limit),
        kt: v(&|c| c.motor.params().torque_constant),
        breakaway: Dir {
            pos: v(&|c| plant(c).positive.breakaway),
            neg: v(&|c| plant(c).negative.breakaway),
        },
        coulomb: Dir {
            pos: v(&|c| plant(c).positive.coulomb),
            neg: v(&|c| plant(c).negative.coulomb),
        },
        viscous: Dir {
            pos: v(&|c| plant(c).positive.viscous),
            neg: v(&|c| plant(c).negative.viscous),
        },
        forward: period(0),
        backward: period(1),
    };
    Some((shape, coefficients))
}

/// The loop's memory for the lanes.
#[derive(Clone, Copy, Debug, Default)]
struct State {
    theta: F,
    omega: F,
    /// `i[k-1]`, the last command after saturation.
    current: F,
    dob_y: F,
    dob_u: F,
    rtob_y: F,
    rtob_u: F,
    integral: F,
    derivative: F,
    measurement: F,
}

/// A step's signals, for the recording.
#[derive(Clone, Copy, Debug, Default)]
struct Signals {
    theta: F,
    omega: F,
    omega_meas: F,
    i_ref: F,
    current: F,
    tau_dis_hat: F,
    tau_ext_hat: F,
    tau_fric: F,
    p: F,
    i: F,
    d: F,
    compensation: F,
}

/// `FrictionModel::torque` without a Stribeck bump.
#[inline(always)]
fn model_torque(c: &Coefficients, omega: F) -> F {
    let positive = omega.ge(F::splat(0.0));
    let coulomb = c.model_coulomb.pick(positive);
    let viscous = c.model_viscous.pick(positive);
    let ramp = ((omega * c.ramp0) * c.ramp1).clamp_to(F::splat(-1.0), F::splat(1.0));
    ramp * coulomb + viscous * omega
}

/// Runs the fast kernel on a group if its configs allow it (else `None`,
/// nothing done). `rows[j]` is the group's part of field `j`.
pub(crate) fn run_group(
    job: &Job<'_>,
    reference: Reference,
    configs: &[ClosedLoopConfig<f64>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
) -> Option<[Metrics; WIDTH]> {
    let (shape, coefficients) = plan(configs)?;
    let acc = run(job, reference, &shape, &coefficients, configs, fields, rows);
    Some(core::array::from_fn(|l| {
        acc.finish(l, job.steps, job.metrics, reference)
    }))
}

#[multiversion(targets("x86_64+avx2+avx"))]
fn run(
    job: &Job<'_>,
    reference: Reference,
    shape: &Shape,
    c: &Coefficients,
    configs: &[ClosedLoopConfig<f64>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
) -> LaneAccumulator<WIDTH> {
    let steps = job.steps;
    let mut state = State::default();
    let mut acc = LaneAccumulator::<WIDTH>::new();
    let recording = !fields.is_empty();
    let mut signals = Signals::default();
    let r = reference.value;
    let band = job.metrics.settling_band * r.abs();
    for k in 0..steps {
        let input = job.inputs.at(k);
        if k + 1 == steps {
            acc.final_omega = state.omega.0;
            acc.final_theta = state.theta.0;
        }
        if job.metrics.at == Some(k) {
            acc.omega_at = state.omega.0;
        }
        let track = (k >= reference.from && r != 0.0).then_some((r, band, k as i64));
        let need = step(
            shape,
            c,
            &mut state,
            &mut acc,
            &mut signals,
            &input,
            k == 0,
            track,
        );
        if need.any() {
            fall_back(configs, &mut state, &mut signals, &input, need);
        }
        if recording {
            record(&signals, &input, fields, rows, steps, k, configs.len());
        }
    }
    acc
}

/// One control period of every lane; returns the lanes whose plant step must
/// be taken by the core, their theta and omega left as they were.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn step(
    shape: &Shape,
    c: &Coefficients,
    s: &mut State,
    acc: &mut LaneAccumulator<WIDTH>,
    out: &mut Signals,
    input: &StepInput,
    first: bool,
    track: Option<(f64, f64, i64)>,
) -> M {
    let zero = F::splat(0.0);
    let (theta, omega) = (s.theta, s.omega);
    // sensor: exact angle, true speed plus its noise
    let w = omega + F::splat(input.velocity_noise);
    // DOB: u = Ktn*i[k-1] + c*omega (- 0), y = a*y + b_now*u (+ b_prev*u[k-1])
    let vt = c.pseudo * w;
    let u = c.ktn * s.current + vt;
    let mut y = c.a * s.dob_y + c.b_now * u;
    if shape.dob_previous_input {
        y = y + c.b_prev * s.dob_u;
    }
    s.dob_y = y;
    s.dob_u = u;
    let dis = y - vt;
    // F_hat at the measured speed, and the RTOB
    let fhat = model_torque(c, w);
    let ext = if shape.rtob_shares_dob_filter {
        let mut y = c.a * s.rtob_y + c.b_now * fhat;
        if shape.dob_previous_input {
            y = y + c.b_prev * s.rtob_u;
        }
        s.rtob_y = y;
        s.rtob_u = fhat;
        y - dis
    } else {
        let vr = c.rpseudo * w;
        let u = c.rktn * s.current + vr - fhat;
        let mut y = c.ra * s.rtob_y + c.rb_now * u;
        if shape.rtob_previous_input {
            y = y + c.rb_prev * s.rtob_u;
        }
        s.rtob_y = y;
        s.rtob_u = u;
        -(y - vr)
    };
    // compensation current
    let torque = match shape.compensation {
        Compensation::None => zero,
        Compensation::Model if shape.friction_from_reference => {
            model_torque(c, F::splat(input.omega_ref))
        }
        Compensation::Model => fhat,
        Compensation::Dob => dis,
        Compensation::DobRtob => dis + ext,
    };
    let comp = torque * c.inv_kt;
    // the command
    let limit = c.limit;
    let cmd = if shape.velocity_loop {
        let error = F::splat(input.omega_ref) - w;
        let previous = if first { w } else { s.measurement };
        let p = c.kp * error;
        let d = c.alpha * s.derivative - c.beta * (w - previous);
        let il = c.integral_limit;
        let candidate = (s.integral + c.ki_ts * error).clamp_to(-il, il);
        let unsaturated = p + candidate + d + comp;
        let total = unsaturated.clamp_to(-limit, limit);
        let winding_up =
            (unsaturated.gt(total) & error.gt(zero)) | (unsaturated.lt(total) & error.lt(zero));
        let held = s.integral;
        let held_total = (p + held + d + comp).clamp_to(-limit, limit);
        let i = F::select(winding_up, held, candidate);
        s.integral = i;
        s.derivative = d;
        s.measurement = w;
        out.p = p;
        out.i = i;
        out.d = d;
        F::select(winding_up, held_total, total)
    } else {
        comp.clamp_to(-limit, limit)
    };
    // metrics of sample k (the state at t, what is applied over the period)
    let e = ext - F::splat(input.tau_ext);
    acc.peak_omega = F(acc.peak_omega).max(omega.abs()).0;
    acc.error_squares = (F(acc.error_squares) + e * e).0;
    acc.rtob_peak = F(acc.rtob_peak).max(e.abs()).0;
    acc.peak_current = F(acc.peak_current).max(cmd.abs()).0;
    if let Some((r, band, k)) = track {
        let off = omega - F::splat(r);
        let signed = if r > 0.0 { off } else { -off };
        acc.excess = F(acc.excess).max(signed).0;
        let outside = off.abs().gt(F::splat(band));
        for (last, o) in acc.last_outside.iter_mut().zip(outside.0) {
            if o != 0 {
                *last = k;
            }
        }
    }
    // plant: stuck at zero, or a whole period sliding one way
    let tau = F::splat(input.tau_ext);
    let i = cmd + F::splat(input.current_noise);
    let drive = c.kt * i + tau;
    // direction(drive): `drive >= 0` is the positive direction
    let breakaway = c.breakaway.pick(drive.ge(zero));
    let stuck = omega.eq(zero) & breakaway.gt(zero) & drive.abs().le(breakaway);
    // kinetic(omega): `omega >= 0` positive; slide_whole_period: `omega > 0`
    // forward (the same for the omega != 0 that can slide)
    let positive = omega.ge(zero);
    let coulomb = c.coulomb.pick(positive);
    let kinetic = F::select(positive, coulomb, -coulomb);
    let u = tau - kinetic;
    let (phi, gamma, viscous) = if shape.symmetric {
        (c.forward.phi, c.forward.gamma, c.viscous.pos)
    } else {
        let forward = omega.gt(zero);
        let m = |f: [[F; 2]; 2], b: [[F; 2]; 2]| {
            [
                [
                    F::select(forward, f[0][0], b[0][0]),
                    F::select(forward, f[0][1], b[0][1]),
                ],
                [
                    F::select(forward, f[1][0], b[1][0]),
                    F::select(forward, f[1][1], b[1][1]),
                ],
            ]
        };
        (
            m(c.forward.phi, c.backward.phi),
            m(c.forward.gamma, c.backward.gamma),
            c.viscous.pick(forward),
        )
    };
    let gu0 = gamma[0][0] * i + gamma[0][1] * u;
    let gu1 = gamma[1][0] * i + gamma[1][1] * u;
    let theta_next = (gu0 + phi[0][0] * theta) + phi[0][1] * omega;
    let omega_next = (gu1 + phi[1][0] * theta) + phi[1][1] * omega;
    let slides = (omega_next * omega).gt(zero);
    s.theta = F::select(slides, theta_next, theta);
    s.omega = F::select(slides, omega_next, F::select(stuck, zero, omega));
    s.current = cmd;
    out.tau_fric = F::select(slides, kinetic + viscous * omega, drive);
    out.theta = theta;
    out.omega = omega;
    out.omega_meas = w;
    out.i_ref = cmd;
    out.current = i;
    out.tau_dis_hat = dis;
    out.tau_ext_hat = ext;
    out.compensation = comp;
    !(slides | stuck)
}

/// The plant step of the lanes in `need`, by the core's own code.
#[inline(never)]
#[cold]
fn fall_back(
    configs: &[ClosedLoopConfig<f64>],
    s: &mut State,
    out: &mut Signals,
    input: &StepInput,
    need: M,
) {
    for l in 0..WIDTH {
        if !need.get(l) {
            continue;
        }
        let Some(config) = configs.get(l).or(configs.last()) else {
            continue;
        };
        let mut motor = MotorState {
            theta: s.theta.0[l],
            omega: s.omega.0[l],
            ..MotorState::default()
        };
        let applied = s.current.0[l] + input.current_noise;
        let plant = config.motor.step(&mut motor, applied, input.tau_ext);
        s.theta.0[l] = motor.theta;
        s.omega.0[l] = motor.omega;
        out.tau_fric.0[l] = plant.friction;
    }
}

/// Writes sample `k` of the group's real lanes into the recording.
fn record(
    sig: &Signals,
    input: &StepInput,
    fields: &[Field],
    rows: &mut [&mut [f64]],
    steps: usize,
    k: usize,
    lanes: usize,
) {
    for l in 0..lanes.min(WIDTH) {
        let sample = Sample {
            theta: sig.theta.0[l],
            omega: sig.omega.0[l],
            theta_meas: sig.theta.0[l],
            omega_meas: sig.omega_meas.0[l],
            i_ref: sig.i_ref.0[l],
            current: sig.current.0[l],
            tau_dis_hat: sig.tau_dis_hat.0[l],
            tau_ext_hat: sig.tau_ext_hat.0[l],
            tau_fric: sig.tau_fric.0[l],
            tau_ext: input.tau_ext,
            p: sig.p.0[l],
            i: sig.i.0[l],
            d: sig.d.0[l],
            compensation: sig.compensation.0[l],
            omega_ref: input.omega_ref,
        };
        for (row, field) in rows.iter_mut().zip(fields) {
            if let Some(slot) = row.get_mut(l * steps + k) {
                *slot = field.of(&sample);
            }
        }
    }
}
