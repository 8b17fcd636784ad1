//! The lane-parallel `f64` kernel: [`WIDTH`] motors per group as four quads
//! of [`QUAD`] lanes, one array per signal (structure of arrays), each
//! control period of a quad one block of packed AVX2 instructions over its
//! four motors (`vmulpd`, `vaddpd`, `vsubpd`, `vcmppd`, `vblendvpd`,
//! `vmaxpd`/`vminpd`, one `ymm` register per signal; see `crate::lanes`). The
//! quads of a group are stepped one after the other within each period, so
//! their independent dependency chains overlap in the CPU. The only branches
//! in a period are on the group's structure (uniform across lanes) and the
//! rare fallback. AVX2 is detected at run time through `pulp`'s safe token;
//! without it (or off x86-64) every group runs the scalar group loop, so the
//! build stays portable and no `unsafe` is written here.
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
//!   (`sat((omega*g0)*g1)*Tc_d + B_d*omega`; `*g1` skipped when `g1 = 1`,
//!   as `x*1 = x` to the bit), `Scalar::clamp_to` (two selects, which are
//!   exactly `vmaxpd(lo, x)` then `vminpd(hi, _)`), and `pid::PidConfig::step`
//!   (clamping anti-windup);
//! - `motor::MotorConfig::step` for an ideal current source with Coulomb +
//!   viscous friction ([`MotorConfig::ideal_period`]) in its two cheap cases:
//!   sliding a whole period in one exact step when the speed keeps its sign
//!   (`slide_whole_period`: `next[r] = (g[r][0]*i + g[r][1]*(tau - Tc_d)) +
//!   phi[r][0]*theta + phi[r][1]*omega`), and staying stuck at zero speed
//!   while `|Kt*i + tau|` does not exceed the breakaway torque (`substep`);
//! - [`crate::Accumulator::record`] for the metrics (its running peaks are
//!   `if x > peak { x } else { peak }`, exactly `vmaxpd(x, peak)`).
//!
//! A structural choice uniform across the group is a branch around the
//! lanes' code (mode, compensation, shared RTOB filter, `b_prev`, whether
//! every lane's plant and model are the same both ways, which skips the
//! per-direction selects): the lanes' arithmetic is the same either way.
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
//! group loop (`Lane::run_group` of the scalar core) instead. Tests check every motor bit
//! for bit against [`ClosedLoopConfig::run`].

use stribeck_core::motor::PeriodStep;
use stribeck_core::{ClosedLoopConfig, Compensation, ControlMode, Scaling};

#[cfg(doc)]
use stribeck_core::{MotorConfig, SensorConfig};

use crate::metrics::{LaneAccumulator, Metrics, Reference};
use crate::{Field, Job};

/// Motors of a quad: one `ymm` register per signal.
pub const QUAD: usize = 4;

/// Quads of a group, stepped one after the other in each control period (so
/// that their independent dependency chains overlap in the CPU, each within
/// the 16 `ymm` registers).
const QUADS: usize = 4;

/// Motors of one group.
pub const WIDTH: usize = QUAD * QUADS;

/// One value per lane of a quad, in memory.
type Lanes = [f64; QUAD];

/// What every motor of a group shares: the structure of the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Shape {
    velocity_loop: bool,
    compensation: Compensation,
    friction_from_reference: bool,
    rtob_shares_dob_filter: bool,
    previous_input: bool,
    /// Every lane's plant has the same discretisation both ways (no selects).
    symmetric: bool,
    /// Every lane's friction model is the same both ways.
    model_symmetric: bool,
    /// Every lane's second ramp factor is 1 (`x*1 == x`: skipped).
    unit_ramp: bool,
}

/// A per-direction coefficient: `pos` for the positive direction (or `omega > 0`).
#[derive(Clone, Copy, Debug, Default)]
struct Dir {
    pos: Lanes,
    neg: Lanes,
}

/// The whole-period plant step of each lane, one direction.
#[derive(Clone, Copy, Debug, Default)]
struct Period {
    phi: [[Lanes; 2]; 2],
    gamma: [[Lanes; 2]; 2],
}

