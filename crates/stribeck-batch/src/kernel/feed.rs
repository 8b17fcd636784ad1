//! Where the kernel reads a step's inputs: one value broadcast to every lane
//! ([`Shared`], every signal shared by the motors: the common case, exactly
//! the broadcasts the kernel always did), or one value per lane
//! ([`PerLane`], when some signal has a row per motor).
//!
//! Per lane, the group's rows are gathered a block of [`BLOCK`] steps at a
//! time into step-major columns (`column[step][register]`, one register's lanes
//! side by side), so that the packed step loads a register's inputs with
//! one aligned load, as it loads a coefficient, and each row is read in
//! runs of contiguous values. Loading lane by lane from the `motors x steps`
//! rows instead would touch every lane's row, `steps` values apart, per register.

use stribeck_core::{Inputs, Lanes, Signal, StepInput};

use super::{RegisterValues, GROUP_SIZE};
use crate::metrics::{direction, LaneAccumulator, Reference};
use crate::Job;

/// The inputs of the kernel's steps, read in order of the step.
pub(super) trait Feed<const M: usize> {
    /// Whether lanes may differ (known when compiling, so the shared feed
    /// carries none of the per-lane code).
    const PER_LANE: bool;
    /// Moves to step `n` (called for `n = 0, 1, ...` in order).
    fn seek(&mut self, n: usize);
    /// Register `q`'s external torque at the current step.
    fn tau_ext(&self, q: usize) -> Lanes<M>;
    /// Register `q`'s speed reference.
    fn omega_ref(&self, q: usize) -> Lanes<M>;
    /// Register `q`'s angle reference (read in position mode only).
    fn theta_ref(&self, q: usize) -> Lanes<M>;
    /// Register `q`'s current noise.
    fn current_noise(&self, q: usize) -> Lanes<M>;
    /// Register `q`'s speed noise.
    fn velocity_noise(&self, q: usize) -> Lanes<M>;
    /// Lane `l`'s inputs (of the group) at the current step, for the scalar code.
    fn lane(&self, l: usize) -> StepInput;
}

/// Every lane the shared inputs.
pub(super) struct Shared<'a> {
    inputs: Inputs<'a>,
    now: StepInput,
}

impl<'a> Shared<'a> {
    pub(super) fn new(inputs: Inputs<'a>) -> Self {
        Self {
            inputs,
            now: StepInput::default(),
        }
    }
}

impl<const M: usize> Feed<M> for Shared<'_> {
    const PER_LANE: bool = false;
    #[inline(always)]
    fn seek(&mut self, n: usize) {
        self.now = self.inputs.at(n);
    }
    #[inline(always)]
    fn tau_ext(&self, _: usize) -> Lanes<M> {
        Lanes::splat(self.now.tau_ext)
    }
    #[inline(always)]
    fn omega_ref(&self, _: usize) -> Lanes<M> {
        Lanes::splat(self.now.omega_ref)
    }
    #[inline(always)]
    fn theta_ref(&self, _: usize) -> Lanes<M> {
        Lanes::splat(self.now.theta_ref)
    }
    #[inline(always)]
    fn current_noise(&self, _: usize) -> Lanes<M> {
        Lanes::splat(self.now.current_noise)
    }
    #[inline(always)]
    fn velocity_noise(&self, _: usize) -> Lanes<M> {
        Lanes::splat(self.now.velocity_noise)
    }
    #[inline(always)]
    fn lane(&self, _: usize) -> StepInput {
        self.now
    }
}

/// Steps gathered per block: 32 steps of the four signals the kernel reads
/// are 16 KiB, which stay in L1 next to the group's state and coefficients.
const BLOCK: usize = 32;

/// One signal of a block: `[step][register]`, each a register's lanes.
type Column<const M: usize, const R: usize> = [[RegisterValues<M>; R]; BLOCK];

