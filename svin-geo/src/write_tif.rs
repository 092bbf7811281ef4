//! Georeferenced float32 GeoTIFF output, written atomically (a temporary file
//! in the same folder, renamed over the target only once GDAL has closed it).

use crate::error::GeoError;
use crate::raster::Grid;
use gdal::raster::{Buffer, RasterCreationOptions};
use gdal::{Dataset, DriverManager};
use std::path::Path;

/// Rows per write call: bounds the copy GDAL's buffer type needs.
const STRIP_ROWS: usize = 256;

/// Creates a one-band float32 dataset of `grid` with `driver` at `path` and
/// writes `data` (`row * width + col`; NaN is the nodata value).
pub(crate) fn create_f32(
    driver: &str,
    path: &Path,
    grid: &Grid,
    data: &[f32],
    options: &[&str],
) -> Result<Dataset, GeoError> {
    crate::raster::quiet_gdal();
    let e = |x: gdal::errors::GdalError| GeoError::write(path, x);
    let drv = DriverManager::get_driver_by_name(driver).map_err(e)?;
    let opts = RasterCreationOptions::from_iter(options.iter().copied());
    let mut ds = drv
        .create_with_band_type_with_options::<f32, _>(path, grid.width, grid.height, 1, &opts)
        .map_err(e)?;
    ds.set_geo_transform(&grid.geotransform).map_err(e)?;
    ds.set_projection(&grid.wkt).map_err(e)?;
    {
        let mut band = ds.rasterband(1).map_err(e)?;
        band.set_no_data_value(Some(f64::NAN)).map_err(e)?;
        let w = grid.width;
        for r0 in (0..grid.height).step_by(STRIP_ROWS) {
            let rows = STRIP_ROWS.min(grid.height - r0);
            let mut buf = Buffer::new((w, rows), data[r0 * w..(r0 + rows) * w].to_vec());
            band.write((0, r0 as isize), (w, rows), &mut buf)
                .map_err(e)?;
        }
    }
    Ok(ds)
}

/// Writes `data` on `grid` as a tiled float32 GeoTIFF at `path` (BigTIFF when
/// needed; NaN marks nodata), atomically: no partial file is left at `path`.
pub fn write_geotiff(path: &Path, grid: &Grid, data: &[f32]) -> Result<(), GeoError> {
    if data.len() != grid.width * grid.height {
        return Err(GeoError::write(
            path,
            format!(
                "{} values for a {}x{} grid",
                data.len(),
                grid.height,
                grid.width
            ),
        ));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out.tif".into());
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|x| GeoError::write(path, x))?;
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let ds = create_f32(
            "GTiff",
            &tmp,
            grid,
            data,
            &[
                "TILED=YES",
                "BIGTIFF=IF_SAFER",
                "COMPRESS=ZSTD",
                "ZSTD_LEVEL=1",
                "PREDICTOR=3",
            ],
        )?;
        ds.close().map_err(|x| GeoError::write(path, x))?;
        std::fs::rename(&tmp, path).map_err(|x| GeoError::write(path, x))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
