//! Q-format fixed point: `i32` values, `i64` products, saturating arithmetic.
//!
//! [`Fixed<F>`] holds `round(x * 2^F)` in an `i32`: range `[-2^(31-F), 2^(31-F))`,
//! resolution `2^-F`. [`Q24`] (`F = 24`: range +-128, resolution 6.0e-8) is the
//! format the controller uses with per-unit signals (see [`crate::scaling`]).
//!
//! Rounding rule: a product is formed exactly in `i64` and rounded to nearest
//! with ties towards `+inf` (add `2^(F-1)`, arithmetic shift right by `F`).
//! Every result saturates at the `i32` limits instead of wrapping, so a step
//! can neither overflow nor panic. Conversions from `f64` (config time only)
//! round to nearest with ties away from zero and saturate; `NaN` converts to 0.
//!
//! Sums of products ([`Number::Acc`] = [`FixedAcc`]) are formed in `i64` with
//! the format's `F` fraction bits: each product is rounded by the rule above
//! but not saturated, additions are exact, and the sum saturates once when it
//! is settled back into `i32`. So `settle(a.mul_acc(x) + b.mul_acc(y))` is
//! `sat(round(a*x) + round(b*y))`, where `a*x + b*y` with `*`, `+` would be
//! `sat(sat(round(a*x)) + sat(round(b*y)))`: the same bits unless a partial
//! result leaves the range, and closer to the exact sum when one does.
//!
//! Integrators ([`Number::Integral`] = [`FixedIntegral`]) keep `2F` fraction
//! bits in an `i64`, and their gains ([`FixedGain`]) up to `2F`: an
//! increment `Ki*ts*e` far below one LSB of `Fixed<F>` (a slow loop at a fast
//! rate, Table I's PI at 1 rad/s of error) adds up instead of rounding to
//! zero at every step. The product of gain and error is exact in `i64` and
//! brought to `2F` fraction bits by an arithmetic shift (rounding down: a
//! bias below `2^-2F` per step); the sum is limited once, and the value read
//! out rounds to nearest like a product.

use core::fmt;
use core::ops::{Add, Mul, Neg, Sub};

use crate::scalar::{unlikely, Number, Scalar};

/// A Q(31-F).F fixed-point number (`repr(transparent)`: an `i32` in C).
#[repr(transparent)]
#[derive(Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Fixed<const F: u32>(pub i32);

/// The controller's fixed-point format: Q7.24.
pub type Q24 = Fixed<24>;

impl<const F: u32> Fixed<F> {
    /// Refuses, at compile time, formats without a rounding bit or sign bit.
    const VALID: () = assert!(F >= 1 && F <= 30, "Fixed<F> needs 1 <= F <= 30");

    /// `2^F` as `f64`.
    const SCALE: f64 = (1u64 << F) as f64;

    /// The raw `i32`.
    pub const fn to_bits(self) -> i32 {
        self.0
    }

    /// From a raw `i32`.
    pub const fn from_bits(bits: i32) -> Self {
        Self(bits)
    }

    /// The smallest step, `2^-F`.
    pub const fn resolution() -> f64 {
        1.0 / Self::SCALE
    }

    /// The largest value, `(2^31 - 1) * 2^-F`.
    pub const fn max_value() -> f64 {
        i32::MAX as f64 / Self::SCALE
    }
}

// Saturation is a branch to a cold path rather than a pair of selects: the
// common, in-range case then costs a compare (x86-64: 2-3 instructions per
// sum instead of 5-6; Cortex-M4: `cmp hi, lo, asr #31` and a predicted branch,
// where a 32-bit add would use QADD anyway). A step that saturates takes a few
// cycles more, which bounds its worst case, not its result.

/// `wide` limited to the `i32` range.
#[inline(always)]
fn saturate(wide: i64) -> i32 {
    // The high word against the sign of the low one, both as i32: written
    // as `narrow as i64 == wide`, the optimiser would go on with `wide` for
    // `narrow as i64` and multiply it as an i64 (UMULL and two MLA on
    // Cortex-M, where SMULL takes two i32).
    let narrow = wide as i32;
    if (wide >> 32) as i32 == narrow >> 31 {
        narrow
    } else {
        limit_towards(wide >= 0)
    }
}

