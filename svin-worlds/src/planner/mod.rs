//! Expert planner: exact shortest paths under the planning model of
//! DESIGN.md section 5 (moving with action a from s costs `l_a * cost(s)`), on a
//! [`CostGrid`].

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

/// A cost map as the planner reads it: `cost[row * w + col]` on an `h x w` grid
/// (`f32::INFINITY` for impassable cells), where moving with action a from s costs
/// `step_weights[a] * cost[s]`. The exact planner's queries are its methods.
#[derive(Clone, Copy, Debug)]
pub struct CostGrid<'a> {
    cost: &'a [f32],
    h: usize,
    w: usize,
    step_weights: &'a [f32; 9],
}

impl<'a> CostGrid<'a> {
    /// `cost` on an `h x w` grid, moves weighted by `step_weights`. Panics unless `cost`
    /// is `h * w` long.
    pub fn new(cost: &'a [f32], h: usize, w: usize, step_weights: &'a [f32; 9]) -> Self {
        assert_eq!(cost.len(), h * w, "cost map size");
        CostGrid {
            cost,
            h,
            w,
            step_weights,
        }
    }

    /// Minimum cost from every cell to `goal` (`f64::INFINITY` where the goal
    /// cannot be reached or the cell is impassable), by reverse Dijkstra.
    pub fn cost_to_go(&self, goal: (usize, usize)) -> Vec<f64> {
        self.reverse_dijkstra(goal).0
    }

    /// [`CostGrid::cost_to_go`] and, per cell, the Dijkstra tree's next cell toward the
    /// goal (`usize::MAX` at the goal and where it is unreachable): the neighbour whose
    /// settling first gave the cell its final cost. Among several optimal successors that
    /// is the one settled first, i.e. the one closest to the goal (a diagonal before a
    /// straight move), then the lowest cell index, up to float rounding of the summed
    /// costs: the rule of an expert that follows Dijkstra predecessors, like the public
    /// VIN generator's.
    pub fn reverse_dijkstra(&self, goal: (usize, usize)) -> (Vec<f64>, Vec<usize>) {
        let (h, w) = (self.h, self.w);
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
            for (a, &(dr, dc)) in ACTIONS.iter().enumerate().skip(1) {
                let ur = vr as isize - dr as isize;
                let uc = vc as isize - dc as isize;
                if ur < 0 || uc < 0 || ur as usize >= h || uc as usize >= w {
                    continue;
                }
                let u = ur as usize * w + uc as usize;
                let cu = self.cost[u] as f64;
                if !cu.is_finite() {
                    continue;
                }
                let nd = d + self.step_weights[a] as f64 * cu;
                if nd < dist[u] {
                    dist[u] = nd;
                    next[u] = cell;
                    heap.push(Entry { cost: nd, cell: u });
                }
            }
        }
        (dist, next)
    }

    /// The actions at `cell` that are optimal under `ctg` (from
    /// [`CostGrid::cost_to_go`]), as a bit set (bit a). At the goal only "stay" is
    /// optimal. Empty where the goal is unreachable.
    pub fn optimal_actions(&self, ctg: &[f64], cell: (usize, usize)) -> u16 {
        let (h, w) = (self.h, self.w);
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
                let via = self.step_weights[a] as f64 * self.cost[s] as f64 + ctg[r * w + c];
                if (via - ctg[s]).abs() <= OPTIMAL_TOLERANCE * ctg[s].max(1.0) {
                    set |= 1 << a;
                }
            }
        }
        set
    }

    /// The exact planner's greedy policy toward `goal`: at every cell the optimal action
    /// ([`CostGrid::optimal_actions`]) with the lowest index, "stay" at the goal and where
    /// the goal is unreachable.
    pub fn optimal_policy(&self, goal: (usize, usize)) -> Vec<u8> {
        let ctg = self.cost_to_go(goal);
        let w = self.w;
        (0..self.h * w)
            .map(|s| {
                let set = self.optimal_actions(&ctg, (s / w, s % w));
                if set == 0 {
                    0
                } else {
                    set.trailing_zeros() as u8
                }
            })
            .collect()
    }

    /// The expert path from `start` to the goal of `ctg` (both included), following at
    /// each state the optimal action with the lowest index; `None` if unreachable.
    pub fn expert_path(&self, ctg: &[f64], start: (usize, usize)) -> Option<Vec<(usize, usize)>> {
        self.expert_path_with(ctg, start, |_, set| (1..9).find(|a| set & (1 << a) != 0))
    }

    /// The expert path from `start` to the goal of `ctg` (both included): at each
    /// state `choose(cell, optimal_set)` picks the action among the optimal ones
    /// ([`CostGrid::optimal_actions`]); `None` if unreachable or `choose` gives up.
    pub fn expert_path_with(
        &self,
        ctg: &[f64],
        start: (usize, usize),
        mut choose: impl FnMut((usize, usize), u16) -> Option<usize>,
    ) -> Option<Vec<(usize, usize)>> {
        let (h, w) = (self.h, self.w);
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
            let set = self.optimal_actions(ctg, cur);
            let a = choose(cur, set).filter(|&a| set & (1 << a) != 0)?;
            cur = step(h, w, cur.0, cur.1, a)?;
            path.push(cur);
        }
        None
    }

    /// True cost of a path: sum over its moves of `l_a * cost(from)`.
    pub fn path_cost(&self, path: &[(usize, usize)]) -> f64 {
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
                self.step_weights[a] as f64 * self.cost[p[0].0 * self.w + p[0].1] as f64
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: [f32; 9] = crate::DEFAULT_STEP_WEIGHTS;

    #[test]
    fn open_grid_is_octile_distance() {
        let (h, w) = (5, 7);
        let cost = vec![1.0f32; h * w];
        let grid = CostGrid::new(&cost, h, w, &L);
        let ctg = grid.cost_to_go((0, 0));
        // From (4, 6): 4 diagonals + 2 straights.
        let expect = 4.0 * std::f32::consts::SQRT_2 as f64 + 2.0;
        assert!((ctg[4 * w + 6] - expect).abs() < 1e-9);
        let path = grid.expert_path(&ctg, (4, 6)).unwrap();
        assert_eq!(path.first(), Some(&(4, 6)));
        assert_eq!(path.last(), Some(&(0, 0)));
        assert!((grid.path_cost(&path) - expect).abs() < 1e-9);
    }

    #[test]
    fn walls_block_and_unreachable_is_none() {
        let (h, w) = (3, 3);
        let inf = f32::INFINITY;
        let cost = vec![1.0, inf, 1.0, 1.0, inf, 1.0, 1.0, inf, 1.0];
        let grid = CostGrid::new(&cost, h, w, &L);
        let ctg = grid.cost_to_go((0, 0));
        assert!(ctg[2].is_infinite());
        assert!(grid.expert_path(&ctg, (2, 2)).is_none());
        assert_eq!(grid.optimal_actions(&ctg, (2, 2)), 0);
        assert_eq!(grid.optimal_actions(&ctg, (0, 0)), 1);
    }
}
