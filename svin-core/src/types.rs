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
    ///
    /// ```
    /// use svin_core::{Cell, MapInput, Model, PlanError, PlanOptions, Workspace};
    ///
    /// // The test kit's model reads one layer (the orbital image); a model with more map
    /// // channels takes them one after the other: `layers[(ch * height + row) * width + col]`.
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    /// let mut image = [0.5f32; 3 * 4]; // 3 rows of 4
    /// image[1 * 4 + 2] = 1.0; // row 1, column 2
    /// let map = MapInput::new(3, 4, &image);
    /// assert_eq!((map.height, map.width, map.border), (3, 4, None));
    ///
    /// let mut ws = Workspace::<f32, 8, 8, 2>::new();
    /// ws.plan(&model, &map, Cell::new(2, 3), &PlanOptions::default())?;
    /// // The planner checks the length against the model's channels and the grid.
    /// let short = MapInput::new(3, 4, &image[..11]);
    /// assert_eq!(
    ///     ws.plan(&model, &short, Cell::new(2, 3), &PlanOptions::default()),
    ///     Err(PlanError::MapSize { expected: 12, found: 11 })
    /// );
    /// # Ok::<(), PlanError>(())
    /// ```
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
    ///
    /// ```
    /// use svin_core::{border_len, Cell, Goal, MapInput, Model, PlanOptions};
    /// use svin_core::{RolloutOutcome, Workspace};
    ///
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    /// let (h, w) = (4, 6);
    /// let image = [0.2f32; 4 * 6];
    /// // A global plan valued the cells east of the tile at 0 and every other border cell at
    /// // -50; the goal lies beyond the tile.
    /// let mut border = [-50.0f32; border_len(4, 6)];
    /// let east = 2 * (w + 2) + h; // column `w`, rows 0..h: the last h values
    /// border[east..].fill(0.0);
    /// let map = MapInput::new(h, w, &image).with_border(&border);
    ///
    /// let mut ws = Workspace::<f32, 8, 8, 2>::new();
    /// ws.plan(&model, &map, Goal::Beyond, &PlanOptions::default())?;
    /// let mut path: heapless::Vec<Cell, 16> = heapless::Vec::new();
    /// let outcome = ws.policy().rollout(Cell::new(1, 0), 16, &mut path)?;
    /// // The route leaves the tile on its east side.
    /// assert_eq!(outcome, RolloutOutcome::Exited);
    /// assert_eq!(path.last().map(|c| c.col), Some(5));
    /// # Ok::<(), svin_core::PlanError>(())
    /// ```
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
///
/// ```
/// use svin_core::model::UpdateRule;
/// use svin_core::{Cell, MapInput, Model, PlanOptions, Workspace};
///
/// // Hard VI, gamma 0.9, up to k = 100 updates, and a reward that is the map layer itself:
/// // -1 everywhere, 0 at the goal. The values settle long before 100 updates.
/// let step = svin_testkit::DEFAULT_STEP;
/// let bytes = svin_testkit::direct_reward_model(8, 8, 0.9, 100, 1.0, step, UpdateRule::Hard);
/// let model = Model::parse(&bytes)?;
/// let goal = Cell::new(7, 7);
/// let mut reward = [-1.0f32; 8 * 8];
/// reward[7 * 8 + 7] = 0.0;
/// let map = MapInput::new(8, 8, &reward);
///
/// let mut ws = Workspace::<f32, 8, 8, 2>::new();
/// let full = ws.plan(&model, &map, goal, &PlanOptions::default())?;
/// assert_eq!((full.iterations, full.early_stopped), (100, false));
/// let mut policy_full = [0u8; 64];
/// ws.copy_policy_map(&mut policy_full)?;
///
/// // Stop once no value changes by more than 1e-4 between two updates.
/// let opts = PlanOptions { early_stop_tol: Some(1e-4) };
/// let early = ws.plan(&model, &map, goal, &opts)?;
/// assert!(early.early_stopped && early.iterations < 100);
/// let mut policy_early = [0u8; 64];
/// ws.copy_policy_map(&mut policy_early)?;
/// assert_eq!(policy_early, policy_full);
/// # Ok::<(), svin_core::PlanError>(())
/// ```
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