/// The `i32` limit on the side of `positive`: the result of an operation
/// that left the range.
#[inline(always)]
fn limit_towards(positive: bool) -> i32 {
    unlikely();
    if positive {
        i32::MAX
    } else {
        i32::MIN
    }
}

/// `round(a * b * 2^-F)` by the module's rule, not saturated: at most `2^(62-F)` in magnitude.
#[inline(always)]
fn rounded_product<const F: u32>(a: i32, b: i32) -> i64 {
    let () = Fixed::<F>::VALID;
    (a as i64 * b as i64 + (1i64 << (F - 1))) >> F
}

/// An exact sum of [`Fixed<F>`] values and rounded products, in `i64` with
/// `F` fraction bits.
///
/// A term is at most `2^31` (a value) or `2^(62-F)` (a product) in
/// magnitude, so a sum is exact up to 3 terms for any `F` and up to `2^24`
/// terms for `F = 24` (the controller's longest has 4); the additions wrap
/// rather than check only so that no panic path exists beyond that.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct FixedAcc<const F: u32>(pub i64);

/// An integrator's memory: a [`Fixed<F>`] value with `2F` fraction bits in
/// an `i64` (range that of `Fixed<F>`, resolution `2^-2F`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct FixedIntegral<const F: u32>(pub i64);

/// An integrator gain, `mantissa * 2^-(F + shift)`: `shift` in `0..=F` is
/// chosen when the config is built so that the mantissa uses most of its
/// 31 bits, which gives a small gain up to `F` more fraction bits than
/// [`Fixed<F>`] holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FixedGain<const F: u32> {
    /// The gain times `2^(F + shift)`, rounded.
    pub mantissa: i32,
    /// Extra fraction bits beyond `F`.
    pub shift: u32,
}

impl<const F: u32> FixedGain<F> {
    /// The gain nearest `value` with the most fraction bits its mantissa
    /// allows; saturates beyond the range of `Fixed<F>`, `NaN` gives 0.
    pub fn from_f64(value: f64) -> Self {
        if value.is_nan() {
            return Self::default();
        }
        // The most extra bits whose rounded mantissa fits (a bounded search).
        let fits = |shift: u32| libm::fabs(libm::round(value * pow2(F + shift))) <= i32::MAX as f64;
        let shift = (1..=F).rev().find(|&shift| fits(shift)).unwrap_or(0);
        Self {
            mantissa: libm::round(value * pow2(F + shift)) as i32,
            shift,
        }
    }

    /// The gain as `f64` (exact).
    pub fn to_f64(self) -> f64 {
        self.mantissa as f64 / pow2(F + self.shift)
    }
}

/// `x >> shift` (arithmetic) for a `shift` below 32 (a gain's, at most
/// `F`), as two 32-bit words: a variable 64-bit shift would also handle
/// shifts of 32 to 63 (on Cortex-M: a test and two conditional shifts
/// more). A larger shift, outside the contract, is taken mod 32 (the
/// 64-bit shift of x86-64 takes it mod 64: no panic either way).
#[inline(always)]
fn shift_right(x: i64, shift: u32) -> i64 {
    let s = shift & 31;
    let (low, high) = (x as u32, (x >> 32) as i32);
    // `high << (32 - s)` in two steps, so that s = 0 shifts in nothing.
    let low = (low >> s) | (((high as u32) << 1) << (31 - s));
    (((high >> s) as i64) << 32) | low as i64
}

/// `sat(integral + product >> shift, lo, hi)` as Cortex-M computes it
/// best (the same bits as the 64-bit form, tested on every host).
#[inline(always)]
fn integrate_in_words<const F: u32>(
    integral: i64,
    product: i64,
    shift: u32,
    lo: i32,
    hi: i32,
) -> i64 {
    let sum = integral.wrapping_add(shift_right(product, shift));
    // Within the limits `lo << F`, `hi << F` when the high word is strictly
    // between theirs (`x >> (32 - F)`): two 32-bit compares, with no 64-bit
    // limits to build; near a limit, the exact clamp.
    let high = (sum >> 32) as i32;
    if high > lo >> (32 - F) && high < hi >> (32 - F) {
        sum
    } else {
        unlikely();
        sum.max((lo as i64) << F).min((hi as i64) << F)
    }
}

