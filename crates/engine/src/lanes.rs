//! Lane types: the numbers the contact law ([`crate::contact`]) is written in. The law is
//! generic over [`Lanes`], so one definition serves every pair loop of [`crate::force`]:
//! * `f64`, one contact (the scalar loop), masks `bool`;
//! * [`F64x4`], four contacts in a 256-bit AVX2 vector, masks [`M4`] (a vector of all-ones or
//!   all-zeros lanes);
//! * [`F64x8`], eight contacts in a 512-bit AVX-512 vector, masks [`M8`] (a mask register).
//!
//! This module owns the arithmetic of one lane and nothing else: each operation is one IEEE
//! operation rounded once (`fma` a b + c, `fnma` c - a b and `fms` a b - c fused, exact negation
//! and absolute value, correctly rounded square root and division), the same in every width,
//! so a law written once in these operations gives the same bits in every kernel. Loading,
//! packing, transposing and storing lanes is the kernels' job (`force.rs`).
//!
//! The vector types hold a raw vector of their width and exist only where the CPU has its
//! instructions: [`Lanes::splat`] is `unsafe` (the caller promises the instruction set), and the
//! kernels wrap vectors they have loaded with the instructions themselves. The methods are
//! `#[inline(always)]` and called from `#[target_feature]` functions, so they compile to the
//! single instructions of that function's target.

use std::ops::{Add, BitAnd, Div, Mul, Sub};

/// A lane mask: which lanes a comparison selected.
pub trait Mask: Copy + std::fmt::Debug + BitAnd<Output = Self> {
    /// The lanes of `self` that are not in `other` (`self & !other`).
    fn and_not(self, other: Self) -> Self;
    /// Is any lane set?
    fn any(self) -> bool;
}

/// One lane width of f64 arithmetic (see the module doc).
pub trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    type Mask: Mask;
    /// `x` in every lane.
    ///
    /// # Safety
    /// The CPU must have the width's instructions (AVX2 and FMA for [`F64x4`], AVX-512F for
    /// [`F64x8`]; nothing for `f64`).
    unsafe fn splat(x: f64) -> Self;
    /// self b + c, rounded once.
    fn fma(self, b: Self, c: Self) -> Self;
    /// c - self b, rounded once (the same value as fma(-self, b, c)).
    fn fnma(self, b: Self, c: Self) -> Self;
    /// self b - c, rounded once.
    fn fms(self, b: Self, c: Self) -> Self;
    fn sqrt(self) -> Self;
    /// |self|: the sign bit cleared.
    fn abs(self) -> Self;
    /// Lanes where self > b (false where either is NaN).
    fn gt(self, b: Self) -> Self::Mask;
    /// Lanes where self < b (false where either is NaN).
    fn lt(self, b: Self) -> Self::Mask;
    /// `if_true` in the lanes of `m`, `if_false` in the others.
    fn select(m: Self::Mask, if_true: Self, if_false: Self) -> Self;
    /// [`Lanes::select`] on each component of a 3-vector.
    #[inline(always)]
    fn select_3(m: Self::Mask, if_true: [Self; 3], if_false: [Self; 3]) -> [Self; 3] {
        [
            Self::select(m, if_true[0], if_false[0]),
            Self::select(m, if_true[1], if_false[1]),
            Self::select(m, if_true[2], if_false[2]),
        ]
    }
}

/// A 3-vector of lanes (component-major: x of every lane, then y, then z).
pub type L3<L> = [L; 3];

