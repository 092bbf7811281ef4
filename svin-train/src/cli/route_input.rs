//! `route`'s inputs: the DTM and image through svin-geo, on the model's cell
//! size, and the start and goal in the user's coordinates as cells.

use anyhow::{bail, Context, Result};
use std::path::Path;
use svin_geo::{covers, read_raster, resample, warp_onto, Body, GeoRaster, MapFrame};
use svin_host::conventions::InputConventions;

/// How `--start` and `--goal` are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Coords {
    /// Longitude, latitude in degrees on the map's body.
    Lonlat,
    /// The CRS's easting, northing (map units).
    Map,
    /// Row, column of the DTM's grid.
    Cell,
}

/// Parses `A,B` as two numbers.
pub fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("expected A,B (two numbers), got {s:?}"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("expected A,B with two finite numbers, got {s:?}"))
    };
    Ok((p(a)?, p(b)?))
}

/// The terrain to plan on: the DTM (resampled to the model's cell size when
/// needed), its frame, the DTM as read (its grid is the outputs' grid) and the image.
pub struct Terrain {
    /// The DTM on the planning grid.
    pub dtm: GeoRaster,
    /// The planning grid's frame.
    pub frame: MapFrame,
    /// The DTM's own frame (the DTM as read).
    pub source_frame: MapFrame,
    /// Whether the DTM was resampled.
    pub resampled: bool,
    /// The image on the planning grid, 0..1, if given.
    pub image: Option<Vec<f32>>,
    /// Ground cell size of the planning grid (metres).
    pub cell_m: (f64, f64),
}

/// Image values as reflectance 0..1: as is when they already are, else 8- or 16-bit counts.
fn normalise_image(path: &Path, v: &mut [f32]) -> Result<()> {
    let max = v
        .iter()
        .filter(|x| x.is_finite())
        .fold(f32::NEG_INFINITY, |a, &b| a.max(b));
    let min = v
        .iter()
        .filter(|x| x.is_finite())
        .fold(f32::INFINITY, |a, &b| a.min(b));
    if !max.is_finite() {
        bail!("{}: the image holds no data over the DTM", path.display());
    }
    if min < 0.0 {
        bail!(
            "{}: image values must be reflectance 0..1 or 8/16-bit counts, found {min}",
            path.display()
        );
    }
    let scale = match max {
        m if m <= 1.0 => 1.0,
        m if m <= 255.0 => 255.0,
        m if m <= 65535.0 => 65535.0,
        m => bail!(
            "{}: image values up to {m}: not reflectance 0..1 nor 8/16-bit counts",
            path.display()
        ),
    };
    v.iter_mut().for_each(|x| *x /= scale);
    Ok(())
}

/// Reads the DTM and image and brings them onto the model's cell size.
pub fn read_terrain(dem: &Path, image: Option<&Path>, conv: &InputConventions) -> Result<Terrain> {
    let raw = read_raster(dem)?;
    let source_frame = MapFrame::new(&raw.grid, dem)?;
    source_frame.check_body(&Body {
        name: conv.body.into(),
        radius_m: conv.body_radius_m,
    })?;
    if raw.nodata_count() == raw.data.len() {
        bail!("{}: every cell is nodata", dem.display());
    }
    let (cx, cy) = source_frame.cell_size_m();
    let want = conv.units.cell_size_m as f64;
    let off = |c: f64| (c - want).abs() > 0.01 * want;
    let resampled = off(cx) || off(cy);
    let dtm = if resampled {
        let g = raw.grid.geotransform;
        let cell = (g[1].abs() * want / cx, g[5].abs() * want / cy);
        resample(&raw, cell)
            .with_context(|| format!("resampling {} to {want} m cells", dem.display()))?
    } else {
        raw
    };
    let frame = MapFrame::new(&dtm.grid, dem)?;
    let cell_m = frame.cell_size_m();
    let image = match image {
        None => None,
        Some(p) => {
            let img = read_raster(p)?;
            if !covers(&img, &dtm.grid)? {
                bail!(
                    "{}: the image's grid does not cover the DTM {} (it must cover every DTM cell)",
                    p.display(),
                    dem.display()
                );
            }
            let mut v = if img.grid.same_cells(&dtm.grid) {
                img.data
            } else {
                warp_onto(&img, &dtm.grid)?.data
            };
            normalise_image(p, &mut v)?;
            Some(v)
        }
    };
    Ok(Terrain {
        dtm,
        frame,
        source_frame,
        resampled,
        image,
        cell_m,
    })
}

impl Terrain {
    /// The fractional planning-grid position (row, col) of a point given as
    /// `coords` (cell (r, c) spans r..r+1), named `which` in errors.
    pub fn position_of(
        &self,
        which: &str,
        p: (f64, f64),
        coords: Coords,
        dem: &Path,
    ) -> Result<(f64, f64)> {
        let g = &self.dtm.grid;
        let (x, y) = match coords {
            Coords::Lonlat => {
                let (mut xs, mut ys) = ([p.0], [p.1]);
                self.frame.lonlat_to_map(&mut xs, &mut ys)?;
                (xs[0], ys[0])
            }
            Coords::Map => p,
            Coords::Cell => {
                let sg = &self.source_frame.grid;
                let ok = p.0 >= 0.0 && p.1 >= 0.0 && p.0.fract() == 0.0 && p.1.fract() == 0.0;
                if !ok {
                    bail!(
                        "--{which} {},{}: a cell is ROW,COL in non-negative whole numbers",
                        p.0,
                        p.1
                    );
                }
                let (r, c) = (p.0 as usize, p.1 as usize);
                if r >= sg.height || c >= sg.width {
                    bail!(
                        "{}: --{which} cell ({r}, {c}) is outside the {}x{} DTM",
                        dem.display(),
                        sg.height,
                        sg.width
                    );
                }
                sg.cell_center(r, c)
            }
        };
        if g.cell_at(x, y).is_none() {
            bail!(
                "{}: --{which} {},{} is outside the map ({})",
                dem.display(),
                p.0,
                p.1,
                self.bounds(coords)?
            );
        }
        let gt = g.geotransform;
        Ok(((y - gt[3]) / gt[5], (x - gt[0]) / gt[1]))
    }

    /// The map's bounds in `coords`, for errors.
    fn bounds(&self, coords: Coords) -> Result<String> {
        let g = &self.source_frame.grid;
        let (x0, y0, x1, y1) = g.extent();
        Ok(match coords {
            Coords::Cell => format!("rows 0..{}, cols 0..{}", g.height, g.width),
            Coords::Map => format!("easting {x0:.1}..{x1:.1}, northing {y0:.1}..{y1:.1}"),
            Coords::Lonlat => {
                let (mut xs, mut ys) = ([x0, x1], [y0, y1]);
                self.source_frame.map_to_lonlat(&mut xs, &mut ys)?;
                format!(
                    "lon {:.6}..{:.6}, lat {:.6}..{:.6}",
                    xs[0], xs[1], ys[0], ys[1]
                )
            }
        })
    }
}
