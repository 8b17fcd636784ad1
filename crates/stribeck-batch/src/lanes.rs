//! `f64` lanes for the kernel: [`F`] holds one value per motor of a group,
//! [`M`] one flag per motor. Every operation is one scalar operation per lane
//! in a fixed-length loop, which LLVM unrolls and packs (SLP vectoriser) into
//! `vaddpd`, `vmulpd`, `vcmppd`, `vblendvpd`, ... (or their SSE2 forms):
//! the lanes are independent, so nothing is reordered within a lane.

use core::ops::{Add, BitAnd, BitOr, Mul, Neg, Not, Sub};

use crate::kernel::WIDTH;

/// One `f64` per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct F(pub(crate) [f64; WIDTH]);

/// One flag per lane: all bits set (-1) or none (0), the layout of a packed
/// compare's result, so that selects are blends on the sign bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct M(pub(crate) [i64; WIDTH]);

macro_rules! binary {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F {
            type Output = F;
            #[inline(always)]
            fn $method(self, rhs: F) -> F {
                let (a, b) = (self.0, rhs.0);
                F(core::array::from_fn(|l| a[l] $op b[l]))
            }
        }
    };
}

binary!(Add, add, +);
binary!(Sub, sub, -);
binary!(Mul, mul, *);

impl Neg for F {
    type Output = F;
    #[inline(always)]
    fn neg(self) -> F {
        let a = self.0;
        F(core::array::from_fn(|l| -a[l]))
    }
}

macro_rules! compare {
    ($($method:ident $op:tt),*) => {
        $(
            #[inline(always)]
            pub(crate) fn $method(self, rhs: F) -> M {
                let (a, b) = (self.0, rhs.0);
                M(core::array::from_fn(|l| -i64::from(a[l] $op b[l])))
            }
        )*
    };
}

impl F {
    /// The same value in every lane.
    #[inline(always)]
    pub(crate) fn splat(v: f64) -> F {
        F([v; WIDTH])
    }

    /// `f(l)` in lane `l`.
    #[inline(always)]
    pub(crate) fn from_fn(f: impl FnMut(usize) -> f64) -> F {
        F(core::array::from_fn(f))
    }

    /// `|x|`.
    #[inline(always)]
    pub(crate) fn abs(self) -> F {
        let a = self.0;
        F(core::array::from_fn(|l| a[l].abs()))
    }

    /// `f64::max` per lane.
    #[inline(always)]
    pub(crate) fn max(self, rhs: F) -> F {
        let (a, b) = (self.0, rhs.0);
        F(core::array::from_fn(|l| a[l].max(b[l])))
    }

    /// `if m { a } else { b }` per lane.
    #[inline(always)]
    pub(crate) fn select(m: M, a: F, b: F) -> F {
        let (m, a, b) = (m.0, a.0, b.0);
        F(core::array::from_fn(|l| if m[l] < 0 { a[l] } else { b[l] }))
    }

    /// `Scalar::clamp_to` for `f64`: two independent selects.
    #[inline(always)]
    pub(crate) fn clamp_to(self, lo: F, hi: F) -> F {
        let above = F::select(self.lt(lo), lo, self);
        F::select(above.gt(hi), hi, above)
    }

    compare!(lt <, le <=, gt >, ge >=, eq ==);
}

impl BitAnd for M {
    type Output = M;
    #[inline(always)]
    fn bitand(self, rhs: M) -> M {
        let (a, b) = (self.0, rhs.0);
        M(core::array::from_fn(|l| a[l] & b[l]))
    }
}

impl BitOr for M {
    type Output = M;
    #[inline(always)]
    fn bitor(self, rhs: M) -> M {
        let (a, b) = (self.0, rhs.0);
        M(core::array::from_fn(|l| a[l] | b[l]))
    }
}

impl Not for M {
    type Output = M;
    #[inline(always)]
    fn not(self) -> M {
        let a = self.0;
        M(core::array::from_fn(|l| !a[l]))
    }
}

impl M {
    /// Whether any lane is set.
    #[inline(always)]
    pub(crate) fn any(self) -> bool {
        self.0.iter().fold(0, |acc, &b| acc | b) != 0
    }

    /// Lane `l` set.
    #[inline(always)]
    pub(crate) fn get(self, l: usize) -> bool {
        self.0.get(l).is_some_and(|&m| m != 0)
    }
}
