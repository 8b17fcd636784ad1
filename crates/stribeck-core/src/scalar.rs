//! The number type the controller runs in.
//!
//! Everything that runs per sample is generic over [`Scalar`]. The trait holds
//! only what Q-format fixed point can also do: add, subtract, multiply, compare
//! and clamp, plus conversion of constants from `f64` (done when a config is
//! built, never in a step). There is deliberately no division, `exp`, `sqrt` or
//! `tanh`: a step that compiles against this trait is fixed-point friendly.
//!
//! Sums of products go through an accumulator, [`Number::Acc`]: each product
//! is formed with [`Number::mul_acc`], terms are added in the accumulator, and
//! the sum is saturated once with [`Number::settle`] (or clamped into a range
//! with [`Number::clamp_acc`]). For floats the accumulator is the float itself
//! and these are the plain operations in the same order, so a float step is
//! unchanged by them. For fixed point the accumulator is an `i64`: products
//! are rounded to the format but not saturated, and a sum saturates once
//! instead of at every addition, as firmware written by hand would do (see
//! [`crate::fixed`]).
//!
//! ```text
//! y = settle(a.mul_acc(y) + b.mul_acc(u))        y = a*y + b*u, saturated once
//! ```

use core::fmt::Debug;
use core::ops::{Add, BitAnd, BitOr, Mul, Neg, Not, Sub};

