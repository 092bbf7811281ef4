//! [`Workspace::plan`]: the planning pipeline, one named step per stage (validate, convert
//! parameters and border values, infer the reward map, check it, value iteration, policy,
//! keep the state).

use crate::clock::{NoClock, PlanStage, StageClock};
use crate::error::{PlanError, Stage};
use crate::kernels::vi_fast;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::types::{Cell, Goal, MapInput, PlanOptions, PlanReport};
use crate::validate::check_plan_inputs;
use crate::vi::{ViOutcome, ViParams};
use crate::view::State;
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
    /// k <= [`crate::MAX_ITERATIONS`] sweeps of `height * width * 9` actions.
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
        self.state.planned = false;
        let goal = goal.into().cell();
        let target = goal.map_or(Goal::Beyond, Goal::Cell);
        check_plan_inputs(model, map, target, opts, Self::CAPACITY)?;
        let (h, w) = (map.height, map.width);
        let mut sat = 0u32;
        let params = ViParams::convert(model.config(), opts, h, w, &mut sat);
        let bordered = self.halo.load(map.border, h, w, &mut sat);
        clock.mark(PlanStage::Checked);
        self.infer(model.layers(), map, goal, &mut sat)?;
        self.check_reward(h, w)?;
        clock.mark(PlanStage::RewardNet);
        // The f32 soft backup runs on values scaled by C (contract v4): l_a, tolerance
        // and border values scaled here, V_k unscaled after the sweeps.
        let scaled = params.soft_domain();
        let sweep_params = scaled.map_or(params, |(_, p)| p);
        if let (Some((c, _)), true) = (scaled, bordered) {
            self.halo.scale(c);
        }
        let halo = self.halo.view(h, w).filter(|_| bordered);
        let sweeps = vi_fast::value_iteration(
            &sweep_params,
            &self.reward,
            halo,
            &mut self.value,
            &mut self.lines,
            &mut sat,
        )?;
        if let Some((c, _)) = scaled {
            self.unscale(sweeps.cur, c, (h, w));
            // Reloaded unscaled for the policy and the queries (f32: nothing to count).
            self.halo.load(map.border, h, w, &mut 0);
        }
        let halo = self.halo.view(h, w).filter(|_| bordered);
        clock.mark(PlanStage::ValueIteration);
        let vk = self.value.get(sweeps.cur).ok_or(PlanError::Internal)?;
        vi_fast::policy_map(
            &params,
            &self.reward,
            halo,
            vk,
            &mut self.policy,
            &mut self.lines,
            &mut sat,
        )?;
        clock.mark(PlanStage::Policy);
        self.keep_state((h, w, bordered), goal, &params, &sweeps);
        Ok(PlanReport {
            iterations: sweeps.done,
            early_stopped: sweeps.early,
            saturations: sat,
        })
    }

    /// V_k = (scaled V_k) / c in value buffer `cur` (contract v4).
    fn unscale(&mut self, cur: usize, c: S, (h, w): (usize, usize)) {
        let mut sat = 0;
        for row in self.value.get_mut(cur).into_iter().flatten().take(h) {
            for v in row.iter_mut().take(w) {
                *v = v.div(c, &mut sat);
            }
        }
    }

    /// The f32 backend refuses a reward map with inf or NaN (Q16.16 values are always finite).
    fn check_reward(&self, h: usize, w: usize) -> Result<(), PlanError> {
        for row in self.reward.iter().take(h) {
            if row.iter().take(w).any(|x| !x.is_finite()) {
                return Err(PlanError::NonFinite {
                    stage: Stage::Reward,
                });
            }
        }
        Ok(())
    }

    /// Records what the queries and the rollout need from a successful plan.
    fn keep_state(
        &mut self,
        (h, w, border): (usize, usize, bool),
        goal: Option<Cell>,
        params: &ViParams<S>,
        sweeps: &ViOutcome,
    ) {
        self.state = State {
            planned: true,
            height: h,
            width: w,
            border,
            goal,
            cur: sweeps.cur,
            gamma: params.gamma,
            step: params.step,
        };
    }
}
