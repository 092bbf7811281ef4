//! One band of a georeferenced raster in memory: its grid (size, geotransform,
//! CRS) and its values as f32, NaN where the file says nodata.

use crate::error::GeoError;
use gdal::Dataset;
use std::path::{Path, PathBuf};

/// A north-up raster grid: `width` x `height` cells, the GDAL geotransform
/// (`x = gt[0] + col * gt[1]`, `y = gt[3] + row * gt[5]` at cell corners) and
/// the CRS as WKT.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// GDAL geotransform; `gt[2] == gt[4] == 0` (north-up).
    pub geotransform: [f64; 6],
    /// The CRS (WKT).
    pub wkt: String,
}

impl Grid {
    /// Map coordinates (x, y) of the centre of cell (`row`, `col`).
    pub fn cell_center(&self, row: usize, col: usize) -> (f64, f64) {
        let g = &self.geotransform;
        (
            g[0] + (col as f64 + 0.5) * g[1],
            g[3] + (row as f64 + 0.5) * g[5],
        )
    }

    /// The cell (row, col) holding map point (x, y), or `None` off the grid.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let g = &self.geotransform;
        let col = ((x - g[0]) / g[1]).floor();
        let row = ((y - g[3]) / g[5]).floor();
        let inside =
            col >= 0.0 && row >= 0.0 && (col as usize) < self.width && (row as usize) < self.height;
        inside.then_some((row as usize, col as usize))
    }

    /// Map extent (x_min, y_min, x_max, y_max) of the cells' outer edges.
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        let g = &self.geotransform;
        let (xa, xb) = (g[0], g[0] + self.width as f64 * g[1]);
        let (ya, yb) = (g[3], g[3] + self.height as f64 * g[5]);
        (xa.min(xb), ya.min(yb), xa.max(xb), ya.max(yb))
    }

    /// Whether `other` has the same size and the same geotransform (to 1e-9 of a cell).
    pub fn same_cells(&self, other: &Grid) -> bool {
        let tol = 1e-9 * self.geotransform[1].abs().max(self.geotransform[5].abs());
        self.width == other.width
            && self.height == other.height
            && self
                .geotransform
                .iter()
                .zip(&other.geotransform)
                .all(|(a, b)| (a - b).abs() <= tol.max(1e-12))
    }
}

/// Band 1 of a raster file.
#[derive(Debug, Clone)]
pub struct GeoRaster {
    /// The file it came from (named in errors).
    pub path: PathBuf,
    /// Its grid.
    pub grid: Grid,
    /// `height * width` values, `row * width + col`, NaN for nodata.
    pub data: Vec<f32>,
}

impl GeoRaster {
    /// Number of nodata (NaN) cells.
    pub fn nodata_count(&self) -> usize {
        self.data.iter().filter(|v| !v.is_finite()).count()
    }
}

/// GDAL prints its errors to stderr by default; a command reports them once, in
/// its own one-line error, so they are silenced here. GDAL's block cache (5% of
/// the RAM by default) is capped at 64 MB: whole bands are read and written
/// once, so a cache only adds to the peak memory of a large map.
pub(crate) fn quiet_gdal() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        gdal::config::set_error_handler(|_, _, _| {});
        if std::env::var_os("GDAL_CACHEMAX").is_none() {
            let _ = gdal::config::set_config_option("GDAL_CACHEMAX", "64");
        }
    });
}

/// Opens `path` with GDAL (any raster format it reads: GeoTIFF, PDS3 `.IMG`, ...).
pub(crate) fn open(path: &Path) -> Result<Dataset, GeoError> {
    quiet_gdal();
    if !path.is_file() {
        return Err(GeoError::unreadable(path, "no such file"));
    }
    Dataset::open(path).map_err(|e| GeoError::unreadable(path, e))
}

/// The grid of an open dataset, checked: a CRS, a north-up geotransform.
pub(crate) fn grid_of(ds: &Dataset, path: &Path) -> Result<Grid, GeoError> {
    let (width, height) = ds.raster_size();
    let bad = |msg: &str| GeoError::BadGrid {
        path: path.to_path_buf(),
        msg: msg.to_string(),
    };
    if width == 0 || height == 0 {
        return Err(bad("is an empty raster"));
    }
    let gt = ds
        .geo_transform()
        .map_err(|_| bad("has no geotransform (cell size and position unknown)"))?;
    if gt[2] != 0.0 || gt[4] != 0.0 {
        return Err(bad(
            "has a rotated grid; only north-up rasters are supported",
        ));
    }
    if gt[1] == 0.0 || gt[5] == 0.0 || !gt.iter().all(|v| v.is_finite()) {
        return Err(bad(
            "has a degenerate geotransform (zero or non-finite cell size)",
        ));
    }
    let wkt = ds.projection();
    if wkt.trim().is_empty() {
        return Err(GeoError::NoCrs {
            path: path.to_path_buf(),
        });
    }
    Ok(Grid {
        width,
        height,
        geotransform: gt,
        wkt,
    })
}

/// Reads band 1 of `path` as f32: its nodata value and non-finite values become NaN.
pub fn read_raster(path: &Path) -> Result<GeoRaster, GeoError> {
    let ds = open(path)?;
    let grid = grid_of(&ds, path)?;
    let band = ds
        .rasterband(1)
        .map_err(|e| GeoError::unreadable(path, e))?;
    let mut data = vec![0f32; grid.width * grid.height];
    band.read_into_slice::<f32>(
        (0, 0),
        (grid.width, grid.height),
        (grid.width, grid.height),
        &mut data,
        None,
    )
    .map_err(|e| GeoError::unreadable(path, e))?;
    if let Some(nd) = band.no_data_value() {
        let nd = nd as f32;
        for v in data.iter_mut().filter(|v| **v == nd) {
            *v = f32::NAN;
        }
    }
    for v in data.iter_mut().filter(|v| !v.is_finite()) {
        *v = f32::NAN;
    }
    Ok(GeoRaster {
        path: path.to_path_buf(),
        grid,
        data,
    })
}