/// What a block's step computes with: one number ([`Scalar`]: `f32`, `f64`,
/// Q-format fixed point) or a set of lanes, one number per motor
/// ([`crate::lanes::Lanes`]). Each step of the DOB, the RTOB, the friction
/// model's torque (with its tabulated Stribeck bump) and the PID is written once against
/// this trait and compiled for both.
///
/// A comparison gives a [`Number::Mask`] (`bool` for a scalar, a flag per
/// lane for lanes), and a choice that depends on the data is a
/// [`Number::select`] (a branch or a conditional move for a scalar, a blend
/// for lanes). Every operation of a lane type is the scalar operation of
/// `f64`, lane by lane, so a lane's results are the scalar's to the bit.
pub trait Number:
    Copy
    + Default
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
{
    /// The result of a comparison: `bool`, or one flag per lane.
    type Mask: Copy
        + Debug
        + Default
        + PartialEq
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;

    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;
    /// A term that is not there: `x + ABSENT` is `x` bit for bit, so a
    /// compiler drops the add (floats: -0.0, since `x + 0.0` turns a -0 into
    /// +0 and must be computed; fixed point: 0).
    const ABSENT: Self;
    /// Whether a gain beyond half the range is kept as two factors
    /// ([`crate::friction::split_product`]; fixed point). A float keeps one
    /// factor and 1, and its products skip the 1.
    const SPLITS_GAINS: bool;
    /// One value, not lanes: a shortcut taken on a value's own test is
    /// cheaper than the work it skips (lanes take it only when every lane
    /// is in it, and the test alone costs about what it skips).
    const SCALAR: bool;

    /// A sum of values and products before it is rounded and saturated back
    /// into `Self` (floats: `Self`; fixed point: a wider integer).
    type Acc: Copy
        + Debug
        + Add<Output = Self::Acc>
        + Sub<Output = Self::Acc>
        + Neg<Output = Self::Acc>;

    /// `self` as an accumulator term (exact).
    fn acc(self) -> Self::Acc;

    /// `self * rhs` as an accumulator term (fixed point: rounded to the
    /// format like `*`, but not saturated).
    fn mul_acc(self, rhs: Self) -> Self::Acc;

    /// The accumulated sum as a `Self`, saturated at the type's limits.
    fn settle(sum: Self::Acc) -> Self;

    /// The memory of an integrator (floats: `Self`; fixed point: wider, so
    /// that increments below one LSB of `Self` are kept, see [`crate::fixed`]).
    type Integral: Copy + Debug + Default + PartialEq + Send + Sync;

    /// A gain that multiplies into an [`Self::Integral`] (floats: `Self`;
    /// fixed point: more fraction bits than `Self`, so small gains keep their
    /// precision).
    type IntegralGain: Copy + Debug + PartialEq + Send + Sync;

    /// `integral + gain*error` limited to `[lo, hi]`, where `lo = -hi <= 0`
    /// (the PID's limits: a float scalar tests `|x| <= hi`, one compare on a
    /// Cortex-M4F where the two bounds are two compares and two loads).
    fn integrate(
        integral: Self::Integral,
        gain: Self::IntegralGain,
        error: Self,
        lo: Self,
        hi: Self,
    ) -> Self::Integral;

    /// The integrator's value as a `Self` (fixed point: rounded to nearest).
    fn integral_value(integral: Self::Integral) -> Self;

    /// The accumulated sum limited to `[-limit, limit]` (requires `limit >= 0`).
    fn clamp_acc(sum: Self::Acc, limit: Self) -> Self;

    /// The accumulated sum limited to `[lo, hi]` (requires `lo <= hi`).
    #[inline(always)]
    fn clamp_acc_to(sum: Self::Acc, lo: Self, hi: Self) -> Self {
        Self::settle(sum).clamp_to(lo, hi)
    }

    /// `self` limited to `[-limit, limit]` (requires `limit >= 0`).
    fn clamp_symmetric(self, limit: Self) -> Self;

    /// Whether the accumulated sum is within `[-limit, limit]` (requires
    /// `limit >= 0`; false for NaN), i.e. whether [`Self::clamp_acc`] would
    /// return it as [`Self::settle`] does.
    fn acc_within(sum: Self::Acc, limit: Self) -> Self::Mask;

    /// `self` limited to `[lo, hi]` (requires `lo <= hi`).
    fn clamp_to(self, lo: Self, hi: Self) -> Self;

    /// A coefficient of magnitude below 1 (a low-pass pole or weight),
    /// prepared when a config is built so that products with it are cheap
    /// (floats: `Self`; fixed point: a whole part in -1..=1 and a 32-bit
    /// fraction, see [`crate::fixed`]).
    type UnitGain: Copy + Debug + PartialEq + Send + Sync;

    /// `settle(a.mul_acc(x) + b.mul_acc(y))` with `a` and `b` the values
    /// [`Scalar::unit_gain`] was given, bit for bit.
    fn filter_pair(a: Self::UnitGain, x: Self, b: Self::UnitGain, y: Self) -> Self;

    /// `self < rhs` (false on NaN).
    fn cmp_lt(self, rhs: Self) -> Self::Mask;

    /// `self > rhs` (false on NaN).
    fn cmp_gt(self, rhs: Self) -> Self::Mask;

    /// `self >= rhs` (false on NaN).
    fn cmp_ge(self, rhs: Self) -> Self::Mask;

    /// `self <= rhs` (false on NaN).
    #[inline(always)]
    fn cmp_le(self, rhs: Self) -> Self::Mask {
        rhs.cmp_ge(self)
    }

    /// `self == rhs` (false on NaN; floats and lanes: one compare).
    #[inline(always)]
    fn cmp_eq(self, rhs: Self) -> Self::Mask {
        self.cmp_ge(rhs) & rhs.cmp_ge(self)
    }

    /// `|self|` (floats and lanes: the sign bit cleared, as `f64::abs`
    /// does, so that `|-0| = +0` bit for bit; fixed point saturates).
    #[inline(always)]
    fn abs(self) -> Self {
        Self::select(self.cmp_lt(Self::ZERO), -self, self)
    }

    /// The running peak `if x > self { x } else { self }`: a NaN `x` leaves
    /// it as it is, and on equality (a signed zero) `self` stays. On x86
    /// exactly `maxpd(x, self)`.
    #[inline(always)]
    fn peak(self, x: Self) -> Self {
        Self::select(x.cmp_gt(self), x, self)
    }

    /// `a < b` of two accumulated sums.
    fn acc_lt(a: Self::Acc, b: Self::Acc) -> Self::Mask;

    /// `a > b` of two accumulated sums.
    fn acc_gt(a: Self::Acc, b: Self::Acc) -> Self::Mask;

    /// `if m { a } else { b }` (lane by lane).
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;

    /// `if m { *a } else { *b }` for a group of values (a struct of `Self`
    /// fields), given as `lanewise`, its fields selected one by one: a
    /// scalar chooses the reference instead, so that only the chosen fields
    /// are read (`lanewise` is then dead code); lanes return `lanewise`.
    fn pick<V: Copy>(m: Self::Mask, a: &V, b: &V, lanewise: V) -> V;

    /// [`Self::select`] of integrator memories.
    fn select_integral(m: Self::Mask, a: Self::Integral, b: Self::Integral) -> Self::Integral;

    /// Whether every lane of `m` is set (a scalar: `m`): a common case that
    /// is cheaper than the general one is taken only when every lane is in it.
    fn all(m: Self::Mask) -> bool;

    /// Whether some lane of `m` is set (a scalar: `m`).
    #[inline(always)]
    fn any(m: Self::Mask) -> bool {
        !Self::all(!m)
    }

    /// A count of control periods (a `u32`, or one per lane), saturating.
    type Count: Copy + Debug + Default + PartialEq + Send + Sync;

    /// `count + 1` (saturating) where `m` is set, else 0: how long a
    /// condition has held.
    fn count_while(count: Self::Count, m: Self::Mask) -> Self::Count;

    /// `count > limit`.
    fn count_above(count: Self::Count, limit: Self::Count) -> Self::Mask;
}

