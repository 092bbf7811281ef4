//! Route files for GIS: a GeoJSON FeatureCollection with one LineString in
//! (lon, lat, elevation) degrees and metres, as mission maps (MMGIS) and QGIS
//! load it, and a CSV of the same waypoints with their map coordinates.

use crate::error::GeoError;
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::Path;

/// One waypoint of a route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Longitude (degrees, the map's body).
    pub lon: f64,
    /// Latitude (degrees).
    pub lat: f64,
    /// Easting (map x, CRS units).
    pub easting: f64,
    /// Northing (map y, CRS units).
    pub northing: f64,
    /// Elevation (metres, the DTM's datum).
    pub elevation_m: f64,
    /// Length driven from the start to here (metres).
    pub distance_m: f64,
}

/// The GeoJSON text of a route: one Feature with a LineString of
/// `[lon, lat, elevation]` and `properties` (e.g. length_m, cost, model, planner).
pub fn route_geojson(points: &[Waypoint], properties: Map<String, Value>) -> Value {
    let coords: Vec<Value> = points
        .iter()
        .map(|p| json!([round(p.lon, 9), round(p.lat, 9), round(p.elevation_m, 3)]))
        .collect();
    json!({
        "type": "FeatureCollection",
        "features": [{
            "type": "Feature",
            "properties": properties,
            "geometry": { "type": "LineString", "coordinates": coords },
        }],
    })
}

/// Rounds to `digits` decimals (1e-9 degrees is 3 mm on Mars).
fn round(v: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (v * s).round() / s
}

/// Writes [`route_geojson`] to `path` atomically.
pub fn write_geojson(
    path: &Path,
    points: &[Waypoint],
    properties: Map<String, Value>,
) -> Result<(), GeoError> {
    let v = route_geojson(points, properties);
    let text = serde_json::to_vec(&v).map_err(|e| GeoError::write(path, e))?;
    svin_worlds::fs::atomic_write_bytes(path, &text)
        .map_err(|e| GeoError::write(path, format!("{e:#}")))
}

/// The CSV header of [`write_csv`].
pub const CSV_HEADER: &str = "lon_deg,lat_deg,easting,northing,elevation_m,distance_m";

/// Writes one waypoint a line (lon, lat, easting, northing, elevation,
/// cumulative length) to `path` atomically.
pub fn write_csv(path: &Path, points: &[Waypoint]) -> Result<(), GeoError> {
    svin_worlds::fs::atomic_write(path, |w| {
        writeln!(w, "{CSV_HEADER}")?;
        for p in points {
            writeln!(
                w,
                "{:.9},{:.9},{:.3},{:.3},{:.3},{:.3}",
                p.lon, p.lat, p.easting, p.northing, p.elevation_m, p.distance_m
            )?;
        }
        Ok(())
    })
    .map_err(|e| GeoError::write(path, format!("{e:#}")))
}
