//! The digest of a plan's outputs: FNV-1a 64 over a fixed little-endian byte string.

use crate::outputs::{outcome_code, PlanOutputs};

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a 64, fed byte by byte.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a64(u64);

impl Default for Fnv1a64 {
    fn default() -> Self {
        Self(FNV_OFFSET)
    }
}

impl Fnv1a64 {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(FNV_PRIME);
        }
    }
    /// Current hash.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// Digest of a plan's outputs over the byte string documented in the module
/// docs; identical on every target.
pub fn digest(out: &impl PlanOutputs) -> u64 {
    let mut h = Fnv1a64::default();
    let (height, width) = out.dims();
    let cells = usize::from(height) * usize::from(width);
    h.write(&[out.backend().code()]);
    h.write(&height.to_le_bytes());
    h.write(&width.to_le_bytes());
    for c in 0..cells {
        h.write(&out.reward_bits(c).to_le_bytes());
    }
    for c in 0..cells {
        h.write(&out.value_bits(c).to_le_bytes());
    }
    for c in 0..cells {
        h.write(&[out.action(c)]);
    }
    let n = out.path_len();
    h.write(&(n as u32).to_le_bytes());
    for i in 0..n {
        let (r, c) = out.path_cell(i);
        h.write(&r.to_le_bytes());
        h.write(&c.to_le_bytes());
    }
    h.write(&[outcome_code(out.outcome())]);
    h.write(&out.saturations().to_le_bytes());
    h.finish()
}
