//! Many closed loops in one call: per-motor parameters, split across cores.
//!
//! [`simulate`] runs `motors` closed loops of `stribeck-core`, each built by
//! the caller's `build(m)` (typically the nominal config with some parameters
//! replaced, see [`params`]), over inputs shared by every motor or given per
//! motor ([`MotorInputs`]). Motor `m`'s trajectory is bit-identical to a
//! single [`ClosedLoopConfig::run`] of its config over [`Job::inputs_of`]`(m)`,
//! whatever the number of threads or how motors are grouped.
//!
//! Scheduling: motors are taken in groups of [`GROUP_SIZE`] (16) and the groups
//! are spread over a rayon pool built for the call with the number of threads
//! asked for (the global pool is not used). A group of `f64` motors runs one
//! of two ways:
//!
//! - through the lane-parallel [`kernel`] when the CPU has AVX-512 or AVX2
//!   (detected at run time; [`Job::simd`] may limit it) and every config of
//!   the group is in its fast case (see the kernel's docs: every loop,
//!   compensation, zero-speed rule, sensor and plant, with or without
//!   adaptation, in SI units). The motors of
//!   the group are lanes of packed `f64` registers (structure of arrays, eight
//!   motors per `zmm` register, four per `ymm`) and each control period is one branch-free
//!   block of the core's own floating-point operations, in the core's order;
//!   a lane whose plant step needs the plant's substep logic (a zero crossing,
//!   a breakaway, anything but sliding one way or staying stuck) takes that
//!   step through `MotorConfig::step` itself. Metrics are accumulated in the
//!   lanes too. It is several times faster per motor-step than the scalar
//!   loop; the README's table of measured figures gives the numbers and
//!   `benches/batch.py` reproduces them.
//! - otherwise (scaled units, a group that mixes structures; `f32` and Q7.24 controllers;
//!   a CPU without AVX2, or `Job::simd` = [`SimdLevel::Scalar`]) through the scalar group loop, which steps the
//!   motors of the group in lock-step with the core's `step`.
//!
//! Each motor gets its [`Metrics`], computed online; with a [`Recording`],
//! chosen signals are also written to caller-provided `motors x steps` arrays
//! (row `m` is motor `m`).
//!
//! [`simulate_with`] also takes a [`Cancel`] flag, polled by every group once
//! per chunk of steps (see [`guard`]); at the same points each group checks
//! that its plants' states are finite, so a diverging loop stops early with
//! [`BatchError::Diverged`] instead of filling its metrics with NaN.

#![forbid(unsafe_code)]

pub mod guard;
mod inputs;
pub mod kernel;
#[cfg(target_arch = "x86_64")]
pub mod metrics;
pub mod params;
pub mod record;

use rayon::prelude::*;
use record::{Rows, SampleRecorder};
use stribeck_core::{ClosedLoopConfig, ClosedLoopState, Inputs, Sample, Scalar, Q24};

pub use guard::{Cancel, Stop};
pub use inputs::MotorInputs;
pub use kernel::SimdLevel;
pub use metrics::{Accumulator, MetricOptions, Metrics, Reference, METRIC_NAMES};
pub use params::{OverrideError, Overrides, Param, NAMES as PARAM_NAMES};
/// The recorded-signal table is the core's (`Field::ALL`, `Field::name`).
pub use stribeck_core::Field;

/// Motors stepped in lock-step by one worker (the lanes of [`kernel`]).
pub const GROUP_SIZE: usize = kernel::GROUP_SIZE;

/// Signals to record and where: `rows[j]` holds `fields[j]` as a row-major
/// `motors x steps` array.
#[derive(Debug)]
pub struct Recording<'o> {
    /// The signals.
    pub fields: Vec<Field>,
    /// One `motors * steps` slice per field.
    pub rows: Vec<&'o mut [f64]>,
}

