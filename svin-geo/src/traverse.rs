//! Rover traverse files as mission maps publish them (MMGIS traverse layers,
//! any GeoJSON): each LineString or MultiLineString feature is one drive, its
//! coordinates (x, y[, elevation]) either lon, lat degrees on the map's body
//! or the map CRS's easting, northing. A MultiLineString's parts are joined
//! in order into one polyline (MMGIS splits a drive where it paused).

use crate::error::GeoError;
use serde_json::Value;
use std::path::Path;

/// One drive of a traverse file.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// Index of its feature in the file (0-based), to name it.
    pub feature: usize,
    /// Its vertices (x, y) in file order, the parts of a MultiLineString joined.
    pub points: Vec<(f64, f64)>,
}

fn bad(path: &Path, msg: impl Into<String>) -> GeoError {
    GeoError::Traverse {
        path: path.to_path_buf(),
        msg: msg.into(),
    }
}

/// The (x, y) of one GeoJSON position (`[x, y]` or `[x, y, z]`).
fn position(v: &Value) -> Option<(f64, f64)> {
    let a = v.as_array()?;
    let (x, y) = (a.first()?.as_f64()?, a.get(1)?.as_f64()?);
    (a.len() <= 4 && x.is_finite() && y.is_finite()).then_some((x, y))
}

/// The vertices of a LineString's coordinate array.
fn line(v: &Value) -> Option<Vec<(f64, f64)>> {
    v.as_array()?.iter().map(position).collect()
}

/// The drive of one geometry, `None` for a geometry that is not a line.
fn geometry(g: &Value, feature: usize, path: &Path) -> Result<Option<Drive>, GeoError> {
    let kind = g.get("type").and_then(Value::as_str).unwrap_or("");
    let coords = g.get("coordinates");
    let broken = || {
        bad(
            path,
            format!("feature {feature}: its {kind} has malformed coordinates"),
        )
    };
    let points = match kind {
        "LineString" => line(coords.ok_or_else(broken)?).ok_or_else(broken)?,
        "MultiLineString" => {
            let parts = coords.and_then(Value::as_array).ok_or_else(broken)?;
            let mut pts = Vec::new();
            for p in parts {
                for q in line(p).ok_or_else(broken)? {
                    // A part that starts where the last ended does not repeat the vertex.
                    if pts.last() != Some(&q) {
                        pts.push(q);
                    }
                }
            }
            pts
        }
        _ => return Ok(None),
    };
    Ok(Some(Drive { feature, points }))
}

/// Parses a traverse file's text (`path` named in errors): every LineString
/// and MultiLineString of a FeatureCollection, a Feature or a bare geometry.
pub fn parse_traverse(text: &str, path: &Path) -> Result<Vec<Drive>, GeoError> {
    let root: Value = serde_json::from_str(text).map_err(|e| {
        bad(
            path,
            format!(
                "is not GeoJSON (not valid JSON: {})",
                crate::error::one_line(&e.to_string())
            ),
        )
    })?;
    let kind = root
        .get("type")
        .and_then(Value::as_str)
        .ok_or_else(|| bad(path, "is not GeoJSON (no \"type\" member at the top level)"))?;
    let features: Vec<&Value> = match kind {
        "FeatureCollection" => root
            .get("features")
            .and_then(Value::as_array)
            .ok_or_else(|| {
                bad(
                    path,
                    "is not GeoJSON (a FeatureCollection without \"features\")",
                )
            })?
            .iter()
            .collect(),
        _ => vec![&root],
    };
    let mut drives = Vec::new();
    for (i, f) in features.into_iter().enumerate() {
        let g = match f.get("type").and_then(Value::as_str) {
            Some("Feature") => f.get("geometry").unwrap_or(&Value::Null),
            _ => f,
        };
        if let Some(d) = geometry(g, i, path)? {
            drives.push(d);
        }
    }
    if drives.is_empty() {
        return Err(bad(
            path,
            "holds no LineString or MultiLineString (a traverse file has one per drive)",
        ));
    }
    Ok(drives)
}

/// Reads a traverse file ([`parse_traverse`]).
pub fn read_traverse(path: &Path) -> Result<Vec<Drive>, GeoError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        bad(
            path,
            format!("cannot be read: {}", crate::error::one_line(&e.to_string())),
        )
    })?;
    parse_traverse(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Vec<Drive>, String> {
        parse_traverse(s, Path::new("t.geojson")).map_err(|e| e.to_string())
    }

    #[test]
    fn features_geometries_and_multilines() {
        let fc = r#"{"type":"FeatureCollection","features":[
            {"type":"Feature","properties":{},"geometry":{"type":"Point","coordinates":[1,2]}},
            {"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[1,2,-4000],[3,4,-4001]]}},
            {"type":"Feature","properties":{},"geometry":{"type":"MultiLineString","coordinates":[[[0,0],[1,1]],[[1,1],[2,0]]]}}]}"#;
        let d = parse(fc).unwrap();
        assert_eq!(d.len(), 2);
        assert_eq!(
            (d[0].feature, d[0].points.clone()),
            (1, vec![(1.0, 2.0), (3.0, 4.0)])
        );
        assert_eq!(d[1].points, vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)]);
        let bare = parse(r#"{"type":"LineString","coordinates":[[5,6],[7,8]]}"#).unwrap();
        assert_eq!(bare[0].points, vec![(5.0, 6.0), (7.0, 8.0)]);
    }

    #[test]
    fn one_line_errors_name_the_file() {
        for (text, want) in [
            ("route,1,2", "is not GeoJSON"),
            ("[1, 2]", "is not GeoJSON"),
            (
                r#"{"type":"FeatureCollection","features":[]}"#,
                "no LineString",
            ),
            (r#"{"type":"Point","coordinates":[1,2]}"#, "no LineString"),
            (
                r#"{"type":"LineString","coordinates":[[1,"a"]]}"#,
                "malformed",
            ),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.starts_with("t.geojson: ") && e.contains(want), "{e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }
}
