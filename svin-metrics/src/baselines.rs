//! Two planners without learning, scored on any dataset exactly as a model is
//! ([`super::evaluate_with`] on their greedy policies), the bar a learned
//! planner must clear:
//!
//! - *straight line*: at every cell the first move of the straight line from
//!   that cell to the goal, the king move nearest the goal's direction: one step
//!   along the major axis of (goal - cell), plus one along the minor axis when
//!   the minor offset is at least half the major one. Blind to the terrain, it
//!   heads for the goal from wherever it is (its route from the start re-aims at
//!   every cell, so it bows off the start-goal segment by up to about an eighth
//!   of its length); it never stalls, so its rollout fails only by entering a cell
//!   the dataset's cost makes impassable.
//! - *slope cost*: the exact planner ([`svin_worlds::planner::CostGrid`]) on
//!   the cost a planner would use from the DTM alone, [`svin_host::route::slope_cost`]
//!   (`1 + (slope / 15 deg)^2`, impassable past the route's slope limit),
//!   the slope from the map's elevation layer; `None` on maps without one.

use super::{evaluate_with, DemoScore, EvalResult, PlanOut, PlanRequest};
use anyhow::{Context, Result};
use serde::Serialize;
use svin_core::model::MapChannel;
use svin_core::ACTIONS;
use svin_host::route::{Dtm, DEFAULT_MAX_SLOPE_DEG};
use svin_worlds::planner::CostGrid;
use svin_worlds::{Dataset, Demo, Map};

/// The action of the straight-line planner at `cell` toward `goal` (0 at the goal).
pub fn straight_line_action(cell: (usize, usize), goal: (usize, usize)) -> u8 {
    let dr = goal.0 as i64 - cell.0 as i64;
    let dc = goal.1 as i64 - cell.1 as i64;
    let m = dr.abs().max(dc.abs());
    if m == 0 {
        return 0;
    }
    // Rounds dr / m and dc / m to -1, 0 or 1, halves away from zero.
    let unit = |d: i64| d.signum() * (2 * d.abs() >= m) as i64;
    let (ur, uc) = (unit(dr), unit(dc));
    ACTIONS
        .iter()
        .position(|&(r, c)| r as i64 == ur && c as i64 == uc)
        .expect("a king move") as u8
}

/// The straight-line planner's policy on an `h` x `w` grid.
pub fn straight_line_policy(h: usize, w: usize, goal: (usize, usize)) -> Vec<u8> {
    (0..h * w)
        .map(|s| straight_line_action((s / w, s % w), goal))
        .collect()
}

/// `map`'s elevation layer as a DTM in metres on the dataset's cells (the units its
/// channels state), `None` without an elevation layer.
pub fn map_dtm(data: &Dataset, map: &Map) -> Option<Dtm> {
    let ch = data
        .meta
        .map_channels
        .iter()
        .position(|&c| c == MapChannel::Elevation)?;
    let (h, w) = (data.meta.height, data.meta.width);
    let units = svin_worlds::units::input_units(&data.meta.map_channels);
    let cell = super::deviation::cell_size_m(data);
    let elevation = map
        .layer(ch, h, w)
        .iter()
        .map(|&v| v * units.elevation_unit_m)
        .collect();
    Some(Dtm {
        height: h,
        width: w,
        cell_m: (cell, cell),
        elevation,
    })
}

/// The slope-cost map of `map` (its elevation layer), `None` without one.
pub fn slope_cost_map(data: &Dataset, map: &Map) -> Option<Vec<f32>> {
    map_dtm(data, map).map(|dtm| dtm.slope_cost(DEFAULT_MAX_SLOPE_DEG))
}

/// A baseline's figures, as `eval --json` prints them.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct BaselineReport {
    /// Its action equals the demonstrated one.
    pub accuracy: f64,
    /// Share of its greedy rollouts reaching the goal.
    pub rollout_success: f64,
    /// Mean over demos of the mean distance from a demo cell to its route (m).
    pub mean_deviation_m: f64,
    /// Mean rollout/demo true cost over its successful rollouts.
    pub cost_ratio: f64,
    /// 95% intervals over demos ([`super::bootstrap`]).
    pub ci95: super::bootstrap::Intervals,
    /// 95% intervals of the model's figure minus this baseline's, paired by demo.
    pub model_minus_baseline_ci95: Option<super::bootstrap::Intervals>,
    /// Per-demo figures, for intervals.
    #[serde(skip)]
    pub per_demo: Vec<DemoScore>,
}

impl BaselineReport {
    fn of(r: EvalResult) -> Self {
        BaselineReport {
            accuracy: r.accuracy,
            rollout_success: r.rollout_success,
            mean_deviation_m: r.mean_deviation_m,
            cost_ratio: r.cost_ratio,
            ci95: super::bootstrap::intervals(&r.per_demo),
            model_minus_baseline_ci95: None,
            per_demo: r.per_demo,
        }
    }

    /// Adds the paired intervals of `model` (scored on the same demos) minus this.
    pub fn compare(&mut self, model: &[DemoScore]) {
        self.model_minus_baseline_ci95 =
            Some(super::bootstrap::paired_difference(model, &self.per_demo));
    }
}

