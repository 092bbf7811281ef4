//! The local planner: exact shortest paths over the sensor window, on the TRUE cost, with
//! terminal costs at the window's horizon.
//!
//! The window is the disk of radius `radius` cells around the rover (`dr^2 + dc^2 <= r^2`),
//! clipped by the world. Moving with action a from cell u costs `l_a * cost(u)`, the model of
//! `svin-train/src/planner/`. Only cells of finite cost are ever entered, so every path this
//! planner returns is hazard-free: that is the rover's safety guarantee.
//!
//! Terminals: every *horizon* cell (a passable window cell with a world neighbour outside
//! the window) with its terminal cost `T(t)` from the caller (e.g. the calibrated value map,
//! or straight-line distance), and the goal with `T = 0` when it lies inside the window. The
//! planner picks the terminal minimising `D(t) + T(t)`, `D` being the window's true
//! shortest-path cost from the rover (ties: lowest world cell index), and returns the path.

use std::collections::BinaryHeap;
use svin_core::ACTIONS;
use svin_worlds::planner::Entry;

/// A local plan.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalPlan {
    /// World cells from the rover (first) to the chosen terminal (last).
    pub path: Vec<(usize, usize)>,
    /// `D(t) + T(t)` of the chosen terminal.
    pub objective: f64,
    /// Planning cost of `path` (`D(t)`: true cost, plus revisit penalties if any).
    pub path_cost: f64,
    /// Whether the terminal is the goal.
    pub reaches_goal: bool,
}

/// The sensor window: which world cells the rover knows the true cost of.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    /// Rover cell.
    pub center: (usize, usize),
    /// Sensor radius (cells).
    pub radius: usize,
    /// World rows.
    pub world_h: usize,
    /// World columns.
    pub world_w: usize,
}

impl Window {
    /// Whether (row, col), which may lie off the world, is a world cell inside the disk.
    pub fn contains(&self, r: isize, c: isize) -> bool {
        if r < 0 || c < 0 || r as usize >= self.world_h || c as usize >= self.world_w {
            return false;
        }
        let dr = r - self.center.0 as isize;
        let dc = c - self.center.1 as isize;
        dr * dr + dc * dc <= (self.radius * self.radius) as isize
    }

    /// Whether a window cell has a world neighbour outside the window (so paths leave here).
    pub fn is_horizon(&self, r: usize, c: usize) -> bool {
        ACTIONS[1..].iter().any(|&(dr, dc)| {
            let (nr, nc) = (r as isize + dr as isize, c as isize + dc as isize);
            let in_world =
                nr >= 0 && nc >= 0 && (nr as usize) < self.world_h && (nc as usize) < self.world_w;
            in_world && !self.contains(nr, nc)
        })
    }
}

/// Revisit penalty: entering world cell `v` costs `per_visit * visits[v]` on top of its
/// true move cost (`visits` is `row * world_w + col`). The loop passes the rover's own visit
/// counts so that, when the guidance changes from one replan to the next (each replan sees a
/// new tile and tile goal), the rover does not oscillate between two choices forever: every
/// return to ground already driven gets dearer. Driven costs are always measured on the true
/// cost alone.
#[derive(Debug, Clone, Copy)]
pub struct Revisit<'a> {
    /// Visits per world cell.
    pub visits: &'a [u16],
    /// Cost units per earlier visit.
    pub per_visit: f64,
}

/// The window's bounding box, with dense per-cell bookkeeping of the search.
struct Search {
    /// World row and column of the box's top-left cell.
    row0: usize,
    col0: usize,
    /// World row and column of the box's bottom-right cell (inclusive).
    row1: usize,
    col1: usize,
    /// World columns (to turn world cells into indices).
    world_w: usize,
    /// Shortest planning cost from the rover per box cell (infinite = not reached).
    dist: Vec<f64>,
    /// World index of each box cell's predecessor on its shortest path.
    prev: Vec<usize>,
}

impl Search {
    fn new(window: &Window) -> Search {
        let r = window.radius;
        let (row0, col0) = (
            window.center.0.saturating_sub(r),
            window.center.1.saturating_sub(r),
        );
        let (row1, col1) = (
            (window.center.0 + r).min(window.world_h - 1),
            (window.center.1 + r).min(window.world_w - 1),
        );
        let cells = (row1 - row0 + 1) * (col1 - col0 + 1);
        Search {
            row0,
            col0,
            row1,
            col1,
            world_w: window.world_w,
            dist: vec![f64::INFINITY; cells],
            prev: vec![usize::MAX; cells],
        }
    }

    /// Box index of a world cell inside the box.
    fn idx(&self, row: usize, col: usize) -> usize {
        (row - self.row0) * (self.col1 - self.col0 + 1) + (col - self.col0)
    }

    /// Box index of a world index.
    fn at(&self, cell: usize) -> usize {
        self.idx(cell / self.world_w, cell % self.world_w)
    }