impl Mask for bool {
    #[inline(always)]
    fn and_not(self, other: bool) -> bool {
        self & !other
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
}

/// The scalar lane: `mul_add` is the fused multiply-add (an FMA instruction in the loops built
/// with FMA, the correctly rounded library call elsewhere: the same value).
impl Lanes for f64 {
    type Mask = bool;
    #[inline(always)]
    unsafe fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn fma(self, b: f64, c: f64) -> f64 {
        self.mul_add(b, c)
    }
    #[inline(always)]
    fn fnma(self, b: f64, c: f64) -> f64 {
        (-self).mul_add(b, c)
    }
    #[inline(always)]
    fn fms(self, b: f64, c: f64) -> f64 {
        self.mul_add(b, -c)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn gt(self, b: f64) -> bool {
        self > b
    }
    #[inline(always)]
    fn lt(self, b: f64) -> bool {
        self < b
    }
    #[inline(always)]
    fn select(m: bool, if_true: f64, if_false: f64) -> f64 {
        if m {
            if_true
        } else {
            if_false
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub use x86::{F64x4, F64x8, M4, M8};

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Lanes, Mask};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, Div, Mul, Sub};

    /// Four f64 lanes in an AVX2 register.
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct F64x4(pub __m256d);

    /// A mask of four lanes: each lane all ones (set) or all zeros.
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct M4(pub __m256d);

    /// Eight f64 lanes in an AVX-512 register.
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct F64x8(pub __m512d);

    /// A mask of eight lanes in a mask register: bit l for lane l.
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct M8(pub __mmask8);

    macro_rules! arrays {
        ($t:ident, $raw:ty) => {
            impl $t {
                /// Three raw vectors (the components of a 3-vector) as lanes.
                #[inline(always)]
                pub fn wrap3(v: [$raw; 3]) -> [$t; 3] {
                    [$t(v[0]), $t(v[1]), $t(v[2])]
                }
                /// A 3-vector of lanes as three raw vectors.
                #[inline(always)]
                pub fn raw3(v: [$t; 3]) -> [$raw; 3] {
                    [v[0].0, v[1].0, v[2].0]
                }
            }
        };
    }
    arrays!(F64x4, __m256d);
    arrays!(F64x8, __m512d);

    impl M4 {
        /// Bit l set for each set lane l.
        #[inline(always)]
        pub fn bits(self) -> u32 {
            // SAFETY: an M4 exists only where the CPU has AVX2 (module doc)
            unsafe { _mm256_movemask_pd(self.0) as u32 }
        }
    }

    impl M8 {
        /// Bit l set for each set lane l.
        #[inline(always)]
        pub fn bits(self) -> u32 {
            u32::from(self.0)
        }
    }

    // SAFETY (every `unsafe` block below): a value of these types exists only where the CPU
    // has its width's instructions (module doc), so the instructions are available.
    macro_rules! binop {
        ($t:ident, $tr:ident, $f:ident, $op:ident) => {
            impl $tr for $t {
                type Output = $t;
                #[inline(always)]
                fn $f(self, b: $t) -> $t {
                    $t(unsafe { $op(self.0, b.0) })
                }
            }
        };
    }
    binop!(F64x4, Add, add, _mm256_add_pd);
    binop!(F64x4, Sub, sub, _mm256_sub_pd);
    binop!(F64x4, Mul, mul, _mm256_mul_pd);
    binop!(F64x4, Div, div, _mm256_div_pd);
    binop!(F64x8, Add, add, _mm512_add_pd);
    binop!(F64x8, Sub, sub, _mm512_sub_pd);
    binop!(F64x8, Mul, mul, _mm512_mul_pd);
    binop!(F64x8, Div, div, _mm512_div_pd);

    impl BitAnd for M4 {
        type Output = M4;
        #[inline(always)]
        fn bitand(self, b: M4) -> M4 {
            M4(unsafe { _mm256_and_pd(self.0, b.0) })
        }
    }
    impl Mask for M4 {
        #[inline(always)]
        fn and_not(self, other: M4) -> M4 {
            M4(unsafe { _mm256_andnot_pd(other.0, self.0) })
        }
        #[inline(always)]
        fn any(self) -> bool {
            self.bits() != 0
        }
    }

    impl BitAnd for M8 {
        type Output = M8;
        #[inline(always)]
        fn bitand(self, b: M8) -> M8 {
            M8(self.0 & b.0)
        }
    }
    impl Mask for M8 {
        #[inline(always)]
        fn and_not(self, other: M8) -> M8 {
            M8(self.0 & !other.0)
        }
        #[inline(always)]
        fn any(self) -> bool {
            self.0 != 0
        }
    }

    impl Lanes for F64x4 {
        type Mask = M4;
        #[inline(always)]
        unsafe fn splat(x: f64) -> F64x4 {
            F64x4(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn fma(self, b: F64x4, c: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_fmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn fnma(self, b: F64x4, c: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_fnmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn fms(self, b: F64x4, c: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_fmsub_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> F64x4 {
            F64x4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> F64x4 {
            F64x4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn gt(self, b: F64x4) -> M4 {
            M4(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, b.0) })
        }
        #[inline(always)]
        fn lt(self, b: F64x4) -> M4 {
            M4(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, b.0) })
        }
        #[inline(always)]
        fn select(m: M4, if_true: F64x4, if_false: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_blendv_pd(if_false.0, if_true.0, m.0) })
        }
    }

    impl Lanes for F64x8 {
        type Mask = M8;
        #[inline(always)]
        unsafe fn splat(x: f64) -> F64x8 {
            F64x8(unsafe { _mm512_set1_pd(x) })
        }
        #[inline(always)]
        fn fma(self, b: F64x8, c: F64x8) -> F64x8 {
            F64x8(unsafe { _mm512_fmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn fnma(self, b: F64x8, c: F64x8) -> F64x8 {
            F64x8(unsafe { _mm512_fnmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn fms(self, b: F64x8, c: F64x8) -> F64x8 {
            F64x8(unsafe { _mm512_fmsub_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> F64x8 {
            F64x8(unsafe { _mm512_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> F64x8 {
            F64x8(unsafe {
                _mm512_castsi512_pd(_mm512_andnot_si512(
                    _mm512_castpd_si512(_mm512_set1_pd(-0.0)),
                    _mm512_castpd_si512(self.0),
                ))
            })
        }
        #[inline(always)]
        fn gt(self, b: F64x8) -> M8 {
            M8(unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, b.0) })
        }
        #[inline(always)]
        fn lt(self, b: F64x8) -> M8 {
            M8(unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, b.0) })
        }
        #[inline(always)]
        fn select(m: M8, if_true: F64x8, if_false: F64x8) -> F64x8 {
            F64x8(unsafe { _mm512_mask_blend_pd(m.0, if_false.0, if_true.0) })
        }
    }
}
