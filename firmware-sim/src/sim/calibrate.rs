//! The value scale: how many true cost units one value unit is worth.
//!
//! V is in reward units (whatever the reward net learned, discounted and with the soft
//! update's entropy bonus); the local planner works in true cost units (time per metre times
//! l_a). `scale` converts one into the other; it is the slope of an affine least-squares fit
//! `true cost-to-go(s) ~ a + scale * (V(goal) - V(s))` over every reachable cell of a fixed
//! set of calibration tiles (their own world, seed [`CALIBRATION_SEED`], never a test
//! scenario), made once per method with that method's own value maps. The offset `a` is the
//! same for every horizon cell, so it cannot change which one wins and is dropped.

use super::backend::{Planner, Source, TileTarget};
use super::tile::Tile;
use super::traverse::LoopConfig;
use anyhow::{bail, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use svin_worlds::planner::CostGrid;
use svin_worlds::terrain::{generate_world, tile_layers, TerrainParams};

/// Seed of the calibration world (fixed: the scale is a property of the model).
pub const CALIBRATION_SEED: u64 = 0x5EED_CA1B;
/// Calibration tiles per method.
pub const CALIBRATION_TILES: usize = 6;

/// Result of the value-scale calibration.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// Cost units per value unit (slope of the fit).
    pub scale: f64,
    /// Offset of the fit (cost units; unused by the planner).
    pub offset: f64,
    /// Coefficient of determination of the fit.
    pub r2: f64,
    /// Cells used.
    pub cells: usize,
}

/// Running sums of the least-squares fit `y ~ offset + scale * x`.
#[derive(Default)]
struct Fit {
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
    n: usize,
}

impl Fit {
    fn add(&mut self, x: f64, y: f64) {
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
        self.n += 1;
    }

    /// The fitted line; an error unless V decreases with the true cost-to-go.
    fn solve(&self) -> Result<Calibration> {
        if self.n < 2 {
            bail!("calibration: no reachable cells");
        }
        let nf = self.n as f64;
        let vx = self.sxx - self.sx * self.sx / nf;
        let vy = self.syy - self.sy * self.sy / nf;
        let cxy = self.sxy - self.sx * self.sy / nf;
        if vx <= 0.0 {
            bail!("calibration: the value map is flat");
        }
        let scale = cxy / vx;
        let offset = (self.sy - scale * self.sx) / nf;
        let r2 = if vy > 0.0 { cxy * cxy / (vx * vy) } else { 0.0 };
        if !(scale.is_finite() && scale > 0.0) {
            bail!("calibration: value does not decrease with true cost-to-go (slope {scale:.3e}); the model is not usable as a guide");
        }
        Ok(Calibration {
            scale,
            offset,
            r2,
            cells: self.n,
        })
    }
}

/// Fits the value scale of `source` (see the module docs). Tile goals: one interior cell and
/// border-ring cells (where the tile goal rule puts goals beyond the tile), all passable.
pub fn calibrate(source: &Source, cfg: &LoopConfig, backend: &mut Planner) -> Result<Calibration> {
    let info = source.info();
    let (gh, gw) = info.grid;
    let size = 2 * gh.max(gw);
    let mut rng = ChaCha8Rng::seed_from_u64(CALIBRATION_SEED);
    let world = generate_world(size, size, &TerrainParams::default(), &mut rng);
    let mut fit = Fit::default();
    let mut v = Vec::new();
    for i in 0..CALIBRATION_TILES {
        let tile = Tile {
            row0: rng.random_range(0..=size - gh),
            col0: rng.random_range(0..=size - gw),
            h: gh,
            w: gw,
        };
        let cost: Vec<f32> = (0..gh)
            .flat_map(|r| {
                world.cost[(tile.row0 + r) * size + tile.col0..][..gw]
                    .iter()
                    .copied()
            })
            .collect();
        let Some(goal) = passable_goal(&mut rng, &tile, &cost, i == 0) else {
            continue;
        };
        let ctg = CostGrid::new(&cost, gh, gw, &cfg.step_weights).cost_to_go(goal);
        let layers = tile_layers(&world, tile.row0, tile.col0, gh, gw, &info.channels);
        backend.value_map(source, &layers, gh, gw, TileTarget::Goal(goal), &mut v)?;
        let vg = v[goal.0 * gw + goal.1] as f64;
        for (s, &y) in ctg.iter().enumerate() {
            if y.is_finite() {
                fit.add(vg - v[s] as f64, y);
            }
        }
    }
    fit.solve()
}

/// A passable tile-local goal (`cost` is the tile's true cost): in the tile's middle half
/// when `interior`, else on its border ring; `None` after 1000 impassable draws.
fn passable_goal(
    rng: &mut ChaCha8Rng,
    tile: &Tile,
    cost: &[f32],
    interior: bool,
) -> Option<(usize, usize)> {
    let (gh, gw) = (tile.h, tile.w);
    for _ in 0..1000 {
        let g = if interior {
            (
                rng.random_range(gh / 4..3 * gh / 4),
                rng.random_range(gw / 4..3 * gw / 4),
            )
        } else {
            tile.ring_cell(rng.random_range(0..tile.ring_len()))
        };
        if cost[g.0 * gw + g.1].is_finite() {
            return Some(g);
        }
    }
    None
}
