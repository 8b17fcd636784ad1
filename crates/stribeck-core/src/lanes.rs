//! Lanes: `N` motors' `f64` values side by side, a [`Number`] whose every
//! operation is the `f64` one, lane by lane.
//!
//! The blocks of a controller step (the DOB and the RTOB, the friction
//! model's torque with its Stribeck bump, the velocity PID, the compensation)
//! are written once against [`Number`]; instantiated for [`Lanes`] they are
//! the step of `N` motors at once, and each lane's results are those of the
//! `f64` step of its own config, to the bit: `+`, `-`, `*` are the IEEE
//! operations (Rust never contracts `a*b + c` into an FMA, nothing is
//! reassociated), comparisons are Rust's (false on NaN) and a data-dependent
//! choice is a per-lane [`Number::select`] where the scalar takes a branch.
//!
//! There is no `unsafe` and no intrinsic here: the operations are loops over
//! the `N` values, always inlined. Called from code compiled for a SIMD
//! target (the batch kernel runs inside `pulp`'s AVX-512 or AVX2 context), the
//! optimiser makes each one a packed instruction (`vaddpd`, `vcmppd`,
//! `vblendvpd`, `vmaxpd`, ...); elsewhere they are correct, only slower.

use core::ops::{Add, BitAnd, BitOr, Mul, Neg, Not, Sub};

use crate::scalar::Number;

/// One `f64` per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<const N: usize>(pub [f64; N]);

/// One flag per lane (a comparison's result), each all bits set (-1) or
/// clear (0) as a packed compare leaves it: a mask of `i64`s stays in a
/// vector register wherever it goes, where `bool`s are spilled and rebuilt
/// flag by flag when a mask crosses a branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LaneMask<const N: usize>([i64; N]);

/// A flag as a lane of a mask.
#[inline(always)]
fn flag(b: bool) -> i64 {
    -i64::from(b)
}

/// One count per lane ([`Number::Count`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LaneCounts<const N: usize>(pub [u32; N]);

impl<const N: usize> Default for LaneCounts<N> {
    /// Every count zero.
    fn default() -> Self {
        Self([0; N])
    }
}

impl<const N: usize> Default for LaneMask<N> {
    /// Every flag clear.
    fn default() -> Self {
        Self([0; N])
    }
}

impl<const N: usize> Default for Lanes<N> {
    fn default() -> Self {
        Self([0.0; N])
    }
}

/// `f(a[l], b[l])` for every lane `l`. Over slice iterators, which the
/// optimiser always unrolls (a loop over arrays' `IntoIter` of `bool`s was
/// left rolled in the kernel, its masks spilled byte by byte).
#[inline(always)]
fn zip<const N: usize, A: Copy, B: Copy, R: Copy + Default>(
    a: [A; N],
    b: [B; N],
    f: impl Fn(A, B) -> R,
) -> [R; N] {
    let mut out = [R::default(); N];
    for ((o, x), y) in out.iter_mut().zip(a.iter()).zip(b.iter()) {
        *o = f(*x, *y);
    }
    out
}

/// `f(a[l])` for every lane `l` (see [`zip`]).
#[inline(always)]
fn each<const N: usize, A: Copy>(mut a: [A; N], f: impl Fn(A) -> A) -> [A; N] {
    for x in a.iter_mut() {
        *x = f(*x);
    }
    a
}

/// `|x|` by clearing the sign bit, as `f64::abs` does.
#[inline(always)]
fn magnitude(x: f64) -> f64 {
    f64::from_bits(x.to_bits() & !(1u64 << 63))
}

impl<const N: usize> Lanes<N> {
    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Self([v; N])
    }

    /// Lane `l` is `f(each[l])`: a lane config gathered from `N` scalar ones.
    #[inline]
    pub fn gather<C>(each: &[&C; N], f: impl Fn(&C) -> f64) -> Self {
        let mut out = [0.0; N];
        for (o, c) in out.iter_mut().zip(each) {
            *o = f(c);
        }
        Self(out)
    }

    /// `|x|` per lane (the sign bit cleared).
    #[inline(always)]
    pub fn abs(self) -> Self {
        Self(each(self.0, magnitude))
    }

    /// The running peak `if x > self { x } else { self }`, per lane.
    #[inline(always)]
    pub fn peak(self, x: Self) -> Self {
        Self(zip(self.0, x.0, |p, x| if x > p { x } else { p }))
    }

    /// `self == rhs` per lane (false on NaN).
    #[inline(always)]
    pub fn cmp_eq(self, rhs: Self) -> LaneMask<N> {
        LaneMask(zip(self.0, rhs.0, |a, b| flag(a == b)))
    }

    /// `self <= rhs` per lane (false on NaN).
    #[inline(always)]
    pub fn cmp_le(self, rhs: Self) -> LaneMask<N> {
        LaneMask(zip(self.0, rhs.0, |a, b| flag(a <= b)))
    }
}