/// Each lane its own inputs.
pub(super) struct PerLane<'a, const M: usize, const R: usize> {
    /// Lane `l`'s inputs; lanes beyond the group's motors repeat its last
    /// (as their coefficients repeat its last config).
    lanes: [Inputs<'a>; GROUP_SIZE],
    tau_ext: Column<M, R>,
    omega_ref: Column<M, R>,
    theta_ref: Column<M, R>,
    current_noise: Column<M, R>,
    velocity_noise: Column<M, R>,
    /// First step of the block.
    start: usize,
    /// The current step.
    n: usize,
}

impl<'a, const M: usize, const R: usize> PerLane<'a, M, R> {
    /// The inputs of the group's `motors` lanes, motors `0..motors` of `job`.
    pub(super) fn new(job: &Job<'a>, motors: usize) -> Self {
        let last = motors.saturating_sub(1);
        let empty = [[[0.0; M]; R]; BLOCK];
        Self {
            lanes: core::array::from_fn(|l| job.inputs_of(l.min(last))),
            tau_ext: empty,
            omega_ref: empty,
            theta_ref: empty,
            current_noise: empty,
            velocity_noise: empty,
            start: 0,
            n: 0,
        }
    }

    /// Gathers the block of steps `start..start + BLOCK` (or up to the end).
    #[inline(never)]
    fn gather(&mut self, start: usize) {
        self.start = start;
        for (l, lane) in self.lanes.iter().enumerate() {
            let (q, j) = (l / M, l % M);
            fill(&mut self.tau_ext, q, j, lane.tau_ext, start);
            fill(&mut self.omega_ref, q, j, lane.omega_ref, start);
            fill(&mut self.theta_ref, q, j, lane.theta_ref, start);
            fill(&mut self.current_noise, q, j, lane.current_noise, start);
            fill(&mut self.velocity_noise, q, j, lane.velocity_noise, start);
        }
    }

    #[inline(always)]
    fn at(&self, column: &Column<M, R>, q: usize) -> Lanes<M> {
        column
            .get(self.n - self.start)
            .and_then(|s| s.get(q))
            .map_or(Lanes::splat(f64::NAN), |v| Lanes(*v))
    }
}

/// Lane `(q, j)` of `column`: `signal`'s values from step `start` on (a
/// constant is written once, with the first block).
fn fill<const M: usize, const R: usize>(
    column: &mut Column<M, R>,
    q: usize,
    j: usize,
    signal: Signal<'_>,
    start: usize,
) {
    let slots = column.iter_mut().filter_map(|s| s.get_mut(q)?.get_mut(j));
    match signal {
        Signal::Constant(_) if start > 0 => {}
        Signal::Constant(v) => slots.for_each(|x| *x = v),
        Signal::Series(s) => {
            let values = s.get(start..).unwrap_or_default();
            slots.zip(values).for_each(|(x, v)| *x = *v);
        }
    }
}

impl<const M: usize, const R: usize> Feed<M> for PerLane<'_, M, R> {
    const PER_LANE: bool = true;
    #[inline(always)]
    fn seek(&mut self, n: usize) {
        self.n = n;
        if n == 0 || n >= self.start + BLOCK {
            self.gather(n);
        }
    }
    #[inline(always)]
    fn tau_ext(&self, q: usize) -> Lanes<M> {
        self.at(&self.tau_ext, q)
    }
    #[inline(always)]
    fn omega_ref(&self, q: usize) -> Lanes<M> {
        self.at(&self.omega_ref, q)
    }
    #[inline(always)]
    fn theta_ref(&self, q: usize) -> Lanes<M> {
        self.at(&self.theta_ref, q)
    }
    #[inline(always)]
    fn current_noise(&self, q: usize) -> Lanes<M> {
        self.at(&self.current_noise, q)
    }
    #[inline(always)]
    fn velocity_noise(&self, q: usize) -> Lanes<M> {
        self.at(&self.velocity_noise, q)
    }
    fn lane(&self, l: usize) -> StepInput {
        self.lanes
            .get(l)
            .map_or_else(StepInput::default, |i| i.at(self.n))
    }
}

