//! Writing recorded signals into the caller's arrays, a block of steps at a
//! time.
//!
//! A trace is `steps` values per motor, and a row-major `motors x steps`
//! array puts a motor's consecutive steps next to each other. A loop that
//! stepped `lanes` motors and stored each sample of each signal where it
//! belongs would write, per step, `lanes x signals` values each into a
//! different cache line and page (rows of a group are `steps * 8` bytes
//! apart), with a choice of signal per value. Instead the hot loop keeps
//! the last few steps in a small buffer that stays in L1 (whole
//! [`Sample`]s for the scalar loops, the recorded lanes' values for the
//! kernel) and every block the buffer is copied out column by column: per
//! signal and motor one run of consecutive values, the signal chosen once
//! per run ([`Field::accessor`] gives each signal a loop of its own).

use stribeck_core::{Accessor, Field, Sample};

/// Bytes a recorder's buffer aims at (a quarter of a 32 KiB L1 data cache,
/// or so: the loop's own state shares it).
const BUFFER_BYTES: usize = 16 << 10;

/// Steps per block: fit `bytes_per_step` into [`BUFFER_BYTES`], at least 8
/// (a 64-byte line per motor and signal) and at most 256.
fn block_steps(bytes_per_step: usize) -> usize {
    (BUFFER_BYTES / bytes_per_step.max(1)).clamp(8, 256)
}

/// Where recorded values go: `rows[c]` receives signal `fields[c]` of `lanes`
/// motors, `steps` values each, motor after motor (the group's part of a
/// `motors x steps` array, or one motor's trace).
#[derive(Debug)]
pub struct Rows<'w, 'r> {
    fields: &'w [Field],
    rows: &'w mut [&'r mut [f64]],
    lanes: usize,
    steps: usize,
}

impl<'w, 'r> Rows<'w, 'r> {
    /// `rows[c]` holds `fields[c]`; a row shorter than `lanes * steps`, or a
    /// field without a row, records nothing there (the callers check the lengths).
    pub fn new(
        fields: &'w [Field],
        rows: &'w mut [&'r mut [f64]],
        lanes: usize,
        steps: usize,
    ) -> Self {
        Self {
            fields,
            rows,
            lanes,
            steps,
        }
    }

    /// Whether any signal is recorded.
    pub fn is_empty(&self) -> bool {
        self.fields.is_empty() || self.rows.is_empty()
    }

    /// For every column `c` and lane `l`, `fill(c, field, l, values)` with
    /// `values` the `count` slots of steps `start..start + count` of lane `l`.
    fn each_run(
        &mut self,
        start: usize,
        count: usize,
        mut fill: impl FnMut(usize, Field, usize, &mut [f64]),
    ) {
        let (lanes, steps) = (self.lanes, self.steps);
        for (c, (row, &field)) in self.rows.iter_mut().zip(self.fields).enumerate() {
            for lane in 0..lanes {
                let from = lane * steps + start;
                if let Some(run) = row.get_mut(from..from + count) {
                    fill(c, field, lane, run);
                }
            }
        }
    }
}

/// Copies one lane's values of one signal out of a block of samples
/// (`block[b * lanes + lane]` is step `b`'s), for [`Field::accessor`].
struct Column<'a> {
    block: &'a [Sample],
    lanes: usize,
    lane: usize,
    out: &'a mut [f64],
}

impl Accessor for Column<'_> {
    type Output = ();

    #[inline(always)]
    fn with<G: Fn(&Sample) -> f64 + Copy>(self, get: G) {
        let samples = self.block.iter().skip(self.lane).step_by(self.lanes.max(1));
        for (slot, sample) in self.out.iter_mut().zip(samples) {
            *slot = get(sample);
        }
    }
}

/// Records whole [`Sample`]s of up to `lanes` motors (the scalar loops):
/// per step each lane's sample is copied into the block, and a full block
/// goes out signal by signal.
#[derive(Debug)]
pub struct SampleRecorder<'w, 'r> {
    rows: Rows<'w, 'r>,
    block: Vec<Sample>,
    block_steps: usize,
    start: usize,
    filled: usize,
}

impl<'w, 'r> SampleRecorder<'w, 'r> {
    /// A recorder of the steps `0..` into `rows`.
    pub fn new(rows: Rows<'w, 'r>) -> Self {
        let lanes = rows.lanes.max(1);
        let block_steps = if rows.is_empty() {
            0
        } else {
            block_steps(lanes * core::mem::size_of::<Sample>())
        };
        Self {
            block: vec![Sample::default(); block_steps * lanes],
            rows,
            block_steps,
            start: 0,
            filled: 0,
        }
    }

