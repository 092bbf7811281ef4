//! A raster's map frame on its body: cell <-> map (easting, northing) <->
//! (lon, lat) in degrees of the CRS's own geographic CRS, through OGR
//! coordinate transforms, and the body's radius (to tell Mars from the Earth).

use crate::error::GeoError;
use crate::raster::Grid;
use gdal::spatial_ref::{AxisMappingStrategy, CoordTransform, SpatialRef};
use std::path::{Path, PathBuf};

/// A planetary body as a CRS names it: its semi-major axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Display name.
    pub name: String,
    /// Semi-major axis (metres).
    pub radius_m: f64,
}

impl Body {
    /// Mars (IAU 2000 sphere and ellipsoid share the 3,396,190 m equatorial radius).
    pub fn mars() -> Body {
        Body {
            name: "Mars".into(),
            radius_m: 3_396_190.0,
        }
    }
}

/// The coordinate frame of a grid: its CRS, the geographic CRS of the same
/// body, and the transforms between them (x = easting or lon, y = northing or lat).
pub struct MapFrame {
    /// The grid.
    pub grid: Grid,
    path: PathBuf,
    geographic: bool,
    radius_m: f64,
    metres_per_unit: f64,
    to_geo: CoordTransform,
    from_geo: CoordTransform,
}

impl std::fmt::Debug for MapFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MapFrame")
            .field("path", &self.path)
            .field("geographic", &self.geographic)
            .field("radius_m", &self.radius_m)
            .finish()
    }
}

impl MapFrame {
    /// The frame of `grid` (read from `path`, named in errors).
    pub fn new(grid: &Grid, path: &Path) -> Result<MapFrame, GeoError> {
        crate::raster::quiet_gdal();
        let err = |msg: String| GeoError::Coordinates {
            path: path.to_path_buf(),
            msg,
        };
        let mut srs = SpatialRef::from_wkt(&grid.wkt)
            .map_err(|e| err(format!("its CRS cannot be parsed: {e}")))?;
        let mut geo = srs
            .geog_cs()
            .map_err(|e| err(format!("its CRS has no geographic CRS: {e}")))?;
        srs.set_axis_mapping_strategy(AxisMappingStrategy::TraditionalGisOrder);
        geo.set_axis_mapping_strategy(AxisMappingStrategy::TraditionalGisOrder);
        let radius_m = srs
            .semi_major()
            .map_err(|e| err(format!("its CRS names no body (semi-major axis): {e}")))?;
        let to_geo = CoordTransform::new(&srs, &geo)
            .map_err(|e| err(format!("no transform to longitude, latitude: {e}")))?;
        let from_geo = CoordTransform::new(&geo, &srs)
            .map_err(|e| err(format!("no transform from longitude, latitude: {e}")))?;
        let geographic = srs.is_geographic();
        let metres_per_unit = if geographic { 1.0 } else { srs.linear_units() };
        Ok(MapFrame {
            grid: grid.clone(),
            path: path.to_path_buf(),
            geographic,
            radius_m,
            metres_per_unit,
            to_geo,
            from_geo,
        })
    }

    /// The body's semi-major axis (metres).
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Refuses a map of another body than `body` (semi-major axis off by more than 1%).
    pub fn check_body(&self, body: &Body) -> Result<(), GeoError> {
        if (self.radius_m - body.radius_m).abs() > 0.01 * body.radius_m {
            return Err(GeoError::WrongBody {
                path: self.path.clone(),
                radius_m: self.radius_m,
                expected: body.name.clone(),
                expected_m: body.radius_m,
            });
        }
        Ok(())
    }

    /// Cell size on the ground (x, y) in metres: from the projection's units,
    /// or for a geographic CRS from degrees on the body's sphere at the grid's
    /// middle latitude.
    pub fn cell_size_m(&self) -> (f64, f64) {
        let g = &self.grid.geotransform;
        if self.geographic {
            let (_, lat) = self.grid.cell_center(self.grid.height / 2, 0);
            let m = self.radius_m * std::f64::consts::PI / 180.0;
            (g[1].abs() * m * lat.to_radians().cos(), g[5].abs() * m)
        } else {
            (
                g[1].abs() * self.metres_per_unit,
                g[5].abs() * self.metres_per_unit,
            )
        }
    }

    /// Map (x, y) of many points to (lon, lat) degrees, in place.
    pub fn map_to_lonlat(&self, x: &mut [f64], y: &mut [f64]) -> Result<(), GeoError> {
        self.to_geo
            .transform_coords(x, y, &mut [])
            .map_err(|e| GeoError::Coordinates {
                path: self.path.clone(),
                msg: format!("map to longitude, latitude: {e}"),
            })
    }

    /// (lon, lat) degrees of many points to map (x, y), in place.
    pub fn lonlat_to_map(&self, x: &mut [f64], y: &mut [f64]) -> Result<(), GeoError> {
        self.from_geo
            .transform_coords(x, y, &mut [])
            .map_err(|e| GeoError::Coordinates {
                path: self.path.clone(),
                msg: format!("longitude, latitude to map: {e}"),
            })
    }

    /// (lon, lat) of the centre of cell (`row`, `col`).
    pub fn cell_to_lonlat(&self, row: usize, col: usize) -> Result<(f64, f64), GeoError> {
        let (x, y) = self.grid.cell_center(row, col);
        let (mut xs, mut ys) = ([x], [y]);
        self.map_to_lonlat(&mut xs, &mut ys)?;
        Ok((xs[0], ys[0]))
    }

    /// The cell holding (lon, lat), or `None` off the grid.
    pub fn lonlat_to_cell(&self, lon: f64, lat: f64) -> Result<Option<(usize, usize)>, GeoError> {
        let (mut xs, mut ys) = ([lon], [lat]);
        self.lonlat_to_map(&mut xs, &mut ys)?;
        Ok(self.grid.cell_at(xs[0], ys[0]))
    }

    /// Great-circle distance (metres) on the body's sphere between two (lon, lat) points.
    pub fn distance_m(&self, a: (f64, f64), b: (f64, f64)) -> f64 {
        let (la, lb) = (a.1.to_radians(), b.1.to_radians());
        let dlat = lb - la;
        let dlon = (b.0 - a.0).to_radians();
        let h = (dlat / 2.0).sin().powi(2) + la.cos() * lb.cos() * (dlon / 2.0).sin().powi(2);
        2.0 * self.radius_m * h.sqrt().min(1.0).asin()
    }
}

/// WKT of the equidistant cylindrical projection on `body`'s sphere, central
/// meridian 0, standard parallel 0 (easting = R * lon, northing = R * lat in
/// radians): the CRS HiRISE and CTX DTMs near the equator come in.
pub fn equirectangular_wkt(body: &Body) -> Result<String, GeoError> {
    crate::raster::quiet_gdal();
    let proj = format!(
        "+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +x_0=0 +y_0=0 +R={} +units=m +no_defs",
        body.radius_m
    );
    let err = |e: gdal::errors::GdalError| GeoError::Coordinates {
        path: PathBuf::from(&proj),
        msg: e.to_string(),
    };
    let mut srs = SpatialRef::from_proj4(&proj).map_err(err)?;
    srs.set_attr_value(
        "PROJCS",
        Some(&format!("{} equidistant cylindrical", body.name)),
    )
    .map_err(err)?;
    srs.set_attr_value("PROJCS|GEOGCS", Some(&format!("{} sphere", body.name)))
        .map_err(err)?;
    srs.to_wkt().map_err(err)
}