impl<const N: usize> LaneMask<N> {
    /// The mask of these flags.
    #[inline(always)]
    pub fn new(flags: [bool; N]) -> Self {
        Self(flags.map(flag))
    }

    /// The flags.
    #[inline(always)]
    pub fn flags(self) -> [bool; N] {
        self.0.map(|m| m != 0)
    }

    /// Lane `l`'s flag (false beyond the lanes).
    #[inline(always)]
    pub fn get(self, l: usize) -> bool {
        self.0.get(l).is_some_and(|&m| m != 0)
    }

    /// The lanes set, as bits (lane `l` is bit `l`; `N <= 32`).
    #[inline(always)]
    pub fn bits(self) -> u32 {
        self.0
            .iter()
            .enumerate()
            .fold(0, |bits, (l, &m)| bits | (u32::from(m != 0) << (l & 31)))
    }
}

/// A binary operator lane by lane.
macro_rules! lanewise {
    ($($ty:ident $trait:ident $method:ident $op:tt),*) => {
        $(
            impl<const N: usize> $trait for $ty<N> {
                type Output = Self;
                #[inline(always)]
                fn $method(self, rhs: Self) -> Self {
                    Self(zip(self.0, rhs.0, |a, b| a $op b))
                }
            }
        )*
    };
}

lanewise!(Lanes Add add +, Lanes Sub sub -, Lanes Mul mul *);
lanewise!(LaneMask BitAnd bitand &, LaneMask BitOr bitor |);

impl<const N: usize> Neg for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(each(self.0, |x| -x))
    }
}

impl<const N: usize> Not for LaneMask<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Self(each(self.0, |m| !m))
    }
}

impl<const N: usize> Number for Lanes<N> {
    type Mask = LaneMask<N>;
    const ZERO: Self = Self([0.0; N]);
    const ONE: Self = Self([1.0; N]);
    const ABSENT: Self = Self([-0.0; N]);
    const SPLITS_GAINS: bool = false;
    const SCALAR: bool = false;

    // As for f64: the accumulator and the integrator are the value itself.
    crate::scalar::float_accumulator!();
    #[inline(always)]
    fn integrate(integral: Self, gain: Self, error: Self, lo: Self, hi: Self) -> Self {
        (integral + gain * error).clamp_to(lo, hi)
    }

    #[inline(always)]
    fn clamp_acc(sum: Self, limit: Self) -> Self {
        sum.clamp_to(-limit, limit)
    }
    #[inline(always)]
    fn clamp_symmetric(self, limit: Self) -> Self {
        self.clamp_to(-limit, limit)
    }
    #[inline(always)]
    fn acc_within(sum: Self, limit: Self) -> LaneMask<N> {
        LaneMask(zip(sum.0, limit.0, |s, l| flag(magnitude(s) <= l)))
    }
    /// `f64::clamp_to`'s `if x < lo { lo } else if x > hi { hi } else { x }`
    /// as two selects, `above = if lo > x { lo } else { x }` then
    /// `if hi < above { hi } else { above }` (the same value for `lo <= hi`,
    /// NaN included): exactly `vmaxpd(lo, x)` and `vminpd(hi, above)`.
    #[inline(always)]
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        let above = zip(lo.0, self.0, |lo, x| if lo > x { lo } else { x });
        Self(zip(hi.0, above, |hi, a| if hi < a { hi } else { a }))
    }

    #[inline(always)]
    fn cmp_lt(self, rhs: Self) -> LaneMask<N> {
        LaneMask(zip(self.0, rhs.0, |a, b| flag(a < b)))
    }
    #[inline(always)]
    fn cmp_gt(self, rhs: Self) -> LaneMask<N> {
        LaneMask(zip(self.0, rhs.0, |a, b| flag(a > b)))
    }
    #[inline(always)]
    fn cmp_ge(self, rhs: Self) -> LaneMask<N> {
        LaneMask(zip(self.0, rhs.0, |a, b| flag(a >= b)))
    }
    // The inherent operations (one packed instruction each).
    #[inline(always)]
    fn cmp_le(self, rhs: Self) -> LaneMask<N> {
        Lanes::cmp_le(self, rhs)
    }
    #[inline(always)]
    fn cmp_eq(self, rhs: Self) -> LaneMask<N> {
        Lanes::cmp_eq(self, rhs)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Lanes::abs(self)
    }
    #[inline(always)]
    fn peak(self, x: Self) -> Self {
        Lanes::peak(self, x)
    }
    #[inline(always)]
    fn acc_lt(a: Self, b: Self) -> LaneMask<N> {
        a.cmp_lt(b)
    }
    #[inline(always)]
    fn acc_gt(a: Self, b: Self) -> LaneMask<N> {
        a.cmp_gt(b)
    }
    #[inline(always)]
    fn select(m: LaneMask<N>, a: Self, b: Self) -> Self {
        let mut out = b.0;
        for ((o, a), m) in out.iter_mut().zip(a.0.iter()).zip(m.0.iter()) {
            *o = if *m != 0 { *a } else { *o };
        }
        Self(out)
    }
    #[inline(always)]
    fn pick<V: Copy>(_: LaneMask<N>, _: &V, _: &V, lanewise: V) -> V {
        lanewise
    }
    #[inline(always)]
    fn select_integral(m: LaneMask<N>, a: Self, b: Self) -> Self {
        Self::select(m, a, b)
    }
    #[inline(always)]
    fn all(m: LaneMask<N>) -> bool {
        m.0.iter().all(|&m| m != 0)
    }
    // each lane's count is the scalar's
    type Count = LaneCounts<N>;
    #[inline(always)]
    fn count_while(count: LaneCounts<N>, m: LaneMask<N>) -> LaneCounts<N> {
        LaneCounts(zip(count.0, m.0, |c, m| f64::count_while(c, m != 0)))
    }
    #[inline(always)]
    fn count_above(count: LaneCounts<N>, limit: LaneCounts<N>) -> LaneMask<N> {
        LaneMask(zip(count.0, limit.0, |c, l| flag(f64::count_above(c, l))))
    }
}