/// How a register's metrics follow the speed reference at a step (the
/// overshoot and the settling band of [`crate::Accumulator::record`]).
#[derive(Clone, Copy)]
pub(super) enum Track<'a, const M: usize, const R: usize> {
    /// Not now: before the final stretch of a shared reference, or a zero one.
    Off,
    /// The shared reference `r`, its band and the step.
    Shared(f64, f64, i64),
    /// Each lane its own reference (a per-motor `omega_ref`), at step `n`.
    Lanes(&'a LaneReferences<M, R>, usize),
}

/// The final speed reference of each lane of a register, its band and the
/// first sample `k0` of its final stretch.
#[derive(Clone, Copy, Debug)]
pub(super) struct RegisterReference<const M: usize> {
    value: RegisterValues<M>,
    /// `crate::metrics::direction` of each lane's reference.
    sign: RegisterValues<M>,
    band: RegisterValues<M>,
    from: [usize; M],
}

impl<const M: usize> RegisterReference<M> {
    /// No reference in any lane.
    const NONE: Self = Self {
        value: [0.0; M],
        sign: [0.0; M],
        band: [0.0; M],
        from: [0; M],
    };
}

/// Every lane's [`RegisterReference`], read off its own speed reference.
pub(super) struct LaneReferences<const M: usize, const R: usize>([RegisterReference<M>; R]);

impl<const M: usize, const R: usize> LaneReferences<M, R> {
    /// The references of the group's `motors` lanes (`shared`: the batch's).
    pub(super) fn new(job: &Job<'_>, shared: Reference, motors: usize) -> Self {
        let last = motors.saturating_sub(1);
        let mut registers = [RegisterReference::NONE; R];
        for l in 0..GROUP_SIZE {
            let r = job.reference_of(l.min(last), shared);
            let (q, j) = (l / M, l % M);
            if let Some(register) = registers.get_mut(q) {
                let slots = (register.value.get_mut(j), register.band.get_mut(j));
                if let (Some(value), Some(band), Some(from), Some(sign)) = (
                    slots.0,
                    slots.1,
                    register.from.get_mut(j),
                    register.sign.get_mut(j),
                ) {
                    // as `Accumulator::new` computes it
                    *band = job.metrics.settling_band * r.value.abs();
                    *value = r.value;
                    *sign = direction(r.value);
                    *from = r.from;
                }
            }
        }
        Self(registers)
    }

    #[inline(always)]
    pub(super) fn register(&self, q: usize) -> &RegisterReference<M> {
        self.0.get(q).unwrap_or(&const { RegisterReference::NONE })
    }
}

impl<const M: usize> RegisterReference<M> {
    /// `Accumulator::record`'s tracking at step `n`, in the lanes past their
    /// own `k0` with a nonzero reference: `if r > 0 { off } else { -off }`
    /// is the select on `r > 0`.
    #[inline(always)]
    pub(super) fn track(&self, acc: &mut LaneAccumulator<M>, omega: Lanes<M>, n: usize) {
        let lanes = self.from.iter().zip(&self.value).enumerate();
        let active = lanes.fold(0u32, |bits, (j, (from, r))| {
            bits | (u32::from(n >= *from && *r != 0.0) << j)
        });
        if active == 0 {
            return;
        }
        let mut next = acc.running;
        let [r, sign, band] = [self.value, self.sign, self.band].map(Lanes);
        let outside = next.track(omega, r, sign, band);
        let lanes = acc
            .running
            .excess
            .0
            .iter_mut()
            .zip(acc.last_outside.iter_mut());
        let new = next.excess.0.iter().zip(outside.flags());
        for (j, ((excess, last), (peak, outside))) in lanes.zip(new).enumerate() {
            if active & (1 << j) != 0 {
                *excess = *peak;
                if outside {
                    *last = n as i64;
                }
            }
        }
    }
}