/// What a batch runs.
#[derive(Clone, Copy, Debug)]
pub struct Job<'a> {
    /// Number of motors.
    pub motors: usize,
    /// Control periods per motor.
    pub steps: usize,
    /// Inputs, shared by every motor but those given in `per_motor`.
    pub inputs: Inputs<'a>,
    /// Inputs with one series per motor, in place of the shared ones (see
    /// [`MotorInputs`]; `MotorInputs::default()`: none).
    pub per_motor: MotorInputs<'a>,
    /// How the metrics are computed.
    pub metrics: MetricOptions,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// What a motor whose plant diverges does to the batch.
    pub on_divergence: OnDivergence,
    /// The widest SIMD level the lane-parallel kernel may use
    /// (`SimdLevel::default()`: the widest this CPU has). The results are
    /// the same bits at every level; a narrower one is for comparing them.
    pub simd: SimdLevel,
}

/// What a batch does when a motor's plant state leaves [`guard::STATE_LIMIT`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OnDivergence {
    /// Stop the batch with [`BatchError::Diverged`].
    #[default]
    Stop,
    /// Give that motor NaN metrics (and NaN samples from its first
    /// out-of-range one on) and run the others to the end, bit-identical to a
    /// batch without it: a Monte-Carlo study counts its unstable draws.
    Nan,
}

impl OnDivergence {
    /// Parses `"raise" | "nan"`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "raise" => Some(Self::Stop),
            "nan" => Some(Self::Nan),
            _ => None,
        }
    }
}

/// Why a batch did not run (or not to the end).
#[derive(Debug)]
pub enum BatchError<E> {
    /// An input series does not have `steps` values (a per-motor one, `motors * steps`).
    Input(&'static str),
    /// A recording slice does not have `motors * steps` values (or fields and rows differ in number).
    Recording {
        /// Values expected.
        expected: usize,
        /// Values found.
        found: usize,
    },
    /// The thread pool could not be built.
    Threads(String),
    /// `build(motor)` failed; the lowest such motor is reported.
    Motor {
        /// Its index.
        motor: usize,
        /// The builder's error.
        error: E,
    },
    /// The [`Cancel`] flag was set: the batch stopped early.
    Cancelled,
    /// A plant's state left the finite range [`guard::STATE_LIMIT`] (an
    /// unstable loop, or a parameter outside its physical range). Reported:
    /// the lowest group with such a motor, and in it the lowest motor out of
    /// range at the group's first failing check (the same for any thread
    /// count: groups and chunks do not depend on it).
    Diverged {
        /// Its index.
        motor: usize,
        /// Its first non-finite sample (see [`Stop::Diverged`]).
        step: usize,
    },
}

/// Why a group of [`GroupScalar::run_group`] stopped before its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroupStop {
    /// The [`Cancel`] flag was set.
    Cancelled,
    /// Lane `lane`'s plant state was not finite after `by` steps.
    Diverged {
        /// The lane (motor of the group).
        lane: usize,
        /// Steps run when it was found.
        by: usize,
    },
}

/// A group's metrics and whether it ran in the lane-parallel kernel, or why it has none.
type GroupResult<E> = Result<([Metrics; GROUP_SIZE], bool), Failure<E>>;

/// Why a group did not finish: its builder failed or it stopped.
enum Failure<E> {
    Build(usize, E),
    Stop(BatchError<E>),
}

/// The metrics of every motor, how many threads ran them, and how many
/// motors ran in the lane-parallel kernel.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `metrics[m]` is motor `m`'s.
    pub metrics: Vec<Metrics>,
    /// Threads of the pool.
    pub threads: usize,
    /// Motors whose group ran in the lane-parallel kernel (the others ran in
    /// the scalar group loop; the results are the same bits either way).
    pub lane_parallel_motors: usize,
    /// The level the kernel ran at (`job.simd` on this CPU; its groups ran
    /// at no other).
    pub simd: SimdLevel,
}

/// Stack of each batch worker thread, bytes (reserved, touched only as deep
/// as a step goes).
const KERNEL_STACK: usize = 32 << 20;

