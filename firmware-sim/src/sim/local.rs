//! The local planner: exact shortest paths over the sensor window, on the TRUE cost, with
//! terminal costs at the window's horizon.
//!
//! The window is the disk of radius `radius` cells around the rover (`dr^2 + dc^2 <= r^2`),
//! clipped by the world. Moving with action a from cell u costs `l_a * cost(u)`, the model of
//! `svin-train/src/planner.rs`. Only cells of finite cost are ever entered, so every path this
//! planner returns is hazard-free: that is the rover's safety guarantee.
//!
//! Terminals: every *horizon* cell (a passable window cell with a world neighbour outside
//! the window) with its terminal cost `T(t)` from the caller (e.g. the calibrated value map,
//! or straight-line distance), and the goal with `T = 0` when it lies inside the window. The
//! planner picks the terminal minimising `D(t) + T(t)`, `D` being the window's true
//! shortest-path cost from the rover (ties: lowest world cell index), and returns the path.

use std::collections::BinaryHeap;
use svin_core::ACTIONS;
use svin_train::planner::Entry;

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

/// Plans over `window` on the true `cost` (`row * world_w + col`, infinite = impassable).
/// `terminal(cell)` gives `T` of a horizon cell (`None` = not a terminal). Returns `None`
/// when no terminal is reachable (the rover is walled in inside its window) or the rover's
/// own cell is impassable. With `revisit = None` the result is the exact optimum of
/// `D(t) + T(t)`.
pub fn plan(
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
    // Dense bookkeeping over the window's bounding box.
    let r = window.radius;
    let (br0, bc0) = (
        window.center.0.saturating_sub(r),
        window.center.1.saturating_sub(r),
    );
    let (br1, bc1) = (
        (window.center.0 + r).min(wh - 1),
        (window.center.1 + r).min(ww - 1),
    );
    let bw = bc1 - bc0 + 1;
    let bh = br1 - br0 + 1;
    let idx = |row: usize, col: usize| (row - br0) * bw + (col - bc0);
    let mut dist = vec![f64::INFINITY; bh * bw];
    let mut prev = vec![usize::MAX; bh * bw];
    let mut heap = BinaryHeap::new();
    dist[idx(window.center.0, window.center.1)] = 0.0;
    heap.push(Entry {
        cost: 0.0,
        cell: s0,
    });
    while let Some(Entry { cost: d, cell }) = heap.pop() {
        let (ur, uc) = (cell / ww, cell % ww);
        if d > dist[idx(ur, uc)] {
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
            let vi = idx(vr, vc);
            if nd < dist[vi] {
                dist[vi] = nd;
                prev[vi] = cell;
                heap.push(Entry {
                    cost: nd,
                    cell: vr * ww + vc,
                });
            }
        }
    }
    // Best terminal, scanned in world-index order (deterministic ties).
    let mut best: Option<(f64, usize, bool)> = None;
    for row in br0..=br1 {
        for col in bc0..=bc1 {
            let d = dist[idx(row, col)];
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
                    best = Some((j, row * ww + col, is_goal));
                }
            }
        }
    }
    let (objective, end, reaches_goal) = best?;
    let mut path = vec![(end / ww, end % ww)];
    let mut cur = end;
    while cur != s0 {
        cur = prev[idx(cur / ww, cur % ww)];
        path.push((cur / ww, cur % ww));
    }
    path.reverse();
    Some(LocalPlan {
        path_cost: dist[idx(end / ww, end % ww)],
        path,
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
