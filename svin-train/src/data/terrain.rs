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
//! ([`crate::io::dataset_file`]): image in steps of 1/255, elevation in steps
//! of 1 cm, cost in steps of 1/256.

use super::gridworld::{assemble, free_components, item_rng, train_map_count};
use super::{Dataset, DatasetKind, DatasetMeta, Demo, Map, DEFAULT_STEP_WEIGHTS};
use crate::io::dataset_file::{quantize_cost, quantize_milli, quantize_unit};
use crate::planner;
use rand::Rng;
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

// ---------------------------------------------------------------- noise

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn hash2(seed: u64, x: i64, y: i64) -> u64 {
    splitmix(seed ^ splitmix((x as u64).wrapping_mul(0x9E37_79B1) ^ (y as u64).rotate_left(32)))
}

/// Uniform in [0, 1) from a hash.
fn unit(hv: u64) -> f32 {
    (hv >> 40) as f32 / (1u64 << 24) as f32
}

/// Unit vectors at multiples of 22.5 degrees.
const GRADIENTS: [(f32, f32); 16] = [
    (1.0, 0.0),
    (0.923_879_5, 0.382_683_43),
    (0.707_106_77, 0.707_106_77),
    (0.382_683_43, 0.923_879_5),
    (0.0, 1.0),
    (-0.382_683_43, 0.923_879_5),
    (-0.707_106_77, 0.707_106_77),
    (-0.923_879_5, 0.382_683_43),
    (-1.0, 0.0),
    (-0.923_879_5, -0.382_683_43),
    (-0.707_106_77, -0.707_106_77),
    (-0.382_683_43, -0.923_879_5),
    (0.0, -1.0),
    (0.382_683_43, -0.923_879_5),
    (0.707_106_77, -0.707_106_77),
    (0.923_879_5, -0.382_683_43),
];

/// Seeded 2-D gradient noise (Perlin-style, hashed lattice gradients,
/// quintic fade), about -1..1, and its fractal sum.
#[derive(Debug, Clone, Copy)]
pub struct Noise {
    seed: u64,
}

impl Noise {
    /// A noise field.
    pub fn new(seed: u64) -> Self {
        Noise { seed }
    }

    fn grad(&self, ix: i64, iy: i64, dx: f32, dy: f32) -> f32 {
        // One of 16 evenly spaced unit gradients (a table: no sin/cos).
        let (gx, gy) = GRADIENTS[(hash2(self.seed, ix, iy) >> 60) as usize];
        gx * dx + gy * dy
    }

    /// Noise at (x, y) in lattice units.
    pub fn at(&self, x: f32, y: f32) -> f32 {
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (ix, iy) = (x0 as i64, y0 as i64);
        let fade = |t: f32| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
        let (u, v) = (fade(fx), fade(fy));
        let n00 = self.grad(ix, iy, fx, fy);
        let n10 = self.grad(ix + 1, iy, fx - 1.0, fy);
        let n01 = self.grad(ix, iy + 1, fx, fy - 1.0);
        let n11 = self.grad(ix + 1, iy + 1, fx - 1.0, fy - 1.0);
        let a = n00 + u * (n10 - n00);
        let b = n01 + u * (n11 - n01);
        (a + v * (b - a)) * std::f32::consts::SQRT_2
    }

    /// Fractal Brownian motion: `octaves` octaves, lacunarity 2, gain 0.5,
    /// normalized to about -1..1; `scale` is the first octave's wavelength.
    pub fn fbm(&self, x: f32, y: f32, scale: f32, octaves: u32) -> f32 {
        let (mut sum, mut amp, mut norm, mut f) = (0.0, 1.0, 0.0, 1.0 / scale);
        for o in 0..octaves {
            let n = Noise::new(self.seed.wrapping_add(o as u64 * 0x51ED));
            sum += amp * n.at(x * f, y * f);
            norm += amp;
            amp *= 0.5;
            f *= 2.0;
        }
        sum / norm
    }
}

// ---------------------------------------------------------------- world

