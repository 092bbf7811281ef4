//! Expert planner: exact shortest paths under the planning model of
//! DESIGN.md section 3 (moving with action a from s costs `l_a * cost(s)`).

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use svin_core::ACTIONS;

pub mod tie_rule;
pub use tie_rule::TieRule;

/// Relative tolerance when deciding whether an action is optimal.
pub const OPTIMAL_TOLERANCE: f64 = 1e-9;

/// A Dijkstra queue entry: a `BinaryHeap<Entry>` pops the lowest cost first,
/// ties by the lowest cell index, so every search is deterministic.
#[derive(PartialEq, Debug)]
pub struct Entry {
    /// Path cost so far.
    pub cost: f64,
    /// Flat cell index.
    pub cell: usize,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on cost, ties by lowest cell index: deterministic.
        other
            .cost
            .total_cmp(&self.cost)
            .then_with(|| other.cell.cmp(&self.cell))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Cell reached from `(row, col)` by action `a`, or `None` off the grid.
pub fn step(h: usize, w: usize, row: usize, col: usize, a: usize) -> Option<(usize, usize)> {
    let (dr, dc) = ACTIONS[a];
    let r = row as isize + dr as isize;
    let c = col as isize + dc as isize;
    (r >= 0 && c >= 0 && (r as usize) < h && (c as usize) < w).then_some((r as usize, c as usize))
}

/// Minimum cost from every cell to `goal` (`f64::INFINITY` where the goal
/// cannot be reached or the cell is impassable), by reverse Dijkstra.
/// `cost` is `row * w + col`, `f32::INFINITY` for impassable cells.
pub fn cost_to_go(
    cost: &[f32],
    h: usize,
    w: usize,
    goal: (usize, usize),
    step_weights: &[f32; 9],
) -> Vec<f64> {
    reverse_dijkstra(cost, h, w, goal, step_weights).0
}

/// [`cost_to_go`] and, per cell, the Dijkstra tree's next cell toward the goal
/// (`usize::MAX` at the goal and where it is unreachable): the neighbour whose
/// settling first gave the cell its final cost. Among several optimal
/// successors that is the one settled first, i.e. the one closest to the goal
/// (a diagonal before a straight move), then the lowest cell index, up to
/// float rounding of the summed costs: the rule of an expert that follows
/// Dijkstra predecessors, like the public VIN generator's.
pub fn reverse_dijkstra(
    cost: &[f32],
    h: usize,
    w: usize,
    goal: (usize, usize),
    step_weights: &[f32; 9],
) -> (Vec<f64>, Vec<usize>) {
    assert_eq!(cost.len(), h * w, "cost map size");
    let mut dist = vec![f64::INFINITY; h * w];
    let mut next = vec![usize::MAX; h * w];
    let g = goal.0 * w + goal.1;
    dist[g] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push(Entry { cost: 0.0, cell: g });
    while let Some(Entry { cost: d, cell }) = heap.pop() {
        if d > dist[cell] {
            continue;
        }
        let (vr, vc) = (cell / w, cell % w);
        // Predecessors u with u + d_a = v, i.e. u = v - d_a.
        for a in 1..9 {
            let (dr, dc) = ACTIONS[a];
            let ur = vr as isize - dr as isize;
            let uc = vc as isize - dc as isize;
            if ur < 0 || uc < 0 || ur as usize >= h || uc as usize >= w {
                continue;
            }
            let u = ur as usize * w + uc as usize;
            let cu = cost[u] as f64;
            if !cu.is_finite() {
                continue;
            }
            let nd = d + step_weights[a] as f64 * cu;
            if nd < dist[u] {
                dist[u] = nd;
                next[u] = cell;
                heap.push(Entry { cost: nd, cell: u });
            }
        }
    }
    (dist, next)
}

/// The actions at `(row, col)` that are optimal under `ctg` (from
/// [`cost_to_go`]), as a bit set (bit a). At the goal only "stay" is optimal.
/// Empty where the goal is unreachable.
pub fn optimal_actions(
    cost: &[f32],
    ctg: &[f64],
    h: usize,
    w: usize,
    cell: (usize, usize),
    step_weights: &[f32; 9],
) -> u16 {
    let s = cell.0 * w + cell.1;
    if ctg[s] == 0.0 {
        return 1;
    }
    if !ctg[s].is_finite() {
        return 0;
    }
    let mut set = 0u16;
    // `a` is an action index into ACTIONS (via `step`) and step_weights alike.
    #[allow(clippy::needless_range_loop)]
    for a in 1..9 {
        if let Some((r, c)) = step(h, w, cell.0, cell.1, a) {
            let via = step_weights[a] as f64 * cost[s] as f64 + ctg[r * w + c];
            if (via - ctg[s]).abs() <= OPTIMAL_TOLERANCE * ctg[s].max(1.0) {
                set |= 1 << a;
            }
        }
    }
    set
}

/// The exact planner's greedy policy on `cost` toward `goal`: at every cell the optimal
/// action ([`optimal_actions`]) with the lowest index, "stay" at the goal and where the goal
/// is unreachable.
pub fn optimal_policy(
    cost: &[f32],
    h: usize,
    w: usize,
    goal: (usize, usize),
    step_weights: &[f32; 9],
) -> Vec<u8> {
    let ctg = cost_to_go(cost, h, w, goal, step_weights);
    (0..h * w)
        .map(|s| {
            let set = optimal_actions(cost, &ctg, h, w, (s / w, s % w), step_weights);
            if set == 0 {
                0
            } else {
                set.trailing_zeros() as u8
            }
        })
        .collect()
}

/// The expert path from `start` to `goal` (both included), following at each
/// state the optimal action with the lowest index; `None` if unreachable.
pub fn expert_path(
    cost: &[f32],
    ctg: &[f64],
    h: usize,
    w: usize,
    start: (usize, usize),
    step_weights: &[f32; 9],
) -> Option<Vec<(usize, usize)>> {
    expert_path_with(cost, ctg, h, w, start, step_weights, |_, set| {
        (1..9).find(|a| set & (1 << a) != 0)
    })
}

/// The expert path from `start` to the goal of `ctg` (both included): at each
/// state `choose(cell, optimal_set)` picks the action among the optimal ones
/// ([`optimal_actions`]); `None` if unreachable or `choose` gives up.
pub fn expert_path_with(
    cost: &[f32],
    ctg: &[f64],
    h: usize,
    w: usize,
    start: (usize, usize),
    step_weights: &[f32; 9],
    mut choose: impl FnMut((usize, usize), u16) -> Option<usize>,
) -> Option<Vec<(usize, usize)>> {
    if !ctg[start.0 * w + start.1].is_finite() {
        return None;
    }
    let mut path = vec![start];
    let mut cur = start;
    // A shortest path visits each cell at most once.
    for _ in 0..h * w {
        if ctg[cur.0 * w + cur.1] == 0.0 {
            return Some(path);
        }
        let set = optimal_actions(cost, ctg, h, w, cur, step_weights);
        let a = choose(cur, set).filter(|&a| set & (1 << a) != 0)?;
        cur = step(h, w, cur.0, cur.1, a)?;
        path.push(cur);
    }
    None
}

/// True cost of a path: sum over its moves of `l_a * cost(from)`.
pub fn path_cost(cost: &[f32], w: usize, path: &[(usize, usize)], step_weights: &[f32; 9]) -> f64 {
    path.windows(2)
        .map(|p| {
            let (dr, dc) = (
                p[1].0 as isize - p[0].0 as isize,
                p[1].1 as isize - p[0].1 as isize,
            );
            let a = ACTIONS
                .iter()
                .position(|&(r, c)| r as isize == dr && c as isize == dc)
                .expect("consecutive path cells must be one action apart");
            step_weights[a] as f64 * cost[p[0].0 * w + p[0].1] as f64
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: [f32; 9] = crate::data::DEFAULT_STEP_WEIGHTS;

    #[test]
    fn open_grid_is_octile_distance() {
        let (h, w) = (5, 7);
        let cost = vec![1.0f32; h * w];
        let ctg = cost_to_go(&cost, h, w, (0, 0), &L);
        // From (4, 6): 4 diagonals + 2 straights.
        let expect = 4.0 * std::f32::consts::SQRT_2 as f64 + 2.0;
        assert!((ctg[4 * w + 6] - expect).abs() < 1e-9);
        let path = expert_path(&cost, &ctg, h, w, (4, 6), &L).unwrap();
        assert_eq!(path.first(), Some(&(4, 6)));
        assert_eq!(path.last(), Some(&(0, 0)));
        assert!((path_cost(&cost, w, &path, &L) - expect).abs() < 1e-9);
    }

    #[test]
    fn walls_block_and_unreachable_is_none() {
        let (h, w) = (3, 3);
        let inf = f32::INFINITY;
        let cost = vec![1.0, inf, 1.0, 1.0, inf, 1.0, 1.0, inf, 1.0];
        let ctg = cost_to_go(&cost, h, w, (0, 0), &L);
        assert!(ctg[2].is_infinite());
        assert!(expert_path(&cost, &ctg, h, w, (2, 2), &L).is_none());
        assert_eq!(optimal_actions(&cost, &ctg, h, w, (2, 2), &L), 0);
        assert_eq!(optimal_actions(&cost, &ctg, h, w, (0, 0), &L), 1);
    }
}