/// A number the controller's step functions can run in (`f32`, `f64`, and
/// Q-format fixed point, [`crate::Fixed`]): a [`Number`] with one lane and
/// what configs and the firmware's boundary need besides.
pub trait Scalar: Number<Mask = bool, Count = u32> + PartialOrd {
    /// The largest representable magnitude, as `f64` (configs refuse
    /// coefficients beyond it).
    const MAX: f64;
    /// The largest magnitude a controller input, output limit or integrator
    /// limit is saturated to (floats: `2^32` for `f32`, `2^256` for `f64`;
    /// fixed point: its whole range). Any coefficient below it times any
    /// signal below it, summed a few times, stays finite, so an infinite or
    /// huge input cannot turn into `inf - inf` inside a step.
    const SIGNAL_LIMIT: f64;

    /// Converts a constant computed in `f64`. Called when configs are built
    /// and at the boundary of a simulation; fixed-point types saturate.
    fn from_f64(value: f64) -> Self;

    /// Converts back to `f64` for recording and analysis.
    fn to_f64(self) -> f64;

    /// Converts an integrator gain computed in `f64` (config time only).
    fn integral_gain(value: f64) -> Self::IntegralGain;

    /// The gain as `f64`, to compare with the value it was made from.
    fn integral_gain_to_f64(gain: Self::IntegralGain) -> f64;

    /// `value` as an integrator memory (exact).
    fn integral_from(value: Self) -> Self::Integral;

    /// Whether `|self| <= SIGNAL_LIMIT` (false for NaN and infinities).
    fn is_ordinary(self) -> bool;

    /// Whether both are ordinary; true only if they are, but it may be false
    /// for a pair that is: floats test `|a| + |b| <= SIGNAL_LIMIT`, one
    /// compare for two inputs, so a pair that is each near the limit takes
    /// the caller's path for inputs to saturate, which leaves ordinary
    /// values as they are.
    #[inline(always)]
    fn both_ordinary(a: Self, b: Self) -> bool {
        a.is_ordinary() & b.is_ordinary()
    }

    /// The least value above `self` (itself at the top of the range; NaN
    /// stays NaN). For searches when a config is built.
    fn next_up(self) -> Self;

