//! The lab's figures: failed rollouts, and the accuracy-rollout frontier of `ceiling`.

mod failures;
mod frontier;

pub use failures::{render_failure_figure, FailureCase, FailureFigure};
pub use frontier::{read_ceiling_json, render_frontier, CeilingPoints};
