//! `gen terrain-world --out X.tif`: the generated world as a georeferenced
//! terrain model, as `route` reads real ones: the DTM (elevation in metres)
//! at `X.tif` and the orthoimage (0..1) at `X.image.tif`, float32 GeoTIFFs on
//! the Mars sphere's equidistant cylindrical projection, 1 m cells, the
//! top-left corner at lon 0, lat 0.

use anyhow::Result;
use std::path::{Path, PathBuf};
use svin_geo::{equirectangular_wkt, write_geotiff, Body, Grid};
use svin_worlds::terrain::TerrainWorld;

/// Whether `out` names a GeoTIFF.
pub fn is_geotiff(out: &Path) -> bool {
    matches!(
        out.extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref(),
        Some("tif" | "tiff")
    )
}

/// The orthoimage's path beside the DTM `out` (`X.tif` -> `X.image.tif`).
pub fn image_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.with_file_name(format!("{stem}.image.tif"))
}

/// Writes the DTM and image of `world` (both atomically).
pub fn write_world_geotiff(out: &Path, world: &TerrainWorld) -> Result<()> {
    let cell = world.cell_m as f64;
    let grid = Grid {
        width: world.width,
        height: world.height,
        geotransform: [0.0, cell, 0.0, 0.0, 0.0, -cell],
        wkt: equirectangular_wkt(&Body::mars())?,
    };
    write_geotiff(out, &grid, &world.elevation)?;
    write_geotiff(&image_path(out), &grid, &world.image)?;
    Ok(())
}
