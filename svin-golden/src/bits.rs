//! Raw 32 bits of a backend number, as golden files store them.

use svin_core::{Scalar, I16F16};

use crate::outputs::Backend;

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

/// Little-endian 32-bit word `index` of `bytes` (0 when out of range).
pub(crate) fn le32(bytes: &[u8], index: usize) -> u32 {
    let word = index
        .checked_mul(4)
        .and_then(|at| bytes.get(at..)?.get(..4));
    match word {
        Some(&[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]),
        _ => 0,
    }
}
