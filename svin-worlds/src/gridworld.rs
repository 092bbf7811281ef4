//! The paper's grid world: 32x32 maps of random rectangular obstacles inside
//! a one-cell border, with expert shortest paths between random connected
//! (start, goal) pairs.
//!
//! The learner's input is one layer, [`MapChannel::Obstacle`] (1.0 obstacle,
//! 0.0 free); the hidden expert cost is 1 on free cells and `f32::INFINITY`
//! on obstacles. Expert paths come from [`crate::planner`] under the step
//! weights in [`GridParams::step_weights`], with ties between optimal actions
//! broken by [`GridParams::ties`].

use super::{Dataset, DatasetKind, DatasetMeta, Demo, Map, DEFAULT_STEP_WEIGHTS};
use crate::planner;
use crate::planner::tie_rule::Expert;
use crate::planner::{CostGrid, TieRule};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use svin_core::model::MapChannel;

/// Grid-world generator settings.
#[derive(Debug, Clone, PartialEq)]
pub struct GridParams {
    /// Grid side (cells).
    pub size: usize,
    /// Number of maps (both splits).
    pub maps: usize,
    /// (start, goal) pairs per map.
    pub demos_per_map: usize,
    /// Fewest and most rectangles per map (some may overlap).
    pub obstacles: (usize, usize),
    /// Largest rectangle side (cells); sides are uniform in 1..=max.
    pub max_obstacle_side: usize,
    /// Share of maps held out for the test split (the last maps).
    pub test_fraction: f64,
    /// Per-action step weights l_a of the expert.
    pub step_weights: [f32; 9],
    /// How the expert chooses among optimal actions.
    pub ties: TieRule,
}

/// The default tie rule of the grid-world generator (why: svin-worlds/README.md).
pub const DEFAULT_TIE_RULE: TieRule = TieRule::Dijkstra;

impl Default for GridParams {
    fn default() -> Self {
        GridParams {
            size: 32,
            maps: 1000,
            demos_per_map: 50,
            obstacles: (20, 50),
            max_obstacle_side: 4,
            test_fraction: 0.1,
            step_weights: DEFAULT_STEP_WEIGHTS,
            ties: DEFAULT_TIE_RULE,
        }
    }
}

/// One generated grid-world map with its demonstrations (map index 0).
pub struct GridItem {
    /// The map.
    pub map: Map,
    /// Demonstrations on it.
    pub demos: Vec<Demo>,
}

