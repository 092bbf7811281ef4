//! The route on a map no larger than the model's tile: svin-core's plan
//! (reward R and value V_k) and a greedy rollout over passable cells.

use crate::deployed::{reward_and_value, workspace, Query};
use anyhow::{anyhow, Result};
use svin_core::{Model, ACTIONS};

/// svin-core's reward and value maps of the whole map toward `goal`.
pub(crate) fn core_plan(
    model_bytes: &[u8],
    layers: &[f32],
    h: usize,
    w: usize,
    goal: (usize, usize),
) -> Result<(Vec<f32>, Vec<f32>)> {
    let model = Model::parse(model_bytes).map_err(|e| anyhow!("the deployed model: {e}"))?;
    let mut ws = workspace::<f32>();
    reward_and_value(&mut ws, &Query::new(&model, h, w, layers, goal))
}

/// The greedy rollout from `start`: at each cell the passable neighbour of the
/// highest `l_a R(s) + gamma V(s')`; `None` when it revisits a cell (a stall)
/// or has no passable move.
#[allow(clippy::too_many_arguments)]
pub(crate) fn greedy_rollout(
    reward: &[f32],
    value: &[f32],
    passable: &[bool],
    (h, w): (usize, usize),
    step_weights: &[f32; 9],
    gamma: f32,
    start: (usize, usize),
    goal: (usize, usize),
) -> Option<Vec<(usize, usize)>> {
    let mut seen = vec![false; h * w];
    let mut path = vec![start];
    let mut cur = start;
    seen[cur.0 * w + cur.1] = true;
    while cur != goal {
        let s = cur.0 * w + cur.1;
        let mut best: Option<(f32, (usize, usize))> = None;
        for (a, &(dr, dc)) in ACTIONS.iter().enumerate().skip(1) {
            let (r, c) = (cur.0 as isize + dr as isize, cur.1 as isize + dc as isize);
            if r < 0 || c < 0 || r >= h as isize || c >= w as isize {
                continue;
            }
            let n = (r as usize, c as usize);
            if !passable[n.0 * w + n.1] {
                continue;
            }
            let q = step_weights[a] * reward[s] + gamma * value[n.0 * w + n.1];
            if best.is_none_or(|(b, _)| q > b) {
                best = Some((q, n));
            }
        }
        let (_, next) = best?;
        if std::mem::replace(&mut seen[next.0 * w + next.1], true) {
            return None;
        }
        path.push(next);
        cur = next;
    }
    Some(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_nn::vi::DEFAULT_STEP_WEIGHTS;

    #[test]
    fn rollout_follows_value_and_avoids_blocked_cells() {
        let (h, w) = (3, 4);
        // Value rises toward the goal at (1, 3); the direct cell (1, 1) is blocked.
        let value: Vec<f32> = (0..h * w).map(|i| (i % w) as f32 - 3.0).collect();
        let reward = vec![-0.1; h * w];
        let mut passable = vec![true; h * w];
        passable[w + 1] = false;
        let p = greedy_rollout(
            &reward,
            &value,
            &passable,
            (h, w),
            &DEFAULT_STEP_WEIGHTS,
            1.0,
            (1, 0),
            (1, 3),
        )
        .unwrap();
        assert_eq!(*p.last().unwrap(), (1, 3));
        assert!(p.iter().all(|&(r, c)| passable[r * w + c]));
    }

    #[test]
    fn rollout_reports_a_stall() {
        let (h, w) = (1, 3);
        // A value peak away from the goal: the rollout would bounce.
        let value = vec![0.0, 5.0, -5.0];
        let reward = vec![-0.1; 3];
        let passable = vec![true; 3];
        assert!(greedy_rollout(
            &reward,
            &value,
            &passable,
            (h, w),
            &DEFAULT_STEP_WEIGHTS,
            1.0,
            (0, 0),
            (0, 2)
        )
        .is_none());
    }
}
