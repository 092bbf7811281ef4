//! The backend trait: every algorithm in the crate is written once over [`Scalar`].
//!
//! Two implementations: `f32` (always) and `fixed::types::I16F16` (feature `fixed`). Each
//! method is a thin wrapper over a primitive in [`crate::arith`]; operations that can saturate
//! take a counter and add 1 to it each time they clamp (f32 never counts: it overflows to
//! infinity instead, which the planner detects and reports as an error).

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    #[cfg(feature = "fixed")]
    impl Sealed for fixed::types::I16F16 {}
}

/// Adds one saturation to `count` when `hit` (never wraps).
#[cfg(feature = "fixed")]
#[inline]
pub(crate) fn count(count: &mut u32, hit: bool) {
    if hit {
        *count = count.saturating_add(1);
    }
}

/// Number type of a planner backend (sealed: `f32`, and `I16F16` with feature `fixed`).
pub trait Scalar:
    Copy + PartialOrd + core::fmt::Debug + sealed::Sealed + crate::kernels::vi_ops::ViOps
{
    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;
    /// Convolution accumulator (f32 for f32, exact i64 sum for Q16.16).
    type Acc: Copy + Default + From<Self::Narrow>;
    /// Per-channel convolution scale in the form the backend applies it.
    type Scale: Copy;
    /// Empty accumulator.
    const ACC_ZERO: Self::Acc;
    /// Short backend name for reports.
    const NAME: &'static str;
    /// True when convolution sums are exact integers (Q16.16: i64, or i32 under
    /// [`Scalar::NARROW_LIMIT`]), so any order of the taps gives the same sum; false for f32,
    /// whose contract fixes the order ci, ky, kx.
    const EXACT_SUMS: bool;

    /// Converts a finite f32 (model parameters, map inputs, tolerances).
    fn from_f32(x: f32, sat: &mut u32) -> Self;
    /// Converts to f32 (for reports and tests; the planner never converts back).
    fn to_f32(self) -> f32;
    /// Addition.
    fn add(self, rhs: Self, sat: &mut u32) -> Self;
    /// Subtraction.
    fn sub(self, rhs: Self, sat: &mut u32) -> Self;
    /// Multiplication.
    fn mul(self, rhs: Self, sat: &mut u32) -> Self;
    /// Division by a positive divisor.
    fn div(self, rhs: Self, sat: &mut u32) -> Self;
    /// How the soft backup forms `d` for an action with `Q = lr + w` (`lr = l_a R(s)`,
    /// `w = gamma V(s + d_a)`) under the max `m` (crate docs, contract v3): `true` (f32)
    /// `w - (m - lr)`, which the fast kernel gets with one subtraction per action after one
    /// per group; `false` (Q16.16) `Q - m`, the same integer when nothing saturates.
    const SOFT_D_FROM_W: bool;
    /// The soft backup's exp (f32: [`crate::arith::exp_f32_scaled`], of an argument already
    /// in the scaled domain of [`Scalar::soft_scale`]; Q16.16: [`crate::arith::exp_q16`]).
    fn exp(self, sat: &mut u32) -> Self;
    /// The factor `C` by which the soft backup's values are scaled for the whole value
    /// iteration (crate docs, contract v4): f32 `beta * 12102203` (one f32 product), so that
    /// the exp's `beta * d * log2(e) * 2^23` is the scaled `d` itself; `None` for Q16.16,
    /// which runs in reward units.
    fn soft_scale(beta: Self) -> Option<Self>;
    /// `|self - rhs|` (for the early-stop test).
    fn abs_diff(self, rhs: Self, sat: &mut u32) -> Self;
    /// ReLU: `self` if `self > 0`, else zero.
    fn relu(self) -> Self;
    /// False for f32 infinities and NaN; always true for Q16.16.
    fn is_finite(self) -> bool;
    /// `acc + w * x` with the backend's accumulation rule.
    fn mac(acc: Self::Acc, w: i8, x: Self) -> Self::Acc;
    /// A cheaper convolution accumulator that gives the same sums where
    /// [`Scalar::NARROW_LIMIT`] allows: i32 for Q16.16, f32 itself for f32.
    type Narrow: Copy + Default;
    /// `Some(L)`: narrow sums equal [`Scalar::mac`]'s whenever `sum |w| * max |x|` (x as
    /// its magnitude, Q16.16 bits) is at most L; `None`: always (f32).
    const NARROW_LIMIT: Option<u64>;
    /// `acc + w * x` in the narrow accumulator (exact under the limit; `Acc::from` widens).
    fn mac_narrow(acc: Self::Narrow, w: i8, x: Self) -> Self::Narrow;
    /// Converts a validated scale (finite, > 0).
    fn scale_from_f32(s: f32, sat: &mut u32) -> Self::Scale;
    /// Applies the scale to an accumulator and adds the bias.
    fn finish(acc: Self::Acc, scale: Self::Scale, bias: Self, sat: &mut u32) -> Self;
}

