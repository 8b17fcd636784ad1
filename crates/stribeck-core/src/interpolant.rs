//! Tabulated functions evaluated with add, multiply and compare only.
//!
//! A function of `x >= 0` sampled on a uniform grid of `N` points over
//! `[0, x_end]` is evaluated by linear interpolation:
//!
//! ```text
//! p = x * (N - 1)/x_end,   i = floor(p),   f(x) = v[i] + (v[i+1] - v[i]) * (p - i)     (f = v[N-1] beyond x_end)
//! ```
//!
//! Built in `f64` when a config is built, evaluated in the step's number
//! type through [`Scalar::table_position`] (fixed point: an integer multiply
//! and a shift), so the step needs no division, `exp` or search, and its cost
//! does not grow with `N`. The interpolation error is at most
//! `h^2 max|f''|/8` with `h = x_end/(N - 1)`.
//!
//! [`LaneTables`] evaluates one `f64` table per lane of [`Lanes`]: each
//! lane's entry is found by its own table's [`Table::entry`] (the scalar
//! code, one lane at a time: an index is a load per lane) and the entries
//! are interpolated by the same [`interpolate`] in lanes, so a lane's value
//! is its table's [`Table::at`] to the bit.

use crate::lanes::Lanes;
use crate::scalar::{Number, Scalar};

/// `v + s * fraction`, saturated once: an entry `v` of a table, its slope
/// `s` to the next entry and the weight of that slope, in any [`Number`].
#[inline(always)]
pub fn interpolate<T: Number>(value: T, slope: T, fraction: T) -> T {
    T::settle(value.acc() + slope.mul_acc(fraction))
}

/// A function of `x >= 0` tabulated at `N` uniform points, `x` in units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table<T: Scalar, const N: usize> {
    /// `v[i] = f(i/scale)`.
    pub values: [T; N],
    /// `v[i+1] - v[i]` (0 for the last entry).
    pub slopes: [T; N],
    /// Positions per unit of `x`: `p = x * scale`.
    pub scale: T::IndexScale,
}

impl<T: Scalar, const N: usize> Table<T, N> {
    /// Tabulates `f` (SI argument) on `[0, x_end]` (SI, > 0) for arguments in
    /// units of `unit` (> 0). The grid is the one the number type's index
    /// scale really gives, so `f` is exact at every grid point. `last`, if
    /// given, replaces the value at the end of the grid (and so beyond it).
    ///
    /// `None` where the number type cannot hold the grid: its index scale
    /// `(N - 1) * unit / x_end` rounds to 0 or overflows, and the grid's
    /// spacing would not be finite (a table of NaN). A config that needs the
    /// table refuses it.
    pub fn sample(
        f: impl Fn(f64) -> f64,
        x_end: f64,
        unit: f64,
        last: Option<f64>,
    ) -> Option<Self> {
        let intervals = N.saturating_sub(1).max(1) as f64;
        let scale = T::index_scale(intervals * unit / x_end);
        let step = unit / T::index_scale_value(scale); // SI spacing of the grid
        if !(step.is_finite() && step > 0.0) {
            return None;
        }
        let mut raw = [0.0; N];
        for (i, v) in raw.iter_mut().enumerate() {
            *v = f(step * i as f64);
        }
        if let (Some(v), Some(end)) = (raw.last_mut(), last) {
            *v = end;
        }
        let mut slopes = [T::ZERO; N];
        for (i, s) in slopes.iter_mut().enumerate() {
            if let (Some(v0), Some(v1)) = (raw.get(i), raw.get(i + 1)) {
                *s = T::from_f64(v1 - v0);
            }
        }
        Some(Self {
            values: raw.map(T::from_f64),
            slopes,
            scale,
        })
    }

    /// The table of `f = 0`, for a function that is never evaluated (the
    /// shape of a friction model without a Stribeck bump).
    pub fn zero() -> Self {
        Self {
            values: [T::ZERO; N],
            slopes: [T::ZERO; N],
            scale: T::index_scale(0.0),
        }
    }

    /// `f(x)` for `x >= 0` (`f(0)` for negative `x`).
    #[inline(always)]
    pub fn at(&self, x: T) -> T {
        match self.entry(x) {
            Some((value, slope, fraction)) => interpolate(value, slope, fraction),
            None => self.end(),
        }
    }

    /// The entry `v[i]` below `x`, its slope `s[i]` and the slope's weight
    /// `p - i` ([`Scalar::table_position`]); `None` beyond the last entry.
    #[inline(always)]
    pub fn entry(&self, x: T) -> Option<(T, T, T)> {
        let (i, fraction) = x.table_position(self.scale);
        match (self.values.get(i), self.slopes.get(i)) {
            (Some(v), Some(s)) => Some((*v, *s, fraction)),
            _ => None,
        }
    }

    /// `f` beyond `x_end`: the last entry.
    #[inline(always)]
    pub fn end(&self) -> T {
        self.values.last().copied().unwrap_or(T::ZERO)
    }

