//! The generator's own cost formula fed with only what a tile's input layers show: ceiling
//! (c) of `svin-lab ceiling` (`lab/README.md`, section "Ceilings"), what a reward net could
//! at best recover without learning what the layers hide.
//!
//! From the layers: the elevation (tile-relative, 1 cm steps) gives the slope and the
//! hillshade exactly as the generator computed them, up to the 1 cm quantization and the
//! tile edge (one-sided differences there, where the generator saw the neighbouring
//! cells); dividing the orbital image by the illumination gives the surface's albedo plus
//! texture and rock specks, and the nearest class albedo gives the class (sand only where
//! the slope allows it, as in the generator). Hidden: the rock abundance beyond the class's
//! base (rocks show only as random specks), the texture noise, and the classes whose
//! textured albedos overlap (sand ripples reach rocky ground's albedo).

use super::world::{base_rocks, hillshade, illumination, slopes, CLASS_ALBEDO};
use super::{traversal_cost, TerrainClass, TerrainParams};
use crate::quantize::quantize_cost;
use crate::units::ELEVATION_UNIT_M;

/// The estimated cost map (`row * w + col`) of an `h x w` tile from its layers, image first
/// then relative elevation in 10 m units (`tile_layers` with `[OrbitalImage, Elevation]`).
pub fn visible_cost(layers: &[f32], h: usize, w: usize, p: &TerrainParams) -> Vec<f32> {
    let n = h * w;
    let (image, rel) = layers.split_at(n);
    let elevation: Vec<f32> = rel.iter().map(|&e| e * ELEVATION_UNIT_M).collect();
    let (slope_deg, grad) = slopes(&elevation, h, w, p);
    (0..n)
        .map(|i| {
            let light = illumination(hillshade(grad[i]));
            let albedo = if light > 0.0 { image[i] / light } else { 0.0 };
            let class = nearest_class(albedo, slope_deg[i], p);
            quantize_cost(traversal_cost(class, base_rocks(class), slope_deg[i], p))
        })
        .collect()
}

/// The class whose albedo is nearest to `albedo`; sand only below the sand slope limit.
fn nearest_class(albedo: f32, slope_deg: f32, p: &TerrainParams) -> TerrainClass {
    let mut best = (f32::INFINITY, TerrainClass::SmoothRegolith);
    for &(class, a) in &CLASS_ALBEDO {
        if class == TerrainClass::SandRipples && slope_deg >= p.max_sand_slope_deg {
            continue;
        }
        let d = (albedo - a).abs();
        if d < best.0 {
            best = (d, class);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gridworld::item_rng;
    use crate::terrain::{generate_world, tile_map};
    use svin_core::model::MapChannel;

    #[test]
    fn slope_limits_and_flat_smooth_ground_are_recovered() {
        let p = TerrainParams::default();
        let world = generate_world(96, 96, &p, &mut item_rng(7, 0));
        let ch = [MapChannel::OrbitalImage, MapChannel::Elevation];
        let tile = tile_map(&world, 16, 16, 64, &ch);
        let est = visible_cost(&tile.layers, 64, 64, &p);
        // Inside the tile the slope is the generator's (up to 1 cm steps), so every cell
        // too steep for any class is impassable in both maps.
        let mut steep = 0;
        for r in 1..63 {
            for c in 1..63 {
                let i = (16 + r) * 96 + 16 + c;
                if world.slope_deg[i] > p.max_slope_deg + 0.5 {
                    steep += 1;
                    assert!(!est[r * 64 + c].is_finite(), "({r}, {c})");
                }
            }
        }
        let agree = (0..64 * 64)
            .filter(|&i| est[i].is_finite() == tile.cost[i].is_finite())
            .count();
        assert!(
            agree * 10 >= 64 * 64 * 8,
            "passability agrees on {agree} cells, steep {steep}"
        );
    }
}