    /// The greatest value below `self` (itself at the bottom of the range).
    fn next_down(self) -> Self;

    /// `self` limited to `[-SIGNAL_LIMIT, SIGNAL_LIMIT]` (not NaN: what a NaN gives is not specified).
    fn saturate_signal(self) -> Self;

    /// `value` (`|value| < 1`; fixed point limits it to that) as a [`Number::UnitGain`].
    fn unit_gain(value: Self) -> Self::UnitGain;

    /// A factor from a value to a position in a table (see
    /// [`crate::interpolant::Table`]), chosen when a config is built.
    type IndexScale: Copy + Debug + PartialEq + Send + Sync;

    /// `scale` (> 0, finite) as an [`Scalar::IndexScale`] (fixed point
    /// rounds it to a multiplier and a shift).
    fn index_scale(scale: f64) -> Self::IndexScale;

    /// The factor an [`Scalar::IndexScale`] really applies.
    fn index_scale_value(scale: Self::IndexScale) -> f64;

    /// `self * scale` split into its integer part (0 for negative values and
    /// NaN, saturating at `usize::MAX`) and its fraction in `[0, 1)`: a
    /// table index and the weight of the next entry, without division.
    fn table_position(self, scale: Self::IndexScale) -> (usize, Self);

    /// The larger of `self` and `other`.
    #[inline(always)]
    fn max_of(self, other: Self) -> Self {
        if self > other {
            self
        } else {
            other
        }
    }

    /// Absolute value.
    #[inline(always)]
    fn abs_val(self) -> Self {
        if self < Self::ZERO {
            -self
        } else {
            self
        }
    }
}

/// The comparisons and selects of a one-lane [`Number`]: Rust's own
/// operators and `if` (the optimiser picks a branch or a conditional move).
macro_rules! one_lane {
    () => {
        #[inline(always)]
        fn cmp_lt(self, rhs: Self) -> bool {
            self < rhs
        }
        #[inline(always)]
        fn cmp_gt(self, rhs: Self) -> bool {
            self > rhs
        }
        #[inline(always)]
        fn cmp_ge(self, rhs: Self) -> bool {
            self >= rhs
        }
        #[inline(always)]
        fn cmp_le(self, rhs: Self) -> bool {
            self <= rhs
        }
        #[inline(always)]
        fn cmp_eq(self, rhs: Self) -> bool {
            self == rhs
        }
        #[inline(always)]
        fn acc_lt(a: Self::Acc, b: Self::Acc) -> bool {
            a < b
        }
        #[inline(always)]
        fn acc_gt(a: Self::Acc, b: Self::Acc) -> bool {
            a > b
        }
        #[inline(always)]
        fn select(m: bool, a: Self, b: Self) -> Self {
            if m {
                a
            } else {
                b
            }
        }
        #[inline(always)]
        fn pick<V: Copy>(m: bool, a: &V, b: &V, _: V) -> V {
            *if m { a } else { b }
        }
        #[inline(always)]
        fn select_integral(m: bool, a: Self::Integral, b: Self::Integral) -> Self::Integral {
            if m {
                a
            } else {
                b
            }
        }
        #[inline(always)]
        fn all(m: bool) -> bool {
            m
        }
        type Count = u32;
        #[inline(always)]
        fn count_while(count: u32, m: bool) -> u32 {
            if m {
                count.saturating_add(1)
            } else {
                0
            }
        }
        #[inline(always)]
        fn count_above(count: u32, limit: u32) -> bool {
            count > limit
        }
    };
}
pub(crate) use one_lane;

/// Marks the path that calls it as rarely taken (the stable form of
/// `core::hint::cold_path`, which needs Rust 1.95).
#[cold]
pub(crate) fn unlikely() {}