/// Per-lane coefficients, read off each lane's config.
#[derive(Clone, Copy, Debug, Default)]
struct Coefficients {
    // DOB
    a: Lanes,
    b_now: Lanes,
    b_prev: Lanes,
    ktn: Lanes,
    pseudo: Lanes,
    // RTOB with its own filter
    ra: Lanes,
    rb_now: Lanes,
    rb_prev: Lanes,
    rktn: Lanes,
    rpseudo: Lanes,
    // friction model F_hat
    model_coulomb: Dir,
    model_viscous: Dir,
    ramp0: Lanes,
    ramp1: Lanes,
    // command
    inv_kt: Lanes,
    limit: Lanes,
    // velocity PID
    kp: Lanes,
    ki_ts: Lanes,
    alpha: Lanes,
    beta: Lanes,
    integral_limit: Lanes,
    // plant
    kt: Lanes,
    breakaway: Dir,
    coulomb: Dir,
    viscous: Dir,
    forward: Period,
    backward: Period,
}

/// The shape and coefficients of a group, or `None` if a config is outside
/// the fast case (see the module docs). Lanes beyond `configs.len()` repeat
/// the last config.
fn plan(configs: &[ClosedLoopConfig<f64>]) -> Option<(Shape, [Coefficients; QUADS])> {
    let first = configs.first()?;
    let shape_of = |c: &ClosedLoopConfig<f64>| -> Option<Shape> {
        let k = &c.controller;
        let velocity_loop = match k.mode() {
            ControlMode::None => false,
            ControlMode::Velocity => true,
            ControlMode::Position => return None,
        };
        let [forward, backward] = c.motor.ideal_period()?;
        let previous_input = k.dob().uses_previous_input;
        let fast = c.sensor.is_exact()
            && *k.scaling() == Scaling::SI
            && !k.rtob().friction.has_stribeck
            && k.rtob().observer.uses_previous_input == previous_input;
        let f = c.motor.params().friction;
        fast.then_some(Shape {
            velocity_loop,
            compensation: k.compensation(),
            friction_from_reference: k.friction_from_reference(),
            rtob_shares_dob_filter: k.rtob_shares_dob_filter(),
            previous_input,
            symmetric: forward == backward && f.positive == f.negative,
            model_symmetric: k.rtob().friction.positive == k.rtob().friction.negative,
            unit_ramp: k.rtob().friction.ramp_gain[1] == 1.0,
        })
    };
    let shape = shape_of(first)?;
    let (mut symmetric, mut model_symmetric, mut unit_ramp) = (true, true, true);
    for c in configs {
        let other = shape_of(c)?;
        if (Shape {
            symmetric: shape.symmetric,
            model_symmetric: shape.model_symmetric,
            unit_ramp: shape.unit_ramp,
            ..other
        }) != shape
        {
            return None;
        }
        symmetric &= other.symmetric;
        model_symmetric &= other.model_symmetric;
        unit_ramp &= other.unit_ramp;
    }
    let shape = Shape {
        symmetric,
        model_symmetric,
        unit_ramp,
        ..shape
    };
    let lane = |l: usize| configs.get(l).or(configs.last()).unwrap_or(first);
    let mut periods = [[PeriodStep {
        phi: [[0.0; 2]; 2],
        gamma: [[0.0; 2]; 2],
    }; 2]; WIDTH];
    for (l, p) in periods.iter_mut().enumerate() {
        *p = lane(l).motor.ideal_period()?;
    }
    Some((
        shape,
        core::array::from_fn(|q| coefficients(q, &lane, &periods)),
    ))
}