/// Both baselines on `demos` of `data`.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct Baselines {
    /// The straight-line planner.
    pub straight_line: BaselineReport,
    /// The exact planner on the slope cost (`None`: the maps have no elevation layer).
    pub slope_cost: Option<BaselineReport>,
}

/// The straight-line planner's output for one plan request.
pub fn straight_line_plan(data: &Dataset, req: PlanRequest) -> PlanOut {
    let (h, w) = (data.meta.height, data.meta.width);
    PlanOut::policy_only(straight_line_policy(h, w, req.goal))
}

/// The slope-cost planner's output for one plan request (`None`: no elevation layer).
pub fn slope_cost_plan(data: &Dataset, req: PlanRequest) -> Option<PlanOut> {
    let cost = slope_cost_map(data, req.map)?;
    let grid = CostGrid::new(
        &cost,
        data.meta.height,
        data.meta.width,
        &data.meta.step_weights,
    );
    Some(PlanOut::policy_only(grid.optimal_policy(req.goal)))
}

/// Scores both baselines on `demos` of `data`.
pub fn baselines(data: &Dataset, demos: &[Demo]) -> Result<Baselines> {
    let straight = evaluate_with(data, demos, |req| Ok(straight_line_plan(data, req)))?;
    let has_elevation = data.meta.map_channels.contains(&MapChannel::Elevation);
    let slope = if has_elevation {
        let r = evaluate_with(data, demos, |req| {
            slope_cost_plan(data, req).context("the map has no elevation layer")
        })?;
        Some(BaselineReport::of(r))
    } else {
        None
    };
    Ok(Baselines {
        straight_line: BaselineReport::of(straight),
        slope_cost: slope,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The straight-line planner's route from `start` on an open 20x20 grid.
    fn route(start: (usize, usize), goal: (usize, usize)) -> Vec<(usize, usize)> {
        let (h, w) = (20, 20);
        let policy = straight_line_policy(h, w, goal);
        let mut cur = start;
        let mut path = vec![cur];
        while cur != goal {
            let a = policy[cur.0 * w + cur.1] as usize;
            cur = svin_worlds::planner::step(h, w, cur.0, cur.1, a).unwrap();
            path.push(cur);
        }
        path
    }

    #[test]
    fn straight_line_heads_for_the_goal() {
        assert_eq!(
            route((0, 0), (4, 2)),
            [(0, 0), (1, 1), (2, 1), (3, 2), (4, 2)]
        );
        assert_eq!(route((5, 5), (2, 2)), [(5, 5), (4, 4), (3, 3), (2, 2)]);
        assert_eq!(route((7, 3), (7, 0)), [(7, 3), (7, 2), (7, 1), (7, 0)]);
        for &(start, goal) in &[((0, 0), (19, 7)), ((18, 2), (3, 15)), ((0, 19), (19, 0))] {
            let cheb = (goal.0 as i64 - start.0 as i64)
                .abs()
                .max((goal.1 as i64 - start.1 as i64).abs());
            assert_eq!(
                route(start, goal).len() as i64,
                cheb + 1,
                "one move per major-axis cell"
            );
        }
        assert_eq!(straight_line_action((3, 3), (3, 3)), 0);
    }

    /// A 9x9 terrain map, flat but for a steep 5 m hill in the middle, and a demo
    /// straight across it from west to east; the stored cost is uniform.
    fn hill_dataset() -> Dataset {
        let n = 9;
        let mut layers = vec![0.5f32; n * n];
        layers.extend((0..n * n).map(|i| {
            let (r, c) = ((i / n) as f32 - 4.0, (i % n) as f32 - 4.0);
            if r.hypot(c) <= 1.5 {
                0.5
            } else {
                0.0
            }
        }));
        let path: Vec<(usize, usize)> = (0..n).map(|c| (4, c)).collect();
        Dataset::one_terrain_map(n, n, layers, vec![Demo::from_cells(0, (4, 8), &path)])
    }

    #[test]
    fn baselines_on_a_tiny_dataset() {
        let ds = hill_dataset();
        let b = baselines(&ds, &ds.test).unwrap();
        let s = &b.straight_line;
        assert_eq!(
            (s.accuracy, s.rollout_success, s.mean_deviation_m),
            (1.0, 1.0, 0.0)
        );
        // The slope-cost planner goes round the hill: off the demo, still at the goal.
        let c = b.slope_cost.as_ref().unwrap();
        assert_eq!(c.rollout_success, 1.0);
        assert!(c.accuracy < 1.0 && c.mean_deviation_m > 0.5, "{c:?}");
        let cost = slope_cost_map(&ds, &ds.maps[0]).unwrap();
        assert!(cost[4 * 9 + 4 - 2].is_infinite() && cost[0] == 1.0);
        // Without an elevation layer there is no slope cost to plan on.
        let mut flat = ds.clone();
        flat.meta.map_channels = vec![MapChannel::OrbitalImage];
        flat.maps[0].layers.truncate(81);
        assert!(baselines(&flat, &flat.test).unwrap().slope_cost.is_none());
    }
}
