//! What one plan produces, as the golden format sees it: the backend tag, the rollout
//! outcome code and [`PlanOutputs`], the read-only view of a plan's outputs that the digest
//! and the comparison work on. Shared by the file format (`format`), the digest and the
//! runner, and importing none of them.

use serde::{Deserialize, Serialize};
use svin_core::RolloutOutcome;

/// Arithmetic backend a case was computed with.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Backend {
    /// f32 backend; maps hold f32 bits.
    F32,
    /// Q16.16 backend; maps hold raw `i32` Q16.16 values.
    Q16,
}

impl Backend {
    /// Byte used for this backend in the digest.
    pub const fn code(self) -> u8 {
        match self {
            Backend::F32 => 0,
            Backend::Q16 => 1,
        }
    }

    /// Short lower-case name (`f32`, `q16`), as the firmware prints it.
    pub const fn name(self) -> &'static str {
        match self {
            Backend::F32 => "f32",
            Backend::Q16 => "q16",
        }
    }
}

/// Byte of a rollout outcome in the file and in the digest: its position in
/// [`RolloutOutcome`] (`Reached` 0, `Loop` 1, `Blocked` 2, `MaxLength` 3, `Exited` 4).
pub const fn outcome_code(outcome: RolloutOutcome) -> u8 {
    match outcome {
        RolloutOutcome::Reached => 0,
        RolloutOutcome::Loop => 1,
        RolloutOutcome::Blocked => 2,
        RolloutOutcome::MaxLength => 3,
        RolloutOutcome::Exited => 4,
    }
}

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
