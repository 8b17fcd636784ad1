//! Writing recorded signals into the caller's arrays, a block of steps at a
//! time.
//!
//! A trace is `steps` values per motor, and a row-major `motors x steps`
//! array puts a motor's consecutive steps next to each other. A loop that
//! stepped `lanes` motors and stored each sample of each signal where it
//! belongs would write, per step, `lanes x signals` values each into a
//! different cache line and page (rows of a group are `steps * 8` bytes
//! apart), with a choice of signal per value. Instead the hot loop keeps
//! the last steps in a buffer (whole [`Sample`]s for the scalar loops, the
//! recorded lanes' values for the kernel) and every block the buffer is
//! copied out column by column: per signal and motor one run of consecutive
//! values, the signal chosen once per run, not per value.

use stribeck_core::{Field, ReadField, Sample};

/// Bytes of a scalar recorder's buffer ([`SampleRecorder`]): about an L1
/// data cache, as each step writes a whole sample per lane into it and
/// the write-out reads it back once per recorded signal.
const SAMPLE_BUFFER_BYTES: usize = 32 << 10;

/// Bytes of the kernel's buffer ([`ColumnRecorder`]): an L2 cache (1-2 MiB
/// a core on current x86), not an L1. A step writes one value per run, so
/// what has to stay in L1 is a line per run, not the buffer; the longer the
/// block, the longer the runs the write-out writes. An L1-sized buffer held
/// 16 steps of 20 signals of 16 lanes: per block 320 scattered 128-byte
/// pieces, most of them partial lines, which made recording every signal
/// cost 2.2 times what NumPy needs to write the same bytes. 1 MiB holds
/// 409 steps of them (3.2 KiB runs), a whole chunk of the kernel's (16
/// lanes of 10 plant substeps, [`crate::guard::chunk`]), which writes its
/// block out after each chunk.
const COLUMN_BUFFER_BYTES: usize = 1 << 20;

/// Steps per block: `bytes_per_step` fitted into `budget`, at least 16 (a
/// run of two 64-byte lines: shorter runs turn the write-out into scattered
/// partial lines) and at most 512. (Rows start wherever the caller's array
/// puts them, so a block of whole lines would not make whole-line runs.)
fn block_steps(bytes_per_step: usize, budget: usize) -> usize {
    (budget / bytes_per_step.max(1)).clamp(16, 512)
}

/// Steps of a block the kernel's write-out takes per pass over its lanes:
/// 32 slots of 16 lanes are 4 KiB of buffer, read from L1 by every lane
/// after the first (a whole column of a 409-step block, 51 KiB, would be
/// read from L2 once per lane), while the lanes' rows are written 256
/// bytes (4 lines) at a time, in ascending order.
const TILE_STEPS: usize = 32;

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

    /// Writes steps `start..start + count` out: column after column, and in
    /// each, `tile` steps of every lane at a time (`tile >= count`: a lane's
    /// whole run at once), so that few rows are written at a time and each
    /// row in ascending order. `fill(c, field, lane, from, values)` fills
    /// `values`, the slots `from..from + values.len()` of column `c` (signal
    /// `field`) and lane `lane`.
    fn write_out(
        &mut self,
        (start, count): (usize, usize),
        tile: usize,
        mut fill: impl FnMut(usize, Field, usize, usize, &mut [f64]),
    ) {
        let (lanes, steps, tile) = (self.lanes, self.steps, tile.max(1));
        for (c, (row, &field)) in self.rows.iter_mut().zip(self.fields).enumerate() {
            for from in (0..count).step_by(tile) {
                let len = tile.min(count - from);
                for lane in 0..lanes {
                    let at = lane * steps + start + from;
                    if let Some(run) = row.get_mut(at..at + len) {
                        fill(c, field, lane, from, run);
                    }
                }
            }
        }
    }
}

