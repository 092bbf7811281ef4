//! The bearing tie-break: among near-equal actions, the move nearest the goal's
//! direction. On an 8-connected grid many king-move paths to a goal have the same
//! length, so a planner's argmax with the lowest index on ties picks one arbitrary
//! interleaving of axis and diagonal moves, while a rasterised straight drive takes
//! the move the straight-line baseline takes
//! ([`svin_metrics::baselines::straight_line_action`]). This module breaks such
//! ties toward that move, for the exact planner (ties of its cost-to-go) and for a
//! learned planner's Q values (actions within `eps` of the best).
//!
//! "Nearest" is in the straight-line baseline's own sense, so that the readout agrees
//! with it whenever its move is a candidate: with `m` the larger of |dr|, |dc| of
//! `goal - cell`, a move `(ur, uc)` is `max(|dr/m - ur|, |dc/m - uc|)` from the goal
//! direction; the baseline's move minimises it, and ranks first on equal distance.
//! "Stay" ranks last (it heads nowhere): it is taken only when no move is a candidate.

use svin_core::ACTIONS;
use svin_metrics::baselines::straight_line_action;
use svin_worlds::planner::{step, CostGrid};

/// The rank key of action `a` at `cell` toward `goal` (lower is nearer the bearing).
fn key(cell: (usize, usize), goal: (usize, usize), a: usize) -> (f64, bool, usize) {
    if a == 0 {
        return (f64::INFINITY, true, a);
    }
    let dr = goal.0 as f64 - cell.0 as f64;
    let dc = goal.1 as f64 - cell.1 as f64;
    let m = dr.abs().max(dc.abs()).max(1.0);
    let (ur, uc) = ACTIONS[a];
    let d = (dr / m - ur as f64).abs().max((dc / m - uc as f64).abs());
    let not_line = straight_line_action(cell, goal) as usize != a;
    (d, not_line, a)
}

/// The action of the bit set `set` (bit a = action a) nearest the goal's bearing from
/// `cell`; `None` for an empty set. At the goal, "stay" if it is in the set.
pub fn nearest_in(set: u16, cell: (usize, usize), goal: (usize, usize)) -> Option<usize> {
    if cell == goal && set & 1 != 0 {
        return Some(0);
    }
    (0..9).filter(|a| set & (1 << a) != 0).min_by(|&a, &b| {
        let (ka, kb) = (key(cell, goal, a), key(cell, goal, b));
        ka.0.total_cmp(&kb.0)
            .then(ka.1.cmp(&kb.1))
            .then(ka.2.cmp(&kb.2))
    })
}

/// How a planner's greedy action is read off its values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TieRule {
    /// The lowest index among the best (the planners' own argmax).
    Lowest,
    /// The move nearest the goal bearing among those within `eps` of the best.
    Bearing {
        /// Tolerance on Q (the exact planner ignores it: its ties are exact).
        eps: f32,
    },
}

impl TieRule {
    /// Its name in tables: `lowest`, or `bearing` with the tolerance.
    pub fn label(self) -> String {
        match self {
            TieRule::Lowest => "lowest index".into(),
            TieRule::Bearing { eps } => format!("bearing, eps {eps}"),
        }
    }
}

/// The exact planner's policy toward `goal` on `cost` (moves weighted by `l`), ties
/// broken by `rule` ("stay" at the goal and where it is unreachable). `Bearing` with
/// `eps` 0 takes the exact ties ([`CostGrid::optimal_actions`]); with `eps` > 0 every move
/// whose cost to the goal through it is within `eps` (cost units: a flat axis step costs
/// 1) of the optimum is a candidate: the exact planner's Q read out as a learned one's.
pub fn exact_policy(
    cost: &[f32],
    (h, w): (usize, usize),
    l: &[f32; 9],
    goal: (usize, usize),
    rule: TieRule,
) -> Vec<u8> {
    let grid = CostGrid::new(cost, h, w, l);
    let ctg = grid.cost_to_go(goal);
    (0..h * w)
        .map(|s| {
            let cell = (s / w, s % w);
            let set = match rule {
                TieRule::Bearing { eps } if eps > 0.0 && ctg[s] > 0.0 && ctg[s].is_finite() => (1
                    ..9)
                    .filter_map(|a| step(h, w, cell.0, cell.1, a).map(|c| (a, c)))
                    .filter(|&(a, (r, c))| {
                        let via = l[a] as f64 * cost[s] as f64 + ctg[r * w + c];
                        via <= ctg[s] + eps as f64
                    })
                    .fold(0u16, |m, (a, _)| m | (1 << a)),
                _ => grid.optimal_actions(&ctg, cell),
            };
            let a = match rule {
                TieRule::Lowest => (set != 0).then(|| set.trailing_zeros() as usize),
                TieRule::Bearing { .. } => nearest_in(set, cell, goal),
            };
            a.unwrap_or(0) as u8
        })
        .collect()
}