/// The accumulator, integrator and unit-gain items of a float type (and of
/// lanes of floats): the value itself, each operation exactly the plain one.
macro_rules! float_accumulator {
    () => {
        type Acc = Self;
        #[inline(always)]
        fn acc(self) -> Self {
            self
        }
        #[inline(always)]
        fn mul_acc(self, rhs: Self) -> Self {
            self * rhs
        }
        #[inline(always)]
        fn settle(sum: Self) -> Self {
            sum
        }
        // The integrator of a float is the float (`integrate`: the sum, then
        // the clamp).
        type Integral = Self;
        type IntegralGain = Self;
        #[inline(always)]
        fn integral_value(integral: Self) -> Self {
            integral
        }
        type UnitGain = Self;
        #[inline(always)]
        fn filter_pair(a: Self, x: Self, b: Self, y: Self) -> Self {
            a * x + b * y
        }
    };
}
pub(crate) use float_accumulator;

/// The [`Number`] items of a float type.
macro_rules! float_number {
    () => {
        type Mask = bool;
        const ZERO: Self = 0.0;
        const ONE: Self = 1.0;
        const ABSENT: Self = -0.0;
        const SPLITS_GAINS: bool = false;
        const SCALAR: bool = true;
        float_accumulator!();
        #[inline(always)]
        fn integrate(integral: Self, gain: Self, error: Self, _lo: Self, hi: Self) -> Self {
            (integral + gain * error).clamp_symmetric(hi)
        }
        // The limits are tests of a value in range and a branch to the rare
        // clamp: on the FPv4 of a Cortex-M4F, which has no min/max
        // instruction, a select costs a compare, a flag transfer, an IT and
        // a move, while an |x| test costs one compare and a branch. The
        // results are those of the selects, NaN included (it passes
        // through both).
        #[inline(always)]
        fn clamp_symmetric(self, limit: Self) -> Self {
            if Self::from_bits(self.to_bits() & (!0 >> 1)) > limit {
                unlikely();
                let above = if self < -limit { -limit } else { self };
                if above > limit {
                    limit
                } else {
                    above
                }
            } else {
                self
            }
        }
        #[inline(always)]
        fn clamp_acc(sum: Self, limit: Self) -> Self {
            // Selects: the friction model's ramp is limited most of the time.
            let above = if sum < -limit { -limit } else { sum };
            if above > limit {
                limit
            } else {
                above
            }
        }
        #[inline(always)]
        fn clamp_to(self, lo: Self, hi: Self) -> Self {
            if self < lo {
                unlikely();
                lo
            } else if self > hi {
                unlikely();
                hi
            } else {
                self
            }
        }
        #[inline(always)]
        fn acc_within(sum: Self, limit: Self) -> bool {
            Self::from_bits(sum.to_bits() & (!0 >> 1)) <= limit
        }
        #[inline(always)]
        fn abs(self) -> Self {
            Self::from_bits(self.to_bits() & (!0 >> 1))
        }
        one_lane!();
    };
}

