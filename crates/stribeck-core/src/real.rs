//! [`Real`]: the numbers of the plant side (the sensor, the plant's
//! friction law and substeps), `f64` or [`Lanes`] of `f64`, which may round,
//! divide and take exponentials where the controller's [`Number`] may not
//! (fixed point has no `floor` or `exp` of its own to offer).
//!
//! Each operation gives the same bits for a lane as for the `f64` scalar, so
//! a block written once against this trait (the encoder of
//! [`crate::sensor`], the plant of [`crate::motor`]) is one implementation
//! for `simulate` and the batch kernel. For `f64` they are `libm`'s; for
//! lanes, `floor` and `exp` are `libm`'s algorithms written with operations
//! that pack (each case a select instead of a branch, tested against `libm`
//! to the bit), and `pow` is `libm::pow` lane by lane.

use crate::lanes::Lanes;
use crate::scalar::Number;

/// A [`Number`] that can be rounded down, divided and exponentiated.
pub trait Real: Number {
    /// The largest integer not above `self` (`floor`, IEEE: `-0.0` stays
    /// `-0.0`, and a NaN or an infinity passes through).
    fn floor(self) -> Self;

    /// `v` (in every lane).
    fn splat(v: f64) -> Self;

    /// `self / rhs` (IEEE).
    fn div(self, rhs: Self) -> Self;

    /// `e^self`, `libm::exp`'s bits (error below 1 ulp).
    fn exp(self) -> Self;

