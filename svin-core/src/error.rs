//! Why a plan, query or rollout was refused.

use crate::model::ModelError;
use crate::types::Cell;

/// Where a numeric overflow surfaced in the f32 backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Stage {
    /// Reward-net output.
    Reward,
    /// A value-iteration update.
    ValueIteration,
    /// Q values of the final value map (policy).
    Policy,
}

/// Why a plan, query or rollout was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum PlanError {
    /// The model does not fit this workspace.
    Model(ModelError),
    /// Height or width is 0.
    EmptyGrid,
    /// The map grid exceeds the workspace capacity.
    GridTooLarge {
        /// Map rows.
        height: usize,
        /// Map columns.
        width: usize,
        /// Workspace row capacity.
        cap_height: usize,
        /// Workspace column capacity.
        cap_width: usize,
    },
    /// `layers.len() != map_channels * height * width`.
    MapSize {
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A map value is NaN or infinite.
    NonFiniteInput {
        /// Index into `layers`.
        index: usize,
    },
    /// The goal cell is outside the map grid.
    GoalOutOfBounds(Cell),
    /// The border slice does not hold `2 * (height + width) + 4` values.
    BorderSize {
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A border value is NaN or infinite.
    NonFiniteBorder {
        /// Index into the border slice.
        index: usize,
    },
    /// [`Goal::Beyond`](crate::Goal::Beyond) without border values: nothing would pull toward
    /// the goal.
    MissingBorder,
    /// The last plan's goal lies beyond the grid, so it has no goal cell.
    GoalBeyondGrid,
    /// The start (or queried) cell is outside the map grid.
    CellOutOfBounds(Cell),
    /// The early-stop tolerance is NaN, infinite or negative.
    BadTolerance,
    /// f32 backend: a value overflowed to infinity or NaN (inputs or weights too large).
    NonFinite {
        /// Where.
        stage: Stage,
    },
    /// No successful plan is held by the workspace (none yet, or the last one failed).
    NotPlanned,
    /// The caller's output slice has the wrong length.
    OutputSize {
        /// Expected length (height * width).
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// An internal invariant failed; unreachable after validation (kept instead of a panic).
    Internal,
    /// A sliced plan was advanced without one begun (or after it failed).
    NotBegun,
    /// A sliced plan was advanced with another model or map than it began with.
    InputsChanged,
}

impl From<ModelError> for PlanError {
    fn from(e: ModelError) -> Self {
        PlanError::Model(e)
    }
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use PlanError::*;
        match *self {
            Model(e) => write!(f, "model does not fit the workspace: {e}"),
            EmptyGrid => write!(f, "map grid has zero rows or columns"),
            GridTooLarge {
                height,
                width,
                cap_height,
                cap_width,
            } => write!(
                f,
                "map grid {height}x{width} exceeds workspace capacity {cap_height}x{cap_width}"
            ),
            MapSize { expected, found } => {
                write!(f, "map layers hold {found} values, expected {expected}")
            }
            NonFiniteInput { index } => write!(f, "map value {index} is NaN or infinite"),
            GoalOutOfBounds(c) => write!(f, "goal ({}, {}) is outside the map", c.row, c.col),
            BorderSize { expected, found } => {
                write!(f, "border holds {found} values, expected {expected}")
            }
            NonFiniteBorder { index } => write!(f, "border value {index} is NaN or infinite"),
            MissingBorder => write!(f, "goal beyond the grid needs border values"),
            GoalBeyondGrid => write!(f, "the plan's goal lies beyond the grid"),
            CellOutOfBounds(c) => write!(f, "cell ({}, {}) is outside the map", c.row, c.col),
            BadTolerance => write!(f, "early-stop tolerance is not finite and >= 0"),
            NonFinite { stage } => write!(f, "f32 overflow to inf/NaN in {stage:?}"),
            NotPlanned => write!(f, "no successful plan in this workspace"),
            OutputSize { expected, found } => {
                write!(f, "output slice holds {found} values, expected {expected}")
            }
            Internal => write!(f, "internal invariant failed (please report)"),
            NotBegun => write!(f, "no sliced plan in progress in this workspace"),
            InputsChanged => write!(
                f,
                "plan advanced with another model or map than it began with"
            ),
        }
    }
}
