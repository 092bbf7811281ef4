//! Resampling through GDAL's warper: a raster onto another grid (bilinear,
//! NaN as nodata on both sides), e.g. a DTM to the model's cell size or an
//! orthoimage onto the DTM's grid.

use crate::error::GeoError;
use crate::raster::{GeoRaster, Grid};
use crate::write_tif::create_f32;
use gdal::raster::reproject;

/// `src` resampled onto `target` (bilinear; NaN where `src` has no data).
pub fn warp_onto(src: &GeoRaster, target: &Grid) -> Result<GeoRaster, GeoError> {
    let e = |x: gdal::errors::GdalError| GeoError::Coordinates {
        path: src.path.clone(),
        msg: format!(
            "resampling failed: {}",
            crate::error::one_line(&x.to_string())
        ),
    };
    let mem = std::path::Path::new("");
    let from = create_f32("MEM", mem, &src.grid, &src.data, &[])?;
    let nan = vec![f32::NAN; target.width * target.height];
    let to = create_f32("MEM", mem, target, &nan, &[])?;
    drop(nan);
    reproject(&from, &to).map_err(e)?;
    drop(from);
    let band = to.rasterband(1).map_err(e)?;
    let mut data = vec![0f32; target.width * target.height];
    band.read_into_slice::<f32>(
        (0, 0),
        (target.width, target.height),
        (target.width, target.height),
        &mut data,
        None,
    )
    .map_err(e)?;
    Ok(GeoRaster {
        path: src.path.clone(),
        grid: target.clone(),
        data,
    })
}

/// The grid covering `grid`'s extent with cells of `cell` (x, y) map units,
/// same origin and CRS (the last row and column may reach past the edge).
pub fn grid_with_cell(grid: &Grid, cell: (f64, f64)) -> Grid {
    let g = grid.geotransform;
    let span_x = grid.width as f64 * g[1].abs();
    let span_y = grid.height as f64 * g[5].abs();
    let width = ((span_x / cell.0) - 1e-9).ceil().max(1.0) as usize;
    let height = ((span_y / cell.1) - 1e-9).ceil().max(1.0) as usize;
    Grid {
        width,
        height,
        geotransform: [
            g[0],
            cell.0 * g[1].signum(),
            0.0,
            g[3],
            0.0,
            cell.1 * g[5].signum(),
        ],
        wkt: grid.wkt.clone(),
    }
}

/// `src` resampled to cells of `cell` (x, y) map units ([`grid_with_cell`]).
pub fn resample(src: &GeoRaster, cell: (f64, f64)) -> Result<GeoRaster, GeoError> {
    warp_onto(src, &grid_with_cell(&src.grid, cell))
}

/// Whether `src`'s grid covers every cell centre of `target` (the corners of
/// its cell-centre box, transformed into `src`'s CRS when it differs).
pub fn covers(src: &GeoRaster, target: &Grid) -> Result<bool, GeoError> {
    use gdal::spatial_ref::{AxisMappingStrategy, CoordTransform, SpatialRef};
    let c = [
        target.cell_center(0, 0),
        target.cell_center(0, target.width - 1),
        target.cell_center(target.height - 1, 0),
        target.cell_center(target.height - 1, target.width - 1),
    ];
    let mut xs: Vec<f64> = c.iter().map(|p| p.0).collect();
    let mut ys: Vec<f64> = c.iter().map(|p| p.1).collect();
    if src.grid.wkt != target.wkt {
        let e = |x: gdal::errors::GdalError| GeoError::Coordinates {
            path: src.path.clone(),
            msg: format!(
                "its CRS cannot be matched to the DTM's: {}",
                crate::error::one_line(&x.to_string())
            ),
        };
        let mut a = SpatialRef::from_wkt(&target.wkt).map_err(e)?;
        let mut b = SpatialRef::from_wkt(&src.grid.wkt).map_err(e)?;
        a.set_axis_mapping_strategy(AxisMappingStrategy::TraditionalGisOrder);
        b.set_axis_mapping_strategy(AxisMappingStrategy::TraditionalGisOrder);
        CoordTransform::new(&a, &b)
            .map_err(e)?
            .transform_coords(&mut xs, &mut ys, &mut [])
            .map_err(e)?;
    }
    let (x0, y0, x1, y1) = src.grid.extent();
    Ok(xs
        .iter()
        .zip(&ys)
        .all(|(&x, &y)| x >= x0 && x <= x1 && y >= y0 && y <= y1))
}