/// Whether `shifted = sum + limit` has `sum` in `[-limit, limit]`, as
/// Cortex-M tests it best: within, `shifted` is below 2^32, its high word
/// 0 and its low word at most `2*limit` (< 2^32 for `0 <= limit < 2^31`),
/// two 32-bit compares with no 64-bit bound to build.
#[inline(always)]
fn within_in_words(shifted: i64, limit: i32) -> bool {
    (shifted >> 32) == 0 && (shifted as u32) <= (limit as u32) << 1
}

/// `2^n` for `n < 64`.
fn pow2(n: u32) -> f64 {
    (1u64 << n.min(63)) as f64
}

impl<const F: u32> Add for FixedAcc<F> {
    type Output = Self;
    #[inline(always)]
    fn add(self, rhs: Self) -> Self {
        Self(self.0.wrapping_add(rhs.0))
    }
}

impl<const F: u32> Sub for FixedAcc<F> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, rhs: Self) -> Self {
        Self(self.0.wrapping_sub(rhs.0))
    }
}

impl<const F: u32> Neg for FixedAcc<F> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(self.0.wrapping_neg())
    }
}

// Arm's DSP extension (Cortex-M4/M7) saturates an i32 sum in one instruction
// (QADD/QSUB), which `saturating_add` compiles to; elsewhere the add and a
// branch to the cold limit are cheaper than a select. Same results.
impl<const F: u32> Add for Fixed<F> {
    type Output = Self;
    #[inline(always)]
    fn add(self, rhs: Self) -> Self {
        if cfg!(target_arch = "arm") {
            return Self(self.0.saturating_add(rhs.0));
        }
        // An i32 sum can only leave the range on the side of `rhs`'s sign.
        match self.0.checked_add(rhs.0) {
            Some(sum) => Self(sum),
            None => Self(limit_towards(rhs.0 > 0)),
        }
    }
}

impl<const F: u32> Sub for Fixed<F> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, rhs: Self) -> Self {
        if cfg!(target_arch = "arm") {
            return Self(self.0.saturating_sub(rhs.0));
        }
        match self.0.checked_sub(rhs.0) {
            Some(difference) => Self(difference),
            None => Self(limit_towards(rhs.0 < 0)),
        }
    }
}

impl<const F: u32> Mul for Fixed<F> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, rhs: Self) -> Self {
        Self(saturate(rounded_product::<F>(self.0, rhs.0)))
    }
}

impl<const F: u32> Neg for Fixed<F> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        match self.0.checked_neg() {
            Some(negated) => Self(negated),
            None => Self(limit_towards(true)),
        }
    }
}

impl<const F: u32> fmt::Debug for Fixed<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Q{}.{}({})", 31 - F, F, self.to_f64())
    }
}

/// A coefficient `c` with `|c| < 1` as `whole + fraction * 2^-32`
/// (`whole` in -1..=1, `|fraction * 2^-32| <= 1/2`), for
/// [`Number::filter_pair`].
///
/// `round(c*x)` by the module's rule is `whole*x + round(fraction*x*2^-32)`,
/// exactly: `c*2^F = whole*2^F + f` with `f = fraction*2^(F-32)` an integer,
/// and `whole*x` an integer. The second term is Arm's `SMMULR` (the rounded
/// high word of an `i32 x i32` product) and fits an `i32`, and so does the
/// sum (`|c*x| < 2^31`), so a pair of such products is two `SMMULR`, two
/// adds and one saturating add (`QADD`), with the bits of the `i64` sum and
/// its one saturation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FixedUnitGain {
    whole: i32,
    fraction: i32,
}

impl FixedUnitGain {
    /// The coefficient as Q7.24 bits again (exact: `fraction` has `F` bits).
    #[inline(always)]
    fn value<const F: u32>(self) -> Fixed<F> {
        Fixed((self.whole << F).wrapping_add(self.fraction >> (32 - F)))
    }

    /// `round(c*x)` (fits an `i32`, see the type).
    #[inline(always)]
    fn product(self, x: i32) -> i32 {
        let high = ((self.fraction as i64 * x as i64 + (1i64 << 31)) >> 32) as i32;
        self.whole.wrapping_mul(x).wrapping_add(high)
    }
}

