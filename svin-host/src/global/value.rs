//! The converged global value map toward a goal, from a learned reward.
//!
//! With gamma = 1 and the hard update, the Bellman fixed point
//! `V(goal) = 0, V(s) = max_a (l_a R(s) + V(s + d_a))` is minus the cheapest
//! path cost to the goal with edge cost `l_a * (-R(s))`. Value iteration would
//! need as many sweeps as the longest path has steps (thousands on a 4096
//! world); Dijkstra ([`svin_worlds::planner::CostGrid::cost_to_go`], in f64) is exact in one
//! pass, but needs positive costs: hence the floor of [`cost_floor`].

use svin_worlds::planner::CostGrid;

/// [`cost_floor`] as a share of the median |R|.
pub const FLOOR_FRACTION: f64 = 1e-3;

/// The smallest step cost per unit of l_a: `FLOOR_FRACTION` (1e-3) times the
/// median |R| of the map, or 1e-3 when that median is 0.
///
/// Why: the learned reward is not guaranteed negative, and where R >= 0 the
/// gamma = 1 fixed point does not exist (looping on such cells would gain
/// without bound). Clamping the cost `-R` up to a small positive floor keeps
/// Dijkstra exact and makes such cells nearly free but never profitable, so
/// among them the shortest (fewest-l_a) route wins. A share of the median
/// rather than a fixed constant because the reward's scale is whatever
/// training made it: the floor stays 1000 times below a typical step cost for
/// any scale.
pub fn cost_floor(reward: &[f32]) -> f32 {
    let mut a: Vec<f32> = reward.iter().map(|r| r.abs()).collect();
    if a.is_empty() {
        return FLOOR_FRACTION as f32;
    }
    let mid = a.len() / 2;
    let (_, m, _) = a.select_nth_unstable_by(mid, |x, y| x.total_cmp(y));
    let floor = (FLOOR_FRACTION * *m as f64) as f32;
    if floor > 0.0 && floor.is_finite() {
        floor
    } else {
        FLOOR_FRACTION as f32
    }
}

/// Per-cell step cost `max(-R(s), floor)` (moving with action a from s costs
/// `l_a` times it).
pub fn step_costs(reward: &[f32], floor: f32) -> Vec<f32> {
    reward.iter().map(|&r| (-r).max(floor)).collect()
}

/// The global value map V (`row * w + col`, reward units, `V(goal) = 0`,
/// negative elsewhere): the hard, gamma = 1 Bellman fixed point of the
/// clamped reward `min(R, -floor)` ([`cost_floor`]), i.e. minus the cheapest
/// path cost to `goal` with edge cost `l_a * max(-R(s), floor)`, by Dijkstra
/// in f64. Every cell reaches the goal (all costs are finite), so V is finite.
/// Panics if `reward` is not `h * w` long or the goal is outside.
pub fn global_value(
    reward: &[f32],
    h: usize,
    w: usize,
    goal: (usize, usize),
    step_weights: &[f32; 9],
) -> Vec<f32> {
    assert_eq!(reward.len(), h * w, "reward map size");
    assert!(goal.0 < h && goal.1 < w, "goal outside the map");
    let cost = step_costs(reward, cost_floor(reward));
    CostGrid::new(&cost, h, w, step_weights)
        .cost_to_go(goal)
        .iter()
        .map(|&c| -(c as f32))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_core::ACTIONS;
    use svin_nn::vi::DEFAULT_STEP_WEIGHTS;

    /// The Bellman fixed point by brute force: synchronous hard updates with
    /// gamma = 1 from V = -inf (goal 0) until nothing changes.
    fn bellman(r: &[f32], h: usize, w: usize, goal: (usize, usize), l: &[f32; 9]) -> Vec<f64> {
        let g = goal.0 * w + goal.1;
        let mut v = vec![f64::NEG_INFINITY; h * w];
        v[g] = 0.0;
        loop {
            let mut next = v.clone();
            for s in (0..h * w).filter(|&s| s != g) {
                for (a, &(dr, dc)) in ACTIONS.iter().enumerate().skip(1) {
                    let (rr, cc) = (
                        (s / w) as isize + dr as isize,
                        (s % w) as isize + dc as isize,
                    );
                    if rr < 0 || cc < 0 || rr >= h as isize || cc >= w as isize {
                        continue;
                    }
                    let q = l[a] as f64 * r[s] as f64 + v[rr as usize * w + cc as usize];
                    next[s] = next[s].max(q);
                }
            }
            if next == v {
                return v;
            }
            v = next;
        }
    }

    #[test]
    fn global_value_is_the_bellman_fixed_point() {
        let (h, w) = (5, 6);
        let r: Vec<f32> = (0..h * w)
            .map(|i| -0.1 - ((i * 37 % 11) as f32) * 0.3)
            .collect();
        for goal in [(0, 0), (2, 3), (4, 5)] {
            let v = global_value(&r, h, w, goal, &DEFAULT_STEP_WEIGHTS);
            let b = bellman(&r, h, w, goal, &DEFAULT_STEP_WEIGHTS);
            assert_eq!(v[goal.0 * w + goal.1], 0.0);
            for (x, y) in v.iter().zip(&b) {
                assert!(
                    (*x as f64 - y).abs() < 1e-5 * y.abs().max(1.0),
                    "{x} vs {y}"
                );
            }
        }
    }

    #[test]
    fn global_value_floors_non_negative_rewards() {
        let (h, w) = (4, 4);
        let mut r = vec![-1.0f32; h * w];
        r[5] = 2.0;
        r[6] = 0.0;
        let floor = cost_floor(&r);
        assert!((floor - 1e-3).abs() < 1e-9);
        let clamped: Vec<f32> = r.iter().map(|&x| x.min(-floor)).collect();
        let v = global_value(&r, h, w, (3, 3), &DEFAULT_STEP_WEIGHTS);
        let b = bellman(&clamped, h, w, (3, 3), &DEFAULT_STEP_WEIGHTS);
        assert!(v.iter().all(|x| x.is_finite() && *x <= 0.0));
        for (x, y) in v.iter().zip(&b) {
            assert!((*x as f64 - y).abs() < 1e-5, "{x} vs {y}");
        }
        assert_eq!(cost_floor(&[0.0; 4]), 1e-3);
    }
}
