//! Scenarios: a seeded Mars-like world much larger than the model's tiles, with its hidden
//! true cost, a start and a distant goal in the same passable region, and the expert's
//! optimal cost over the whole map.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use svin_worlds::gridworld::free_components;
use svin_worlds::planner::CostGrid;
use svin_worlds::terrain::{generate_world, TerrainParams, TerrainWorld};

/// One traverse problem. Every field is a pure function of (`seed`, `index`, `size`).
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Position of this scenario in its batch.
    pub index: usize,
    /// Seed the world was drawn from (batch seed mixed with the index).
    pub seed: u64,
    /// The world (orbital layers and the hidden true cost).
    pub world: TerrainWorld,
    /// Start cell (row, col), passable.
    pub start: (usize, usize),
    /// Goal cell (row, col), passable and connected to the start.
    pub goal: (usize, usize),
    /// True cost-to-go to the goal of every cell (svin-train planner), infinite where unreachable.
    pub ctg: Vec<f64>,
    /// The expert's optimal path on the whole map (true cost).
    pub expert_path: Vec<(usize, usize)>,
}

impl Scenario {
    /// Optimal true cost from start to goal.
    pub fn expert_cost(&self) -> f64 {
        self.ctg[self.start.0 * self.world.width + self.start.1]
    }
}

/// Mixes a batch seed and a scenario index into one world seed (SplitMix64 finaliser), so
/// scenario i is the same whatever the batch size.
pub fn scenario_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Builds scenario `index` of batch `seed` on a `size` x `size` world: start and goal are
/// drawn from the largest passable 8-connected region, at least `min_dist_fraction * size`
/// cells apart (Euclidean) so the goal is far outside the first tile. Worlds whose region
/// cannot host such a pair are redrawn from the same stream.
pub fn make_scenario(
    seed: u64,
    index: usize,
    size: usize,
    min_dist_fraction: f64,
    step_weights: &[f32; 9],
) -> Scenario {
    let s = scenario_seed(seed, index);
    let mut rng = ChaCha8Rng::seed_from_u64(s);
    let params = TerrainParams::default();
    let min_d2 = (min_dist_fraction * size as f64).powi(2);
    loop {
        let world = generate_world(size, size, &params, &mut rng);
        let (label, big, big_size) = free_components(&world.cost, size, size);
        if big_size < size * size / 4 {
            continue;
        }
        let region: Vec<usize> = (0..size * size).filter(|&c| label[c] == big).collect();
        for _ in 0..200 {
            let a = region[rng.random_range(0..region.len())];
            let b = region[rng.random_range(0..region.len())];
            let (sr, sc, gr, gc) = (a / size, a % size, b / size, b % size);
            let d2 = (sr as f64 - gr as f64).powi(2) + (sc as f64 - gc as f64).powi(2);
            if d2 < min_d2 {
                continue;
            }
            let grid = CostGrid::new(&world.cost, size, size, step_weights);
            let ctg = grid.cost_to_go((gr, gc));
            let Some(expert_path) = grid.expert_path(&ctg, (sr, sc)) else {
                continue;
            };
            return Scenario {
                index,
                seed: s,
                world,
                start: (sr, sc),
                goal: (gr, gc),
                ctg,
                expert_path,
            };
        }
    }
}