/// The [`Scalar`] items of a float type.
macro_rules! float_scalar {
    () => {
        #[inline(always)]
        fn integral_gain(value: f64) -> Self {
            Self::from_f64(value)
        }
        #[inline(always)]
        fn integral_gain_to_f64(gain: Self) -> f64 {
            gain.to_f64()
        }
        #[inline(always)]
        fn integral_from(value: Self) -> Self {
            value
        }
        #[inline(always)]
        fn is_ordinary(self) -> bool {
            // |x| by clearing the sign bit (core has no `abs` at this MSRV);
            // a NaN compares false.
            Self::from_bits(self.to_bits() & (!0 >> 1)) <= Self::SIGNAL_LIMIT as Self
        }
        #[inline(always)]
        fn both_ordinary(a: Self, b: Self) -> bool {
            // A NaN or an infinity makes the sum NaN or infinite; the sum
            // of two values within the limit is finite (the limit is far
            // below the type's maximum).
            let abs = |x: Self| Self::from_bits(x.to_bits() & (!0 >> 1));
            abs(a) + abs(b) <= Self::SIGNAL_LIMIT as Self
        }
        fn next_up(self) -> Self {
            // (core's `next_up` is newer than the MSRV)
            if self.is_nan() || self == Self::INFINITY {
                self
            } else if self == 0.0 {
                Self::from_bits(1)
            } else if self > 0.0 {
                Self::from_bits(self.to_bits() + 1)
            } else {
                Self::from_bits(self.to_bits() - 1)
            }
        }
        fn next_down(self) -> Self {
            -Scalar::next_up(-self)
        }
        #[inline(always)]
        fn saturate_signal(self) -> Self {
            // Written so that each bound is one max or min instruction with
            // the bound as its second operand (x86 maxss/minss give that
            // operand for a NaN: the caller has ruled NaN out before).
            let limit = Self::SIGNAL_LIMIT as Self;
            let above = if self > -limit { self } else { -limit };
            if above < limit {
                above
            } else {
                limit
            }
        }
        #[inline(always)]
        fn unit_gain(value: Self) -> Self {
            value
        }
        type IndexScale = Self;
        fn index_scale(scale: f64) -> Self {
            Self::from_f64(scale)
        }
        fn index_scale_value(scale: Self) -> f64 {
            scale.to_f64()
        }
        #[inline(always)]
        fn table_position(self, scale: Self) -> (usize, Self) {
            // The compare maps NaN and -0 to +0, the same operation as
            // `crate::interpolant::LaneTables` (on x86 one `maxsd`, as
            // `max(0.0)` is); `as` saturates. On an Arm FPU without VMAXNM
            // (Cortex-M4F) `max` is a call to fmaxf, which makes every
            // caller save registers for it; in soft float the compare is
            // the call (about 25 instructions) and fmaxf is cheaper.
            let product = self * scale;
            let soft_float = cfg!(all(target_arch = "arm", not(target_abi = "eabihf")));
            let position = if soft_float {
                product.max(0.0)
            } else if product > 0.0 {
                product
            } else {
                0.0
            };
            let index = position as usize;
            (index, position - index as Self)
        }
    };
}

impl Number for f64 {
    float_number!();
}

impl Scalar for f64 {
    const MAX: f64 = f64::MAX;
    const SIGNAL_LIMIT: f64 = 1.157_920_892_373_162e77; // 2^256
    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    float_scalar!();
}

impl Number for f32 {
    float_number!();
}

impl Scalar for f32 {
    const MAX: f64 = f32::MAX as f64;
    const SIGNAL_LIMIT: f64 = 4_294_967_296.0; // 2^32
    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    float_scalar!();
}

#[cfg(test)]
mod tests {
    use super::{Number, Scalar};

    #[test]
    fn clamp_and_abs_follow_their_definitions() {
        assert_eq!(3.0_f64.clamp_to(-1.0, 1.0), 1.0);
        assert_eq!((-3.0_f32).clamp_to(-1.0, 1.0), -1.0);
        assert_eq!(0.5_f64.clamp_to(-1.0, 1.0), 0.5);
        assert_eq!((-2.0_f64).abs_val(), 2.0);
        assert_eq!(2.0_f32.max_of(-1.0), 2.0);
        // the absolute value of +0 is +0, not -0 (a sign a later product keeps)
        assert_eq!(0.0_f64.abs_val().to_bits(), 0.0_f64.to_bits());
        assert_eq!(0.0_f32.abs_val().to_bits(), 0.0_f32.to_bits());
        assert_eq!(f32::from_f64(0.1).to_f64(), 0.1_f32 as f64);
    }

    #[test]
    fn table_positions_split_integer_and_fraction() {
        assert_eq!(2.75_f64.table_position(2.0), (5, 0.5));
        assert_eq!((-1.0_f32).table_position(3.0), (0, 0.0));
        assert_eq!(f64::NAN.table_position(3.0), (0, 0.0));
        assert_eq!(1e300_f64.table_position(1e10).0, usize::MAX);
    }
}
