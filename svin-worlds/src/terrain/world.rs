//! The world generator: relief, craters, slopes, terrain classes and rocks, the
//! rendered orbital image and the hidden traversal cost, one named step each.

use super::noise::{hash2, splitmix, unit, Noise};
use super::{TerrainClass, TerrainParams, TerrainWorld};
use crate::quantize::{quantize_cost, quantize_milli, quantize_unit};
use rand::Rng;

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

/// The world's noise fields and its offset in noise space.
struct Fields {
    relief: Noise,
    regional: Noise,
    rock: Noise,
    sand: Noise,
    bedrock: Noise,
    fine: Noise,
    ripple: Noise,
    texture: Noise,
    speck: u64,
    /// Direction of the sand-ripple crests (radians).
    ripple_dir: f32,
    /// World offset so tiles from one stream do not all start at the origin.
    offset: (f32, f32),
    width: usize,
}

impl Fields {
    /// Ten seeds from `rng`, in a fixed order.
    fn draw(w: usize, rng: &mut impl Rng) -> Self {
        let seeds: [u64; 10] = std::array::from_fn(|_| rng.random());
        Fields {
            relief: Noise::new(seeds[0]),
            regional: Noise::new(seeds[1]),
            rock: Noise::new(seeds[2]),
            sand: Noise::new(seeds[3]),
            bedrock: Noise::new(seeds[4]),
            fine: Noise::new(seeds[5]),
            ripple: Noise::new(seeds[6]),
            texture: Noise::new(seeds[7]),
            speck: seeds[8],
            ripple_dir: unit(seeds[6]) * std::f32::consts::PI,
            offset: (unit(seeds[9]) * 1e4, unit(splitmix(seeds[9])) * 1e4),
            width: w,
        }
    }

    /// Noise-space coordinates of cell `i`.
    fn xy(&self, i: usize) -> (f32, f32) {
        let w = self.width;
        (
            (i % w) as f32 + self.offset.0,
            (i / w) as f32 + self.offset.1,
        )
    }
}

/// Fractal relief plus a gentle regional trend.
fn relief(n: usize, f: &Fields, p: &TerrainParams) -> Vec<f32> {
    (0..n)
        .map(|i| {
            let (x, y) = f.xy(i);
            p.relief_m * f.relief.fbm(x, y, p.relief_scale, 5)
                + 2.0 * p.relief_m * f.regional.fbm(x, y, p.relief_scale * 4.0, 2)
        })
        .collect()
}

/// Craters: power-law radii, depth/diameter up to 0.2 (fresh) down to 0.03
/// (degraded), raised rims, rocky ejecta around fresh ones. Returns the ejecta.
fn add_craters(
    elevation: &mut [f32],
    h: usize,
    w: usize,
    p: &TerrainParams,
    rng: &mut impl Rng,
) -> Vec<f32> {
    let n = h * w;
    let mut ejecta = vec![0f32; n];
    let expected = p.craters_per_10k * (n as f32) / 1e4;
    let count = {
        // Poisson-like: round a jittered expectation.
        let j: f32 = rng.random_range(0.6..1.4);
        (expected * j).round() as usize
    };
    for _ in 0..count {
        add_crater(elevation, &mut ejecta, h, w, p, rng);
    }
    ejecta
}

/// One crater of random radius, place and freshness.
fn add_crater(
    elevation: &mut [f32],
    ejecta: &mut [f32],
    h: usize,
    w: usize,
    p: &TerrainParams,
    rng: &mut impl Rng,
) {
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

/// Slope (degrees) and downhill gradient per cell: central differences,
/// one-sided at the edges.
pub(crate) fn slopes(
    elevation: &[f32],
    h: usize,
    w: usize,
    p: &TerrainParams,
) -> (Vec<f32>, Vec<(f32, f32)>) {
    let n = h * w;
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
    (slope_deg, grad)
}

/// Classes and rock abundance: bedrock on noise-selected outcrops and steeper
/// ground, sand in low ground, rocky ground on noise patches and ejecta.
fn classes_and_rocks(
    f: &Fields,
    elevation: &[f32],
    slope_deg: &[f32],
    ejecta: &[f32],
    p: &TerrainParams,
) -> (Vec<TerrainClass>, Vec<f32>) {
    let n = elevation.len();
    let mean_e = elevation.iter().sum::<f32>() / n as f32;
    let mut class = vec![TerrainClass::SmoothRegolith; n];
    let mut rocks = vec![0f32; n];
    for i in 0..n {
        let (x, y) = f.xy(i);
        let low = (mean_e - elevation[i]) / p.relief_m;
        let bed = f.bedrock.fbm(x, y, 28.0, 4) + 0.012 * slope_deg[i];
        let sand = f.sand.fbm(x, y, 32.0, 4) + 0.35 * low;
        let rock = f.rock.fbm(x, y, 20.0, 4) + ejecta[i];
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
            TerrainClass::RockyGround => base_rocks(class[i]) + 0.7 * (rock - 0.18).max(0.0),
            other => base_rocks(other),
        };
        let fine = 0.04 * f.fine.fbm(x, y, 6.0, 2);
        rocks[i] = (base + fine + 0.5 * ejecta[i]).clamp(0.0, 0.6);
    }
    (class, rocks)
}

