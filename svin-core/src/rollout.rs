//! Rollout: follow the greedy policy map of the last plan from a start cell
//! (`ws.policy().rollout(..)`: one entry point for every workspace kind).

use crate::error::PlanError;
use crate::types::{Cell, RolloutOutcome};
use crate::view::PolicyView;
use crate::ACTIONS;

impl PolicyView<'_> {
    /// Follows the greedy policy from `start`, writing the visited cells (start first) into
    /// `path`, at most `min(max_len, N)` cells. At each cell, in this order: goal ->
    /// [`RolloutOutcome::Reached`]; greedy action stay -> `Blocked`; next cell outside the
    /// grid (border values) -> `Exited`; next cell already on the path -> `Loop`; path full
    /// -> `MaxLength`; else step. `max_len == 0` gives an empty path
    /// and `MaxLength`. Bound: at most `min(max_len, N)` steps, each scanning the path once.
    ///
    /// ```
    /// use svin_core::{Cell, MapInput, Model, PlanOptions, RolloutOutcome, Workspace};
    ///
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    /// let image = [0.2f32; 8 * 8];
    /// let mut ws = Workspace::<f32, 8, 8, 2>::new();
    /// let goal = Cell::new(7, 7);
    /// ws.plan(&model, &MapInput::new(8, 8, &image), goal, &PlanOptions::default())?;
    ///
    /// // The path lives on the stack: a heapless vector of at most 64 cells.
    /// let mut path: heapless::Vec<Cell, 64> = heapless::Vec::new();
    /// let outcome = ws.policy().rollout(Cell::new(0, 0), 64, &mut path)?;
    /// assert_eq!(outcome, RolloutOutcome::Reached);
    /// assert_eq!(path.len(), 8); // the diagonal, start and goal included
    /// assert_eq!(path.last(), Some(&goal));
    ///
    /// // A shorter limit stops early; the path holds what was walked.
    /// let outcome = ws.policy().rollout(Cell::new(0, 0), 3, &mut path)?;
    /// assert_eq!(outcome, RolloutOutcome::MaxLength);
    /// assert_eq!(path.as_slice(), &[Cell::new(0, 0), Cell::new(1, 1), Cell::new(2, 2)]);
    /// # Ok::<(), svin_core::PlanError>(())
    /// ```
    // Not inlined: one copy serves both backends and every workspace capacity.
    #[inline(never)]
    pub fn rollout<const N: usize>(
        &self,
        start: Cell,
        max_len: usize,
        path: &mut heapless::Vec<Cell, N>,
    ) -> Result<RolloutOutcome, PlanError> {
        path.clear();
        self.check_cell(start)?;
        let limit = max_len.min(N);
        if limit == 0 {
            return Ok(RolloutOutcome::MaxLength);
        }
        let mut cur = start;
        if path.push(cur).is_err() {
            return Ok(RolloutOutcome::MaxLength);
        }
        for _ in 0..limit {
            if Some(cur) == self.goal {
                return Ok(RolloutOutcome::Reached);
            }
            let a = self.greedy_action(cur)?;
            if a == 0 {
                return Ok(RolloutOutcome::Blocked);
            }
            let &(dr, dc) = ACTIONS.get(usize::from(a)).ok_or(PlanError::Internal)?;
            let nr = cur.row.wrapping_add_signed(i16::from(dr));
            let nc = cur.col.wrapping_add_signed(i16::from(dc));
            let next = Cell::new(nr, nc);
            if usize::from(nr) >= self.height || usize::from(nc) >= self.width {
                return Ok(RolloutOutcome::Exited);
            }
            if path.contains(&next) {
                return Ok(RolloutOutcome::Loop);
            }
            if path.len() >= limit || path.push(next).is_err() {
                return Ok(RolloutOutcome::MaxLength);
            }
            cur = next;
        }
        // limit cells pushed and the last is not the goal (checked above for all earlier ones).
        Ok(if Some(cur) == self.goal {
            RolloutOutcome::Reached
        } else {
            RolloutOutcome::MaxLength
        })
    }
}
