//! The learned reward R over a whole world of any size, as a mosaic of blocks.
//!
//! The terrain models' inputs depend on the window they are cut from (the
//! elevation is relative to the window mean, [`relative_elevation`]), so R of a
//! world cannot be one convolution over it. Instead the world is split into
//! `block` x `block` blocks; for each block the float reward net runs on the
//! model-grid-sized window centred on the block (clamped inside the world,
//! like the simulator's `Tile::around`), goal layer all zero, and only the
//! block's cells are kept. Memory stays at one window of activations per
//! thread, whatever the world size.

use anyhow::{ensure, Result};
use rayon::prelude::*;
use svin_core::model::MapChannel;
use svin_nn::float_plan::{float_reward_opt, vi_params, FloatScratch, Setup};
use svin_nn::model::FloatModel;
use svin_nn::net::Net;
use svin_worlds::terrain::{relative_elevation, TerrainWorld};

/// Default block side of [`reward_mosaic`]: a 64x64 model window keeps a
/// 16-cell margin around each block, four times the terrain net's receptive
/// radius, so zero padding never reaches a kept cell inside the world.
pub const DEFAULT_BLOCK: usize = 32;

/// A world's map layers, channel-major (`(ch * height + row) * width + col`),
/// in a model's map-channel order. Unlike a model input, the
/// [`MapChannel::Elevation`] layer holds ABSOLUTE elevation in metres: each
/// window makes it relative exactly as [`svin_worlds::terrain::tile_layers`].
#[derive(Debug, Clone, PartialEq)]
pub struct WorldLayers {
    /// Rows.
    pub height: usize,
    /// Columns.
    pub width: usize,
    /// What each layer is, in order.
    pub channels: Vec<MapChannel>,
    /// `channels.len() * height * width` values.
    pub data: Vec<f32>,
}

impl WorldLayers {
    /// Checks the shape and that every value is finite (errors say where).
    pub fn new(
        height: usize,
        width: usize,
        channels: Vec<MapChannel>,
        data: Vec<f32>,
    ) -> Result<Self> {
        let n = height * width;
        ensure!(
            n > 0 && !channels.is_empty(),
            "empty world {height}x{width}"
        );
        ensure!(
            data.len() == channels.len() * n,
            "{} values for {} layers of {height}x{width}",
            data.len(),
            channels.len()
        );
        if let Some(k) = data.iter().position(|v| !v.is_finite()) {
            anyhow::bail!(
                "layer {} (row {}, col {}) is not finite",
                k / n,
                k % n / width,
                k % width
            );
        }
        Ok(WorldLayers {
            height,
            width,
            channels,
            data,
        })
    }

    /// The layers of a generated terrain world: image, absolute elevation,
    /// obstacles (1 where the hidden cost is impassable), as `channels` asks.
    pub fn from_terrain(world: &TerrainWorld, channels: &[MapChannel]) -> Self {
        let mut data = Vec::with_capacity(channels.len() * world.height * world.width);
        for ch in channels {
            match ch {
                MapChannel::OrbitalImage => data.extend_from_slice(&world.image),
                MapChannel::Elevation => data.extend_from_slice(&world.elevation),
                MapChannel::Obstacle => {
                    data.extend(
                        world
                            .cost
                            .iter()
                            .map(|c| if c.is_finite() { 0.0 } else { 1.0 }),
                    )
                }
            }
        }
        WorldLayers {
            height: world.height,
            width: world.width,
            channels: channels.to_vec(),
            data,
        }
    }