/// A table-position factor in fixed point: `multiplier * 2^-shift`, the
/// multiplier below `2^31` so `raw * multiplier` fits an `i64`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedIndexScale {
    multiplier: i64,
    shift: u32,
}

impl<const F: u32> Number for Fixed<F> {
    type Mask = bool;
    const ZERO: Self = Self(0);
    const ONE: Self = Self(1 << F);
    const ABSENT: Self = Self(0);
    const SPLITS_GAINS: bool = true;
    const SCALAR: bool = true;

    #[inline(always)]
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        Self(self.0.max(lo.0).min(hi.0))
    }

    type Acc = FixedAcc<F>;

    #[inline(always)]
    fn acc(self) -> FixedAcc<F> {
        FixedAcc(self.0 as i64)
    }

    #[inline(always)]
    fn mul_acc(self, rhs: Self) -> FixedAcc<F> {
        FixedAcc(rounded_product::<F>(self.0, rhs.0))
    }

    #[inline(always)]
    fn settle(sum: FixedAcc<F>) -> Self {
        Self(saturate(sum.0))
    }

    #[inline(always)]
    fn clamp_acc(sum: FixedAcc<F>, limit: Self) -> Self {
        // On Arm: saturated to i32 first, then clamped in i32, the same
        // value as |limit| fits in i32 (-limit > i32::MIN). Clamped as an
        // i64, the result would stay an i64 for the optimiser, and a product
        // of it would become a 64-bit multiply (UMULL and two MLA).
        if cfg!(target_arch = "arm") {
            return Self::settle(sum).clamp_symmetric(limit);
        }
        let limit = limit.0 as i64;
        Self(sum.0.max(-limit).min(limit) as i32)
    }

    #[inline(always)]
    fn acc_within(sum: FixedAcc<F>, limit: Self) -> bool {
        // -limit <= sum <= limit as one unsigned compare of sum + limit.
        let shifted = sum.0.wrapping_add(limit.0 as i64);
        if !cfg!(target_arch = "arm") {
            return (shifted as u64) <= (2 * limit.0 as i64) as u64;
        }
        within_in_words(shifted, limit.0)
    }

    #[inline(always)]
    fn clamp_acc_to(sum: FixedAcc<F>, lo: Self, hi: Self) -> Self {
        // As in clamp_acc: lo and hi are i32, so saturating first changes nothing.
        if cfg!(target_arch = "arm") {
            return Self::settle(sum).clamp_to(lo, hi);
        }
        Self(sum.0.max(lo.0 as i64).min(hi.0 as i64) as i32)
    }

    type Integral = FixedIntegral<F>;
    type IntegralGain = FixedGain<F>;

    #[inline(always)]
    fn integrate(
        integral: FixedIntegral<F>,
        gain: FixedGain<F>,
        error: Self,
        lo: Self,
        hi: Self,
    ) -> FixedIntegral<F> {
        // |mantissa*error| <= 2^62 and |integral| <= 2^(31+F) within the
        // limits, so the sum is exact; wrapping (and a masked shift) only
        // keep a hand-made out-of-contract state from a panic path.
        let product = gain.mantissa as i64 * error.0 as i64;
        if !cfg!(target_arch = "arm") {
            // x86-64: a 64-bit shift, and two selects for the limits.
            let sum = integral.0.wrapping_add(product.wrapping_shr(gain.shift));
            return FixedIntegral(sum.max((lo.0 as i64) << F).min((hi.0 as i64) << F));
        }
        FixedIntegral(integrate_in_words::<F>(
            integral.0, product, gain.shift, lo.0, hi.0,
        ))
    }

    #[inline(always)]
    fn integral_value(integral: FixedIntegral<F>) -> Self {
        // Within the limits the rounded value fits in i32; `as` keeps a
        // hand-made out-of-range state from a panic path (it wraps).
        Self((integral.0.wrapping_add(1i64 << (F - 1)) >> F) as i32)
    }

    #[inline(always)]
    fn clamp_symmetric(self, limit: Self) -> Self {
        // Negating a limit >= 0 cannot overflow; a negative limit (outside
        // the contract) wraps at worst, it never panics.
        Self(self.0.max(limit.0.wrapping_neg()).min(limit.0))
    }

    type UnitGain = FixedUnitGain;

    #[inline(always)]
    fn filter_pair(a: FixedUnitGain, x: Self, b: FixedUnitGain, y: Self) -> Self {
        if cfg!(target_arch = "arm") {
            Self(a.product(x.0).saturating_add(b.product(y.0)))
        } else {
            // x86-64 has no SMMULR or QADD: the i64 sum is cheaper there
            // (the same bits).
            Self::settle(a.value().mul_acc(x) + b.value().mul_acc(y))
        }
    }

    crate::scalar::one_lane!();
}

