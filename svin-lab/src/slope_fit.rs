//! What a cost computed from the DTM alone can reach on a set of demonstrations: the
//! exact planner ([`svin_worlds::planner::CostGrid`]) on a uniform cost and on the
//! family `1 + (slope / scale)^p` (impassable past a slope limit or without data), whose
//! member at 15 deg, p = 2 is the slope-cost baseline
//! ([`svin_metrics::baselines::slope_cost_map`]); each under the lowest-index and the
//! bearing tie rule ([`crate::bearing`]). Also the tie structure of the demonstrations
//! under a cost: how many labels take an optimal move, and how many had a choice.

use crate::bearing::{exact_policy, TieRule};
use anyhow::{Context, Result};
use serde::Serialize;
use svin_metrics::baselines::map_dtm;
use svin_metrics::{evaluate_with, EvalResult, PlanOut};
use svin_worlds::planner::CostGrid;
use svin_worlds::{Dataset, Demo, Map};

/// A cost map of the DTM.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DtmCost {
    /// 1 on every cell: shortest king-move paths (1 per axis step, sqrt 2 per diagonal).
    Uniform,
    /// `1 + (slope / scale_deg)^exponent`, infinite past `max_slope_deg` or without data.
    Slope {
        /// Slope (degrees) at which the cost doubles.
        scale_deg: f32,
        /// Power of the slope.
        exponent: f32,
        /// Steepest passable slope (degrees).
        max_slope_deg: f32,
    },
}

impl DtmCost {
    /// Its name in tables.
    pub fn label(self) -> String {
        match self {
            DtmCost::Uniform => "uniform".into(),
            DtmCost::Slope {
                scale_deg,
                exponent,
                ..
            } => format!("1 + (slope / {scale_deg} deg)^{exponent}"),
        }
    }

    /// The cost map of `map` of `data` (its elevation layer for a slope cost).
    pub fn of(self, data: &Dataset, map: &Map) -> Result<Vec<f32>> {
        let n = data.meta.height * data.meta.width;
        match self {
            DtmCost::Uniform => Ok(vec![1.0; n]),
            DtmCost::Slope {
                scale_deg,
                exponent,
                max_slope_deg,
            } => Ok(slope_deg(data, map)?
                .into_iter()
                .map(|s| {
                    if s <= max_slope_deg {
                        1.0 + (s / scale_deg).powf(exponent)
                    } else {
                        f32::INFINITY
                    }
                })
                .collect()),
        }
    }
}

/// The slope (degrees, Horn's method, NaN without data) of `map`'s elevation layer.
pub fn slope_deg(data: &Dataset, map: &Map) -> Result<Vec<f32>> {
    Ok(map_dtm(data, map)
        .context("the maps have no elevation layer")?
        .slope_deg())
}

/// The exact planner on `cost` over `demos`, ties broken by `rule`.
pub fn score(data: &Dataset, demos: &[Demo], cost: DtmCost, rule: TieRule) -> Result<EvalResult> {
    let (h, w) = (data.meta.height, data.meta.width);
    let l = data.meta.step_weights;
    evaluate_with(data, demos, |req| {
        let c = cost.of(data, req.map)?;
        Ok(PlanOut::policy_only(exact_policy(
            &c,
            (h, w),
            &l,
            req.goal,
            rule,
        )))
    })
}

/// How the demonstrations' labels sit among a cost's optimal moves.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct TieStructure {
    /// Labels counted (the goal's "stay" left out: it is always optimal).
    pub moves: usize,
    /// Share of them whose move is optimal under the cost.
    pub label_optimal: f64,
    /// Share where more than one move is optimal.
    pub tie_share: f64,
    /// Mean number of optimal moves.
    pub mean_optimal_moves: f64,
    /// Share whose move is optimal where the lowest-index move is not: the labels that
    /// only a different tie rule can reproduce.
    pub optimal_but_not_lowest: f64,
}

/// The tie structure of `demos` under `cost`.
pub fn tie_structure(data: &Dataset, demos: &[Demo], cost: DtmCost) -> Result<TieStructure> {
    let (h, w) = (data.meta.height, data.meta.width);
    let l = data.meta.step_weights;
    let labels = data.labels_of(demos)?;
    let (mut moves, mut optimal, mut ties, mut count, mut other) = (0usize, 0, 0, 0u64, 0);
    for (d, labels) in demos.iter().zip(&labels) {
        let c = cost.of(data, &data.maps[d.map])?;
        let grid = CostGrid::new(&c, h, w, &l);
        let ctg = grid.cost_to_go((d.goal.0 as usize, d.goal.1 as usize));
        for &(cell, a) in labels {
            let (cell, a) = (cell as usize, a as usize);
            if a == 0 {
                continue;
            }
            let set = grid.optimal_actions(&ctg, (cell / w, cell % w));
            moves += 1;
            let hit = set & (1 << a) != 0;
            optimal += hit as usize;
            ties += (set.count_ones() > 1) as usize;
            count += u64::from(set.count_ones());
            other += (hit && set.trailing_zeros() as usize != a) as usize;
        }
    }
    let share = |k: usize| k as f64 / moves.max(1) as f64;
    Ok(TieStructure {
        moves,
        label_optimal: share(optimal),
        tie_share: share(ties),
        mean_optimal_moves: count as f64 / moves.max(1) as f64,
        optimal_but_not_lowest: share(other),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat 8x8 tile and the rasterised straight drive from (0, 0) to (4, 2).
    fn flat() -> Dataset {
        let n = 8;
        let mut layers = vec![0.5f32; n * n];
        layers.extend(vec![0.0f32; n * n]);
        let path = [(0, 0), (1, 1), (2, 1), (3, 2), (4, 2)];
        Dataset::one_terrain_map(n, n, layers, vec![Demo::from_cells(0, (4, 2), &path)])
    }

    #[test]
    fn flat_ground_ties_and_the_family() {
        let ds = flat();
        let t = tie_structure(&ds, &ds.test, DtmCost::Uniform).unwrap();
        // Every move of a shortest path is optimal; (0,0), (1,1) and (2,1) have S and SE
        // optimal, (3,2) only S.
        assert_eq!((t.moves, t.label_optimal, t.tie_share), (4, 1.0, 0.75));
        assert_eq!(t.mean_optimal_moves, 1.75);
        // The lowest index (SE) misses the label S at (1,1) only.
        assert_eq!(t.optimal_but_not_lowest, 0.25);
        let slope = DtmCost::Slope {
            scale_deg: 15.0,
            exponent: 2.0,
            max_slope_deg: 25.0,
        };
        // Flat: the slope cost is 1 everywhere, the same planner as the uniform cost.
        assert_eq!(slope.of(&ds, &ds.maps[0]).unwrap(), vec![1.0; 64]);
        let low = score(&ds, &ds.test, slope, TieRule::Lowest).unwrap();
        let bear = score(
            &ds,
            &ds.test,
            DtmCost::Uniform,
            TieRule::Bearing { eps: 0.0 },
        )
        .unwrap();
        // The drive is the straight line: the bearing rule takes every label, the
        // lowest index all but S at (1,1) (4 of 5 labels with the goal's "stay").
        assert_eq!(bear.accuracy, 1.0);
        assert_eq!(low.accuracy, 0.8);
    }
}
