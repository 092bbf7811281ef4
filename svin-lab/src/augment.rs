//! On-policy demonstrations (DAgger, Ross et al. 2011, one aggregation round): the
//! greedy rollouts of a trained model on the training demos, and the expert's path
//! from the states where the rollout left the expert's choices.
//!
//! A model trained on demonstrated paths only sees the states the expert visits; once
//! its greedy policy steps off them it meets states nobody labelled, and errors
//! compound (most failed terrain rollouts end on an impassable cell the expert's paths
//! never came near). For each training demo this rolls the model's greedy policy out
//! from the demo's start on the true cost; at every visited state whose move (the
//! step to the next state, or the failing move) is not one of the expert's optimal
//! actions there, the expert's own path from that state to the goal is a new
//! demonstration on the same map. The new demos carry the expert's correction at the
//! state the model reached and the expert's choices from there on.

use svin_metrics::{DemoRollout, RolloutFailure};
use svin_worlds::planner::CostGrid;
use svin_worlds::{action_between, Dataset, Demo};

/// How many on-policy demos one rollout may give at most, and which.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Picks {
    /// Demos from the first deviating states of the rollout.
    pub first: usize,
    /// Demos from the last deviating states (before a failure, the ones that led to
    /// it), besides the first ones.
    pub last: usize,
}

/// The cells of a rollout toward `goal` where it deviated from the expert, in rollout
/// order: states whose move is not an optimal action under the true cost (`grid`, with
/// its cost-to-go `ctg` toward `goal`).
fn deviations(
    grid: &CostGrid,
    ctg: &[f64],
    goal: (usize, usize),
    r: &DemoRollout,
) -> Vec<(usize, usize)> {
    let path = &r.trace.path;
    let u16s = |(r, c): (usize, usize)| (r as u16, c as u16);
    let mut out = Vec::new();
    for (i, &s) in path.iter().enumerate() {
        if s == goal {
            break;
        }
        let moved = match (path.get(i + 1), r.trace.failure) {
            (Some(&next), _) => action_between(u16s(s), u16s(next)),
            (None, Some(f)) if f.kind == RolloutFailure::Blocked => Some(0),
            (None, Some(f)) => action_between(u16s(s), u16s(f.at)),
            (None, None) => None,
        };
        let Some(a) = moved else { continue };
        if grid.optimal_actions(ctg, s) & (1 << a) == 0 {
            out.push(s);
        }
    }
    out
}

/// The on-policy demos of `demos` (training demos of `data`, each with its rollout
/// under the model, `rollouts[i]` of `demos[i]`): per rollout the expert's path from up
/// to `picks.first` first and `picks.last` last deviating states, in rollout order.
pub fn on_policy_demos(
    data: &Dataset,
    demos: &[Demo],
    rollouts: &[DemoRollout],
    picks: Picks,
) -> Vec<Demo> {
    let mut out = Vec::new();
    for (demo, r) in demos.iter().zip(rollouts) {
        let grid = data.cost_grid(demo.map);
        let goal = (demo.goal.0 as usize, demo.goal.1 as usize);
        let ctg = grid.cost_to_go(goal);
        let dev = deviations(&grid, &ctg, goal, r);
        let n = dev.len();
        for (i, &s) in dev.iter().enumerate() {
            if i >= picks.first && i + picks.last < n {
                continue;
            }
            if let Some(path) = grid.expert_path(&ctg, s) {
                if path.len() >= 2 {
                    out.push(Demo::from_cells(demo.map, goal, &path));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_metrics::trace::demo_rollout;
    use svin_worlds::{DatasetKind, DatasetMeta, Map, DEFAULT_STEP_WEIGHTS};

    /// One 3x5 map, a wall of impassable cells in row 1 but for column 4.
    fn data() -> Dataset {
        let (h, w) = (3, 5);
        let mut cost = vec![1.0f32; h * w];
        for c in 0..4 {
            cost[w + c] = f32::INFINITY;
        }
        Dataset {
            meta: DatasetMeta {
                kind: DatasetKind::Terrain,
                height: h,
                width: w,
                map_channels: vec![svin_core::model::MapChannel::OrbitalImage],
                step_weights: DEFAULT_STEP_WEIGHTS,
                seed: 0,
                generator: String::new(),
            },
            maps: vec![Map {
                layers: vec![0.0; h * w],
                cost,
            }],
            train: vec![],
            test: vec![],
        }
    }

    #[test]
    fn the_expert_corrects_a_rollout_that_walks_into_the_wall() {
        let data = data();
        let grid = data.cost_grid(0);
        let ctg = grid.cost_to_go((2, 0));
        let demo = Demo::from_cells(0, (2, 0), &grid.expert_path(&ctg, (0, 0)).unwrap());
        let expert = demo.path.clone();
        // The expert goes east along row 0 and round the wall's end. A policy that
        // moves south everywhere (action 5: row + 1) walks into the wall at once.
        let south = svin_worlds::planner::step(3, 5, 0, 0, 5).unwrap();
        assert_eq!(south, (1, 0));
        let r = demo_rollout(&data, &demo, &[5u8; 15]);
        assert_eq!(r.trace.failure.unwrap().kind, RolloutFailure::Impassable);
        let picks = Picks { first: 1, last: 1 };
        let new = on_policy_demos(&data, std::slice::from_ref(&demo), &[r], picks);
        assert_eq!(new.len(), 1);
        assert_eq!(new[0].path, expert, "the deviation was at the start");
        // The expert's own policy never deviates: nothing to add.
        let policy: Vec<u8> = grid.optimal_policy((2, 0));
        let r = demo_rollout(&data, &demo, &policy);
        assert!(r.trace.failure.is_none());
        assert!(on_policy_demos(&data, &[demo], &[r], picks).is_empty());
    }
}
