//! Raw 32 bits of a backend number, as golden files store them.

use svin_core::{Scalar, I16F16};

use crate::format::Backend;

/// A backend number whose raw 32 bits the golden format stores: f32 bits, or the Q16.16
/// `i32` bits.
pub trait RawBits: Scalar {
    /// The golden backend tag of this number type.
    const BACKEND: Backend;
    /// Raw bits (f32 bits, or Q16.16 `i32` bits).
    fn raw(self) -> u32;
}

impl RawBits for f32 {
    const BACKEND: Backend = Backend::F32;
    fn raw(self) -> u32 {
        self.to_bits()
    }
}

impl RawBits for I16F16 {
    const BACKEND: Backend = Backend::Q16;
    fn raw(self) -> u32 {
        self.to_bits() as u32
    }
}