impl<const F: u32> Scalar for Fixed<F> {
    const MAX: f64 = i32::MAX as f64 / (1u64 << F) as f64;

    fn from_f64(value: f64) -> Self {
        if value.is_nan() {
            return Self(0);
        }
        let scaled = value * Self::SCALE;
        // `as` saturates float-to-int conversions.
        Self(libm::round(scaled) as i32)
    }

    #[inline(always)]
    fn to_f64(self) -> f64 {
        self.0 as f64 / Self::SCALE
    }

    const SIGNAL_LIMIT: f64 = Self::MAX;

    #[inline(always)]
    fn is_ordinary(self) -> bool {
        true
    }

    fn next_up(self) -> Self {
        Self(self.0.saturating_add(1))
    }

    fn next_down(self) -> Self {
        Self(self.0.saturating_sub(1))
    }

    #[inline(always)]
    fn saturate_signal(self) -> Self {
        // Every i32 is within the range: nothing to limit.
        self
    }

    fn integral_gain(value: f64) -> FixedGain<F> {
        FixedGain::from_f64(value)
    }

    fn integral_gain_to_f64(gain: FixedGain<F>) -> f64 {
        gain.to_f64()
    }

    #[inline(always)]
    fn integral_from(value: Self) -> FixedIntegral<F> {
        FixedIntegral((value.0 as i64) << F)
    }

    fn unit_gain(value: Self) -> FixedUnitGain {
        let () = Self::VALID;
        let one = 1i64 << F;
        let bits = (value.0 as i64).clamp(1 - one, one - 1);
        // Round half up: whole in -1..=1 and f in [-2^(F-1), 2^(F-1)).
        let whole = (bits + (one >> 1)) >> F;
        let f = bits - (whole << F);
        FixedUnitGain {
            whole: whole as i32,
            fraction: (f << (32 - F)) as i32,
        }
    }

    type IndexScale = FixedIndexScale;

    fn index_scale(scale: f64) -> FixedIndexScale {
        const TOP: f64 = (1u64 << 31) as f64;
        let scale = if scale.is_finite() && scale > 0.0 {
            scale
        } else {
            0.0
        };
        // As many fractional bits as keep the multiplier below 2^31, at most 62.
        let shift = (0..62u32)
            .find(|&shift| scale * ((1u64 << (shift + 1)) as f64) >= TOP)
            .unwrap_or(62);
        let multiplier = libm::round(scale * (1u64 << shift) as f64).min(TOP - 1.0);
        FixedIndexScale {
            multiplier: multiplier as i64,
            shift,
        }
    }

    fn index_scale_value(scale: FixedIndexScale) -> f64 {
        scale.multiplier as f64 / (1u64 << scale.shift) as f64
    }