    /// `self^e`, `libm::pow`'s bits.
    fn pow(self, e: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn floor(self) -> f64 {
        libm::floor(self)
    }
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn div(self, rhs: f64) -> f64 {
        self / rhs
    }
    #[inline(always)]
    fn exp(self) -> f64 {
        libm::exp(self)
    }
    #[inline(always)]
    fn pow(self, e: f64) -> f64 {
        libm::pow(self, e)
    }
}

/// `2^52`: from there on every `f64` is an integer.
const INTEGERS_FROM: f64 = 4_503_599_627_370_496.0;

/// `f(x)` in every lane, a loop the optimiser packs (`array::map` is a
/// call it does not always inline, and then runs without the kernel's
/// SIMD features).
#[inline(always)]
fn each_lane<const N: usize>(mut x: Lanes<N>, f: fn(f64) -> f64) -> Lanes<N> {
    for v in x.0.iter_mut() {
        *v = f(*v);
    }
    x
}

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

/// The `f64` whose bits are `high << 32`: a bound on the high word of `|x|`
/// in `libm::exp` as a bound on `|x|` itself (positive floats order as
/// their bits do).
#[inline(always)]
fn from_high_word(high: u64) -> f64 {
    f64::from_bits(high << 32)
}

// libm::exp's constants (FreeBSD e_exp.c), as libm spells them.
#[allow(clippy::excessive_precision)]
const LN2HI: f64 = 6.931_471_803_691_238_164_90e-1;
#[allow(clippy::excessive_precision)]
const LN2LO: f64 = 1.908_214_929_270_587_700_02e-10;
/// `1/ln 2` (libm's `INVLN2`, the same bits).
const INVLN2: f64 = core::f64::consts::LOG2_E;
#[allow(clippy::excessive_precision)]
const P1: f64 = 1.666_666_666_666_660_190_37e-1;
#[allow(clippy::excessive_precision)]
const P2: f64 = -2.777_777_777_701_559_338_42e-3;
#[allow(clippy::excessive_precision)]
const P3: f64 = 6.613_756_321_437_934_361_17e-5;
#[allow(clippy::excessive_precision)]
const P4: f64 = -1.653_390_220_546_525_153_90e-6;
#[allow(clippy::excessive_precision)]
const P5: f64 = 4.138_136_797_057_238_460_39e-8;

/// `2^n` for an integer `n` in `[-1022, 1023]` (given as an `f64`): its
/// biased exponent `n + 1023` is the low bits of `n + (2^52 + 1023)`, moved
/// up to the exponent field (the shift drops the sum's own exponent).
#[inline(always)]
fn power_of_two(n: f64) -> f64 {
    f64::from_bits((n + (INTEGERS_FROM + 1023.0)).to_bits() << 52)
}

/// `libm::exp` (FreeBSD `e_exp.c`) for lanes, each case a select and each
/// operation one over all lanes (so that it packs: a per-lane function
/// with these branches stays scalar): the argument reduction `x = k ln2 + r`
/// (`k = 0` for `|x| <= ln2/2`, where the reduction then gives `r = x`
/// exactly; elsewhere `x != 0`, so its sign is `x < 0`), the rational
/// approximation on `r`, the scaling by `2^k` (`libm::scalbn`'s one
/// pre-scaling step where `2^k` is out of range, which is all `exp` needs;
/// with `k = 0` the product is `y * 1`, `y` itself), then the special
/// cases: NaN, overflow, underflow to 0 and `|x| <= 2^-28` (`1 + x`).
#[inline(always)]
#[allow(clippy::excessive_precision)] // libm's bounds, as it spells them
fn exp_lanes<const N: usize>(given: Lanes<N>) -> Lanes<N> {
    type T<const N: usize> = Lanes<N>;
    let c = T::<N>::splat;
    let (lowest, highest) = (
        c(-745.133_219_101_941_108_42),
        c(709.782_712_893_383_973_096),
    );
    // the special cases' lanes (beyond the range, NaN) take the general
    // path at 0, whose value is then replaced: at their own argument it
    // would scale by garbage powers of two and could pass through
    // subnormal numbers, which cost a microcode assist per operation
    let special = !(given.cmp_ge(lowest) & given.cmp_le(highest));
    let x = T::select(special, T::ZERO, given);
    let magnitude = x.abs();
    let negative = x.cmp_lt(T::ZERO);
    let sign = T::select(negative, c(-1.0), c(1.0));
    let t = c(INVLN2) * x + T::select(negative, c(-0.5), c(0.5));
    let truncated = T::select(t.cmp_lt(T::ZERO), -(-t).floor(), t.floor());
    let k = T::select(
        magnitude.cmp_ge(c(from_high_word(0x3ff0_a2b2))),
        truncated,
        T::select(
            magnitude.cmp_ge(c(from_high_word(0x3fd6_2e43))),
            sign,
            T::ZERO,
        ),
    );
    let hi = x - k * c(LN2HI);
    let lo = k * c(LN2LO);
    let r = hi - lo;
    let rr = r * r;
    let p = c(P1) + rr * (c(P2) + rr * (c(P3) + rr * (c(P4) + rr * c(P5))));
    let q = r - rr * p;
    let y = c(1.0) + ((r * q).div(c(2.0) - q) - lo + hi);
    let (over, under) = (k.cmp_gt(c(1023.0)), k.cmp_lt(c(-1022.0)));
    let prescale = T::select(
        over,
        c(from_high_word(0x7fe0_0000)),
        T::select(under, c(f64::from_bits(0x0360_0000_0000_0000)), c(1.0)),
    );
    let n = k - T::select(over, c(1023.0), T::select(under, c(-969.0), T::ZERO));
    let scaled = (y * prescale) * each_lane(n, power_of_two);
    let result = T::select(
        magnitude.cmp_lt(c(from_high_word(0x3e30_0001))),
        c(1.0) + x,
        scaled,
    );
    let result = T::select(given.cmp_lt(lowest), T::ZERO, result);
    let result = T::select(
        given.cmp_gt(highest),
        given * c(from_high_word(0x7fe0_0000)),
        result,
    );
    T::select(given.cmp_eq(given), result, given)
}

impl<const N: usize> Real for Lanes<N> {
    #[inline(always)]
    fn floor(self) -> Self {
        each_lane(self, floor_lane)
    }
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; N])
    }
    #[inline(always)]
    fn div(self, rhs: Self) -> Self {
        let mut out = self.0;
        for (o, r) in out.iter_mut().zip(rhs.0.iter()) {
            *o /= *r;
        }
        Lanes(out)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        exp_lanes(self)
    }
    #[inline(always)]
    fn pow(self, e: Self) -> Self {
        let mut out = self.0;
        for (o, e) in out.iter_mut().zip(e.0.iter()) {
            *o = libm::pow(*o, *e);
        }
        Lanes(out)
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

    fn check_exp(x: f64) {
        let got = Lanes([x, -x]).exp();
        for (x, y) in [x, -x].iter().zip(got.0) {
            assert_eq!(y.to_bits(), libm::exp(*x).to_bits(), "exp({x:e})");
        }
    }

    #[test]
    #[allow(clippy::excessive_precision)] // libm's bounds, as it spells them
    fn lanes_exp_is_libm_exp_to_the_bit() {
        // each case's bounds, one ulp either side, and the special values
        let bounds = [
            0.0,
            f64::MIN_POSITIVE,
            5e-324,
            from_high_word(0x3e30_0000),
            from_high_word(0x3e30_0001),
            from_high_word(0x3fd6_2e42),
            from_high_word(0x3fd6_2e43),
            from_high_word(0x3ff0_a2b2),
            from_high_word(0x4086_232b),
            0.5 * core::f64::consts::LN_2,
            1.5 * core::f64::consts::LN_2,
            708.396_418_532_264_106_22,
            709.782_712_893_383_973_096,
            745.133_219_101_941_108_42,
            1e3,
            f64::MAX,
            f64::INFINITY,
        ];
        for b in bounds {
            for x in [
                b,
                f64::from_bits(b.to_bits().saturating_sub(1)),
                f64::from_bits(b.to_bits() + 1),
            ] {
                check_exp(x);
            }
        }
        assert_eq!(INVLN2.to_bits(), 0x3ff7_1547_652b_82fe, "libm's INVLN2");
        let nan = Lanes([f64::NAN, -f64::NAN]).exp();
        assert!(nan.0.iter().all(|y| y.is_nan()));
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut draw = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..20_000 {
            // uniform in [-750, 750] and log-uniform magnitudes from 2^-40 to 2^10
            let u = (draw() >> 11) as f64 / (1u64 << 53) as f64;
            check_exp((u - 0.5) * 1500.0);
            let e = (draw() % 50) as i32 - 40;
            check_exp(libm::scalbn(1.0 + u, e));
            // the plant's argument: -(omega/omega_s)^2
            check_exp(-(u * 30.0) * (u * 30.0));
        }
    }
}