/// `[f(each[0]), ...]`, or `None` if `f` refuses any: `N` configs'
/// parts, each present, to gather into lanes.
pub fn all_of<A, R: Copy, const N: usize>(
    each: &[A; N],
    f: impl Fn(&A) -> Option<R>,
) -> Option<[R; N]> {
    let mut out = [f(each.first()?)?; N];
    for (o, a) in out.iter_mut().zip(each) {
        *o = f(a)?;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane operation against the `f64` one on values that include
    /// the edge cases (signed zeros, infinities, NaN), bit for bit.
    #[test]
    fn each_lane_is_the_f64_operation() {
        let values = [
            0.0,
            -0.0,
            1.5,
            -2.25,
            1e300,
            -1e-300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for &x in &values {
            for &y in &values {
                for &z in &values {
                    let l = |v: f64| Lanes([v, y, z, x]);
                    let (a, b, c) = (l(x), l(y), l(z));
                    let check = |lanes: Lanes<4>, f: &dyn Fn(f64, f64, f64) -> f64| {
                        for (l, got) in lanes.0.iter().enumerate() {
                            let want = f(a.0[l], b.0[l], c.0[l]);
                            assert!(same(*got, want), "{x} {y} {z}: {got} vs {want}");
                        }
                    };
                    check(a + b, &|p, q, _| p + q);
                    check(a - b, &|p, q, _| p - q);
                    check(a * b, &|p, q, _| p * q);
                    check(-a, &|p, _, _| -p);
                    check(a.abs(), &|p, _, _| magnitude(p));
                    check(a.peak(b), &|p, q, _| if q > p { q } else { p });
                    // clamp_to requires lo <= hi
                    let (lo, hi_) = (Lanes::splat(y), Lanes::splat(z));
                    if y <= z {
                        let got = a.clamp_to(lo, hi_);
                        for (g, p) in got.0.iter().zip(a.0) {
                            assert!(same(*g, p.clamp_to(y, z)));
                        }
                    }
                    let hi = Lanes::splat(magnitude(y));
                    let wide = Lanes([x, y, z, x]);
                    let clamped = Lanes::clamp_acc(wide, hi);
                    for (got, v) in clamped.0.iter().zip(wide.0) {
                        assert!(same(*got, f64::clamp_acc(v, magnitude(y))));
                    }
                    let m = a.cmp_gt(b);
                    let picked = Lanes::select(m, a, c);
                    for (l, got) in picked.0.iter().enumerate() {
                        let (p, q, r) = (a.0[l], b.0[l], c.0[l]);
                        assert!(same(*got, if p > q { p } else { r }));
                        assert_eq!(m.get(l), p > q);
                        assert_eq!(a.cmp_lt(b).get(l), p < q);
                        assert_eq!(a.cmp_ge(b).get(l), p >= q);
                        assert_eq!(a.cmp_le(b).get(l), p <= q);
                        assert_eq!(a.cmp_eq(b).get(l), p == q);
                        assert_eq!(
                            Lanes::acc_within(a, hi).get(l),
                            f64::acc_within(p, magnitude(y))
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn masks_combine_lane_by_lane() {
        let a = LaneMask::new([true, true, false, false]);
        let b = LaneMask::new([true, false, true, false]);
        assert_eq!((a & b).flags(), [true, false, false, false]);
        assert_eq!((a | b).flags(), [true, true, true, false]);
        assert_eq!((!a).flags(), [false, false, true, true]);
        assert_eq!((a | b).bits(), 0b0111);
        assert!((a | b).get(2) && !(a | b).get(3) && !a.get(4));
        assert!(Lanes::<4>::all(LaneMask::new([true; 4])));
        assert!(!Lanes::<4>::all(a));
    }
}