    /// The model input layers of the `h` x `w` window at (`row0`, `col0`),
    /// as [`svin_worlds::terrain::tile_layers`] computes them, elevation in units of
    /// `elevation_unit_m` (the model's, `FloatModel::units`).
    pub fn window(
        &self,
        row0: usize,
        col0: usize,
        h: usize,
        w: usize,
        elevation_unit_m: f32,
    ) -> Vec<f32> {
        assert!(
            row0 + h <= self.height && col0 + w <= self.width,
            "window outside the world"
        );
        let n = self.height * self.width;
        let mut out = Vec::with_capacity(self.channels.len() * h * w);
        for (i, ch) in self.channels.iter().enumerate() {
            let layer = &self.data[i * n..(i + 1) * n];
            let cut = (0..h).flat_map(|r| &layer[(row0 + r) * self.width + col0..][..w]);
            match ch {
                MapChannel::Elevation => {
                    let e: Vec<f32> = cut.copied().collect();
                    out.extend(relative_elevation(&e, elevation_unit_m));
                }
                MapChannel::OrbitalImage | MapChannel::Obstacle => out.extend(cut),
            }
        }
        out
    }
}

/// Top-left corner of the `h` x `w` window centred on `center` (cell
/// (h/2, w/2) of the window), clamped inside a `world_h` x `world_w` world:
/// the rule of the simulator's `Tile::around`. Needs `h <= world_h`, `w <= world_w`.
pub fn window_around(
    center: (usize, usize),
    h: usize,
    w: usize,
    world_h: usize,
    world_w: usize,
) -> (usize, usize) {
    (
        center.0.saturating_sub(h / 2).min(world_h - h),
        center.1.saturating_sub(w / 2).min(world_w - w),
    )
}

/// Number of blocks [`reward_mosaic`] runs the net on (for a progress bar).
pub fn block_count(height: usize, width: usize, block: usize) -> usize {
    height.div_ceil(block.max(1)) * width.div_ceil(block.max(1))
}

/// The net, its parameters and the window size of a mosaic.
struct Runner {
    setup: Setup,
    params: Vec<f32>,
    win: (usize, usize),
    /// The model's elevation unit (metres).
    elevation_unit_m: f32,
}

impl Runner {
    /// The reward of the block at (`r0`, `c0`) of size `bh` x `bw`, written
    /// into `strip` (the block's rows of the world, `row - r0` first).
    fn block(
        &self,
        world: &WorldLayers,
        (r0, c0, bh, bw): (usize, usize, usize, usize),
        strip: &mut [f32],
        scratch: &mut FloatScratch,
    ) {
        let (wh, ww) = self.win;
        let center = (r0 + bh / 2, c0 + bw / 2);
        let (wr0, wc0) = window_around(center, wh, ww, world.height, world.width);
        let layers = world.window(wr0, wc0, wh, ww, self.elevation_unit_m);
        let r = float_reward_opt(&self.setup, &self.params, &layers, None, scratch);
        for dr in 0..bh {
            let src = &r[(r0 + dr - wr0) * ww + (c0 - wc0)..][..bw];
            strip[dr * world.width + c0..][..bw].copy_from_slice(src);
        }
    }
}