/// A learned planner's policy from its Q values (`q[cell * 9 + a]`, -inf off the grid)
/// and its own greedy `policy`: `Lowest` keeps `policy`; `Bearing` takes, where the
/// best Q is finite, the valid action within `eps` of it nearest the goal bearing.
pub fn q_policy(
    q: &[f32],
    policy: &[u8],
    h: usize,
    w: usize,
    goal: (usize, usize),
    rule: TieRule,
) -> Vec<u8> {
    let TieRule::Bearing { eps } = rule else {
        return policy.to_vec();
    };
    (0..h * w)
        .map(|s| {
            let cell = (s / w, s % w);
            let qs = &q[s * 9..s * 9 + 9];
            let valid = |a: usize| a == 0 || step(h, w, cell.0, cell.1, a).is_some();
            let best = (0..9)
                .filter(|&a| valid(a))
                .map(|a| qs[a])
                .fold(f32::NEG_INFINITY, f32::max);
            if !best.is_finite() {
                return policy[s];
            }
            let set = (0..9)
                .filter(|&a| valid(a) && qs[a] >= best - eps)
                .fold(0u16, |m, a| m | (1 << a));
            nearest_in(set, cell, goal).map_or(policy[s], |a| a as u8)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_worlds::DEFAULT_STEP_WEIGHTS;

    #[test]
    fn bearing_picks_the_straight_line_move_among_optimal_ones() {
        // Goal 6 rows down, 2 columns right: S (5) and SE (4) both optimal on a uniform
        // cost; the straight line takes S (2 * 2 < 6), the lowest index SE.
        let (h, w) = (10, 10);
        let cost = vec![1.0f32; h * w];
        let l = DEFAULT_STEP_WEIGHTS;
        let goal = (7, 4);
        let low = exact_policy(&cost, (h, w), &l, goal, TieRule::Lowest);
        let bear = exact_policy(&cost, (h, w), &l, goal, TieRule::Bearing { eps: 0.0 });
        assert_eq!(low[w + 2], 4);
        assert_eq!(bear[w + 2], 5);
        // On uniform ground the bearing-tied exact planner is the straight line.
        for (s, &a) in bear.iter().enumerate() {
            assert_eq!(a, straight_line_action((s / w, s % w), goal), "cell {s}");
        }
        // Whatever the tolerance, on uniform ground the straight line's move is optimal,
        // so a candidate, and ranks first (from 2 - sqrt 2 on, other moves join it).
        for eps in [0.1, 0.7, 3.0] {
            let near = exact_policy(&cost, (h, w), &l, goal, TieRule::Bearing { eps });
            assert_eq!(near, bear, "eps {eps}");
        }
        // Costlier cells on the straight line: the exact planner leaves it, the readout
        // within 1 of the optimum stays on it.
        let mut rough = cost.clone();
        rough[2 * w + 2] = 1.5;
        let exact = exact_policy(&rough, (h, w), &l, goal, TieRule::Bearing { eps: 0.0 });
        let near = exact_policy(&rough, (h, w), &l, goal, TieRule::Bearing { eps: 1.0 });
        assert_eq!(near[w + 2], 5);
        assert_ne!(exact[w + 2], 5);
        // A move that is not optimal is never taken, however near the bearing.
        assert_eq!(nearest_in(1 << 4, (1, 2), goal), Some(4));
        assert_eq!(nearest_in(0, (1, 2), goal), None);
        assert_eq!(nearest_in(1 | (1 << 3), (1, 2), goal), Some(3));
        assert_eq!(nearest_in(1 | (1 << 3), goal, goal), Some(0));
    }

    #[test]
    fn q_readout_takes_near_ties_within_eps_only() {
        let (h, w) = (3, 3);
        let goal = (2, 2);
        let mut q = vec![f32::NEG_INFINITY; h * w * 9];
        // Cell (0, 1): goal 2 down, 1 right, bearing SE (4); S (5) best by 0.05.
        let s = 1;
        for (a, v) in [
            (0, -3.0),
            (3, -2.0),
            (4, -1.05),
            (5, -1.0),
            (6, -1.5),
            (7, -2.5),
        ] {
            q[s * 9 + a] = v;
        }
        let policy = vec![5u8; h * w];
        let own = q_policy(&q, &policy, h, w, goal, TieRule::Lowest);
        assert_eq!(own, policy);
        let tight = q_policy(&q, &policy, h, w, goal, TieRule::Bearing { eps: 0.01 });
        assert_eq!(tight[s], 5);
        let loose = q_policy(&q, &policy, h, w, goal, TieRule::Bearing { eps: 0.1 });
        assert_eq!(loose[s], 4);
        // Cells without finite Q keep the planner's own action.
        assert_eq!(loose[0], 5);
    }
}