    /// Largest `|f(x) - exact(x)|` on `n + 1` points spread over `[0, x_end]`
    /// (SI `x`, `unit` as in [`Table::sample`]).
    pub fn max_error(&self, exact: impl Fn(f64) -> f64, x_end: f64, unit: f64, n: usize) -> f64 {
        (0..=n)
            .map(|j| {
                let x = x_end * j as f64 / n as f64;
                libm::fabs(self.at(T::from_f64(x / unit)).to_f64() - exact(x))
            })
            .fold(0.0, f64::max)
    }
}

/// One `f64` table per lane: lane `l` is evaluated in `tables[l]` (each
/// with its own grid and values).
#[derive(Clone, Copy, Debug)]
pub struct LaneTables<'a, const L: usize, const N: usize> {
    tables: [&'a Table<f64, N>; L],
    /// Each lane's [`Table::scale`] and [`Table::end`], gathered once.
    scale: Lanes<L>,
    end: Lanes<L>,
}

/// `2^52`: a value in `[0, 2^52)` plus this is rounded to an integer, held
/// in the sum's low bits.
const INTEGERS_FROM: f64 = 4_503_599_627_370_496.0;

impl<'a, const L: usize, const N: usize> LaneTables<'a, L, N> {
    /// Lane `l` evaluated in `tables[l]`.
    pub fn new(tables: [&'a Table<f64, N>; L]) -> Self {
        Self {
            tables,
            scale: Lanes(tables.map(|t| t.scale)),
            end: Lanes(tables.map(Table::end)),
        }
    }

    /// Lane `l` is `tables[l].at(x[l])`, bit for bit. The position is
    /// `f64::table_position`'s, `p = if x*scale > 0 { x*scale } else { 0 }`
    /// (NaN to 0); where `p < N` its integer part is found by rounding
    /// (`p + 2^52 - 2^52`, one less where that rounded up: `floor`, which
    /// is the scalar's truncating `as usize` for `p >= 0`), in lanes, and
    /// its entries are loaded lane by lane; the interpolation is
    /// [`interpolate`] in lanes; a lane at or beyond `p = N` (the scalar's
    /// index out of its table) takes its table's end.
    #[inline(always)]
    pub fn at(&self, x: Lanes<L>) -> Lanes<L> {
        let position = Lanes::ZERO.peak(x * self.scale);
        let inside = position.cmp_lt(Lanes::splat(N as f64));
        // a lane beyond its table reads entry 0 (then takes its end)
        let p = Lanes::select(inside, position, Lanes::ZERO);
        let shifted = p + Lanes::splat(INTEGERS_FROM);
        let rounded = shifted - Lanes::splat(INTEGERS_FROM);
        let up = rounded.cmp_gt(p);
        let whole = Lanes::select(up, rounded - Lanes::ONE, rounded);
        let fraction = p - whole;
        let (mut value, mut slope) = ([0.0; L], [0.0; L]);
        let entries = value.iter_mut().zip(slope.iter_mut()).zip(&self.tables);
        for (l, ((v, s), table)) in entries.enumerate() {
            // the sum's low bits are the rounded integer
            let bits = shifted.0.get(l).map_or(0, |x| x.to_bits());
            let index = bits
                .wrapping_sub(INTEGERS_FROM.to_bits())
                .wrapping_sub(u64::from(up.get(l)));
            let index = usize::try_from(index).unwrap_or(usize::MAX);
            if let (Some(value), Some(step)) = (table.values.get(index), table.slopes.get(index)) {
                (*v, *s) = (*value, *step);
            }
        }
        let within = interpolate(Lanes(value), Lanes(slope), fraction);
        Lanes::select(inside, within, self.end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixed::Q24;

    #[test]
    fn interpolates_linearly_and_is_flat_beyond_the_end() {
        // f(x) = x^2 on [0, 4] with 5 points: exact at integers, chords between
        let t = Table::<f64, 5>::sample(|x| x * x, 4.0, 1.0, None).unwrap();
        for (x, want) in [
            (0.0, 0.0),
            (1.0, 1.0),
            (1.5, 2.5),
            (3.0, 9.0),
            (4.0, 16.0),
            (9.0, 16.0),
        ] {
            assert!(
                (t.at(x) - want).abs() < 1e-12,
                "f({x}) = {} != {want}",
                t.at(x)
            );
        }
        assert_eq!(t.at(-1.0), 0.0);
        // arguments in units of 2 (x = 0.75 units is 1.5 SI)
        let u = Table::<f64, 5>::sample(|x| x * x, 4.0, 2.0, Some(0.0)).unwrap();
        assert!((u.at(0.75) - 2.5).abs() < 1e-12 && u.at(5.0) == 0.0);
    }

    #[test]
    fn fixed_point_agrees_with_floats_to_its_resolution() {
        let f = |x: f64| libm::exp(-x * x);
        let t = Table::<Q24, 257>::sample(f, 3.0, 1.0, None).unwrap();
        let e = t.max_error(f, 3.0, 1.0, 4096);
        // h = 3/256: h^2/8 * max|f''| = 3.4e-5, plus the format's 6e-8 steps
        assert!(e < 3.5e-5, "{e}");
        // a unit far from 1 (per-unit speed of 314 rad/s)
        let s = Table::<Q24, 257>::sample(f, 3.0, 314.16, None).unwrap();
        let e = s.max_error(f, 3.0, 314.16, 4096);
        assert!(e < 5e-5, "{e}");
    }
}