/// Albedo and texture of cell `i` (at noise-space `(x, y)`) by class.
fn albedo_texture(f: &Fields, class: TerrainClass, i: usize, p: &TerrainParams) -> (f32, f32) {
    let w = f.width;
    let (x, y) = f.xy(i);
    match class {
        TerrainClass::SmoothRegolith => (0.50, 0.03 * f.texture.fbm(x, y, 5.0, 2)),
        TerrainClass::RockyGround => (0.44, 0.04 * f.texture.fbm(x, y, 3.0, 2)),
        TerrainClass::SandRipples => {
            // Straight crests across the world, bent by a smooth warp
            // (local coordinates keep the phase precise in f32).
            let (lx, ly) = ((i % w) as f32, (i / w) as f32);
            let phase = (lx * f.ripple_dir.cos() + ly * f.ripple_dir.sin()) / p.ripple_wavelength;
            let wobble = 2.0 * f.ripple.fbm(x, y, 24.0, 2);
            (0.27, 0.15 * (std::f32::consts::TAU * phase + wobble).sin())
        }
        TerrainClass::Bedrock => {
            let cracks = (f.texture.fbm(x, y, 7.0, 3).abs() < 0.06) as u8 as f32;
            (0.68, 0.05 * f.texture.fbm(x, y, 2.5, 2) - 0.18 * cracks)
        }
    }
}

/// Hillshade of a cell with elevation gradient `(dz/dx, dz/dy)` (x east, y south): the
/// cosine of the angle to the sun (from the west-north-west, 35 degrees high), >= 0.
pub(crate) fn hillshade((gx, gy): (f32, f32)) -> f32 {
    let (el, az) = (35f32.to_radians(), 20f32.to_radians());
    // Sun direction in (east, north, up); rows grow southwards.
    let sun = (-el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
    // Normal of z(east, north): (-dz/de, -dz/dn, 1); dz/dn = -gy.
    let (nx, ny, nz) = (-gx, gy, 1.0);
    let norm = (nx * nx + ny * ny + nz * nz).sqrt();
    ((nx * sun.0 + ny * sun.1 + nz * sun.2) / norm).max(0.0)
}

/// Brightness factor of a surface with hillshade `shade`: ambient plus direct light.
pub(crate) fn illumination(shade: f32) -> f32 {
    0.1 + 1.5 * shade
}

/// Albedo of each class without texture (what [`albedo_texture`] starts from).
pub(crate) const CLASS_ALBEDO: [(TerrainClass, f32); 4] = [
    (TerrainClass::SandRipples, 0.27),
    (TerrainClass::RockyGround, 0.44),
    (TerrainClass::SmoothRegolith, 0.50),
    (TerrainClass::Bedrock, 0.68),
];

/// Rock abundance a class starts from before noise and ejecta ([`classes_and_rocks`]).
pub(crate) fn base_rocks(class: TerrainClass) -> f32 {
    match class {
        TerrainClass::SmoothRegolith => 0.02,
        TerrainClass::RockyGround => 0.08,
        TerrainClass::SandRipples => 0.005,
        TerrainClass::Bedrock => 0.04,
    }
}

/// The orbital image: hillshade (sun from the west-north-west, 35 degrees high)
/// times per-class albedo and texture, with rocks as bright faces or shadows.
fn render_image(
    f: &Fields,
    grad: &[(f32, f32)],
    class: &[TerrainClass],
    rocks: &[f32],
    p: &TerrainParams,
) -> Vec<f32> {
    let w = f.width;
    let (ox, oy) = f.offset;
    let mut image = vec![0f32; grad.len()];
    for i in 0..grad.len() {
        let shade = hillshade(grad[i]);
        let hv = hash2(
            f.speck,
            (i % w) as i64 + ox as i64,
            (i / w) as i64 + oy as i64,
        );
        let (albedo, tex) = albedo_texture(f, class[i], i, p);
        debug_assert!(CLASS_ALBEDO
            .iter()
            .any(|&(c, a)| c == class[i] && a == albedo));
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
        let v = (albedo + tex + rock_px) * illumination(shade);
        image[i] = quantize_unit(v);
    }
    image
}

/// Generates an `h` x `w` world. Deterministic in the state of `rng`.
///
/// ```
/// use svin_core::model::MapChannel;
/// use svin_worlds::gridworld::item_rng;
/// use svin_worlds::terrain::{generate_world, tile_map, TerrainParams};
/// let mut rng = item_rng(42, 0); // world 0 of seed 42
/// let world = generate_world(96, 96, &TerrainParams::default(), &mut rng);
/// let tile = tile_map(&world, 16, 16, 64, &[MapChannel::OrbitalImage, MapChannel::Elevation]);
/// assert_eq!(tile.layers.len(), 2 * 64 * 64);
/// assert_eq!(tile.cost[0], world.cost[16 * 96 + 16]);
/// ```
pub fn generate_world(h: usize, w: usize, p: &TerrainParams, rng: &mut impl Rng) -> TerrainWorld {
    let fields = Fields::draw(w, rng);
    let mut elevation = relief(h * w, &fields, p);
    let ejecta = add_craters(&mut elevation, h, w, p, rng);
    for e in elevation.iter_mut() {
        *e = quantize_milli(*e / 10.0) * 10.0;
    }
    let (slope_deg, grad) = slopes(&elevation, h, w, p);
    let (class, rocks) = classes_and_rocks(&fields, &elevation, &slope_deg, &ejecta, p);
    let image = render_image(&fields, &grad, &class, &rocks, p);
    let cost = (0..h * w)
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