/// The coefficients of quad `q`; `lane(l)` is the config of lane `l` of the group.
fn coefficients<'c>(
    q: usize,
    lane: &dyn Fn(usize) -> &'c ClosedLoopConfig<f64>,
    periods: &[[PeriodStep; 2]; WIDTH],
) -> Coefficients {
    let v = |f: &dyn Fn(&ClosedLoopConfig<f64>) -> f64| -> Lanes {
        core::array::from_fn(|j| f(lane(q * QUAD + j)))
    };
    let period = |d: usize| {
        let at = |m: &dyn Fn(&PeriodStep) -> [[f64; 2]; 2], r: usize, col: usize| -> Lanes {
            core::array::from_fn(|j| {
                periods
                    .get(q * QUAD + j)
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
    Coefficients {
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
    }
}

/// The loop's memory for the lanes.
#[derive(Clone, Copy, Debug, Default)]
struct State {
    theta: Lanes,
    omega: Lanes,
    /// `i[k-1]`, the last command after saturation.
    current: Lanes,
    dob_y: Lanes,
    dob_u: Lanes,
    rtob_y: Lanes,
    rtob_u: Lanes,
    integral: Lanes,
    derivative: Lanes,
    measurement: Lanes,
}

/// A step's signals, for the recording.
#[derive(Clone, Copy, Debug, Default)]
struct Signals {
    theta: Lanes,
    omega: Lanes,
    omega_meas: Lanes,
    i_ref: Lanes,
    current: Lanes,
    tau_dis_hat: Lanes,
    tau_ext_hat: Lanes,
    tau_fric: Lanes,
    p: Lanes,
    i: Lanes,
    d: Lanes,
    compensation: Lanes,
}

/// Whether a group of these configs (at most [`WIDTH`]) is taken
/// through the lane-parallel kernel on this CPU, rather than through the
/// scalar group loop (for tests and diagnostics; the results are the same).
pub fn takes(configs: &[ClosedLoopConfig<f64>]) -> bool {
    configs.len() <= WIDTH && available() && plan(configs).is_some()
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
pub(crate) fn run_group(
    job: &Job<'_>,
    reference: Reference,
    configs: &[ClosedLoopConfig<f64>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
) -> Option<[Metrics; WIDTH]> {
    #[cfg(target_arch = "x86_64")]
    {
        let simd = pulp::x86::V3::try_new()?;
        let (shape, coefficients) = plan(configs)?;
        let kernel = avx2::Kernel {
            simd,
            job,
            reference,
            shape: &shape,
            c: &coefficients,
            configs,
            fields,
            rows,
        };
        let acc = pulp::Simd::vectorize(simd, kernel);
        Some(core::array::from_fn(|l| {
            let (q, j) = (l / QUAD, l % QUAD);
            let a = acc.get(q).copied().unwrap_or_else(LaneAccumulator::new);
            a.finish(j, job.steps, job.metrics, reference)
        }))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (job, reference, configs, fields, rows, plan);
        None
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use pulp::x86::V3;
    use stribeck_core::{ClosedLoopConfig, Compensation, MotorState, Sample, StepInput};

    use super::{Coefficients, Dir, Lanes, Shape, Signals, State, QUAD, QUADS, WIDTH};
    use crate::lanes::{Load, X, XM};
    use crate::metrics::{LaneAccumulator, Reference};
    use crate::{Field, Job};

    #[inline(always)]
    fn load2(k: V3, m: &[[Lanes; 2]; 2]) -> [[X; 2]; 2] {
        [
            [k.load(&m[0][0]), k.load(&m[0][1])],
            [k.load(&m[1][0]), k.load(&m[1][1])],
        ]
    }

    #[inline(always)]
    fn select2(k: V3, first: XM, a: &[[Lanes; 2]; 2], b: &[[Lanes; 2]; 2]) -> [[X; 2]; 2] {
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

    /// `FrictionModel::torque` without a Stribeck bump.
    #[inline(always)]
    fn model_torque(k: V3, shape: &Shape, c: &Coefficients, omega: X) -> X {
        let (coulomb, viscous) = if shape.model_symmetric {
            (k.load(&c.model_coulomb.pos), k.load(&c.model_viscous.pos))
        } else {
            let positive = omega.ge(k.splat(0.0));
            (
                pick(k, &c.model_coulomb, positive),
                pick(k, &c.model_viscous, positive),
            )
        };
        // `(omega*g0)*g1`; `x*1.0` is `x` to the bit, so a unit `g1` is skipped
        let scaled = omega * k.load(&c.ramp0);
        let scaled = if shape.unit_ramp {
            scaled
        } else {
            scaled * k.load(&c.ramp1)
        };
        let ramp = scaled.clamp_to(k.splat(-1.0), k.splat(1.0));
        ramp * coulomb + viscous * omega
    }

    /// A group's whole run, handed to `pulp` so that it is compiled with the
    /// AVX2 features enabled (every call below it is inlined).
    pub(super) struct Kernel<'a, 'j, 'r> {
        pub(super) simd: V3,
        pub(super) job: &'a Job<'j>,
        pub(super) reference: Reference,
        pub(super) shape: &'a Shape,
        pub(super) c: &'a [Coefficients; QUADS],
        pub(super) configs: &'a [ClosedLoopConfig<f64>],
        pub(super) fields: &'a [Field],
        pub(super) rows: &'a mut [&'r mut [f64]],
    }

    impl pulp::WithSimd for Kernel<'_, '_, '_> {
        type Output = [LaneAccumulator<QUAD>; QUADS];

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
            } = self;
            run(simd, job, reference, shape, c, configs, fields, rows)
        }
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn run(
        k: V3,
        job: &Job<'_>,
        reference: Reference,
        shape: &Shape,
        c: &[Coefficients; QUADS],
        configs: &[ClosedLoopConfig<f64>],
        fields: &[Field],
        rows: &mut [&mut [f64]],
    ) -> [LaneAccumulator<QUAD>; QUADS] {
        let a = (k, job, reference, shape, c, configs, fields);
        match (shape.velocity_loop, !fields.is_empty()) {
            (false, false) => steps::<false, false>(a, rows),
            (false, true) => steps::<false, true>(a, rows),
            (true, false) => steps::<true, false>(a, rows),
            (true, true) => steps::<true, true>(a, rows),
        }
    }

    type Args<'a, 'j> = (
        V3,
        &'a Job<'j>,
        Reference,
        &'a Shape,
        &'a [Coefficients; QUADS],
        &'a [ClosedLoopConfig<f64>],
        &'a [Field],
    );

    /// Every control period of the group, the quads one after the other in each.
    #[inline(always)]
    fn steps<const VELOCITY: bool, const RECORD: bool>(
        (k, job, reference, shape, c, configs, fields): Args<'_, '_>,
        rows: &mut [&mut [f64]],
    ) -> [LaneAccumulator<QUAD>; QUADS] {
        let steps = job.steps;
        let mut state = [State::default(); QUADS];
        let mut acc = [LaneAccumulator::<QUAD>::new(); QUADS];
        let mut signals = [Signals::default(); QUADS];
        let r = reference.value;
        let band = job.metrics.settling_band * r.abs();
        for n in 0..steps {
            let input = job.inputs.at(n);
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
            let track = (n >= reference.from && r != 0.0).then_some((r, band, n as i64));
            let first = n == 0;
            let mut need = 0;
            for q in 0..QUADS {
                let (Some(c), Some(st), Some(ac), Some(sg)) = (
                    c.get(q),
                    state.get_mut(q),
                    acc.get_mut(q),
                    signals.get_mut(q),
                ) else {
                    continue;
                };
                let bits = step::<VELOCITY, RECORD>(k, shape, c, st, ac, sg, &input, first, track);
                need |= bits << (q * QUAD);
            }
            if need != 0 {
                fall_back(configs, &mut state, &mut signals, &input, need);
            }
            if RECORD {
                record(&signals, &input, fields, rows, steps, n, configs.len());
            }
        }
        acc
    }

    /// One control period of every lane; returns the lanes (as bits) whose
    /// plant step must be taken by the core, their theta and omega left as
    /// they were.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn step<const VELOCITY: bool, const RECORD: bool>(
        k: V3,
        shape: &Shape,
        c: &Coefficients,
        s: &mut State,
        acc: &mut LaneAccumulator<QUAD>,
        out: &mut Signals,
        input: &StepInput,
        first: bool,
        track: Option<(f64, f64, i64)>,
    ) -> u32 {
        let zero = k.splat(0.0);
        let (theta, omega) = (k.load(&s.theta), k.load(&s.omega));
        let current = k.load(&s.current);
        // sensor: exact angle, true speed plus its noise
        let w = omega + k.splat(input.velocity_noise);
        // DOB: u = Ktn*i[k-1] + c*omega (- 0), y = a*y + b_now*u (+ b_prev*u[k-1])
        let vt = k.load(&c.pseudo) * w;
        let u = k.load(&c.ktn) * current + vt;
        let mut y = k.load(&c.a) * k.load(&s.dob_y) + k.load(&c.b_now) * u;
        if shape.previous_input {
            y = y + k.load(&c.b_prev) * k.load(&s.dob_u);
            s.dob_u = u.get();
        }
        s.dob_y = y.get();
        let dis = y - vt;
        // F_hat at the measured speed, and the RTOB
        let fhat = model_torque(k, shape, c, w);
        let ext = if shape.rtob_shares_dob_filter {
            // through the DOB's filter: g/(s+g) F_hat - tau_dis_hat
            let mut y = k.load(&c.a) * k.load(&s.rtob_y) + k.load(&c.b_now) * fhat;
            if shape.previous_input {
                y = y + k.load(&c.b_prev) * k.load(&s.rtob_u);
                s.rtob_u = fhat.get();
            }
            s.rtob_y = y.get();
            y - dis
        } else {
            // its own filter, F_hat removed from its input
            let vr = k.load(&c.rpseudo) * w;
            let u = k.load(&c.rktn) * current + vr - fhat;
            let mut y = k.load(&c.ra) * k.load(&s.rtob_y) + k.load(&c.rb_now) * u;
            if shape.previous_input {
                y = y + k.load(&c.rb_prev) * k.load(&s.rtob_u);
                s.rtob_u = u.get();
            }
            s.rtob_y = y.get();
            -(y - vr)
        };
        // compensation current
        let torque = match shape.compensation {
            Compensation::None => zero,
            Compensation::Model if shape.friction_from_reference => {
                model_torque(k, shape, c, k.splat(input.omega_ref))
            }
            Compensation::Model => fhat,
            Compensation::Dob => dis,
            Compensation::DobRtob => dis + ext,
        };
        let comp = torque * k.load(&c.inv_kt);
        // the command
        let limit = k.load(&c.limit);
        let cmd = if VELOCITY {
            let error = k.splat(input.omega_ref) - w;
            let previous = if first { w } else { k.load(&s.measurement) };
            let p = k.load(&c.kp) * error;
            let d = k.load(&c.alpha) * k.load(&s.derivative) - k.load(&c.beta) * (w - previous);
            let il = k.load(&c.integral_limit);
            let held = k.load(&s.integral);
            let candidate = (held + k.load(&c.ki_ts) * error).clamp_to(-il, il);
            let unsaturated = p + candidate + d + comp;
            let total = unsaturated.clamp_to(-limit, limit);
            let winding_up =
                (unsaturated.gt(total) & error.gt(zero)) | (unsaturated.lt(total) & error.lt(zero));
            let held_total = (p + held + d + comp).clamp_to(-limit, limit);
            let i = X::select(winding_up, held, candidate);
            s.integral = i.get();
            s.derivative = d.get();
            s.measurement = w.get();
            if RECORD {
                out.p = p.get();
                out.i = i.get();
                out.d = d.get();
            }
            X::select(winding_up, held_total, total)
        } else {
            comp.clamp_to(-limit, limit)
        };
        // metrics of sample k (the state at t, what is applied over the period)
        let e = ext - k.splat(input.tau_ext);
        acc.peak_omega = k.load(&acc.peak_omega).peak(omega.abs()).get();
        acc.error_squares = (k.load(&acc.error_squares) + e * e).get();
        acc.rtob_peak = k.load(&acc.rtob_peak).peak(e.abs()).get();
        acc.peak_current = k.load(&acc.peak_current).peak(cmd.abs()).get();
        if let Some((r, band, n)) = track {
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
        // plant: stuck at zero, or a whole period sliding one way
        let tau = k.splat(input.tau_ext);
        let i = cmd + k.splat(input.current_noise);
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
            out.tau_fric = X::select(slides, kinetic + viscous * omega, drive).get();
            out.theta = theta.get();
            out.omega = omega.get();
            out.omega_meas = w.get();
            out.i_ref = cmd.get();
            out.current = i.get();
            out.tau_dis_hat = dis.get();
            out.tau_ext_hat = ext.get();
            out.compensation = comp.get();
        }
        (!(slides | stuck)).bits()
    }

    /// The plant step of the lanes in `need`, by the core's own code.
    #[inline(never)]
    #[cold]
    fn fall_back(
        configs: &[ClosedLoopConfig<f64>],
        states: &mut [State; QUADS],
        signals: &mut [Signals; QUADS],
        input: &StepInput,
        need: u32,
    ) {
        for l in 0..WIDTH {
            if need & (1 << l) == 0 {
                continue;
            }
            let (q, j) = (l / QUAD, l % QUAD);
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
            let applied = s.current[j] + input.current_noise;
            let plant = config.motor.step(&mut motor, applied, input.tau_ext);
            s.theta[j] = motor.theta;
            s.omega[j] = motor.omega;
            out.tau_fric[j] = plant.friction;
        }
    }

    /// Writes sample `n` of the group's real lanes into the recording.
    fn record(
        signals: &[Signals; QUADS],
        input: &StepInput,
        fields: &[Field],
        rows: &mut [&mut [f64]],
        steps: usize,
        n: usize,
        lanes: usize,
    ) {
        for l in 0..lanes.min(WIDTH) {
            let (q, j) = (l / QUAD, l % QUAD);
            let Some(sig) = signals.get(q) else {
                continue;
            };
            let lane = l;
            let l = j;
            let sample = Sample {
                theta: sig.theta[l],
                omega: sig.omega[l],
                theta_meas: sig.theta[l],
                omega_meas: sig.omega_meas[l],
                i_ref: sig.i_ref[l],
                current: sig.current[l],
                tau_dis_hat: sig.tau_dis_hat[l],
                tau_ext_hat: sig.tau_ext_hat[l],
                tau_fric: sig.tau_fric[l],
                tau_ext: input.tau_ext,
                p: sig.p[l],
                i: sig.i[l],
                d: sig.d[l],
                compensation: sig.compensation[l],
                omega_ref: input.omega_ref,
            };
            for (row, field) in rows.iter_mut().zip(fields) {
                if let Some(slot) = row.get_mut(lane * steps + n) {
                    *slot = field.of(&sample);
                }
            }
        }
    }
}
