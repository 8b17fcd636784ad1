//! [`Real`]: the numbers of the plant side (the sensor), `f64` or
//! [`Lanes`] of `f64`, which may round where the controller's [`Number`]
//! may not (fixed point has no `floor` of its own to offer).
//!
//! Each operation gives the same bits for a lane as for the `f64` scalar, so
//! a block written once against this trait (the encoder of
//! [`crate::sensor`]) is one implementation for `simulate` and the batch
//! kernel.

use crate::lanes::Lanes;
use crate::scalar::Number;

/// A [`Number`] that can be rounded down.
pub trait Real: Number {
    /// The largest integer not above `self` (`floor`, IEEE: `-0.0` stays
    /// `-0.0`, and a NaN or an infinity passes through).
    fn floor(self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn floor(self) -> f64 {
        libm::floor(self)
    }
}

/// `2^52`: from there on every `f64` is an integer.
const INTEGERS_FROM: f64 = 4_503_599_627_370_496.0;

/// `floor(x)` with operations that pack (add, compare, select), exactly
/// `libm::floor` (tested): below `2^52` in magnitude, `x + 2^52 - 2^52` (for
/// `x < 0`: `x - 2^52 + 2^52`) is `x` rounded to an integer, one less where
/// that rounded up; from `2^52` on, and for NaN and infinities, `x` itself;
/// a zero keeps its sign.
#[inline(always)]
fn floor_lane(x: f64) -> f64 {
    let magnitude = f64::from_bits(x.to_bits() & !(1u64 << 63));
    let shift = if x < 0.0 {
        -INTEGERS_FROM
    } else {
        INTEGERS_FROM
    };
    let rounded = (x + shift) - shift;
    let down = if rounded > x { rounded - 1.0 } else { rounded };
    if magnitude < INTEGERS_FROM && x != 0.0 {
        down
    } else {
        x
    }
}

impl<const N: usize> Real for Lanes<N> {
    #[inline(always)]
    fn floor(self) -> Self {
        Lanes(self.0.map(floor_lane))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(lanes: [f64; 4]) {
        let got = Lanes(lanes).floor();
        for (x, y) in lanes.iter().zip(got.0) {
            assert_eq!(y.to_bits(), libm::floor(*x).to_bits(), "floor({x:e})");
        }
    }

    #[test]
    fn lanes_floor_is_libm_floor_to_the_bit() {
        let edge = INTEGERS_FROM;
        let specials = [
            [0.0, -0.0, 0.5, -0.5],
            [1.0, -1.0, 1.5, -1.5],
            [2.5, -2.5, 0.999_999_999_999_999_9, -0.999_999_999_999_999_9],
            [f64::MIN_POSITIVE, -f64::MIN_POSITIVE, 5e-324, -5e-324],
            [edge - 0.5, -(edge - 0.5), edge, -edge],
            [edge + 1.0, 2.0 * edge + 2.0, 1e300, -1e300],
            [f64::MAX, f64::MIN, f64::INFINITY, f64::NEG_INFINITY],
        ];
        specials.into_iter().for_each(check);
        // encoder-like values: counts and fractions of a count, at several scales
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut draw = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            (unit - 0.5) * [1.0, 1e3, 1e6, 1e12, 1e16][(state % 5) as usize]
        };
        for _ in 0..5_000 {
            check([draw(), draw(), draw(), draw()]);
        }
        assert!(Lanes([f64::NAN; 2]).floor().0.iter().all(|y| y.is_nan()));
    }
}
