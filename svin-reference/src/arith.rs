//! The two number systems of the contract, as the reference uses them.
//!
//! Each method is one operation of the contract, built from
//! [`svin_core::arith`] scalar primitives (f32: plain IEEE operations, one
//! rounding each, no fused multiply-add). Q16.16 operations count a
//! saturation every time a primitive reports it clamped.

use svin_core::arith;
use svin_golden::Backend;

/// Arithmetic of one backend.
pub trait Arith {
    /// A number (f32, or Q16.16 raw `i32` bits).
    type N: Copy + PartialOrd + std::fmt::Debug;
    /// Convolution accumulator.
    type Acc: Copy;
    /// Convolution scale in the form the backend applies it.
    type Scale: Copy;
    /// Which backend this is.
    const BACKEND: Backend;
    /// 0.
    fn zero() -> Self::N;
    /// 1 (the goal-layer value).
    fn one() -> Self::N;
    /// Converts a map value or model parameter.
    fn param(&mut self, x: f32) -> Self::N;
    /// Converts a convolution scale.
    fn scale(&mut self, s: f32) -> Self::Scale;
    /// Empty accumulator.
    fn acc_zero() -> Self::Acc;
    /// `acc + w * x`.
    fn mac(acc: Self::Acc, w: i8, x: Self::N) -> Self::Acc;
    /// Scale, then bias.
    fn finish(&mut self, acc: Self::Acc, scale: Self::Scale, bias: Self::N) -> Self::N;
    /// ReLU.
    fn relu(x: Self::N) -> Self::N;
    /// a + b.
    fn add(&mut self, a: Self::N, b: Self::N) -> Self::N;
    /// a - b.
    fn sub(&mut self, a: Self::N, b: Self::N) -> Self::N;
    /// a * b.
    fn mul(&mut self, a: Self::N, b: Self::N) -> Self::N;
    /// a / b (b > 0).
    fn div(&mut self, a: Self::N, b: Self::N) -> Self::N;
    /// The soft backup's e^x (f32: `svin_core::arith::exp_f32_scaled` of the scaled
    /// argument, contract v4).
    fn exp(&mut self, x: Self::N) -> Self::N;
    /// The scale of the soft backup's domain (contract v4): f32 `beta * log2(e) * 2^23`
    /// (the f32 `12102203`, one product), `None` for Q16.16 (reward units).
    fn soft_scale(&mut self, beta: Self::N) -> Option<Self::N>;
    /// The soft backup's `d` for `Q = lr + w` under the max `m`: `w - (m - lr)` when true
    /// (f32), `Q - m` when false (Q16.16).
    const SOFT_D_FROM_W: bool;
    /// False for f32 inf/NaN.
    fn is_finite(x: Self::N) -> bool;
    /// Raw 32 bits.
    fn bits(x: Self::N) -> u32;
    /// Saturations so far.
    fn saturations(&self) -> u32;
}

/// The f32 backend.
#[derive(Debug, Default, Clone, Copy)]
pub struct F32Arith;

impl Arith for F32Arith {
    type N = f32;
    const SOFT_D_FROM_W: bool = true;
    type Acc = f32;
    type Scale = f32;
    const BACKEND: Backend = Backend::F32;
    fn zero() -> f32 {
        0.0
    }
    fn one() -> f32 {
        1.0
    }
    fn param(&mut self, x: f32) -> f32 {
        x
    }
    fn scale(&mut self, s: f32) -> f32 {
        s
    }
    fn acc_zero() -> f32 {
        0.0
    }
    fn mac(acc: f32, w: i8, x: f32) -> f32 {
        let prod = f32::from(w) * x;
        acc + prod
    }
    fn finish(&mut self, acc: f32, scale: f32, bias: f32) -> f32 {
        arith::apply_scale_f32(acc, scale, bias)
    }
    fn relu(x: f32) -> f32 {
        arith::relu_f32(x)
    }
    fn add(&mut self, a: f32, b: f32) -> f32 {
        a + b
    }
    fn sub(&mut self, a: f32, b: f32) -> f32 {
        a - b
    }
    fn mul(&mut self, a: f32, b: f32) -> f32 {
        a * b
    }
    fn div(&mut self, a: f32, b: f32) -> f32 {
        a / b
    }
    fn exp(&mut self, x: f32) -> f32 {
        arith::exp_f32_scaled(x)
    }
    fn soft_scale(&mut self, beta: f32) -> Option<f32> {
        Some(beta * 12_102_203.0)
    }
    fn is_finite(x: f32) -> bool {
        x.is_finite()
    }
    fn bits(x: f32) -> u32 {
        x.to_bits()
    }
    fn saturations(&self) -> u32 {
        0
    }
}

/// The Q16.16 backend: numbers are raw `i32` bits (value = bits / 65536).
#[derive(Debug, Default, Clone, Copy)]
pub struct Q16Arith {
    /// Saturated operations so far.
    pub saturations: u32,
}

impl Q16Arith {
    fn count<T>(&mut self, (v, saturated): (T, bool)) -> T {
        if saturated {
            self.saturations = self.saturations.saturating_add(1);
        }
        v
    }
}

impl Arith for Q16Arith {
    type N = i32;
    const SOFT_D_FROM_W: bool = false;
    type Acc = i64;
    type Scale = i64;
    const BACKEND: Backend = Backend::Q16;
    fn zero() -> i32 {
        0
    }
    fn one() -> i32 {
        arith::Q16_ONE
    }
    fn param(&mut self, x: f32) -> i32 {
        self.count(arith::f32_to_q16(x))
    }
    fn scale(&mut self, s: f32) -> i64 {
        self.count(arith::scale_to_q32(s))
    }
    fn acc_zero() -> i64 {
        0
    }
    fn mac(acc: i64, w: i8, x: i32) -> i64 {
        acc + i64::from(w) * i64::from(x)
    }
    fn finish(&mut self, acc: i64, scale: i64, bias: i32) -> i32 {
        let scaled = self.count(arith::apply_scale_q16(acc, scale));
        self.count(arith::add_q16(scaled, bias))
    }
    fn relu(x: i32) -> i32 {
        if x > 0 {
            x
        } else {
            0
        }
    }
    fn add(&mut self, a: i32, b: i32) -> i32 {
        self.count(arith::add_q16(a, b))
    }
    fn sub(&mut self, a: i32, b: i32) -> i32 {
        self.count(arith::sub_q16(a, b))
    }
    fn mul(&mut self, a: i32, b: i32) -> i32 {
        self.count(arith::mul_q16(a, b))
    }
    fn div(&mut self, a: i32, b: i32) -> i32 {
        self.count(arith::div_q16(a, b))
    }
    fn exp(&mut self, x: i32) -> i32 {
        self.count(arith::exp_q16(x))
    }
    fn soft_scale(&mut self, _beta: i32) -> Option<i32> {
        None
    }
    fn is_finite(_x: i32) -> bool {
        true
    }
    fn bits(x: i32) -> u32 {
        x as u32
    }
    fn saturations(&self) -> u32 {
        self.saturations
    }
}
