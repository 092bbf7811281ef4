//! Backend operations of the fast value-iteration kernels: the same primitives as
//! [`crate::Scalar`], without saturation counting. The f32 ones are the Scalar ones; the Q16.16
//! ones are exact only while nothing saturates, which [`ViOps::sweep_is_unsaturated`]
//! guarantees before a fast sweep runs (else the reference sweep runs and counts).

/// Fast-kernel primitives (sealed through [`Scalar`]; implemented for f32 and Q16.16).
pub trait ViOps: Copy + PartialOrd {
    /// True for f32: `+0` and `-0` compare equal but differ in bits, so a reordered max
    /// must recheck zero results.
    const SIGNED_ZERO: bool;
    /// `self + rhs`.
    fn add_u(self, rhs: Self) -> Self;
    /// `self - rhs`.
    fn sub_u(self, rhs: Self) -> Self;
    /// `self * rhs`.
    fn mul_u(self, rhs: Self) -> Self;
    /// `l * r` for a step weight `l`, the cheapest exact way (Q16.16: `r` itself when `l` is 1).
    fn step_times(l: Self, r: Self) -> Self;
    /// The backend's exp for `self <= 0`.
    fn exp_nonpos(self) -> Self;
    /// `self / se` for `self <= 0` and `se >= 1` (the soft backup's division).
    fn div_nonpos(self, se: Self) -> Self;
    /// `self == 0` (either sign).
    fn is_zero(self) -> bool;
    /// Same bit pattern (f32: `-0` differs from `+0`).
    fn same_bits(self, other: Self) -> bool;
    /// `acc` turned non-finite when `v` is (f32: `acc + (v - v)`; Q16.16: `acc`).
    fn finite_acc(acc: Self, v: Self) -> Self;
    /// Magnitude bound as an integer (Q16.16: `|bits|`; f32: 0, unused).
    fn magnitude(self) -> u64;
    /// True when, with |l_a R(s)| <= `lr_max` and |gamma V_n(s)| <= `w_max`, no primitive
    /// of a sweep (and of the policy and the early-stop difference) can saturate.
    fn sweep_is_unsaturated(lr_max: u64, w_max: u64, beta: Self) -> bool;
}

impl ViOps for f32 {
    const SIGNED_ZERO: bool = true;
    #[inline(always)]
    fn add_u(self, rhs: Self) -> Self {
        self + rhs
    }
    #[inline(always)]
    fn sub_u(self, rhs: Self) -> Self {
        self - rhs
    }
    #[inline(always)]
    fn mul_u(self, rhs: Self) -> Self {
        self * rhs
    }
    #[inline(always)]
    fn step_times(l: Self, r: Self) -> Self {
        l * r
    }
    #[inline(always)]
    fn exp_nonpos(self) -> Self {
        crate::arith::exp_f32(self)
    }
    #[inline(always)]
    fn div_nonpos(self, se: Self) -> Self {
        self / se
    }
    #[inline(always)]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline(always)]
    fn same_bits(self, other: Self) -> bool {
        self.to_bits() == other.to_bits()
    }
    #[inline(always)]
    #[allow(clippy::eq_op)] // v - v is 0 for finite v and NaN otherwise: the point
    fn finite_acc(acc: Self, v: Self) -> Self {
        acc + (v - v)
    }
    #[inline(always)]
    fn magnitude(self) -> u64 {
        0
    }
    #[inline(always)]
    fn sweep_is_unsaturated(_lr_max: u64, _w_max: u64, _beta: Self) -> bool {
        true
    }
}

#[cfg(feature = "fixed")]
mod q16 {
    use super::ViOps;
    use crate::kernels::vi_exp::{div_q16_nonpos, exp_q16_nonpos};
    use fixed::types::I16F16;

    impl ViOps for I16F16 {
        const SIGNED_ZERO: bool = false;
        #[inline(always)]
        fn add_u(self, rhs: Self) -> Self {
            I16F16::from_bits(self.to_bits().wrapping_add(rhs.to_bits()))
        }
        #[inline(always)]
        fn sub_u(self, rhs: Self) -> Self {
            I16F16::from_bits(self.to_bits().wrapping_sub(rhs.to_bits()))
        }
        #[inline(always)]
        fn mul_u(self, rhs: Self) -> Self {
            // mul_q16 without the clamp: (a * b + 2^15) >> 16 on the exact product.
            let p = i64::from(self.to_bits()) * i64::from(rhs.to_bits());
            I16F16::from_bits(((p + (1 << 15)) >> 16) as i32)
        }
        #[inline(always)]
        fn step_times(l: Self, r: Self) -> Self {
            // mul_q16(1.0, r) == r exactly.
            if l == I16F16::ONE {
                r
            } else {
                l.mul_u(r)
            }
        }
        #[inline(always)]
        fn exp_nonpos(self) -> Self {
            I16F16::from_bits(exp_q16_nonpos(self.to_bits()))
        }
        #[inline(always)]
        fn div_nonpos(self, se: Self) -> Self {
            I16F16::from_bits(div_q16_nonpos(self.to_bits(), se.to_bits()))
        }
        #[inline(always)]
        fn is_zero(self) -> bool {
            self.to_bits() == 0
        }
        #[inline(always)]
        fn same_bits(self, other: Self) -> bool {
            self.to_bits() == other.to_bits()
        }
        #[inline(always)]
        fn finite_acc(acc: Self, _v: Self) -> Self {
            acc
        }
        #[inline(always)]
        fn magnitude(self) -> u64 {
            u64::from(self.to_bits().unsigned_abs())
        }
        /// With A = lr_max + w_max bounding every |Q|: d = Q - m >= -2A; beta * d needs
        /// beta * 2A < 2^47; the soft sum of 9 terms in [d, 0] is >= -18A; V = m + sq/se is
        /// in [-19A, A] and |V_{n+1} - V_n| <= 20A. So 20A < 2^31 suffices.
        fn sweep_is_unsaturated(lr_max: u64, w_max: u64, beta: Self) -> bool {
            let a = lr_max + w_max;
            let beta = u64::from(beta.to_bits().unsigned_abs());
            20 * a < 1 << 31 && beta * 2 * a < 1 << 47
        }
    }
}
