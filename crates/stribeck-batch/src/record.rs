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
//! per run, not per value.

use stribeck_core::{Field, Sample};

/// Bytes a recorder's buffer aims at: about an L1 data cache (32-48 KiB),
/// shared with the loop's own state, so the values written per step stay
/// there until they go out.
const BUFFER_BYTES: usize = 32 << 10;

/// Steps per block: fit `bytes_per_step` into [`BUFFER_BYTES`], at least
/// 16 (a run of two 64-byte lines per motor and signal: runs much shorter
/// than that turn the write-out into scattered partial lines) and at most 256.
fn block_steps(bytes_per_step: usize) -> usize {
    (BUFFER_BYTES / bytes_per_step.max(1)).clamp(16, 256)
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

/// `out[b] = get(&block[b][lane])`: one lane's run of values out of a block
/// of steps (a strided read from L1, a contiguous write).
#[inline(always)]
fn gather<T, const LANES: usize>(
    out: &mut [f64],
    block: &[[T; LANES]],
    lane: usize,
    get: impl Fn(&T) -> f64,
) {
    if lane >= LANES {
        return; // (never: lets the loop index without a check)
    }
    for (slot, step) in out.iter_mut().zip(block) {
        *slot = get(&step[lane]);
    }
}

/// Records whole [`Sample`]s of up to `LANES` motors (the scalar loops):
/// per step each lane's sample is copied into the block as its array of
/// values ([`Sample::values`]: stored field by field, where a copy of the
/// 160-byte struct would be a call to `memcpy` per sample), and a full
/// block goes out signal by signal.
#[derive(Debug)]
pub struct SampleRecorder<'w, 'r, const LANES: usize> {
    rows: Rows<'w, 'r>,
    block: Vec<[[f64; Field::COUNT]; LANES]>,
    block_steps: usize,
    start: usize,
    filled: usize,
}

impl<'w, 'r, const LANES: usize> SampleRecorder<'w, 'r, LANES> {
    /// A recorder of the steps `0..` into `rows` (of at most `LANES` lanes).
    pub fn new(rows: Rows<'w, 'r>) -> Self {
        let block_steps = if rows.is_empty() {
            0
        } else {
            block_steps(LANES * core::mem::size_of::<Sample>())
        };
        Self {
            block: vec![[[0.0; Field::COUNT]; LANES]; block_steps],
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
    pub fn open_step(&mut self) -> usize {
        if self.filled == self.block_steps {
            self.flush();
        }
        self.filled += 1;
        self.filled - 1
    }

    /// Stores lane `lane`'s sample of the step whose slot is `slot`.
    #[inline(always)]
    pub fn put(&mut self, slot: usize, lane: usize, sample: &Sample) {
        if let Some(s) = self.block.get_mut(slot).and_then(|b| b.get_mut(lane)) {
            *s = sample.values();
        }
    }

    /// [`Self::open_step`] and [`Self::put`] for lane 0 (a single motor).
    #[inline(always)]
    pub fn push(&mut self, sample: &Sample) {
        if self.is_recording() {
            let slot = self.open_step();
            self.put(slot, 0, sample);
        }
    }

    /// Writes out the steps buffered so far.
    #[inline(never)]
    pub fn flush(&mut self) {
        let count = self.filled;
        let block = self.block.get(..count).unwrap_or_default();
        self.rows
            .each_run(self.start, count, |_, field, lane, out| {
                let j = field.index();
                gather(out, block, lane, |values| {
                    values.get(j).copied().unwrap_or(f64::NAN)
                });
            });
        self.start += count;
        self.filled = 0;
    }
}

/// Records per-lane values produced column by column (the kernel): column
/// `c` is either buffered, `LANES` values per step, or constant per lane.
#[derive(Debug)]
pub struct ColumnRecorder<'w, 'r, const LANES: usize> {
    rows: Rows<'w, 'r>,
    /// Per column, `Some(values)` if it is constant (`values[lane]`).
    constants: Vec<Option<Vec<f64>>>,
    /// `buffer[c * block_steps + slot]`: column `c`'s lanes at a step.
    buffer: Vec<[f64; LANES]>,
    block_steps: usize,
    start: usize,
    filled: usize,
}

impl<'w, 'r, const LANES: usize> ColumnRecorder<'w, 'r, LANES> {
    /// A recorder of steps `0..` into `rows` (of at most `LANES` lanes);
    /// `constant(field)` is `Some` per-lane values for a signal that does
    /// not change over the run.
    pub fn new(rows: Rows<'w, 'r>, constant: impl Fn(Field) -> Option<Vec<f64>>) -> Self {
        let constants: Vec<_> = rows.fields.iter().map(|f| constant(*f)).collect();
        let block_steps = block_steps(constants.len() * LANES * 8);
        Self {
            buffer: vec![[0.0; LANES]; constants.len() * block_steps],
            constants,
            rows,
            block_steps,
            start: 0,
            filled: 0,
        }
    }

    /// Opens the next step's slot (writing out the block first if it is full).
    #[inline(always)]
    pub fn open_step(&mut self) -> usize {
        if self.filled == self.block_steps {
            self.flush();
        }
        self.filled += 1;
        self.filled - 1
    }

    /// Column `c`'s lanes at step slot `slot`, to fill.
    #[inline(always)]
    pub fn lanes_mut(&mut self, c: usize, slot: usize) -> Option<&mut [f64; LANES]> {
        self.buffer.get_mut(c * self.block_steps + slot)
    }

    /// Writes out the steps buffered so far.
    #[inline(never)]
    pub fn flush(&mut self) {
        let (count, block_steps) = (self.filled, self.block_steps);
        let (buffer, constants) = (&self.buffer, &self.constants);
        self.rows.each_run(self.start, count, |c, _, lane, out| {
            match constants.get(c) {
                Some(Some(values)) => out.fill(values.get(lane).copied().unwrap_or(f64::NAN)),
                _ => {
                    let from = c * block_steps;
                    let block = buffer.get(from..from + count).unwrap_or_default();
                    gather(out, block, lane, |v| *v);
                }
            }
        });
        self.start += count;
        self.filled = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sample `k` of lane `l`: every signal holds a value unique to (signal, lane, step).
    fn sample(l: usize, k: usize) -> Sample {
        let mut s = Sample::default();
        for f in Field::ALL {
            let v = (f.index() * 1_000_000 + l * 10_000 + k) as f64;
            match f {
                Field::Omega => s.omega = v,
                Field::Z => s.z = v,
                Field::TauExt => s.tau_ext = v,
                Field::Theta => s.theta = v,
                _ => {}
            }
        }
        s
    }

    /// Rows as a direct write of every value would leave them (the oracle).
    fn direct(fields: &[Field], lanes: usize, steps: usize) -> Vec<Vec<f64>> {
        fields
            .iter()
            .map(|f| {
                (0..lanes * steps)
                    .map(|j| sample(j / steps, j % steps).get(*f))
                    .collect()
            })
            .collect()
    }

    #[test]
    fn samples_go_out_as_a_direct_write_would_leave_them() {
        let fields = [Field::Z, Field::Omega, Field::TauExt, Field::Theta];
        // steps: shorter than a block, a block's worth, one more, several blocks and a part
        for (lanes, steps) in [(1, 5), (1, 256), (3, 257), (16, 1000), (13, 37)] {
            let mut out = vec![vec![f64::NAN; lanes * steps]; fields.len()];
            let mut rows: Vec<&mut [f64]> = out.iter_mut().map(|r| r.as_mut_slice()).collect();
            let mut recorder =
                SampleRecorder::<16>::new(Rows::new(&fields, &mut rows, lanes, steps));
            assert!(recorder.is_recording());
            for k in 0..steps {
                let slot = recorder.open_step();
                for l in 0..lanes {
                    recorder.put(slot, l, &sample(l, k));
                }
                if k % 97 == 96 {
                    recorder.flush(); // a chunk ends: flushing mid-block changes nothing
                }
            }
            recorder.flush();
            assert_eq!(
                out,
                direct(&fields, lanes, steps),
                "{lanes} lanes, {steps} steps"
            );
        }
    }

    #[test]
    fn columns_and_constants_go_out_as_a_direct_write_would_leave_them() {
        let fields = [Field::Omega, Field::Z, Field::Theta];
        let (lanes, steps) = (13, 301);
        let mut out = vec![vec![f64::NAN; lanes * steps]; fields.len()];
        let mut rows: Vec<&mut [f64]> = out.iter_mut().map(|r| r.as_mut_slice()).collect();
        let z: Vec<f64> = (0..lanes).map(|l| sample(l, 0).z).collect();
        let mut recorder =
            ColumnRecorder::<16>::new(Rows::new(&fields, &mut rows, lanes, steps), |f| {
                (f == Field::Z).then(|| z.clone())
            });
        for k in 0..steps {
            let slot = recorder.open_step();
            for (c, f) in fields.iter().enumerate() {
                if let Some(values) = recorder.lanes_mut(c, slot) {
                    for (l, v) in values.iter_mut().enumerate() {
                        *v = sample(l, k).get(*f);
                    }
                }
            }
        }
        recorder.flush();
        let mut want = direct(&fields, lanes, steps);
        // Z is constant per lane: the value of step 0
        for (j, v) in want[1].iter_mut().enumerate() {
            *v = sample(j / steps, 0).z;
        }
        assert_eq!(out, want);
    }

    #[test]
    fn nothing_to_record_records_nothing() {
        let mut rows: Vec<&mut [f64]> = Vec::new();
        let mut recorder = SampleRecorder::<1>::new(Rows::new(&[], &mut rows, 1, 10));
        assert!(!recorder.is_recording());
        recorder.push(&sample(0, 0));
        recorder.flush();
    }
}
