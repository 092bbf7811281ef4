//! A plan and its rollout as raw bits, in host memory: what the host runs of svin-core
//! (and the trainer's independent reference) produce, and what golden files are written from.

use crate::{Backend, PlanOutputs};
use std::vec::Vec;
use svin_core::RolloutOutcome as Outcome;

/// Everything one plan plus rollout produces, as raw bits.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRecord {
    /// Backend.
    pub backend: Backend,
    /// Grid height.
    pub height: usize,
    /// Grid width.
    pub width: usize,
    /// R, row-major, raw 32 bits (f32 bits or Q16.16 `i32` as `u32`).
    pub reward: Vec<u32>,
    /// V_k, row-major, raw 32 bits.
    pub value: Vec<u32>,
    /// Q_k, `cell * 9 + a`, raw 32 bits; invalid actions hold 0 (never read).
    pub q: Vec<u32>,
    /// Greedy action per cell.
    pub policy: Vec<u8>,
    /// Rollout cells, start first.
    pub path: Vec<(u16, u16)>,
    /// How the rollout ended.
    pub outcome: Outcome,
    /// Q16.16 saturations during the plan (0 for f32).
    pub saturations: u32,
}

impl PlanOutputs for PlanRecord {
    fn backend(&self) -> Backend {
        self.backend
    }
    fn dims(&self) -> (u16, u16) {
        (self.height as u16, self.width as u16)
    }
    fn reward_bits(&self, cell: usize) -> u32 {
        self.reward[cell]
    }
    fn value_bits(&self, cell: usize) -> u32 {
        self.value[cell]
    }
    fn action(&self, cell: usize) -> u8 {
        self.policy[cell]
    }
    fn path_len(&self) -> usize {
        self.path.len()
    }
    fn path_cell(&self, i: usize) -> (u16, u16) {
        self.path[i]
    }
    fn outcome(&self) -> Outcome {
        self.outcome
    }
    fn saturations(&self) -> u32 {
        self.saturations
    }
}