/// The learned reward R (`row * width + col`) of a whole world: per
/// `block` x `block` block, the float reward net on the model-grid-sized
/// window centred on it (smaller only where the world is smaller), goal
/// layer all zero. Rayon-parallel over strips of blocks; every block is
/// computed alone, so the bytes do not depend on the thread count.
/// `progress` is called once per finished block.
pub fn reward_mosaic(
    model: &FloatModel,
    world: &WorldLayers,
    block: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<f32>> {
    ensure!(
        world.channels == model.map_channels,
        "the world has layers {:?} but the model reads {:?}",
        world.channels,
        model.map_channels
    );
    let (gh, gw) = (model.grid_height, model.grid_width);
    ensure!(
        (1..=gh.min(gw)).contains(&block),
        "block {block} must be in 1..={} (the model grid {gh}x{gw})",
        gh.min(gw)
    );
    let win = (gh.min(world.height), gw.min(world.width));
    let net = Net::from_model(model)?;
    let params = net.params_of(model);
    let vi = vi_params(model, win.0, win.1);
    let run = Runner {
        setup: Setup { net, vi },
        params,
        win,
        elevation_unit_m: model.units().elevation_unit_m,
    };
    let (h, w) = (world.height, world.width);
    let mut reward = vec![0.0f32; h * w];
    reward.par_chunks_mut(block * w).enumerate().for_each_init(
        FloatScratch::default,
        |scratch, (i, strip)| {
            let r0 = i * block;
            let bh = block.min(h - r0);
            for c0 in (0..w).step_by(block) {
                let bw = block.min(w - c0);
                run.block(world, (r0, c0, bh, bw), strip, scratch);
                progress();
            }
        },
    );
    Ok(reward)
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_core::model::UpdateRule;
    use svin_nn::float_plan::float_reward_opt;
    use svin_nn::net::presets::{new_model, NetPreset, PlanSettings};
    use svin_worlds::gridworld::item_rng;
    use svin_worlds::terrain::{generate_world, tile_layers, TerrainParams};

    const CH: [MapChannel; 2] = [MapChannel::OrbitalImage, MapChannel::Elevation];

    fn test_model(grid: usize) -> FloatModel {
        let plan = PlanSettings {
            gamma: 0.98,
            k: 10,
            beta: 1.0,
            step_weights: svin_nn::vi::DEFAULT_STEP_WEIGHTS,
            update: UpdateRule::Soft,
        };
        new_model(NetPreset::Terrain, grid, grid, &CH, &plan, 7).unwrap()
    }

    fn world(h: usize, w: usize) -> TerrainWorld {
        generate_world(h, w, &TerrainParams::default(), &mut item_rng(3, 0))
    }

    #[test]
    fn global_window_matches_tile_layers() {
        let tw = world(40, 50);
        let wl = WorldLayers::from_terrain(&tw, &CH);
        assert_eq!(
            wl.window(5, 7, 16, 20, svin_worlds::units::ELEVATION_UNIT_M),
            tile_layers(&tw, 5, 7, 16, 20, &CH)
        );
    }

    #[test]
    fn global_mosaic_of_one_tile_is_the_tile_reward() {
        let m = test_model(16);
        let tw = world(16, 16);
        let wl = WorldLayers::from_terrain(&tw, &CH);
        let mosaic = reward_mosaic(&m, &wl, 8, &|| {}).unwrap();
        let setup = Setup::from_model(&m, 16, 16).unwrap();
        let params = setup.net.params_of(&m);
        let layers = tile_layers(&tw, 0, 0, 16, 16, &CH);
        let tile = float_reward_opt(&setup, &params, &layers, None, &mut Default::default());
        assert_eq!(mosaic, tile);
    }

    #[test]
    fn global_mosaic_is_thread_count_independent() {
        let m = test_model(16);
        let wl = WorldLayers::from_terrain(&world(45, 37), &CH);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| reward_mosaic(&m, &wl, 8, &|| {}).unwrap())
        };
        let one = run(1);
        assert_eq!(one.len(), 45 * 37);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one), bits(&run(3)));
        assert_eq!(block_count(45, 37, 8), 6 * 5);
    }

    #[test]
    fn global_mosaic_rejects_bad_block_and_channels() {
        let m = test_model(16);
        let wl = WorldLayers::from_terrain(&world(20, 20), &CH);
        assert!(reward_mosaic(&m, &wl, 0, &|| {}).is_err());
        assert!(reward_mosaic(&m, &wl, 17, &|| {}).is_err());
        let one = WorldLayers::from_terrain(&world(20, 20), &CH[..1]);
        assert!(reward_mosaic(&m, &one, 8, &|| {}).is_err());
    }

    #[test]
    fn global_window_around_clamps() {
        assert_eq!(window_around((0, 0), 8, 8, 20, 30), (0, 0));
        assert_eq!(window_around((10, 15), 8, 8, 20, 30), (6, 11));
        assert_eq!(window_around((19, 29), 8, 8, 20, 30), (12, 22));
    }
}
