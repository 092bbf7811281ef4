//! svin-geo: Rover SVIN's ground-side geodata, through GDAL (the system
//! library, via the georust `gdal` crate). The flight crates, the C API and
//! the simulator do not depend on it.
//!
//! - [`read_raster`]: band 1 of a DTM or orthoimage (GeoTIFF, PDS3 `.IMG`, any
//!   raster GDAL reads) with its [`Grid`] (geotransform, CRS) and nodata as NaN;
//! - [`MapFrame`]: cell <-> map (easting, northing) <-> (lon, lat) on the map's
//!   [`Body`], and the ground cell size;
//! - [`warp_onto`], [`resample`]: GDAL's warper onto another grid or cell size;
//! - [`write_geotiff`]: a georeferenced float32 GeoTIFF, atomically;
//! - [`write_geojson`], [`write_csv`]: route waypoints for GIS;
//! - [`read_traverse`]: a rover's drives from a GeoJSON traverse file, and
//!   [`rasterise_polyline`], a drive as an 8-connected path of cells.
//!
//! Every error is a [`GeoError`] naming the file.

mod drive_cells;
mod error;
mod frame;
mod raster;
mod route_out;
mod traverse;
mod warp;
mod write_tif;

pub use drive_cells::rasterise_polyline;
pub use error::GeoError;
pub use frame::{equirectangular_wkt, Body, MapFrame};
pub use raster::{read_raster, GeoRaster, Grid};
pub use route_out::{route_geojson, write_csv, write_geojson, Waypoint, CSV_HEADER};
pub use traverse::{parse_traverse, read_traverse, Drive};
pub use warp::{covers, grid_with_cell, resample, warp_onto};
pub use write_tif::write_geotiff;