/// Runs `job.motors` closed loops, motor `m` built by `build(m)`.
///
/// Builders run on the worker threads, one call per motor. If some fail,
/// the others still run and the error of the lowest motor index is returned
/// (the same whatever the thread count).
pub fn simulate<T, E, B>(
    job: &Job<'_>,
    build: B,
    recording: Option<Recording<'_>>,
) -> Result<Outcome, BatchError<E>>
where
    T: GroupScalar,
    E: Send,
    B: Fn(usize) -> Result<ClosedLoopConfig<T>, E> + Sync,
{
    simulate_with(job, build, recording, &Cancel::new())
}

/// [`simulate`], stopping early with [`BatchError::Cancelled`] once `cancel`
/// is set (from another thread; checked per chunk of steps, see [`guard`]).
pub fn simulate_with<T, E, B>(
    job: &Job<'_>,
    build: B,
    recording: Option<Recording<'_>>,
    cancel: &Cancel,
) -> Result<Outcome, BatchError<E>>
where
    T: GroupScalar,
    E: Send,
    B: Fn(usize) -> Result<ClosedLoopConfig<T>, E> + Sync,
{
    let (motors, steps) = (job.motors, job.steps);
    if let Some(name) = job
        .inputs
        .mismatch(steps)
        .or_else(|| job.per_motor.mismatch(motors, steps))
    {
        return Err(BatchError::Input(name));
    }
    let (fields, rows) = match recording {
        Some(r) => (r.fields, r.rows),
        None => (Vec::new(), Vec::new()),
    };
    let expected = motors.saturating_mul(steps);
    if fields.len() != rows.len() {
        return Err(BatchError::Recording {
            expected: fields.len(),
            found: rows.len(),
        });
    }
    if let Some(bad) = rows.iter().find(|r| r.len() != expected) {
        return Err(BatchError::Recording {
            expected,
            found: bad.len(),
        });
    }
    let groups = motors.div_ceil(GROUP_SIZE);
    // Per group, its GROUP_SIZE rows of every recorded field.
    let mut parts: Vec<Vec<&mut [f64]>> = (0..groups).map(|_| Vec::new()).collect();
    let group_len = (GROUP_SIZE * steps).max(1);
    for row in rows {
        for (part, chunk) in parts.iter_mut().zip(row.chunks_mut(group_len)) {
            part.push(chunk);
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(job.threads)
        // the kernel's instances inline every block of the step (the
        // substeps' plant, exp, the Stribeck lookup): unoptimised, one frame
        // takes more than the 2 MiB a thread gets by default
        .stack_size(KERNEL_STACK)
        .build()
        .map_err(|e| BatchError::Threads(e.to_string()))?;
    let reference = Reference::of(&job.inputs, steps);
    let fields = &fields;
    let build = &build;
    let results: Vec<GroupResult<E>> = pool.install(|| {
        parts
            .into_par_iter()
            .enumerate()
            .map(|(g, mut rows)| {
                if cancel.requested() {
                    return Err(Failure::Stop(BatchError::Cancelled));
                }
                let first = g * GROUP_SIZE;
                let lanes = GROUP_SIZE.min(motors - first);
                // the group's motors are motors 0.. of its job (their per-motor rows first)
                let job = &job.motors_from(first);
                let mut configs = Vec::with_capacity(lanes);
                for m in first..first + lanes {
                    configs.push(build(m).map_err(|e| Failure::Build(m, e))?);
                }
                let lane_parallel = T::lane_parallel(&configs, job.simd);
                let run = T::run_group(job, reference, &configs, fields, &mut rows, cancel);
                match (run, job.on_divergence) {
                    (Err(GroupStop::Diverged { .. }), OnDivergence::Nan) => {
                        one_by_one(job, reference, &configs, fields, &mut rows, cancel)
                    }
                    (run, _) => run,
                }
                .map(|metrics| (metrics, lane_parallel))
                .map_err(|stop| {
                    Failure::Stop(match stop {
                        GroupStop::Cancelled => BatchError::Cancelled,
                        GroupStop::Diverged { lane, by } => BatchError::Diverged {
                            motor: first + lane,
                            step: configs.get(lane).map_or(by, |c| {
                                guard::first_divergence(c, &job.inputs_of(lane), by)
                            }),
                        },
                    })
                })
            })
            .collect()
    });
    // A cancelled batch reports that first: its other errors may be partial.
    let stopped =
        |r: &Result<_, Failure<E>>| matches!(r, Err(Failure::Stop(BatchError::Cancelled)));
    if results.iter().any(stopped) {
        return Err(BatchError::Cancelled);
    }
    let mut metrics = Vec::with_capacity(motors);
    let mut lane_parallel_motors = 0;
    for (g, result) in results.into_iter().enumerate() {
        let (group, lane_parallel) = result.map_err(|f| match f {
            Failure::Build(motor, error) => BatchError::Motor { motor, error },
            Failure::Stop(e) => e,
        })?;
        let lanes = GROUP_SIZE.min(motors - g * GROUP_SIZE);
        metrics.extend(group.iter().take(lanes).copied());
        lane_parallel_motors += if lane_parallel { lanes } else { 0 };
    }
    Ok(Outcome {
        metrics,
        threads: pool.current_num_threads(),
        lane_parallel_motors,
        simd: job.simd.on_this_cpu(),
    })
}

/// A group with a diverged motor, rerun motor by motor ([`OnDivergence::Nan`]):
/// each runs alone through the same group loop (bit-identical: lanes do not
/// interact), and a diverged one gets NaN metrics and NaN samples from its
/// first out-of-range one on.
fn one_by_one<T: GroupScalar>(
    job: &Job<'_>,
    reference: Reference,
    configs: &[ClosedLoopConfig<T>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
    cancel: &Cancel,
) -> Result<[Metrics; GROUP_SIZE], GroupStop> {
    let steps = job.steps;
    let mut metrics = [Metrics::nan(); GROUP_SIZE];
    for (lane, (config, slot)) in configs.iter().zip(metrics.iter_mut()).enumerate() {
        let span = lane * steps..(lane + 1) * steps;
        let mut own: Vec<&mut [f64]> = rows
            .iter_mut()
            .map(|r| r.get_mut(span.clone()).unwrap_or_default())
            .collect();
        let own_job = job.motors_from(lane);
        match T::run_group(
            &own_job,
            reference,
            core::slice::from_ref(config),
            fields,
            &mut own,
            cancel,
        ) {
            Ok(m) => *slot = m.first().copied().unwrap_or_else(Metrics::nan),
            Err(GroupStop::Diverged { by, .. }) => {
                let from = guard::first_divergence(config, &own_job.inputs_of(0), by);
                for row in &mut own {
                    row.iter_mut().skip(from).for_each(|x| *x = f64::NAN);
                }
            }
            Err(GroupStop::Cancelled) => return Err(GroupStop::Cancelled),
        }
    }
    Ok(metrics)
}

/// A number type the controllers of a batch can run in.
///
/// Implemented for `f64`, `f32` and [`Q24`], each with its group loop compiled
/// here, in this crate, so the optimiser's inlining of the closed-loop step
/// into it does not depend on the crate that calls [`simulate`].
pub trait GroupScalar: Scalar + Send + Sync {
    /// Up to [`GROUP_SIZE`] motors in lock-step, motors `0..configs.len()` of
    /// `job` (its per-motor inputs start at the group's first motor);
    /// `reference` is the shared speed reference ([`Job::reference_of`]);
    /// `rows[j]` is the group's part of field `j`. Stops early when `cancel`
    /// is set or a plant diverges.
    fn run_group(
        job: &Job<'_>,
        reference: Reference,
        configs: &[ClosedLoopConfig<Self>],
        fields: &[Field],
        rows: &mut [&mut [f64]],
        cancel: &Cancel,
    ) -> Result<[Metrics; GROUP_SIZE], GroupStop>;

    /// Whether [`Self::run_group`] runs these configs in the lane-parallel
    /// kernel on this CPU, limited to `simd`.
    fn lane_parallel(configs: &[ClosedLoopConfig<Self>], simd: SimdLevel) -> bool;
}

/// `impl Lane` for a number type whose group loop is `$run` (called with
/// the trait method's arguments) and which runs in the lane-parallel kernel
/// when `$kernel` says so.
macro_rules! lane {
    ($t:ty, $run:expr, $kernel:expr) => {
        impl GroupScalar for $t {
            fn lane_parallel(configs: &[ClosedLoopConfig<Self>], simd: SimdLevel) -> bool {
                $kernel(configs, simd)
            }

            #[inline(never)]
            fn run_group(
                job: &Job<'_>,
                reference: Reference,
                configs: &[ClosedLoopConfig<Self>],
                fields: &[Field],
                rows: &mut [&mut [f64]],
                cancel: &Cancel,
            ) -> Result<[Metrics; GROUP_SIZE], GroupStop> {
                $run(job, reference, configs, fields, rows, cancel)
            }
        }
    };
}

/// The `f64` group loop: the lane-parallel kernel when the group is in its
/// fast case, the scalar loop otherwise.
fn run_group_f64(
    job: &Job<'_>,
    reference: Reference,
    configs: &[ClosedLoopConfig<f64>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
    cancel: &Cancel,
) -> Result<[Metrics; GROUP_SIZE], GroupStop> {
    kernel::run_group(job, reference, configs, fields, rows, cancel)
        .unwrap_or_else(|| run_group(job, reference, configs, fields, rows, cancel))
}

lane!(f64, run_group_f64, kernel::takes_at);
lane!(f32, run_group, |_, _| false);
lane!(Q24, run_group, |_, _| false);

#[inline(always)]
fn run_group<T: Scalar>(
    job: &Job<'_>,
    reference: Reference,
    configs: &[ClosedLoopConfig<T>],
    fields: &[Field],
    rows: &mut [&mut [f64]],
    cancel: &Cancel,
) -> Result<[Metrics; GROUP_SIZE], GroupStop> {
    let steps = job.steps;
    let mut states = [ClosedLoopState::<T>::default(); GROUP_SIZE];
    let mut accumulators: [Accumulator; GROUP_SIZE] =
        core::array::from_fn(|l| Accumulator::new(job.metrics, job.reference_of(l, reference)));
    // each lane's own inputs, or (`None`) the shared ones, read once per step
    let own = (!job.per_motor.is_empty())
        .then(|| core::array::from_fn::<_, GROUP_SIZE, _>(|l| job.inputs_of(l)));
    let substeps = configs
        .iter()
        .map(|c| c.motor.substeps())
        .max()
        .unwrap_or(1);
    let chunk = guard::chunk(substeps, configs.len());
    let mut recorder =
        SampleRecorder::<GROUP_SIZE>::new(Rows::new(fields, rows, configs.len(), steps));
    let recording = recorder.is_recording();
    let mut scratch = Sample::default();
    let mut from = 0;
    while from < steps {
        let to = steps.min(from.saturating_add(chunk));
        for k in from..to {
            let shared = job.inputs.at(k);
            let slot = if recording { recorder.open_step() } else { 0 };
            for (lane, ((config, state), acc)) in configs
                .iter()
                .zip(states.iter_mut())
                .zip(accumulators.iter_mut())
                .enumerate()
            {
                let input = match &own {
                    Some(lanes) => lanes.get(lane).map_or(shared, |i| i.at(k)),
                    None => shared,
                };
                // the step writes its sample into the block (or `scratch`)
                let sample = match recorder.sample_mut(slot, lane) {
                    Some(sample) => sample,
                    None => &mut scratch,
                };
                config.step_into(state, &input, sample);
                acc.record(k, sample);
            }
        }
        if recording {
            recorder.flush();
        }
        let lanes = states.iter().take(configs.len());
        if let Some(lane) = lanes.map(|s| guard::finite(&s.motor)).position(|ok| !ok) {
            return Err(GroupStop::Diverged { lane, by: to });
        }
        if cancel.requested() {
            return Err(GroupStop::Cancelled);
        }
        from = to;
    }
    Ok(accumulators.map(|a| a.finish()))
}
