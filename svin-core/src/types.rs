//! The planner's plain data types: cells, map input, options, report, Q values and rollout
//! outcomes.

use crate::scalar::Scalar;

/// A grid cell; row 0 is the top row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Cell {
    /// Row, 0 at the top.
    pub row: u16,
    /// Column, 0 at the left.
    pub col: u16,
}

impl Cell {
    /// The cell at (`row`, `col`).
    pub const fn new(row: u16, col: u16) -> Self {
        Self { row, col }
    }
}

/// Map layers for one plan: `layers[(ch * height + row) * width + col]`, the channels in the
/// model's [`crate::model::ModelConfig::map_channels`] order, the goal layer not included (the
/// planner builds it from the goal cell). Optionally the values just outside the grid
/// ([`MapInput::with_border`]).
#[derive(Debug, Clone, Copy)]
pub struct MapInput<'m> {
    /// Grid rows (1..=workspace capacity).
    pub height: usize,
    /// Grid columns (1..=workspace capacity).
    pub width: usize,
    /// Channel-major, then row-major values; every value must be finite.
    pub layers: &'m [f32],
    /// Border values (see [`MapInput::with_border`]); `None`: actions leaving the grid are
    /// invalid.
    pub border: Option<&'m [f32]>,
}

impl<'m> MapInput<'m> {
    /// Bundles a grid size and its layers (checked by
    /// [`Workspace::plan`](crate::Workspace::plan)).
    pub const fn new(height: usize, width: usize, layers: &'m [f32]) -> Self {
        Self {
            height,
            width,
            layers,
            border: None,
        }
    }

    /// Adds the values of the ring of cells just outside the grid, a fixed boundary condition
    /// of value iteration (a tile cut from a larger map whose values come from a global plan).
    /// [`border_len`]`(height, width) = 2 * (height + width) + 4` finite values in this order:
    /// row -1 from column -1 to `width` (`width + 2` values), row `height` from column -1 to
    /// `width` (`width + 2`), column -1 for rows `0..height` (`height`), column `width` for
    /// rows `0..height` (`height`). See the crate docs, "Border values".
    pub const fn with_border(self, border: &'m [f32]) -> Self {
        Self {
            border: Some(border),
            ..self
        }
    }
}

/// Number of border values of an `height x width` grid: `2 * (height + width) + 4`
/// (saturating, so any input is total).
pub const fn border_len(height: usize, width: usize) -> usize {
    height
        .saturating_add(width)
        .saturating_mul(2)
        .saturating_add(4)
}

/// Where the plan's goal is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Goal {
    /// A grid cell: the goal layer is 1 there.
    Cell(Cell),
    /// Beyond the grid: the goal layer is all 0 and the border values
    /// ([`MapInput::with_border`], then required) carry the pull toward the goal.
    Beyond,
}

impl From<Cell> for Goal {
    fn from(c: Cell) -> Self {
        Goal::Cell(c)
    }
}

impl Goal {
    /// The goal cell, `None` when beyond the grid.
    pub const fn cell(self) -> Option<Cell> {
        match self {
            Goal::Cell(c) => Some(c),
            Goal::Beyond => None,
        }
    }
}

/// Options of one plan. The default runs exactly the model's k iterations (as in training).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PlanOptions {
    /// Stop after the first iteration n (1-based) whose `max |V_n - V_{n-1}|` over the grid is
    /// `<= tol` (compared in the backend's arithmetic, `tol` converted like an input). Never
    /// more than k iterations. Must be finite and >= 0.
    pub early_stop_tol: Option<f32>,
}

/// What a successful plan did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PlanReport {
    /// Value-iteration updates performed (k unless early stop triggered).
    pub iterations: u16,
    /// True when early stop ended value iteration before k updates.
    pub early_stopped: bool,
    /// Q16.16: how many primitive operations saturated (clamped) during the plan, counted as
    /// executed in the documented order (conversions, conv, VI, policy). Always 0 for f32.
    pub saturations: u32,
}

/// How a rollout ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum RolloutOutcome {
    /// The last cell of the path is the goal.
    Reached,
    /// The greedy action at the last cell leads to a cell already on the path: the greedy
    /// policy is deterministic, so it would cycle forever.
    Loop,
    /// The greedy action at the last cell (not the goal) is "stay": the policy will not move.
    Blocked,
    /// The path reached its maximum length without reaching the goal.
    MaxLength,
    /// The greedy action at the last cell leaves the grid (a plan with border values): the
    /// route goes on beyond the grid.
    Exited,
}

/// Q_k(s, .) of one cell, in action order; `valid[a]` is false where the action leaves the grid
/// of a plan without border values (its `q[a]` is zero and takes no part in anything).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QValues<S> {
    /// Q values (zero for invalid actions).
    pub q: [S; 9],
    /// Which actions stay on the grid (or reach a border value).
    pub valid: [bool; 9],
    /// Saturations while computing these Q values (Q16.16).
    pub saturations: u32,
}

impl<S: Scalar> QValues<S> {
    /// Q of action `a`, `None` if invalid or `a >= 9`.
    pub fn get(&self, a: usize) -> Option<S> {
        match (self.valid.get(a), self.q.get(a)) {
            (Some(true), Some(&q)) => Some(q),
            _ => None,
        }
    }

    /// argmax over valid actions, lowest index on ties (strict `>` scan in action order).
    /// Action 0 (stay) is always valid, so there is always an answer.
    pub fn greedy(&self) -> u8 {
        let mut best = 0u8;
        let mut best_q = self.q[0];
        for a in 1..9u8 {
            if let Some(q) = self.get(usize::from(a)) {
                if q > best_q {
                    best = a;
                    best_q = q;
                }
            }
        }
        best
    }
}