/// The traversal-time cost of one cell (before quantization): a class base
/// factor (slip and roughness), times a rock factor, times a slope factor
/// (steeper for sand, which slips); impassable past the slope and rock
/// thresholds of `p`.
pub fn traversal_cost(class: TerrainClass, rocks: f32, slope_deg: f32, p: &TerrainParams) -> f32 {
    let sand = class == TerrainClass::SandRipples;
    if slope_deg > p.max_slope_deg
        || rocks > p.max_rocks
        || (sand && slope_deg > p.max_sand_slope_deg)
    {
        return f32::INFINITY;
    }
    let base = match class {
        TerrainClass::SmoothRegolith => 1.0,
        TerrainClass::RockyGround => 1.6,
        TerrainClass::SandRipples => 2.5,
        TerrainClass::Bedrock => 1.2,
    };
    let slope_ref = if sand { 8.0 } else { 15.0 };
    base * (1.0 + 6.0 * rocks) * (1.0 + (slope_deg / slope_ref).powi(2))
}

/// Generates an `h` x `w` world. Deterministic in the state of `rng`.
///
/// ```
/// use svin_core::model::MapChannel;
/// use svin_train::data::gridworld::item_rng;
/// use svin_train::data::terrain::{generate_world, tile_map, TerrainParams};
/// let mut rng = item_rng(42, 0); // world 0 of seed 42
/// let world = generate_world(96, 96, &TerrainParams::default(), &mut rng);
/// let tile = tile_map(&world, 16, 16, 64, &[MapChannel::OrbitalImage, MapChannel::Elevation]);
/// assert_eq!(tile.layers.len(), 2 * 64 * 64);
/// assert_eq!(tile.cost[0], world.cost[16 * 96 + 16]);
/// ```
pub fn generate_world(h: usize, w: usize, p: &TerrainParams, rng: &mut impl Rng) -> TerrainWorld {
    let n = h * w;
    let seeds: [u64; 10] = std::array::from_fn(|_| rng.random());
    let relief = Noise::new(seeds[0]);
    let regional = Noise::new(seeds[1]);
    let n_rock = Noise::new(seeds[2]);
    let n_sand = Noise::new(seeds[3]);
    let n_bed = Noise::new(seeds[4]);
    let n_fine = Noise::new(seeds[5]);
    let n_ripple = Noise::new(seeds[6]);
    let n_tex = Noise::new(seeds[7]);
    let speck = seeds[8];
    // World offset so tiles from one stream do not all start at the origin.
    let (ox, oy) = (unit(seeds[9]) * 1e4, unit(splitmix(seeds[9])) * 1e4);
    let xy = |i: usize| ((i % w) as f32 + ox, (i / w) as f32 + oy);

    // Fractal relief plus a gentle regional trend.
    let mut elevation: Vec<f32> = (0..n)
        .map(|i| {
            let (x, y) = xy(i);
            p.relief_m * relief.fbm(x, y, p.relief_scale, 5)
                + 2.0 * p.relief_m * regional.fbm(x, y, p.relief_scale * 4.0, 2)
        })
        .collect();

    // Craters: power-law radii, depth/diameter up to 0.2 (fresh) down to
    // 0.03 (degraded), raised rims, rocky ejecta around fresh ones.
    let mut ejecta = vec![0f32; n];
    let expected = p.craters_per_10k * (n as f32) / 1e4;
    let count = {
        // Poisson-like: round a jittered expectation.
        let j: f32 = rng.random_range(0.6..1.4);
        (expected * j).round() as usize
    };
    for _ in 0..count {
        let (rmin, rmax) = p.crater_radius;
        let u: f32 = rng.random();
        let r = (rmin * (1.0 - u * (1.0 - (rmin / rmax).powf(1.8))).powf(-1.0 / 1.8)).min(rmax);
        let cy: f32 = rng.random_range(-r..h as f32 + r);
        let cx: f32 = rng.random_range(-r..w as f32 + r);
        let fresh: f32 = rng.random_range(0.15..1.0);
        let depth = 0.2 * fresh * 2.0 * r * p.cell_m;
        let rim = 0.25 * depth;
        let reach = 3.0 * r;
        let (r0, r1) = (
            (cy - reach).floor().max(0.0) as usize,
            ((cy + reach).ceil().max(0.0) as usize).min(h),
        );
        let (c0, c1) = (
            (cx - reach).floor().max(0.0) as usize,
            ((cx + reach).ceil().max(0.0) as usize).min(w),
        );
        for row in r0..r1 {
            for col in c0..c1 {
                let d = (((row as f32 - cy).powi(2) + (col as f32 - cx).powi(2)).sqrt()) / r;
                if d > 3.0 {
                    continue;
                }
                let i = row * w + col;
                let dz = if d < 1.0 {
                    -depth + (depth + rim) * d * d
                } else {
                    rim * d.powi(-3)
                };
                elevation[i] += dz;
                if (0.85..2.5).contains(&d) {
                    ejecta[i] += fresh * 0.3 * (-((d - 1.2) / 0.5).powi(2)).exp();
                }
            }
        }
    }
    for e in elevation.iter_mut() {
        *e = quantize_milli(*e / 10.0) * 10.0;
    }

    // Slope and downhill gradient (central differences, one-sided at edges).
    let mut slope_deg = vec![0f32; n];
    let mut grad = vec![(0f32, 0f32); n];
    for row in 0..h {
        for col in 0..w {
            let at = |r: usize, c: usize| elevation[r * w + c];
            let (cl, cr) = (col.saturating_sub(1), (col + 1).min(w - 1));
            let (ru, rd) = (row.saturating_sub(1), (row + 1).min(h - 1));
            let gx = if cr > cl {
                (at(row, cr) - at(row, cl)) / ((cr - cl) as f32 * p.cell_m)
            } else {
                0.0
            };
            let gy = if rd > ru {
                (at(rd, col) - at(ru, col)) / ((rd - ru) as f32 * p.cell_m)
            } else {
                0.0
            };
            grad[row * w + col] = (gx, gy);
            slope_deg[row * w + col] = (gx * gx + gy * gy).sqrt().atan().to_degrees();
        }
    }

    // Classes: bedrock on noise-selected outcrops and steeper ground, sand
    // in low ground, rocky ground on noise patches and ejecta.
    let mean_e = elevation.iter().sum::<f32>() / n as f32;
    let mut class = vec![TerrainClass::SmoothRegolith; n];
    let mut rocks = vec![0f32; n];
    for i in 0..n {
        let (x, y) = xy(i);
        let low = (mean_e - elevation[i]) / p.relief_m;
        let bed = n_bed.fbm(x, y, 28.0, 4) + 0.012 * slope_deg[i];
        let sand = n_sand.fbm(x, y, 32.0, 4) + 0.35 * low;
        let rock = n_rock.fbm(x, y, 20.0, 4) + ejecta[i];
        class[i] = if bed > 0.32 {
            TerrainClass::Bedrock
        } else if sand > 0.2 && slope_deg[i] < p.max_sand_slope_deg {
            TerrainClass::SandRipples
        } else if rock > 0.18 {
            TerrainClass::RockyGround
        } else {
            TerrainClass::SmoothRegolith
        };
        let base = match class[i] {
            TerrainClass::SmoothRegolith => 0.02,
            TerrainClass::RockyGround => 0.08 + 0.7 * (rock - 0.18).max(0.0),
            TerrainClass::SandRipples => 0.005,
            TerrainClass::Bedrock => 0.04,
        };
        let fine = 0.04 * n_fine.fbm(x, y, 6.0, 2);
        rocks[i] = (base + fine + 0.5 * ejecta[i]).clamp(0.0, 0.6);
    }

    // Image: hillshade (sun from the west-north-west, 35 degrees high) times
    // per-class albedo and texture.
    let (el, az) = (35f32.to_radians(), 20f32.to_radians());
    // Sun direction in (east, north, up); rows grow southwards.
    let sun = (-el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
    let ripple_dir = unit(seeds[6]) * std::f32::consts::PI;
    let mut image = vec![0f32; n];
    for i in 0..n {
        let (x, y) = xy(i);
        let (gx, gy) = grad[i];
        // Normal of z(east, north): (-dz/de, -dz/dn, 1); dz/dn = -gy.
        let (nx, ny, nz) = (-gx, gy, 1.0);
        let norm = (nx * nx + ny * ny + nz * nz).sqrt();
        let shade = ((nx * sun.0 + ny * sun.1 + nz * sun.2) / norm).max(0.0);
        let hv = hash2(
            speck,
            (i % w) as i64 + ox as i64,
            (i / w) as i64 + oy as i64,
        );
        let (albedo, tex) = match class[i] {
            TerrainClass::SmoothRegolith => (0.50, 0.03 * n_tex.fbm(x, y, 5.0, 2)),
            TerrainClass::RockyGround => (0.44, 0.04 * n_tex.fbm(x, y, 3.0, 2)),
            TerrainClass::SandRipples => {
                // Straight crests across the world, bent by a smooth warp
                // (local coordinates keep the phase precise in f32).
                let (lx, ly) = ((i % w) as f32, (i / w) as f32);
                let phase = (lx * ripple_dir.cos() + ly * ripple_dir.sin()) / p.ripple_wavelength;
                let wobble = 2.0 * n_ripple.fbm(x, y, 24.0, 2);
                (0.27, 0.15 * (std::f32::consts::TAU * phase + wobble).sin())
            }
            TerrainClass::Bedrock => {
                let cracks = (n_tex.fbm(x, y, 7.0, 3).abs() < 0.06) as u8 as f32;
                (0.68, 0.05 * n_tex.fbm(x, y, 2.5, 2) - 0.18 * cracks)
            }
        };
        // Rocks: bright lit faces or dark shadows on a share of the cells
        // that grows with the rock abundance.
        let rock_px = if unit(hv) < (rocks[i] - 0.03).max(0.0) * 2.5 {
            if (hv & 1) == 0 {
                0.22
            } else {
                -0.22
            }
        } else {
            0.0
        };
        let v = (albedo + tex + rock_px) * (0.1 + 1.5 * shade);
        image[i] = quantize_unit(v);
    }

    let cost = (0..n)
        .map(|i| quantize_cost(traversal_cost(class[i], rocks[i], slope_deg[i], p)))
        .collect();
    TerrainWorld {
        height: h,
        width: w,
        cell_m: p.cell_m,
        elevation,
        class,
        rocks,
        slope_deg,
        image,
        cost,
    }
}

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
                let e = cut(&world.elevation);
                let mean = e.iter().map(|&v| v as f64).sum::<f64>() / e.len() as f64;
                out.extend(
                    e.iter()
                        .map(|&v| quantize_milli(((v as f64 - mean) / 10.0) as f32)),
                );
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

/// Draws `n` expert demonstrations on a cost map: goal and start in the
/// largest connected passable region, at least `min_dist` cells apart
/// (Chebyshev), each with its own goal; the path is the minimum-time expert
/// path. Returns fewer when the region is too small to find such pairs.
pub fn sample_demos(
    cost: &[f32],
    h: usize,
    w: usize,
    n: usize,
    min_dist: usize,
    step_weights: &[f32; 9],
    rng: &mut impl Rng,
) -> Vec<Demo> {
    let (label, big, big_size) = free_components(cost, h, w);
    if big_size < 2 {
        return Vec::new();
    }
    let region: Vec<usize> = (0..h * w).filter(|&s| label[s] == big).collect();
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
        let ctg = planner::cost_to_go(cost, h, w, (gr, gc), step_weights);
        let Some(path) = planner::expert_path(cost, &ctg, h, w, (sr, sc), step_weights) else {
            continue;
        };
        demos.push(Demo {
            map: 0,
            goal: (gr as u16, gc as u16),
            path: path.iter().map(|&(r, c)| (r as u16, c as u16)).collect(),
        });
    }
    demos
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
    /// Include the elevation layer after the image.
    pub elevation_layer: bool,
    /// Expert step weights.
    pub step_weights: [f32; 9],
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
            elevation_layer: true,
            step_weights: DEFAULT_STEP_WEIGHTS,
            world: TerrainParams::default(),
        }
    }
}

impl TerrainDatasetParams {
    /// The learner's input channels, in order.
    pub fn channels(&self) -> Vec<MapChannel> {
        if self.elevation_layer {
            vec![MapChannel::OrbitalImage, MapChannel::Elevation]
        } else {
            vec![MapChannel::OrbitalImage]
        }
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
            "terrain v1: tiles {} ({} train), size {}, demos/tile {}, min start-goal distance {:.2} x side, {:?}",
            p.tiles,
            train_map_count(p.tiles, p.test_fraction),
            p.size,
            p.demos_per_tile,
            p.min_dist_fraction,
            p.world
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
