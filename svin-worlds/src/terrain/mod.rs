//! Mars-like terrain: our stand-in for the paper's Jezero orbital set.
//!
//! [`generate_world`] builds a world of any size (64x64 tiles for datasets,
//! 256x256 and more for the replanning simulator): elevation from fractal
//! gradient noise plus craters with raised rims and ejecta, four terrain
//! classes drawn from noise fields and topography, rock abundance, slope, a
//! rendered grayscale orbital image (hillshading, per-class albedo and
//! texture, visibly striped sand ripples) and the hidden expert traversal-time
//! cost. [`tile_map`] cuts a tile and computes the learner's inputs;
//! [`sample_demos`] draws minimum-time expert paths between far-apart
//! waypoints.
//!
//! The cost is in the spirit of the Mars 2020 traversability assessment: a
//! relative time per metre that grows with the class (slip and roughness),
//! the rock abundance and the slope, and is impassable (`f32::INFINITY`)
//! past slope and rock thresholds (see [`traversal_cost`]). The learner never
//! sees it: its inputs are [`MapChannel::OrbitalImage`] (0..1) and, by
//! default, [`MapChannel::Elevation`] (metres relative to the tile mean / 10).
//!
//! All stored values sit on the lossless grids of the dataset file
//! ([`crate::quantize`]): image in steps of 1/255, elevation in steps
//! of 1 cm, cost in steps of 1/256.

mod noise;
mod tiles;
mod visible;
mod world;

pub use noise::Noise;
pub use tiles::{relative_elevation, sample_demos, tile_layers, tile_map, ExpertNoise};
pub use visible::visible_cost;
pub use world::{generate_world, traversal_cost};

use super::gridworld::{assemble, item_rng, train_map_count};
use super::{Dataset, DatasetKind, DatasetMeta, Demo, Map, DEFAULT_STEP_WEIGHTS};
use svin_core::model::MapChannel;

/// Terrain class of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum TerrainClass {
    /// Fine-grained, firm regolith: the fastest ground.
    SmoothRegolith = 0,
    /// Regolith strewn with rocks.
    RockyGround = 1,
    /// Loose sand in ripple fields: high slip, dark, striped.
    SandRipples = 2,
    /// Exposed, fractured bedrock: bright, good traction, rough.
    Bedrock = 3,
}

impl TerrainClass {
    /// All classes, by index.
    pub const ALL: [TerrainClass; 4] = [
        TerrainClass::SmoothRegolith,
        TerrainClass::RockyGround,
        TerrainClass::SandRipples,
        TerrainClass::Bedrock,
    ];
    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            TerrainClass::SmoothRegolith => "smooth regolith",
            TerrainClass::RockyGround => "rocky ground",
            TerrainClass::SandRipples => "sand ripples",
            TerrainClass::Bedrock => "bedrock",
        }
    }
}

/// Terrain generator settings. The defaults make 64x64 tiles of 1 m cells
/// with a few percent to a few tens of percent of impassable cells.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainParams {
    /// Cell side in metres.
    pub cell_m: f32,
    /// Amplitude of the fractal relief (metres).
    pub relief_m: f32,
    /// Wavelength of the largest relief octave (cells).
    pub relief_scale: f32,
    /// Mean number of craters per 10,000 cells.
    pub craters_per_10k: f32,
    /// Smallest and largest crater radius (cells).
    pub crater_radius: (f32, f32),
    /// Slope above which any cell is impassable (degrees).
    pub max_slope_deg: f32,
    /// Slope above which sand is impassable (degrees).
    pub max_sand_slope_deg: f32,
    /// Rock abundance above which a cell is impassable (area fraction).
    pub max_rocks: f32,
    /// Sand-ripple wavelength (cells).
    pub ripple_wavelength: f32,
}

impl Default for TerrainParams {
    fn default() -> Self {
        TerrainParams {
            cell_m: 1.0,
            relief_m: 5.0,
            relief_scale: 48.0,
            craters_per_10k: 18.0,
            crater_radius: (2.0, 14.0),
            max_slope_deg: 25.0,
            max_sand_slope_deg: 15.0,
            max_rocks: 0.25,
            ripple_wavelength: 4.0,
        }
    }
}