/// Per-item random generator: stream `index` of the ChaCha8 key `seed`, so
/// item `index` is the same whatever the thread count or item count.
pub fn item_rng(seed: u64, index: u64) -> ChaCha8Rng {
    use rand::SeedableRng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

/// Labels of the 8-connected components of the free cells (`usize::MAX` on
/// obstacles) and the label of the largest one.
pub fn free_components(cost: &[f32], h: usize, w: usize) -> (Vec<usize>, usize, usize) {
    let mut label = vec![usize::MAX; h * w];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for s in 0..h * w {
        if label[s] != usize::MAX || !cost[s].is_finite() {
            continue;
        }
        let id = sizes.len();
        let mut size = 0;
        label[s] = id;
        stack.push(s);
        while let Some(u) = stack.pop() {
            size += 1;
            for a in 1..9 {
                if let Some((r, c)) = planner::step(h, w, u / w, u % w, a) {
                    let v = r * w + c;
                    if label[v] == usize::MAX && cost[v].is_finite() {
                        label[v] = id;
                        stack.push(v);
                    }
                }
            }
        }
        sizes.push(size);
    }
    let (best, best_size) = sizes
        .iter()
        .enumerate()
        .max_by_key(|&(i, &s)| (s, std::cmp::Reverse(i)))
        .map(|(i, &s)| (i, s))
        .unwrap_or((usize::MAX, 0));
    (label, best, best_size)
}

/// The obstacle mask (true = obstacle) of one map: border plus rectangles.
pub fn obstacle_mask(p: &GridParams, rng: &mut impl Rng) -> Vec<bool> {
    let n = p.size;
    let mut obs = vec![false; n * n];
    for i in 0..n {
        obs[i] = true;
        obs[(n - 1) * n + i] = true;
        obs[i * n] = true;
        obs[i * n + n - 1] = true;
    }
    let count = rng.random_range(p.obstacles.0..=p.obstacles.1.max(p.obstacles.0));
    for _ in 0..count {
        let hh = rng.random_range(1..=p.max_obstacle_side.max(1));
        let ww = rng.random_range(1..=p.max_obstacle_side.max(1));
        let r0 = rng.random_range(0..n.saturating_sub(hh).max(1));
        let c0 = rng.random_range(0..n.saturating_sub(ww).max(1));
        for r in r0..(r0 + hh).min(n) {
            for c in c0..(c0 + ww).min(n) {
                obs[r * n + c] = true;
            }
        }
    }
    obs
}

/// Stream offset of the tie draws: item `index` breaks random ties from stream
/// `TIE_STREAM | index`, so maps, goals and starts are the same under every rule.
const TIE_STREAM: u64 = 1 << 63;

/// Generates grid-world map number `index` of a dataset seeded by `seed`.
/// Maps whose largest free region is too small to host the demonstrations
/// are redrawn (from the same item stream, so still deterministic).
pub fn generate_item(p: &GridParams, seed: u64, index: u64) -> GridItem {
    let mut rng = item_rng(seed, index);
    let mut tie_rng = item_rng(seed, TIE_STREAM | index);
    let n = p.size;
    loop {
        let obs = obstacle_mask(p, &mut rng);
        let cost: Vec<f32> = obs
            .iter()
            .map(|&o| if o { f32::INFINITY } else { 1.0 })
            .collect();
        let (label, big, big_size) = free_components(&cost, n, n);
        // Need at least two cells, and a region worth planning in.
        if big_size < 2 || big_size * 4 < (n - 2) * (n - 2) {
            continue;
        }
        let region: Vec<usize> = (0..n * n).filter(|&s| label[s] == big).collect();
        let grid = CostGrid::new(&cost, n, n, &p.step_weights);
        let mut demos = Vec::with_capacity(p.demos_per_map);
        // A few goals per map, several starts per goal: saves Dijkstra runs
        // while still covering the map.
        while demos.len() < p.demos_per_map {
            let g = region[rng.random_range(0..region.len())];
            let goal = (g / n, g % n);
            let expert = Expert::new(p.ties, grid, goal);
            for _ in 0..5 {
                if demos.len() == p.demos_per_map {
                    break;
                }
                let s = loop {
                    let s = region[rng.random_range(0..region.len())];
                    if s != g {
                        break s;
                    }
                };
                let path = expert
                    .path((s / n, s % n), &mut tie_rng)
                    .expect("start and goal are in one connected region");
                demos.push(Demo::from_cells(0, goal, &path));
            }
        }
        let layers = obs.iter().map(|&o| if o { 1.0 } else { 0.0 }).collect();
        return GridItem {
            map: Map { layers, cost },
            demos,
        };
    }
}

/// Number of training maps for `maps` maps and a test share (at least one
/// map in each split when there are two or more maps).
pub fn train_map_count(maps: usize, test_fraction: f64) -> usize {
    let test = ((maps as f64) * test_fraction).round() as usize;
    let test = if maps >= 2 {
        test.clamp(1, maps - 1)
    } else {
        0
    };
    maps - test
}

/// Assembles generated items into a dataset: maps `0..train_map_count` form
/// the training split, the rest the test split.
pub fn assemble(meta: DatasetMeta, items: Vec<(Map, Vec<Demo>)>, test_fraction: f64) -> Dataset {
    let n_train = train_map_count(items.len(), test_fraction);
    let mut ds = Dataset {
        meta,
        maps: Vec::with_capacity(items.len()),
        train: Vec::new(),
        test: Vec::new(),
    };
    for (i, (map, demos)) in items.into_iter().enumerate() {
        ds.maps.push(map);
        let split = if i < n_train {
            &mut ds.train
        } else {
            &mut ds.test
        };
        split.extend(demos.into_iter().map(|d| Demo { map: i, ..d }));
    }
    ds
}

/// Metadata of a grid-world dataset. The description names the tie rule
/// unless it is [`TieRule::Lowest`], so such files keep the bytes they had
/// before the rule was an option.
pub fn meta(p: &GridParams, seed: u64) -> DatasetMeta {
    let ties = match p.ties {
        TieRule::Lowest => String::new(),
        rule => format!(", ties {}", rule.name()),
    };
    DatasetMeta {
        kind: DatasetKind::GridWorld,
        height: p.size,
        width: p.size,
        map_channels: vec![MapChannel::Obstacle],
        step_weights: p.step_weights,
        seed,
        generator: format!(
            "gridworld v1: size {}, maps {}, demos/map {}, rectangles {}..={} of side 1..={}, border 1, test fraction {}{ties}",
            p.size, p.maps, p.demos_per_map, p.obstacles.0, p.obstacles.1, p.max_obstacle_side, p.test_fraction
        ),
    }
}

/// Generates a whole grid-world dataset (rayon-parallel over maps;
/// `progress` is called once per finished map).
pub fn generate(p: &GridParams, seed: u64, progress: &(dyn Fn() + Sync)) -> Dataset {
    use rayon::prelude::*;
    let items: Vec<(Map, Vec<Demo>)> = (0..p.maps as u64)
        .into_par_iter()
        .map(|i| {
            let it = generate_item(p, seed, i);
            progress();
            (it.map, it.demos)
        })
        .collect();
    assemble(meta(p, seed), items, p.test_fraction)
}
