//! [`Workspace::plan`]: the planning pipeline in one call (validate, convert parameters and
//! border values, infer the reward map, check it, value iteration, policy, keep the state),
//! as the steps of a sliced plan ([`crate::slice`]) run to the end.

use crate::clock::{NoClock, PlanStage, StageClock};
use crate::error::PlanError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::types::{Goal, MapInput, PlanOptions, PlanReport};
use crate::workspace::Workspace;

impl<S: Scalar, const H: usize, const W: usize, const LINES: usize> Workspace<S, H, W, LINES> {
    /// Runs the reward net on `map` with the one-hot goal layer (all 0 for
    /// [`Goal::Beyond`]), then k value-iteration updates (toward the border values when
    /// `map` has them), then the greedy policy map. `goal` is a [`Cell`](crate::Cell) or a
    /// [`Goal`]. On error the workspace holds no plan.
    ///
    /// Checks, in order: model capacity, grid size, map length, finite map values, border
    /// length and finite border values, goal in bounds (a border for [`Goal::Beyond`]),
    /// tolerance. Bounded: at most `(layers + 1) * height` row steps for the net and
    /// k <= [`crate::MAX_ITERATIONS`] sweeps of `height * width * 9` actions
    /// ([`crate::PlanBound`]). The same as [`Workspace::plan_begin`] followed by
    /// [`Workspace::plan_advance`] until the plan is done.
    ///
    /// ```
    /// use svin_core::{Cell, MapInput, Model, PlanError, PlanOptions, Workspace};
    ///
    /// // A `.svin` file (flash or `include_bytes!` on the rover; here the test kit's small
    /// // soft SVIN, reward 0.47 * image + 10 * goal - 1.5 on grids up to 8x8, k = 16).
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    ///
    /// // One map layer (the orbital image), row-major; a 6x8 grid in an 8x8 workspace.
    /// let mut image = [0.2f32; 6 * 8];
    /// image[2 * 8 + 3] = 0.9;
    /// let mut ws = Workspace::<f32, 8, 8, 2>::new();
    /// let map = MapInput::new(6, 8, &image);
    /// let report = ws.plan(&model, &map, Cell::new(5, 7), &PlanOptions::default())?;
    /// assert_eq!((report.iterations, report.early_stopped, report.saturations), (16, false, 0));
    /// assert_eq!(ws.grid()?, (6, 8));
    /// // Moving toward the goal (south-east) beats staying.
    /// assert!(ws.value(Cell::new(4, 6))? > ws.value(Cell::new(0, 0))?);
    ///
    /// // A refused plan names the problem and leaves no plan behind.
    /// let err = ws.plan(&model, &map, Cell::new(6, 0), &PlanOptions::default());
    /// assert_eq!(err, Err(PlanError::GoalOutOfBounds(Cell::new(6, 0))));
    /// assert_eq!(ws.grid(), Err(PlanError::NotPlanned));
    /// # Ok::<(), PlanError>(())
    /// ```
    pub fn plan(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: impl Into<Goal>,
        opts: &PlanOptions,
    ) -> Result<PlanReport, PlanError> {
        self.plan_timed(model, map, goal, opts, &mut NoClock)
    }

    /// [`Workspace::plan`], calling `clock.mark` at the end of each [`PlanStage`] so that the
    /// caller can time the stages (the planner never reads a clock: same results as `plan`).
    pub fn plan_timed(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: impl Into<Goal>,
        opts: &PlanOptions,
        clock: &mut impl StageClock,
    ) -> Result<PlanReport, PlanError> {
        self.plan_begin(model, map, goal, opts)?;
        clock.mark(PlanStage::Checked);
        // Every step in one slice: the steps of a plan are far fewer than u32::MAX.
        let done = self.plan_advance_timed(model, map, u32::MAX, clock)?;
        done.report.ok_or(PlanError::Internal)
    }
}
