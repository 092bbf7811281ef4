//! The plain-data types of the C calls: cells, map input, options, reports, Q values,
//! rollout results, and the C type that carries each backend number.

use core::mem::{align_of, size_of};

use svin_core::{Cell, PlanProgress, PlanReport, RolloutOutcome, I16F16};

/// A grid cell; row 0 is the top row.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SvinCell {
    /// Row, 0 at the top.
    pub row: u16,
    /// Column, 0 at the left.
    pub col: u16,
}

impl From<SvinCell> for Cell {
    fn from(c: SvinCell) -> Self {
        Cell::new(c.row, c.col)
    }
}

/// Map layers of one plan: `layers[(ch * height + row) * width + col]`, channels in the
/// model's order, the goal layer not included; `layers_len` must be
/// `map_channels * height * width`, every value finite.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SvinMap {
    /// Channel-major, then row-major values (caller-owned, read during `svin_plan` only).
    pub layers: *const f32,
    /// Number of floats at `layers`.
    pub layers_len: usize,
    /// Grid rows (1..=workspace capacity).
    pub height: usize,
    /// Grid columns (1..=workspace capacity).
    pub width: usize,
}

/// Options of one plan; pass NULL for the defaults (exactly the model's k updates).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct SvinPlanOptions {
    /// Non-zero: stop after the first update whose largest value change is <= the tolerance.
    pub early_stop: u8,
    /// Early-stop tolerance (finite, >= 0), used when `early_stop` is non-zero.
    pub early_stop_tol: f32,
}

/// What a successful plan did.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SvinPlanReport {
    /// Q16.16: saturated (clamped) primitive operations during the plan; 0 for f32.
    pub saturations: u32,
    /// Value-iteration updates performed.
    pub iterations: u16,
    /// 1 when early stop ended value iteration before k updates, else 0.
    pub early_stopped: u8,
}

impl From<PlanReport> for SvinPlanReport {
    fn from(r: PlanReport) -> Self {
        Self {
            saturations: r.saturations,
            iterations: r.iterations,
            early_stopped: u8::from(r.early_stopped),
        }
    }
}

/// Where a sliced plan stands (`svin_plan_begin`, `svin_plan_advance`, `svin_plan_progress`).
/// A step is one reward-net row step, the preparation of value iteration, one value-iteration
/// sweep, or the policy map; `svin_plan_advance` runs at most its budget of them.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SvinPlanProgress {
    /// Steps run since the plan began.
    pub steps: u32,
    /// The most steps this plan can take: `(layers + 1) * height + k + 2` (fewer when value
    /// iteration stops early).
    pub steps_max: u32,
    /// 1 when the plan is done (its results are in the workspace and `report` is set), else 0.
    pub done: u8,
    /// The plan's report once done (zero before).
    pub report: SvinPlanReport,
}

impl From<PlanProgress> for SvinPlanProgress {
    fn from(p: PlanProgress) -> Self {
        Self {
            steps: p.steps,
            steps_max: p.steps_max,
            done: u8::from(p.is_done()),
            report: p.report.map(Into::into).unwrap_or_default(),
        }
    }
}

/// Q_k of one cell, f32 kinds.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SvinQF32 {
    /// Q value per action (0 for invalid actions), in action order: stay, N, NE, E, SE, S,
    /// SW, W, NW.
    pub q: [f32; 9],
    /// 1 where the action stays on the grid, else 0.
    pub valid: [u8; 9],
}

/// Q_k of one cell, Q16.16 kinds (raw values).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SvinQQ16 {
    /// Raw Q16.16 Q value per action (0 for invalid actions), in action order.
    pub q: [i32; 9],
    /// 1 where the action stays on the grid, else 0.
    pub valid: [u8; 9],
    /// Saturated operations while computing these values.
    pub saturations: u32,
}

/// How a rollout ended.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SvinOutcome {
    /// The last cell of the path is the goal.
    Reached = 0,
    /// The next greedy cell is already on the path: the policy would cycle.
    Loop = 1,
    /// The greedy action at the last cell (not the goal) is "stay".
    Blocked = 2,
    /// The path reached its maximum length before the goal.
    MaxLength = 3,
    /// The greedy action at the last cell leaves the grid (a plan with border values).
    Exited = 4,
}

/// Length and outcome of a rollout.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SvinRolloutResult {
    /// Cells written to the path, start first.
    pub len: usize,
    /// How the rollout ended.
    pub outcome: SvinOutcome,
}

impl From<RolloutOutcome> for SvinOutcome {
    fn from(o: RolloutOutcome) -> Self {
        match o {
            RolloutOutcome::Reached => Self::Reached,
            RolloutOutcome::Loop => Self::Loop,
            RolloutOutcome::Blocked => Self::Blocked,
            RolloutOutcome::MaxLength => Self::MaxLength,
            RolloutOutcome::Exited => Self::Exited,
        }
    }
}

const _: () = assert!(size_of::<I16F16>() == size_of::<u32>());
const _: () = assert!(align_of::<I16F16>() == align_of::<u32>());
const _: () = assert!(size_of::<f32>() == size_of::<u32>());
const _: () = assert!(align_of::<f32>() == align_of::<u32>());