    /// Whether anything is recorded (if not, [`Self::put`] does nothing).
    #[inline(always)]
    pub fn is_recording(&self) -> bool {
        self.block_steps != 0
    }

    /// Opens the next step's slot (writing out the block first if it is
    /// full); returns its index, for [`Self::put`].
    #[inline(always)]
    pub fn next(&mut self) -> usize {
        if self.filled == self.block_steps {
            self.flush();
        }
        self.filled += 1;
        self.filled - 1
    }

    /// Stores lane `lane`'s sample of the step whose slot is `slot`.
    #[inline(always)]
    pub fn put(&mut self, slot: usize, lane: usize, sample: &Sample) {
        if let Some(s) = self.block.get_mut(slot * self.rows.lanes + lane) {
            *s = *sample;
        }
    }

    /// [`Self::next`] and [`Self::put`] for a single motor.
    #[inline(always)]
    pub fn push(&mut self, sample: &Sample) {
        if self.is_recording() {
            let slot = self.next();
            self.put(slot, 0, sample);
        }
    }

    /// Writes out the steps buffered so far.
    #[inline(never)]
    pub fn flush(&mut self) {
        let (count, lanes) = (self.filled, self.rows.lanes);
        let block = self.block.get(..count * lanes).unwrap_or_default();
        self.rows
            .each_run(self.start, count, |_, field, lane, out| {
                field.accessor(Column {
                    block,
                    lanes,
                    lane,
                    out,
                })
            });
        self.start += count;
        self.filled = 0;
    }
}

/// Records per-lane values produced column by column (the kernel): column
/// `c` is either buffered, `lanes` values per step, or constant per lane.
#[derive(Debug)]
pub struct ColumnRecorder<'w, 'r> {
    rows: Rows<'w, 'r>,
    /// Per column, `Some(values)` if it is constant (`values[lane]`).
    constants: Vec<Option<Vec<f64>>>,
    /// `buffer[(c * block_steps + b) * lanes + lane]`.
    buffer: Vec<f64>,
    block_steps: usize,
    start: usize,
    filled: usize,
}

impl<'w, 'r> ColumnRecorder<'w, 'r> {
    /// A recorder of steps `0..` into `rows`; `constant(c)` is `Some`
    /// per-lane values for a column that does not change over the run.
    pub fn new(rows: Rows<'w, 'r>, constant: impl Fn(usize, Field) -> Option<Vec<f64>>) -> Self {
        let constants: Vec<_> = rows
            .fields
            .iter()
            .enumerate()
            .map(|(c, f)| constant(c, *f))
            .collect();
        let lanes = rows.lanes.max(1);
        let buffered = constants.len();
        let block_steps = block_steps(buffered * lanes * 8);
        Self {
            buffer: vec![0.0; buffered * block_steps * lanes],
            constants,
            rows,
            block_steps,
            start: 0,
            filled: 0,
        }
    }

    /// Opens the next step's slot (writing out the block first if it is full).
    #[inline(always)]
    pub fn next(&mut self) -> usize {
        if self.filled == self.block_steps {
            self.flush();
        }
        self.filled += 1;
        self.filled - 1
    }

    /// The slots of column `c` at step slot `slot`, lanes `first..`.
    #[inline(always)]
    pub fn lanes_mut(&mut self, c: usize, slot: usize, first: usize) -> &mut [f64] {
        let lanes = self.rows.lanes;
        let at = (c * self.block_steps + slot) * lanes;
        self.buffer
            .get_mut(at + first..at + lanes)
            .unwrap_or_default()
    }

    /// Writes out the steps buffered so far.
    #[inline(never)]
    pub fn flush(&mut self) {
        let (count, lanes, block_steps) = (self.filled, self.rows.lanes, self.block_steps);
        let (buffer, constants) = (&self.buffer, &self.constants);
        self.rows.each_run(self.start, count, |c, _, lane, out| {
            match constants.get(c) {
                Some(Some(values)) => out.fill(values.get(lane).copied().unwrap_or(f64::NAN)),
                _ => {
                    let block = buffer
                        .get(c * block_steps * lanes..)
                        .unwrap_or_default()
                        .iter()
                        .skip(lane)
                        .step_by(lanes.max(1));
                    for (slot, v) in out.iter_mut().zip(block) {
                        *slot = *v;
                    }
                }
            }
        });
        self.start += count;
        self.filled = 0;
    }
}
