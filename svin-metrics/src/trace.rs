//! The greedy rollout of one held-out demo, traced: the cells it visited and,
//! when it failed, how and where. [`super::evaluate_with`] scores exactly this
//! rollout ([`demo_rollout`]); [`rollouts_with`] returns it per demo, for
//! figures of the failures (`svin-lab failures`).

use super::{request, PlanOut, PlanRequest, RolloutFailure};
use anyhow::{Context, Result};
use rayon::prelude::*;
use svin_worlds::planner::step;
use svin_worlds::{Dataset, Demo};

/// How and where a greedy rollout failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Failed {
    /// How it ended.
    pub kind: RolloutFailure,
    /// Where: the cell it stayed in ([`RolloutFailure::Blocked`]), the cell visited
    /// before that it was about to enter again ([`RolloutFailure::Loop`]), or the
    /// impassable cell it was about to enter ([`RolloutFailure::Impassable`]).
    pub at: (usize, usize),
}

/// A traced greedy rollout.
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutTrace {
    /// Cells entered, the start first: up to the goal, or up to the last cell
    /// before the failure (the failing move is not in it).
    pub path: Vec<(usize, usize)>,
    /// `None` when the goal was reached.
    pub failure: Option<Failed>,
}

/// Greedy rollout of `policy` (`policy[cell]`) from `start` on the true `cost`
/// (non-finite = impassable), traced; see [`super::rollout`] for the rules.
pub fn trace_rollout(
    policy: &[u8],
    cost: &[f32],
    (h, w): (usize, usize),
    start: (usize, usize),
    goal: (usize, usize),
) -> RolloutTrace {
    let mut seen = vec![false; h * w];
    let mut cur = start;
    let mut path = vec![cur];
    seen[cur.0 * w + cur.1] = true;
    let fail = |path, kind, at| RolloutTrace {
        path,
        failure: Some(Failed { kind, at }),
    };
    while cur != goal {
        let a = policy[cur.0 * w + cur.1] as usize;
        // A policy never leaves the grid (off-grid actions are invalid): like stay.
        let Some(next) = step(h, w, cur.0, cur.1, a).filter(|_| a != 0) else {
            return fail(path, RolloutFailure::Blocked, cur);
        };
        let n = next.0 * w + next.1;
        if seen[n] {
            return fail(path, RolloutFailure::Loop, next);
        }
        if !cost[n].is_finite() {
            return fail(path, RolloutFailure::Impassable, next);
        }
        seen[n] = true;
        path.push(next);
        cur = next;
    }
    RolloutTrace {
        path,
        failure: None,
    }
}

/// The greedy rollout of one demo under a planner's output, as the metrics score it.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoRollout {
    /// The rollout from the demo's start to its goal.
    pub trace: RolloutTrace,
    /// True cost of the rollout over the demo's, when it reached the goal.
    pub cost_ratio: Option<f64>,
}

/// The greedy rollout of `policy` from `demo`'s start, with its cost ratio.
pub fn demo_rollout(data: &Dataset, demo: &Demo, policy: &[u8]) -> DemoRollout {
    let (h, w) = (data.meta.height, data.meta.width);
    let goal = (demo.goal.0 as usize, demo.goal.1 as usize);
    let start = (demo.path[0].0 as usize, demo.path[0].1 as usize);
    let trace = trace_rollout(policy, &data.maps[demo.map].cost, (h, w), start, goal);
    let cost_ratio = trace.failure.is_none().then(|| {
        let grid = data.cost_grid(demo.map);
        let dc = grid.path_cost(&demo.path_usize());
        let rc = grid.path_cost(&trace.path);
        if dc > 0.0 {
            rc / dc
        } else {
            1.0
        }
    });
    DemoRollout { trace, cost_ratio }
}

/// The greedy rollout of every demo of `demos` under a planner (as in
/// [`super::evaluate_with`]), in demo order.
pub fn rollouts_with<F>(data: &Dataset, demos: &[Demo], plan: F) -> Result<Vec<DemoRollout>>
where
    F: Fn(PlanRequest) -> Result<PlanOut> + Sync,
{
    demos
        .par_iter()
        .enumerate()
        .map(|(i, d)| {
            let out = plan(request(data, d)).with_context(|| format!("demo {i}"))?;
            Ok(demo_rollout(data, d, &out.policy))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{trace_rollout, Failed, RolloutFailure};

    /// A 1x4 corridor from column 0, goal at column 3: E = action 3, W = action 7.
    fn failed(policy: [u8; 4], cost: [f32; 4]) -> Option<Failed> {
        trace_rollout(&policy, &cost, (1, 4), (0, 0), (0, 3)).failure
    }

    #[test]
    fn failures_say_where() {
        let free = [1.0; 4];
        let at = |kind, c| Some(Failed { kind, at: (0, c) });
        assert_eq!(failed([3, 0, 3, 0], free), at(RolloutFailure::Blocked, 1));
        assert_eq!(failed([3, 3, 7, 0], free), at(RolloutFailure::Loop, 1));
        let wall = [1.0, 1.0, f32::INFINITY, 1.0];
        assert_eq!(
            failed([3, 3, 3, 0], wall),
            at(RolloutFailure::Impassable, 2)
        );
        let t = trace_rollout(&[3, 3, 3, 0], &wall, (1, 4), (0, 0), (0, 3));
        assert_eq!(
            t.path,
            vec![(0, 0), (0, 1)],
            "the failing move is not in the path"
        );
    }
}