    #[inline(always)]
    fn table_position(self, scale: FixedIndexScale) -> (usize, Self) {
        // raw < 2^31 and multiplier < 2^31: the product fits an i64.
        let position = ((self.0.max(0) as i64) * scale.multiplier).wrapping_shr(scale.shift);
        let index = position >> F;
        let fraction = (position & ((1i64 << F) - 1)) as i32;
        (usize::try_from(index).unwrap_or(usize::MAX), Self(fraction))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_rounds_and_saturates() {
        let a = Q24::from_f64(1.5);
        let b = Q24::from_f64(-0.25);
        assert_eq!((a + b).to_f64(), 1.25);
        assert_eq!((a * b).to_f64(), -0.375);
        assert_eq!(Q24::from_f64(1e9).0, i32::MAX);
        assert_eq!(Q24::from_f64(-1e9).0, i32::MIN);
        assert_eq!(Q24::from_f64(f64::NAN).0, 0);
        let big = Q24::from_f64(100.0);
        assert_eq!((big * big).0, i32::MAX);
        assert_eq!((-big * big).0, i32::MIN);
        assert_eq!((big + big).0, i32::MAX);
        assert_eq!((-Q24::from_bits(i32::MIN)).0, i32::MAX);
        // ties go towards +inf
        let half_lsb = Q24::from_bits(1) * Q24::from_f64(0.5);
        assert_eq!(half_lsb.0, 1);
        let minus_half_lsb = Q24::from_bits(-1) * Q24::from_f64(0.5);
        assert_eq!(minus_half_lsb.0, 0);
    }

    #[test]
    fn products_are_within_half_a_step_of_exact() {
        for &(x, y) in &[
            (0.1234567, -3.3),
            (7.77, 0.003),
            (-0.5, -0.5),
            (127.0, 0.99),
        ] {
            let p = (Q24::from_f64(x) * Q24::from_f64(y)).to_f64();
            let exact = Q24::from_f64(x).to_f64() * Q24::from_f64(y).to_f64();
            assert!((p - exact).abs() <= 0.5 * Q24::resolution(), "{x}*{y}");
        }
    }

    /// The module's rule computed in i128: round half up, then saturate.
    fn exact_rounded(a: i32, b: i32) -> i128 {
        (a as i128 * b as i128 + (1 << 23)).div_euclid(1 << 24)
    }

    fn saturated(x: i128) -> i32 {
        x.clamp(i32::MIN as i128, i32::MAX as i128) as i32
    }

    /// Deterministic values that favour the edges of the range.
    fn samples() -> impl Iterator<Item = i32> {
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let edges = [
            0,
            1,
            -1,
            i32::MAX,
            i32::MIN,
            i32::MAX - 1,
            i32::MIN + 1,
            1 << 24,
        ];
        edges.into_iter().chain((0..400).map(move |_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // a random magnitude class, so small and huge values both occur
            let shift = (state >> 59) as u32;
            ((state as i64) >> (32 + shift.min(31))) as i32
        }))
    }

    #[test]
    fn accumulated_sums_saturate_once_against_an_exact_oracle() {
        let mut window = [0i32; 5];
        for (n, next) in samples().enumerate() {
            window.rotate_left(1);
            window[4] = next;
            if n < 4 {
                continue;
            }
            let [a, x, b, y, v] = window;
            let (qa, qx, qb, qy, qv) = (
                Q24::from_bits(a),
                Q24::from_bits(x),
                Q24::from_bits(b),
                Q24::from_bits(y),
                Q24::from_bits(v),
            );
            let exact = exact_rounded(a, x) + exact_rounded(b, y) - v as i128;
            let sum = qa.mul_acc(qx) + qb.mul_acc(qy) - qv.acc();
            assert_eq!(sum.0 as i128, exact, "{a}*{x} + {b}*{y} - {v}");
            assert_eq!(Q24::settle(sum).0, saturated(exact));
            let limit = Q24::from_bits(v.unsigned_abs().min(i32::MAX as u32) as i32);
            assert_eq!(
                Q24::clamp_acc(sum, limit).0 as i128,
                exact.clamp(-(limit.0 as i128), limit.0 as i128)
            );
            let within = exact.abs() <= limit.0 as i128;
            assert_eq!(
                Q24::acc_within(sum, limit),
                within,
                "{exact} within {limit:?}"
            );
            let shifted = sum.0.wrapping_add(limit.0 as i64);
            assert_eq!(within_in_words(shifted, limit.0), within, "{exact}");
            // the operators agree with the oracle too
            assert_eq!((qa * qx).0, saturated(exact_rounded(a, x)));
            assert_eq!((qa + qx).0, saturated(a as i128 + x as i128));
            assert_eq!((qa - qx).0, saturated(a as i128 - x as i128));
            assert_eq!((-qa).0, saturated(-(a as i128)));
            assert_eq!(qa.clamp_symmetric(limit).0, a.clamp(-limit.0, limit.0));
        }
    }

