//! The physical scale of the generated worlds' map layers, which every model trained on them
//! records in its file ([`svin_core::model::InputUnits`]): terrain cells are 1 m, the
//! elevation layer is relative to the tile mean in units of 10 m; grid-world cells have no
//! ground scale.

use svin_core::model::{InputUnits, MapChannel};

/// Ground size of one terrain cell, metres.
pub const CELL_SIZE_M: f32 = 1.0;
/// Metres per unit of the terrain's elevation layer.
pub const ELEVATION_UNIT_M: f32 = 10.0;

/// The units of maps with these layers as the generators make them: the terrain's for image
/// or elevation layers, an abstract grid for obstacle layers only.
pub fn input_units(map_channels: &[MapChannel]) -> InputUnits {
    let has = |c: MapChannel| map_channels.contains(&c);
    let physical = has(MapChannel::OrbitalImage) || has(MapChannel::Elevation);
    InputUnits {
        cell_size_m: if physical { CELL_SIZE_M } else { 0.0 },
        elevation_unit_m: if has(MapChannel::Elevation) {
            ELEVATION_UNIT_M
        } else {
            0.0
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_and_grid_world_units() {
        let terrain = input_units(&[MapChannel::OrbitalImage, MapChannel::Elevation]);
        assert_eq!((terrain.cell_size_m, terrain.elevation_unit_m), (1.0, 10.0));
        let image_only = input_units(&[MapChannel::OrbitalImage]);
        assert_eq!(
            (image_only.cell_size_m, image_only.elevation_unit_m),
            (1.0, 0.0)
        );
        assert_eq!(input_units(&[MapChannel::Obstacle]), InputUnits::ABSTRACT);
    }
}