/// The steps a recorder holds: slots `0..filled` of a block of
/// `block_steps` hold steps `start..start + filled` of the trace.
#[derive(Debug)]
struct Cursor {
    block_steps: usize,
    start: usize,
    filled: usize,
}

impl Cursor {
    fn new(block_steps: usize) -> Self {
        Self {
            block_steps,
            start: 0,
            filled: 0,
        }
    }

    /// Whether the block has no free slot (it must be written out first).
    #[inline(always)]
    fn is_full(&self) -> bool {
        self.filled == self.block_steps
    }

    /// Takes the next free slot.
    #[inline(always)]
    fn take(&mut self) -> usize {
        self.filled += 1;
        self.filled - 1
    }

    /// Empties the block; returns the `(start, count)` of the steps it held.
    fn drain(&mut self) -> (usize, usize) {
        let held = (self.start, self.filled);
        self.start += self.filled;
        self.filled = 0;
        held
    }
}

/// Opens the next step's slot of `recorder` (its block is `cursor(recorder)`),
/// writing the block out with `flush` first if it is full.
#[inline(always)]
fn open_step<R>(
    recorder: &mut R,
    cursor: impl Fn(&mut R) -> &mut Cursor,
    flush: impl FnOnce(&mut R),
) -> usize {
    if cursor(recorder).is_full() {
        flush(recorder);
    }
    cursor(recorder).take()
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

/// [`gather`] of one signal, its getter chosen once per run ([`Field::read`]).
struct Gather<'o, 'b, const LANES: usize> {
    out: &'o mut [f64],
    block: &'b [[Sample; LANES]],
    lane: usize,
}

impl<const LANES: usize> ReadField for Gather<'_, '_, LANES> {
    type Output = ();
    #[inline(always)]
    fn read(self, get: impl Fn(&Sample) -> f64 + Copy) {
        gather(self.out, self.block, self.lane, get);
    }
}

/// Records whole [`Sample`]s of up to `LANES` motors (the scalar loops):
/// each step's samples are written by the closed loop's step straight into
/// the block ([`Self::sample_mut`] with
/// [`stribeck_core::ClosedLoopConfig::step_into`]), and a full block goes
/// out signal by signal, the requested signals only. Copying each sample
/// into the block after the step was 20 of the 42 instructions a step that
/// recording four signals added to `stribeck.simulate`.
#[derive(Debug)]
pub struct SampleRecorder<'w, 'r, const LANES: usize> {
    rows: Rows<'w, 'r>,
    block: Vec<[Sample; LANES]>,
    cursor: Cursor,
    /// Where [`Self::push_with`]'s step writes when nothing is recorded.
    scratch: Sample,
}

impl<'w, 'r, const LANES: usize> SampleRecorder<'w, 'r, LANES> {
    /// A recorder of the steps `0..` into `rows` (of at most `LANES` lanes).
    pub fn new(rows: Rows<'w, 'r>) -> Self {
        let block_steps = if rows.is_empty() {
            0
        } else {
            block_steps(LANES * core::mem::size_of::<Sample>(), SAMPLE_BUFFER_BYTES)
        };
        Self {
            block: vec![[Sample::default(); LANES]; block_steps],
            rows,
            cursor: Cursor::new(block_steps),
            scratch: Sample::default(),
        }
    }

    /// Whether anything is recorded (if not, [`Self::put`] does nothing).
    #[inline(always)]
    pub fn is_recording(&self) -> bool {
        self.cursor.block_steps != 0
    }

    /// Opens the next step's slot (writing out the block first if it is
    /// full); returns its index, for [`Self::put`] and [`Self::sample_mut`].
    #[inline(always)]
    pub fn open_step(&mut self) -> usize {
        open_step(self, |r| &mut r.cursor, Self::flush)
    }

    /// Lane `lane`'s sample of the step whose slot is `slot`, for the step to
    /// write (`None` if nothing is recorded).
    #[inline(always)]
    pub fn sample_mut(&mut self, slot: usize, lane: usize) -> Option<&mut Sample> {
        self.block.get_mut(slot).and_then(|b| b.get_mut(lane))
    }

    /// Stores lane `lane`'s sample of the step whose slot is `slot` (a copy:
    /// [`Self::sample_mut`] lets the step write it in place).
    #[inline(always)]
    pub fn put(&mut self, slot: usize, lane: usize, sample: &Sample) {
        if let Some(s) = self.sample_mut(slot, lane) {
            *s = *sample;
        }
    }

    /// [`Self::open_step`] and [`Self::put`] for lane 0 (a single motor).
    #[inline(always)]
    pub fn push(&mut self, sample: &Sample) {
        self.push_with(|s| *s = *sample);
    }

    /// The next step of lane 0 (a single motor): `write(sample)` fills its
    /// slot in the block (or a scratch sample if nothing is recorded).
    #[inline(always)]
    pub fn push_with(&mut self, write: impl FnOnce(&mut Sample)) {
        if self.is_recording() {
            let slot = self.open_step();
            if let Some(s) = self.block.get_mut(slot).and_then(|b| b.first_mut()) {
                return write(s);
            }
        }
        write(&mut self.scratch);
    }

    /// Writes out the steps buffered so far.
    #[inline(never)]
    pub fn flush(&mut self) {
        let block = &self.block;
        self.rows.write_out(
            self.cursor.drain(),
            usize::MAX,
            |_, field, lane, from, out| {
                let block = block.get(from..).unwrap_or_default();
                field.read(Gather { out, block, lane });
            },
        );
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
    cursor: Cursor,
}

impl<'w, 'r, const LANES: usize> ColumnRecorder<'w, 'r, LANES> {
    /// A recorder of steps `0..` into `rows` (of at most `LANES` lanes);
    /// `constant(field)` is `Some` per-lane values for a signal that does
    /// not change over the run.
    pub fn new(rows: Rows<'w, 'r>, constant: impl Fn(Field) -> Option<Vec<f64>>) -> Self {
        let constants: Vec<_> = rows.fields.iter().map(|f| constant(*f)).collect();
        let block_steps = block_steps(constants.len() * LANES * 8, COLUMN_BUFFER_BYTES);
        Self {
            buffer: vec![[0.0; LANES]; constants.len() * block_steps],
            constants,
            rows,
            cursor: Cursor::new(block_steps),
        }
    }

    /// Opens the next step's slot (writing out the block first if it is full).
    #[inline(always)]
    pub fn open_step(&mut self) -> usize {
        open_step(self, |r| &mut r.cursor, Self::flush)
    }

    /// Column `c`'s lanes at step slot `slot`, to fill.
    #[inline(always)]
    pub fn lanes_mut(&mut self, c: usize, slot: usize) -> Option<&mut [f64; LANES]> {
        self.buffer.get_mut(c * self.cursor.block_steps + slot)
    }

    /// Writes out the steps buffered so far.
    #[inline(never)]
    pub fn flush(&mut self) {
        let block_steps = self.cursor.block_steps;
        let (buffer, constants) = (&self.buffer, &self.constants);
        self.rows.write_out(
            self.cursor.drain(),
            TILE_STEPS,
            |c, _, lane, from, out| match constants.get(c) {
                Some(Some(values)) => out.fill(values.get(lane).copied().unwrap_or(f64::NAN)),
                _ => {
                    let at = c * block_steps + from;
                    let block = buffer.get(at..at + out.len()).unwrap_or_default();
                    gather(out, block, lane, |v| *v);
                }
            },
        );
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
        // a full block (512 steps), a block cut short by a flush at step 700
        // (the kernel flushes after each chunk of steps) and the rest, each
        // written out in tiles of 32 steps and a shorter last one
        let (lanes, steps) = (13, 1100);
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
            if k == 699 {
                recorder.flush();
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