    #[test]
    fn filter_pairs_are_the_accumulated_sum_bit_for_bit() {
        let mut previous = 0;
        for (n, next) in samples().enumerate() {
            // a coefficient of |c| < 1 from every sample pair, edges included
            let c = Q24::from_bits(next.clamp(-(1 << 24) + 1, (1 << 24) - 1));
            let d = Q24::from_bits((previous >> 7) ^ n as i32);
            let d = Q24::from_bits(d.0.clamp(-(1 << 24) + 1, (1 << 24) - 1));
            let (x, y) = (Q24::from_bits(previous), Q24::from_bits(next));
            let want = Q24::settle(c.mul_acc(x) + d.mul_acc(y));
            let (gc, gd) = (Q24::unit_gain(c), Q24::unit_gain(d));
            assert_eq!(Q24::filter_pair(gc, x, gd, y), want);
            // the Arm form on any host, and the gains read back exactly
            let arm = Q24::from_bits(gc.product(x.0).saturating_add(gd.product(y.0)));
            assert_eq!(arm, want, "{c:?}*{x:?} + {d:?}*{y:?}");
            assert_eq!((gc.value::<24>(), gd.value::<24>()), (c, d));
            previous = next;
        }
        // the extremes: |c| just below 1 against i32::MIN and MAX
        let top = Q24::from_bits((1 << 24) - 1);
        for c in [
            top,
            -top,
            Q24::from_bits(1 << 23),
            Q24::from_bits(-(1 << 23)),
        ] {
            for x in [i32::MIN, i32::MAX, -1, 1] {
                let x = Q24::from_bits(x);
                let g = Q24::unit_gain(c);
                assert_eq!(
                    Q24::from_bits(g.product(x.0).saturating_add(g.product(x.0))),
                    Q24::settle(c.mul_acc(x) + c.mul_acc(x))
                );
            }
        }
    }

    #[test]
    fn the_two_word_shift_is_the_64_bit_one() {
        for (n, x) in samples().enumerate() {
            let wide = (x as i64) << 31 ^ (n as i64 * 0x9E37_79B9);
            for s in 0..32 {
                assert_eq!(shift_right(wide, s), wide >> s, "{wide} >> {s}");
                assert_eq!(shift_right(x as i64, s), (x as i64) >> s);
            }
        }
    }

    #[test]
    fn integration_clamps_exactly_at_and_near_the_limits() {
        // The exact rule: sum, then max(lo << F), min(hi << F).
        let exact = |i: i64, g: FixedGain<24>, e: i32, lo: i32, hi: i32| {
            (i + ((g.mantissa as i64 * e as i64) >> g.shift))
                .max((lo as i64) << 24)
                .min((hi as i64) << 24)
        };
        let gains = [
            FixedGain::<24>::from_f64(1e-4),
            FixedGain::from_f64(0.37),
            FixedGain::from_f64(90.0),
        ];
        for (n, e) in samples().enumerate() {
            let limit = [1, 255, 256, 1 << 23, i32::MAX][n % 5];
            for g in gains {
                for start in [-limit, -limit + 1, 0, limit - 1, limit] {
                    for offset in [-(1i64 << 33), -1, 0, 1, 1 << 33] {
                        let i = (((start as i64) << 24) + offset)
                            .clamp(-(limit as i64) << 24, (limit as i64) << 24);
                        let got = Q24::integrate(
                            FixedIntegral(i),
                            g,
                            Q24::from_bits(e),
                            Q24::from_bits(-limit),
                            Q24::from_bits(limit),
                        );
                        let want = exact(i, g, e, -limit, limit);
                        assert_eq!(got.0, want, "{i} {g:?} {e}");
                        // the Cortex-M form on any host
                        let product = g.mantissa as i64 * e as i64;
                        let words = integrate_in_words::<24>(i, product, g.shift, -limit, limit);
                        assert_eq!(words, want);
                    }
                }
            }
        }
    }

    #[test]
    fn a_sum_is_exact_where_stepwise_saturation_would_not_be() {
        let big = Q24::from_f64(100.0);
        let one = Q24::ONE;
        // 100*100 + (-100)*100 + 1: each product alone is out of range, and
        // the two limits are not symmetric (2^31 - 1 against -2^31)
        let sum = big.mul_acc(big) + (-big).mul_acc(big) + one.acc();
        assert_eq!(Q24::settle(sum), one);
        let stepwise = big * big + (-big) * big + one;
        assert_eq!(stepwise.0, one.0 - 1);
    }
}