/// A generated world; every field is `row * width + col`.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainWorld {
    /// Rows.
    pub height: usize,
    /// Columns.
    pub width: usize,
    /// Cell side (metres).
    pub cell_m: f32,
    /// Elevation (metres, arbitrary datum).
    pub elevation: Vec<f32>,
    /// Terrain class.
    pub class: Vec<TerrainClass>,
    /// Rock abundance (fraction of the cell area covered by rocks, 0..1).
    pub rocks: Vec<f32>,
    /// Slope (degrees).
    pub slope_deg: Vec<f32>,
    /// Orbital image, 0 (black) ..= 1 (white), in steps of 1/255.
    pub image: Vec<f32>,
    /// Expert traversal-time cost per metre (relative; 1 = firm flat
    /// regolith), `f32::INFINITY` where impassable; steps of 1/256.
    pub cost: Vec<f32>,
}

/// Terrain dataset settings.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainDatasetParams {
    /// Tiles (both splits).
    pub tiles: usize,
    /// Tile side (cells).
    pub size: usize,
    /// Demonstrations per tile (6 by default: ~50k training paths for 9000
    /// tiles, each tile seen from several goals).
    pub demos_per_tile: usize,
    /// Minimum start-goal distance as a share of the tile side.
    pub min_dist_fraction: f64,
    /// Share of tiles held out.
    pub test_fraction: f64,
    /// Include the orbital-image layer.
    pub image_layer: bool,
    /// Include the elevation layer (after the image, if any).
    pub elevation_layer: bool,
    /// Expert step weights.
    pub step_weights: [f32; 9],
    /// How the expert misjudges the cost (default: not at all).
    pub expert_noise: ExpertNoise,
    /// World generator settings.
    pub world: TerrainParams,
}

impl Default for TerrainDatasetParams {
    fn default() -> Self {
        TerrainDatasetParams {
            tiles: 9000,
            size: 64,
            demos_per_tile: 6,
            min_dist_fraction: 0.4,
            test_fraction: 0.1,
            image_layer: true,
            elevation_layer: true,
            step_weights: DEFAULT_STEP_WEIGHTS,
            expert_noise: ExpertNoise::default(),
            world: TerrainParams::default(),
        }
    }
}

impl TerrainDatasetParams {
    /// The learner's input channels, in order.
    pub fn channels(&self) -> Vec<MapChannel> {
        let layers = [
            (self.image_layer, MapChannel::OrbitalImage),
            (self.elevation_layer, MapChannel::Elevation),
        ];
        layers.iter().filter(|l| l.0).map(|l| l.1).collect()
    }
}

/// Generates tile `index`: its own world (redrawn, from the same stream,
/// while the passable region cannot host the demonstrations), cut whole.
pub fn generate_tile(
    p: &TerrainDatasetParams,
    seed: u64,
    index: u64,
) -> (Map, Vec<Demo>, TerrainWorld) {
    let mut rng = item_rng(seed, index);
    let min_dist = ((p.size as f64) * p.min_dist_fraction).round() as usize;
    loop {
        let world = generate_world(p.size, p.size, &p.world, &mut rng);
        let demos = sample_demos(
            &world.cost,
            p.size,
            p.size,
            p.demos_per_tile,
            min_dist,
            &p.step_weights,
            p.expert_noise,
            &mut rng,
        );
        if demos.len() == p.demos_per_tile {
            let map = tile_map(&world, 0, 0, p.size, &p.channels());
            return (map, demos, world);
        }
    }
}

/// Metadata of a terrain dataset.
pub fn meta(p: &TerrainDatasetParams, seed: u64) -> DatasetMeta {
    DatasetMeta {
        kind: DatasetKind::Terrain,
        height: p.size,
        width: p.size,
        map_channels: p.channels(),
        step_weights: p.step_weights,
        seed,
        generator: format!(
            "terrain v1: tiles {} ({} train), size {}, demos/tile {}, min start-goal distance {:.2} x side, {:?}{}",
            p.tiles,
            train_map_count(p.tiles, p.test_fraction),
            p.size,
            p.demos_per_tile,
            p.min_dist_fraction,
            p.world,
            if p.expert_noise.sigma == 0.0 {
                String::new()
            } else {
                format!(", {:?}", p.expert_noise)
            }
        ),
    }
}

/// Generates a whole terrain dataset, rayon-parallel over tiles (`progress`
/// is called once per finished tile); the last `test_fraction` of the tiles
/// form the test split.
pub fn generate_dataset(
    p: &TerrainDatasetParams,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> Dataset {
    use rayon::prelude::*;
    let items: Vec<(Map, Vec<Demo>)> = (0..p.tiles as u64)
        .into_par_iter()
        .map(|i| {
            let (m, d, _) = generate_tile(p, seed, i);
            progress();
            (m, d)
        })
        .collect();
    assemble(meta(p, seed), items, p.test_fraction)
}
