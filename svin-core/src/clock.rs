//! Per-stage timing hook: a caller passes a [`StageClock`] to [`crate::Workspace::plan_timed`]
//! to read its own timer between the plan's stages. The planner only calls
//! [`StageClock::mark`]; it never reads a clock, so results cannot depend on one, and
//! [`crate::Workspace::plan`] uses [`NoClock`], whose empty `mark` compiles away.

/// The point of a plan that has just been reached, in execution order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum PlanStage {
    /// Inputs validated and parameters converted; the reward net starts next.
    Checked,
    /// Reward map done.
    RewardNet,
    /// Value iteration done; the policy map starts next.
    ValueIteration,
    /// Policy map done; the plan returns next.
    Policy,
}

/// Called by the planner once at the end of each [`PlanStage`].
pub trait StageClock {
    /// `stage_done` has just finished.
    fn mark(&mut self, stage_done: PlanStage);
}

/// The clock [`crate::Workspace::plan`] passes: does nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoClock;

impl StageClock for NoClock {
    #[inline(always)]
    fn mark(&mut self, _stage_done: PlanStage) {}
}
