//! Cutting tiles out of a world (the learner's input layers and the hidden cost)
//! and drawing expert demonstrations on them.

use super::{Noise, TerrainWorld};
use crate::gridworld::free_components;
use crate::planner::CostGrid;
use crate::quantize::quantize_milli;
use crate::units::ELEVATION_UNIT_M;
use crate::{Demo, Map};
use rand::Rng;
use svin_core::model::MapChannel;

/// The input layers the learner sees for a set of channels, for a
/// `size_h` x `size_w` window at (`row0`, `col0`): the image as is, the
/// elevation relative to the window mean in units of 10 m (1 cm steps).
pub fn tile_layers(
    world: &TerrainWorld,
    row0: usize,
    col0: usize,
    size_h: usize,
    size_w: usize,
    channels: &[MapChannel],
) -> Vec<f32> {
    assert!(
        row0 + size_h <= world.height && col0 + size_w <= world.width,
        "tile outside the world"
    );
    let cut = |f: &[f32]| -> Vec<f32> {
        (0..size_h)
            .flat_map(|r| {
                f[(row0 + r) * world.width + col0..][..size_w]
                    .iter()
                    .copied()
            })
            .collect()
    };
    let mut out = Vec::with_capacity(channels.len() * size_h * size_w);
    for ch in channels {
        match ch {
            MapChannel::OrbitalImage => out.extend(cut(&world.image)),
            MapChannel::Elevation => {
                out.extend(relative_elevation(&cut(&world.elevation), ELEVATION_UNIT_M))
            }
            MapChannel::Obstacle => {
                out.extend(
                    cut(&world.cost)
                        .iter()
                        .map(|c| if c.is_finite() { 0.0 } else { 1.0 }),
                )
            }
        }
    }
    out
}

/// The elevation input layer of a window from its absolute elevations
/// (metres, row-major): relative to the window mean, in units of `unit_m` metres
/// (the generators' [`ELEVATION_UNIT_M`], 10 m, or what a model file states), on
/// 1 cm steps. Shared by [`tile_layers`] and the global reward mosaic so both
/// see exactly the same inputs.
pub fn relative_elevation(e: &[f32], unit_m: f32) -> Vec<f32> {
    let mean = e.iter().map(|&v| v as f64).sum::<f64>() / e.len() as f64;
    e.iter()
        .map(|&v| quantize_milli(((v as f64 - mean) / f64::from(unit_m)) as f32))
        .collect()
}

/// Cuts a `size` x `size` tile at (`row0`, `col0`) into a dataset map: the
/// learner's layers ([`tile_layers`]) and the hidden cost.
pub fn tile_map(
    world: &TerrainWorld,
    row0: usize,
    col0: usize,
    size: usize,
    channels: &[MapChannel],
) -> Map {
    let layers = tile_layers(world, row0, col0, size, size, channels);
    let cost = (0..size)
        .flat_map(|r| {
            world.cost[(row0 + r) * world.width + col0..][..size]
                .iter()
                .copied()
        })
        .collect();
    Map { layers, cost }
}

/// How an imperfect expert misjudges the cost: each demonstration is planned
/// on `cost * exp(sigma * n)`, where `n` is its own smooth noise field
/// (two octaves of gradient noise, about -1..1, first wavelength `scale`
/// cells). It models a driver who reads whole patches of ground as better or
/// worse than they are, so the demonstrations are optimal for a slightly
/// different cost than the one the rollouts are scored on. Impassable cells
/// stay impassable. `sigma = 0` is the exact expert and draws nothing from
/// the stream, so such datasets are byte-identical to those made before the
/// option existed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpertNoise {
    /// Log-cost amplitude (0: exact expert).
    pub sigma: f32,
    /// First-octave wavelength, cells.
    pub scale: f32,
}

impl Default for ExpertNoise {
    fn default() -> Self {
        ExpertNoise {
            sigma: 0.0,
            scale: 8.0,
        }
    }
}

impl ExpertNoise {
    /// The cost as one noisy expert sees it (noise field seeded by `seed`).
    pub fn perceived(&self, cost: &[f32], w: usize, seed: u64) -> Vec<f32> {
        let field = Noise::new(seed);
        cost.iter()
            .enumerate()
            .map(|(s, &c)| {
                let n = field.fbm((s % w) as f32, (s / w) as f32, self.scale, 2);
                c * (self.sigma * n).exp()
            })
            .collect()
    }
}

/// Draws `n` expert demonstrations on a cost map: goal and start in the
/// largest connected passable region, at least `min_dist` cells apart
/// (Chebyshev), each with its own goal; the path is the minimum-time expert
/// path, on the cost as `noise` perceives it. Returns fewer when the region
/// is too small to find such pairs.
#[allow(clippy::too_many_arguments)]
pub fn sample_demos(
    cost: &[f32],
    h: usize,
    w: usize,
    n: usize,
    min_dist: usize,
    step_weights: &[f32; 9],
    noise: ExpertNoise,
    rng: &mut impl Rng,
) -> Vec<Demo> {
    let (label, big, big_size) = free_components(cost, h, w);
    if big_size < 2 {
        return Vec::new();
    }
    let region: Vec<usize> = (0..h * w).filter(|&s| label[s] == big).collect();
    let grid = CostGrid::new(cost, h, w, step_weights);
    let mut demos = Vec::with_capacity(n);
    let mut tries = 0;
    while demos.len() < n && tries < 20 * n {
        tries += 1;
        let g = region[rng.random_range(0..region.len())];
        let s = region[rng.random_range(0..region.len())];
        let (gr, gc, sr, sc) = (g / w, g % w, s / w, s % w);
        if gr.abs_diff(sr).max(gc.abs_diff(sc)) < min_dist {
            continue;
        }
        // The exact expert plans on the true cost; a noisy one on its own view of it.
        let seen;
        let expert = if noise.sigma == 0.0 {
            grid
        } else {
            seen = noise.perceived(cost, w, rng.random());
            CostGrid::new(&seen, h, w, step_weights)
        };
        let ctg = expert.cost_to_go((gr, gc));
        let Some(path) = expert.expert_path(&ctg, (sr, sc)) else {
            continue;
        };
        demos.push(Demo::from_cells(0, (gr, gc), &path));
    }
    demos
}