    /// Dijkstra from the rover over the window's passable cells.
    fn run(
        &mut self,
        cost: &[f32],
        window: &Window,
        step_weights: &[f32; 9],
        revisit: Option<Revisit<'_>>,
    ) {
        let ww = self.world_w;
        let s0 = window.center.0 * ww + window.center.1;
        let mut heap = BinaryHeap::new();
        let i0 = self.at(s0);
        self.dist[i0] = 0.0;
        heap.push(Entry {
            cost: 0.0,
            cell: s0,
        });
        while let Some(Entry { cost: d, cell }) = heap.pop() {
            let (ur, uc) = (cell / ww, cell % ww);
            if d > self.dist[self.idx(ur, uc)] {
                continue;
            }
            let cu = cost[cell] as f64;
            for (a, &(dr, dc)) in ACTIONS.iter().enumerate().skip(1) {
                let (vr, vc) = (ur as isize + dr as isize, uc as isize + dc as isize);
                if !window.contains(vr, vc) {
                    continue;
                }
                let (vr, vc) = (vr as usize, vc as usize);
                if !cost[vr * ww + vc].is_finite() {
                    continue;
                }
                let mut nd = d + step_weights[a] as f64 * cu;
                if let Some(rv) = &revisit {
                    nd += rv.per_visit * rv.visits[vr * ww + vc] as f64;
                }
                let vi = self.idx(vr, vc);
                if nd < self.dist[vi] {
                    self.dist[vi] = nd;
                    self.prev[vi] = cell;
                    heap.push(Entry {
                        cost: nd,
                        cell: vr * ww + vc,
                    });
                }
            }
        }
    }

    /// The reached terminal minimising `D(t) + T(t)`, scanned in world-index order
    /// (deterministic ties): `(objective, world index, is the goal)`.
    fn best_terminal(
        &self,
        window: &Window,
        goal: (usize, usize),
        terminal: &dyn Fn((usize, usize)) -> Option<f64>,
    ) -> Option<(f64, usize, bool)> {
        let mut best: Option<(f64, usize, bool)> = None;
        for row in self.row0..=self.row1 {
            for col in self.col0..=self.col1 {
                let d = self.dist[self.idx(row, col)];
                if !d.is_finite() {
                    continue;
                }
                let is_goal = (row, col) == goal;
                let t = if is_goal {
                    Some(0.0)
                } else if window.is_horizon(row, col) {
                    terminal((row, col))
                } else {
                    None
                };
                if let Some(t) = t {
                    let j = d + t;
                    if best.is_none_or(|(bj, _, _)| j < bj) {
                        best = Some((j, row * self.world_w + col, is_goal));
                    }
                }
            }
        }
        best
    }

    /// World cells of the shortest path from world index `start` to world index `end`.
    fn path(&self, start: usize, end: usize) -> Vec<(usize, usize)> {
        let ww = self.world_w;
        let mut path = vec![(end / ww, end % ww)];
        let mut cur = end;
        while cur != start {
            cur = self.prev[self.at(cur)];
            path.push((cur / ww, cur % ww));
        }
        path.reverse();
        path
    }
}

/// Plans over `window` on the true `cost` (`row * world_w + col`, infinite = impassable).
/// `terminal(cell)` gives `T` of a horizon cell (`None` = not a terminal). Returns `None`
/// when no terminal is reachable (the rover is walled in inside its window) or the rover's
/// own cell is impassable. With `revisit = None` the result is the exact optimum of
/// `D(t) + T(t)`.
pub fn plan_window(
    cost: &[f32],
    window: &Window,
    step_weights: &[f32; 9],
    goal: (usize, usize),
    terminal: &dyn Fn((usize, usize)) -> Option<f64>,
    revisit: Option<Revisit<'_>>,
) -> Option<LocalPlan> {
    let (wh, ww) = (window.world_h, window.world_w);
    assert_eq!(cost.len(), wh * ww, "cost map size");
    let s0 = window.center.0 * ww + window.center.1;
    if !cost[s0].is_finite() {
        return None;
    }
    let mut search = Search::new(window);
    search.run(cost, window, step_weights, revisit);
    let (objective, end, reaches_goal) = search.best_terminal(window, goal, terminal)?;
    Some(LocalPlan {
        path_cost: search.dist[search.at(end)],
        path: search.path(s0, end),
        objective,
        reaches_goal,
    })
}

/// Octile distance between two cells (`l` = 1 straight, sqrt 2 diagonal): the true cost of
/// the straight-line path on the cheapest ground (cost 1), so an admissible heuristic.
pub fn octile(a: (usize, usize), b: (usize, usize)) -> f64 {
    let dr = a.0.abs_diff(b.0) as f64;
    let dc = a.1.abs_diff(b.1) as f64;
    let (lo, hi) = if dr < dc { (dr, dc) } else { (dc, dr) };
    (hi - lo) + lo * std::f64::consts::SQRT_2
}
