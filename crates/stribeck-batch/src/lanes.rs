//! Packed `f64` lanes for the kernel, through `pulp`'s AVX2 token (safe
//! wrappers of `core::arch`; the token exists only once the CPU is known to
//! have AVX2, checked at run time).
//!
//! [`X`] holds one value per motor of a quad of a group (one `__m256d`),
//! [`XM`] one flag per motor (all bits set or clear, as a packed compare
//! leaves it). Each operation is the IEEE operation of the scalar code, lane
//! by lane: `vaddpd`/`vsubpd`/`vmulpd` (never an FMA), compares with the
//! ordered, quiet predicates of Rust's `<`, `<=`, `>`, `>=`, `==` (false on
//! NaN), `vblendvpd` for `if m { a } else { b }`, sign-bit masks for `abs` and
//! unary minus. Nothing is reordered within a lane.

use core::arch::x86_64::{__m256d, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ};
use core::ops::{Add, BitAnd, BitOr, Mul, Neg, Not, Sub};

use pulp::bytemuck;
use pulp::x86::V3;

pub(crate) use crate::kernel::{RegisterValues, MOTORS_PER_REGISTER};

type Raw = __m256d;

/// One `f64` per lane, in registers.
#[derive(Clone, Copy, Debug)]
pub(crate) struct X {
    k: V3,
    v: Raw,
}

/// One flag per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct XM {
    k: V3,
    v: Raw,
}

/// Loads and constants (the token makes them).
pub(crate) trait Load {
    /// The lanes of `a`.
    fn load(self, a: &RegisterValues) -> X;
    /// `v` in every lane.
    fn splat(self, v: f64) -> X;
    /// `b` in every lane.
    fn flag(self, b: bool) -> XM;
}

impl Load for V3 {
    #[inline(always)]
    fn load(self, a: &RegisterValues) -> X {
        X {
            k: self,
            v: bytemuck::cast(*a),
        }
    }

    #[inline(always)]
    fn splat(self, v: f64) -> X {
        X {
            k: self,
            v: self.avx._mm256_set1_pd(v),
        }
    }

    #[inline(always)]
    fn flag(self, b: bool) -> XM {
        let bits: [i64; MOTORS_PER_REGISTER] = [-i64::from(b); MOTORS_PER_REGISTER];
        XM {
            k: self,
            v: bytemuck::cast(bits),
        }
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for X {
            type Output = X;
            #[inline(always)]
            fn $method(self, rhs: X) -> X {
                let avx = self.k.avx;
                X {
                    k: self.k,
                    v: avx.$intrinsic(self.v, rhs.v),
                }
            }
        }
    };
}

binary!(Add, add, _mm256_add_pd);
binary!(Sub, sub, _mm256_sub_pd);
binary!(Mul, mul, _mm256_mul_pd);

impl Neg for X {
    type Output = X;
    /// Flips the sign bit, as Rust's unary minus does.
    #[inline(always)]
    fn neg(self) -> X {
        let sign = self.k.splat(-0.0);
        let avx = self.k.avx;
        X {
            k: self.k,
            v: avx._mm256_xor_pd(self.v, sign.v),
        }
    }
}

macro_rules! compare {
    ($($method:ident $predicate:ident),*) => {
        $(
            #[inline(always)]
            pub(crate) fn $method(self, rhs: X) -> XM {
                let avx = self.k.avx;
                XM {
                    k: self.k,
                    v: avx._mm256_cmp_pd::<$predicate>(self.v, rhs.v),
                }
            }
        )*
    };
}

impl X {
    /// The lanes back in memory.
    #[inline(always)]
    pub(crate) fn get(self) -> RegisterValues {
        bytemuck::cast(self.v)
    }

    /// `|x|`: clears the sign bit, as `f64::abs` does.
    #[inline(always)]
    pub(crate) fn abs(self) -> X {
        let magnitude = self
            .k
            .load(&[f64::from_bits(!(1u64 << 63)); MOTORS_PER_REGISTER]);
        let avx = self.k.avx;
        X {
            k: self.k,
            v: avx._mm256_and_pd(self.v, magnitude.v),
        }
    }

    /// `if m { a } else { b }` per lane.
    #[inline(always)]
    pub(crate) fn select(m: XM, a: X, b: X) -> X {
        let avx = m.k.avx;
        X {
            k: m.k,
            v: avx._mm256_blendv_pd(b.v, a.v, m.v),
        }
    }

    /// [`crate::metrics::peak`] per lane, `if x > self { x } else { self }`:
    /// exactly `vmaxpd(x, self)` (it returns its second operand unless the
    /// first is greater: on equality, a signed zero or a NaN too).
    #[inline(always)]
    pub(crate) fn peak(self, x: X) -> X {
        X {
            k: self.k,
            v: self.k.avx._mm256_max_pd(x.v, self.v),
        }
    }

    compare!(le _CMP_LE_OQ, gt _CMP_GT_OQ, ge _CMP_GE_OQ, eq _CMP_EQ_OQ);
}

macro_rules! logic {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for XM {
            type Output = XM;
            #[inline(always)]
            fn $method(self, rhs: XM) -> XM {
                let avx = self.k.avx;
                XM {
                    k: self.k,
                    v: avx.$intrinsic(self.v, rhs.v),
                }
            }
        }
    };
}

logic!(BitAnd, bitand, _mm256_and_pd);
logic!(BitOr, bitor, _mm256_or_pd);

impl Not for XM {
    type Output = XM;
    #[inline(always)]
    fn not(self) -> XM {
        let all = self.k.flag(true);
        let avx = self.k.avx;
        XM {
            k: self.k,
            v: avx._mm256_xor_pd(self.v, all.v),
        }
    }
}

impl XM {
    /// The lanes set, as bits (lane `l` is bit `l`).
    #[inline(always)]
    pub(crate) fn bits(self) -> u32 {
        let avx = self.k.avx;
        avx._mm256_movemask_pd(self.v) as u32
    }
}
