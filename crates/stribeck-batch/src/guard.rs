//! Runs that can stop early: a cancel flag and the plant's finiteness,
//! both checked once per chunk of steps.
//!
//! A long run is cut into chunks of about [`CHECK_BUDGET`] plant substeps
//! (summed over the motors stepped together). After each chunk the run
//! stops if another thread has set its [`Cancel`] flag (the Python binding
//! does, on Ctrl-C) or if the plant's state has left the finite range
//! [`STATE_LIMIT`] (the loop diverged, or a parameter is outside its
//! physical range). The chunks only
//! decide where the loop pauses to look: the arithmetic of every step is
//! the same as in one unbroken [`ClosedLoopConfig::run`], so the results
//! are bit-identical. Checking per chunk rather than per sample keeps the
//! cost out of the inner loop: one atomic load and a few comparisons every
//! few hundred microseconds of work.

use core::sync::atomic::{AtomicBool, Ordering};
use stribeck_core::{ClosedLoopConfig, ClosedLoopState, Inputs, MotorState, Sample, Scalar};

/// Plant substeps (times motors stepped together) between two checks:
/// 65536, which is 0.05 to 5 ms of work on the plants of `stribeck-core`,
/// so a cancelled run stops well within 0.2 s. A step is never split, so a
/// check comes at least once per step.
pub const CHECK_BUDGET: usize = 1 << 16;

/// Set from another thread to stop runs at their next check.
#[derive(Debug, Default)]
pub struct Cancel(AtomicBool);

impl Cancel {
    /// Not requested.
    pub const fn new() -> Self {
        Self(AtomicBool::new(false))
    }

    /// Asks every run polling this flag to stop.
    pub fn request(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether a stop was asked for.
    #[inline]
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Why a run stopped before its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// [`Cancel::request`] was called.
    Cancelled,
    /// The plant's state at sample `step` (time `step*ts`, `1..=steps`; `steps`
    /// is the state after the last period) is the first outside [`STATE_LIMIT`].
    Diverged {
        /// The sample.
        step: usize,
    },
}

/// Steps per chunk for `motors` stepped together with `substeps` each.
pub fn chunk(substeps: u32, motors: usize) -> usize {
    let per_step = (substeps as usize).saturating_mul(motors).max(1);
    (CHECK_BUDGET / per_step).max(1)
}

/// The plant's finite range: every state variable within `+-1e30` (in its
/// SI unit, or in any consistent unit system: no drive comes within 20
/// orders of magnitude of it). Beyond it a run has diverged even if it has
/// not reached `inf` yet: an unstable loop around a float controller, which
/// saturates what it reads at `2^256`, can swing at `1e76` rad/s for ever.
pub const STATE_LIMIT: f64 = 1e30;

/// Whether `x` is within the finite range (false for NaN).
#[inline(always)]
pub fn bounded(x: f64) -> bool {
    x.abs() <= STATE_LIMIT
}

/// Whether every state variable of the plant is within [`STATE_LIMIT`].
#[inline]
pub fn finite(m: &MotorState) -> bool {
    bounded(m.theta)
        && bounded(m.omega)
        && bounded(m.current)
        && bounded(m.current_error_integral)
        && bounded(m.z)
}

/// `steps` periods of `config` from rest, `record(k, &sample)` for each,
/// checked per chunk (see the module docs).
///
/// On divergence the run is replayed from rest with a check after every
/// step, to name the first non-finite sample exactly (the replay costs at
/// most the time already spent, and only on failure).
pub fn run<T: Scalar>(
    config: &ClosedLoopConfig<T>,
    steps: usize,
    inputs: &Inputs<'_>,
    cancel: &Cancel,
    mut record: impl FnMut(usize, &Sample),
) -> Result<(), Stop> {
    run_with(config, steps, inputs, cancel, |k, state| {
        let sample = config.step(state, &inputs.at(k));
        record(k, &sample);
    })
}

/// [`run`], with period `k` taken by `step(k, &mut state)`, which calls
/// `config`'s step on `inputs.at(k)` itself: e.g. with
/// [`ClosedLoopConfig::step_into`] a recorder's own storage, so that the
/// sample is not copied there afterwards. The checks are [`run`]'s.
pub fn run_with<T: Scalar>(
    config: &ClosedLoopConfig<T>,
    steps: usize,
    inputs: &Inputs<'_>,
    cancel: &Cancel,
    mut step: impl FnMut(usize, &mut ClosedLoopState<T>),
) -> Result<(), Stop> {
    let mut state = ClosedLoopState::<T>::default();
    let chunk = chunk(config.motor.substeps(), 1);
    let mut from = 0;
    while from < steps {
        let to = steps.min(from.saturating_add(chunk));
        for k in from..to {
            step(k, &mut state);
        }
        if !finite(&state.motor) {
            return Err(Stop::Diverged {
                step: first_divergence(config, inputs, to),
            });
        }
        if cancel.requested() {
            return Err(Stop::Cancelled);
        }
        from = to;
    }
    Ok(())
}

/// The first sample (`1..=until`) at which a run of `config` from rest has
/// its plant state outside [`STATE_LIMIT`]; `until` if there is none before.
pub fn first_divergence<T: Scalar>(
    config: &ClosedLoopConfig<T>,
    inputs: &Inputs<'_>,
    until: usize,
) -> usize {
    let mut state = ClosedLoopState::<T>::default();
    for k in 0..until {
        config.step(&mut state, &inputs.at(k));
        if !finite(&state.motor) {
            return k + 1;
        }
    }
    until
}