impl Scalar for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    type Acc = f32;
    type Scale = f32;
    const ACC_ZERO: f32 = 0.0;
    const NAME: &'static str = "f32";
    const EXACT_SUMS: bool = false;
    const SOFT_D_FROM_W: bool = true;

    #[inline]
    fn from_f32(x: f32, _sat: &mut u32) -> Self {
        x
    }
    #[inline]
    fn to_f32(self) -> f32 {
        self
    }
    #[inline]
    fn add(self, rhs: Self, _sat: &mut u32) -> Self {
        self + rhs
    }
    #[inline]
    fn sub(self, rhs: Self, _sat: &mut u32) -> Self {
        self - rhs
    }
    #[inline]
    fn mul(self, rhs: Self, _sat: &mut u32) -> Self {
        self * rhs
    }
    #[inline]
    fn div(self, rhs: Self, _sat: &mut u32) -> Self {
        self / rhs
    }
    #[inline]
    fn exp(self, _sat: &mut u32) -> Self {
        crate::arith::exp_f32_scaled(self)
    }
    #[inline]
    fn soft_scale(beta: Self) -> Option<Self> {
        Some(beta * crate::arith::EXP_F32_SCALE)
    }
    #[inline]
    fn abs_diff(self, rhs: Self, _sat: &mut u32) -> Self {
        let d = self - rhs;
        if d < 0.0 {
            -d
        } else {
            d
        }
    }
    #[inline]
    fn relu(self) -> Self {
        crate::arith::relu_f32(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline]
    fn mac(acc: f32, w: i8, x: f32) -> f32 {
        acc + f32::from(w) * x
    }
    type Narrow = f32;
    const NARROW_LIMIT: Option<u64> = None;
    #[inline]
    fn mac_narrow(acc: f32, w: i8, x: f32) -> f32 {
        Self::mac(acc, w, x)
    }
    #[inline]
    fn scale_from_f32(s: f32, _sat: &mut u32) -> f32 {
        s
    }
    #[inline]
    fn finish(acc: f32, scale: f32, bias: f32, _sat: &mut u32) -> f32 {
        crate::arith::apply_scale_f32(acc, scale, bias)
    }
}

#[cfg(feature = "fixed")]
mod q16 {
    use super::{count, Scalar};
    use crate::arith;
    use fixed::types::I16F16;

    #[inline]
    fn wrap((v, hit): (i32, bool), sat: &mut u32) -> I16F16 {
        count(sat, hit);
        I16F16::from_bits(v)
    }

    impl Scalar for I16F16 {
        const ZERO: Self = I16F16::ZERO;
        const ONE: Self = I16F16::ONE;
        type Acc = i64;
        type Scale = i64;
        const ACC_ZERO: i64 = 0;
        const NAME: &'static str = "q16.16";
        const EXACT_SUMS: bool = true;
        const SOFT_D_FROM_W: bool = false;

        #[inline]
        fn from_f32(x: f32, sat: &mut u32) -> Self {
            wrap(arith::f32_to_q16(x), sat)
        }
        #[inline]
        fn to_f32(self) -> f32 {
            arith::q16_to_f32(self.to_bits())
        }
        #[inline]
        fn add(self, rhs: Self, sat: &mut u32) -> Self {
            wrap(arith::add_q16(self.to_bits(), rhs.to_bits()), sat)
        }
        #[inline]
        fn sub(self, rhs: Self, sat: &mut u32) -> Self {
            wrap(arith::sub_q16(self.to_bits(), rhs.to_bits()), sat)
        }
        #[inline]
        fn mul(self, rhs: Self, sat: &mut u32) -> Self {
            wrap(arith::mul_q16(self.to_bits(), rhs.to_bits()), sat)
        }
        #[inline]
        fn div(self, rhs: Self, sat: &mut u32) -> Self {
            wrap(arith::div_q16(self.to_bits(), rhs.to_bits()), sat)
        }
        #[inline]
        fn exp(self, sat: &mut u32) -> Self {
            wrap(arith::exp_q16(self.to_bits()), sat)
        }
        #[inline]
        fn soft_scale(_beta: Self) -> Option<Self> {
            None
        }
        #[inline]
        fn abs_diff(self, rhs: Self, sat: &mut u32) -> Self {
            let d = i64::from(self.to_bits()) - i64::from(rhs.to_bits());
            let d = d.unsigned_abs();
            let hit = d > i32::MAX as u64;
            count(sat, hit);
            I16F16::from_bits(if hit { i32::MAX } else { d as i32 })
        }
        #[inline]
        fn relu(self) -> Self {
            if self.to_bits() > 0 {
                self
            } else {
                I16F16::ZERO
            }
        }
        #[inline]
        fn is_finite(self) -> bool {
            true
        }
        #[inline]
        fn mac(acc: i64, w: i8, x: Self) -> i64 {
            // Exact: |w * x| < 2^38 and at most 32 * 49 terms are summed.
            acc + i64::from(w) * i64::from(x.to_bits())
        }
        type Narrow = i32;
        /// Every partial sum is bounded by `sum |w| * max |x|`: within i32, the i32 sum is the
        /// exact integer sum, as the i64 one is.
        const NARROW_LIMIT: Option<u64> = Some(i32::MAX as u64);
        #[inline]
        fn mac_narrow(acc: i32, w: i8, x: Self) -> i32 {
            acc.wrapping_add(i32::from(w).wrapping_mul(x.to_bits()))
        }
        #[inline]
        fn scale_from_f32(s: f32, sat: &mut u32) -> i64 {
            let (v, hit) = arith::scale_to_q32(s);
            count(sat, hit);
            v
        }
        #[inline]
        fn finish(acc: i64, scale: i64, bias: Self, sat: &mut u32) -> Self {
            let scaled = wrap(arith::apply_scale_q16(acc, scale), sat);
            scaled.add(bias, sat)
        }
    }
}
