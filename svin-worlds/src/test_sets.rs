//! Tiny synthetic datasets for tests and examples: a few small grid worlds with random
//! walls, expert demonstrations on them, built in milliseconds. Not a benchmark set (use
//! [`crate::gridworld`] for that); every crate's tests share this one builder.

use crate::planner::CostGrid;
use crate::{Dataset, DatasetKind, DatasetMeta, Demo, Map, DEFAULT_STEP_WEIGHTS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use svin_core::model::MapChannel;

/// Grid worlds of `n_maps` maps `h x w` with a border and random wall cells,
/// `per_map` demos each; the last fifth of the maps are the test split.
pub fn tiny_gridworld(n_maps: usize, per_map: usize, h: usize, w: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let l = DEFAULT_STEP_WEIGHTS;
    let mut maps = Vec::new();
    let (mut train, mut test) = (Vec::new(), Vec::new());
    let n_test = (n_maps / 5).max(1);
    while maps.len() < n_maps {
        let mut obst = vec![0.0f32; h * w];
        for r in 0..h {
            for c in 0..w {
                let border = r == 0 || c == 0 || r == h - 1 || c == w - 1;
                if border || rng.random_bool(0.15) {
                    obst[r * w + c] = 1.0;
                }
            }
        }
        let cost: Vec<f32> = obst
            .iter()
            .map(|&o| if o > 0.5 { f32::INFINITY } else { 1.0 })
            .collect();
        let free: Vec<usize> = (0..h * w).filter(|&i| obst[i] == 0.0).collect();
        if free.len() < 4 {
            continue;
        }
        let mi = maps.len();
        let mut demos = Vec::new();
        let mut tries = 0;
        while demos.len() < per_map && tries < 50 * per_map {
            tries += 1;
            let g = free[rng.random_range(0..free.len())];
            let s = free[rng.random_range(0..free.len())];
            if g == s {
                continue;
            }
            let goal = (g / w, g % w);
            let grid = CostGrid::new(&cost, h, w, &l);
            let ctg = grid.cost_to_go(goal);
            if let Some(p) = grid.expert_path(&ctg, (s / w, s % w)) {
                demos.push(Demo {
                    map: mi,
                    goal: (goal.0 as u16, goal.1 as u16),
                    path: p.iter().map(|&(r, c)| (r as u16, c as u16)).collect(),
                });
            }
        }
        maps.push(Map { layers: obst, cost });
        if mi >= n_maps - n_test {
            test.extend(demos);
        } else {
            train.extend(demos);
        }
    }
    Dataset {
        meta: DatasetMeta {
            kind: DatasetKind::GridWorld,
            height: h,
            width: w,
            map_channels: vec![MapChannel::Obstacle],
            step_weights: l,
            seed,
            generator: "tests: tiny grid world".into(),
        },
        maps,
        train,
        test,
    }
}
