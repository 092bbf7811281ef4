//! The digest of a plan's outputs (FNV-1a 64 over a fixed little-endian byte string) and
//! the read-only view of outputs it and the comparison work on.

use svin_core::RolloutOutcome;

use crate::format::{le32, outcome_code, Backend, GoldenCase};

/// Read access to one plan's outputs, implemented by a golden case (the
/// expected side) and by a [`crate::Runner`] run of a case (the actual side), so one
/// comparison and one digest serve both.
pub trait PlanOutputs {
    /// Backend that produced the outputs.
    fn backend(&self) -> Backend;
    /// Grid (H, W).
    fn dims(&self) -> (u16, u16);
    /// Reward map entry as raw 32 bits (f32 bits or Q16.16 raw).
    fn reward_bits(&self, cell: usize) -> u32;
    /// Value map entry as raw 32 bits.
    fn value_bits(&self, cell: usize) -> u32;
    /// Greedy action of a cell.
    fn action(&self, cell: usize) -> u8;
    /// Cells in the rollout path.
    fn path_len(&self) -> usize;
    /// Rollout path cell `i` (row, col).
    fn path_cell(&self, i: usize) -> (u16, u16);
    /// Rollout outcome.
    fn outcome(&self) -> RolloutOutcome;
    /// Saturated operations counted during the plan.
    fn saturations(&self) -> u32;
}

impl PlanOutputs for GoldenCase<'_> {
    fn backend(&self) -> Backend {
        self.backend
    }
    fn dims(&self) -> (u16, u16) {
        (self.height, self.width)
    }
    fn reward_bits(&self, cell: usize) -> u32 {
        le32(self.reward, cell)
    }
    fn value_bits(&self, cell: usize) -> u32 {
        le32(self.value, cell)
    }
    fn action(&self, cell: usize) -> u8 {
        self.policy.get(cell).copied().unwrap_or(u8::MAX)
    }
    fn path_len(&self) -> usize {
        self.path.len() / 4
    }
    fn path_cell(&self, i: usize) -> (u16, u16) {
        let w = le32(self.path, i);
        ((w & 0xFFFF) as u16, (w >> 16) as u16)
    }
    fn outcome(&self) -> RolloutOutcome {
        self.outcome
    }
    fn saturations(&self) -> u32 {
        self.saturations
    }
}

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
