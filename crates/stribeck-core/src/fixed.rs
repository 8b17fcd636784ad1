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

use core::fmt;
use core::ops::{Add, Mul, Neg, Sub};

use crate::scalar::Scalar;

/// A Q(31-F).F fixed-point number.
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

#[inline(always)]
fn saturate(wide: i64) -> i32 {
    wide.clamp(i32::MIN as i64, i32::MAX as i64) as i32
}

impl<const F: u32> Add for Fixed<F> {
    type Output = Self;
    #[inline(always)]
    fn add(self, rhs: Self) -> Self {
        Self(self.0.saturating_add(rhs.0))
    }
}

impl<const F: u32> Sub for Fixed<F> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, rhs: Self) -> Self {
        Self(self.0.saturating_sub(rhs.0))
    }
}

impl<const F: u32> Mul for Fixed<F> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, rhs: Self) -> Self {
        let () = Self::VALID;
        let product = self.0 as i64 * rhs.0 as i64;
        Self(saturate((product + (1i64 << (F - 1))) >> F))
    }
}

impl<const F: u32> Neg for Fixed<F> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(self.0.saturating_neg())
    }
}

impl<const F: u32> fmt::Debug for Fixed<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Q{}.{}({})", 31 - F, F, self.to_f64())
    }
}

impl<const F: u32> Scalar for Fixed<F> {
    const ZERO: Self = Self(0);
    const ONE: Self = Self(1 << F);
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

    #[inline(always)]
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        Self(self.0.max(lo.0).min(hi.0))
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
}
