//! `svin-train gen drives`: a rover's real drives as demonstrations. Each
//! drive of a traverse file (GeoJSON LineString or MultiLineString, lon, lat
//! degrees on the map's body or the map CRS's easting, northing) that lies on
//! the DTM becomes one map and one demonstration: the model-sized tile around
//! the drive, its layers made as `route` makes them ([`map_layers`] on the DTM
//! brought to the model's cell size by [`read_terrain`], then
//! [`svin_host::global::WorldLayers::window`]), and the drive as an 8-connected cell path
//! ([`rasterise_polyline`]) from its first to its last cell.
//!
//! The stored cost of a tile (what tie-aware accuracy, the exact-planner score
//! and cost ratios of `eval` refer to) is the DTM's slope cost
//! ([`Dtm::slope_cost`], impassable past the route's slope limit and on
//! nodata), the drive's own cells kept passable: the rover drove there.

use super::route_input::{read_terrain, Coords};
use anyhow::{bail, Result};
use rand::seq::SliceRandom;
use std::path::{Path, PathBuf};
use svin_core::model::MapChannel;
use svin_geo::{rasterise_polyline, read_traverse, Drive};
use svin_host::conventions::conventions_of;
use svin_host::global::window_around;
use svin_host::route::{map_layers, slope_cost, Dtm, DEFAULT_MAX_SLOPE_DEG};
use svin_worlds::{Dataset, Demo};
use svin_worlds::{DatasetKind, DatasetMeta, Map};

/// What `gen drives` reads.
#[derive(Debug, Clone)]
pub struct DrivesInput<'a> {
    /// The DTM.
    pub dem: &'a Path,
    /// The orthoimage (a hillshade of the DTM stands in without one).
    pub image: Option<&'a Path>,
    /// The traverse file.
    pub traverse: &'a Path,
    /// How the traverse's coordinates are given.
    pub coords: Coords,
    /// Tile side (cells of the model's size).
    pub tile: usize,
    /// The dataset's map layers, in order.
    pub channels: Vec<MapChannel>,
    /// Share of drives in the test split (1 = all).
    pub test_fraction: f64,
    /// Cross-validation: `(k, n)` puts fold k of n (drives dealt round a seeded
    /// shuffle) in the test split and the other folds in train, instead of
    /// `test_fraction`.
    pub fold: Option<(usize, usize)>,
    /// Seed of the split.
    pub seed: u64,
}

/// Why drives were left out, counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Skipped {
    /// A vertex off the DTM.
    pub off_map: usize,
    /// A cell without elevation.
    pub nodata: usize,
    /// Fewer than 3 cells.
    pub short: usize,
    /// Wider or taller than a tile.
    pub too_long: usize,
}

/// The dataset of the drives and what was left out.
pub struct Drives {
    /// The dataset (one map per kept drive).
    pub dataset: Dataset,
    /// The traverse features of the kept drives, in the dataset's map order.
    pub features: Vec<usize>,
    /// Drives left out.
    pub skipped: Skipped,
    /// Drives in the file.
    pub total: usize,
    /// Drive cells steeper than the slope limit, kept passable.
    pub steep_cells: usize,
}

impl Drives {
    /// The one summary line of what was kept and left out.
    pub fn summary(&self) -> String {
        let mut line = summary(self.features.len(), self.total, self.skipped);
        if self.steep_cells > 0 {
            line += &format!(
                "; {} drive cells steeper than {DEFAULT_MAX_SLOPE_DEG} deg kept passable",
                self.steep_cells
            );
        }
        line
    }
}

/// The drive's vertices as fractional cell positions (row, col) of the
/// planning grid; `None` when they cannot be placed on the map at all (lon,
/// lat out of range: e.g. map coordinates read as degrees), which counts as off it.
fn positions(
    d: &Drive,
    terrain: &super::route_input::Terrain,
    coords: Coords,
) -> Option<Vec<(f64, f64)>> {
    let (mut xs, mut ys): (Vec<f64>, Vec<f64>) = d.points.iter().copied().unzip();
    if coords == Coords::Lonlat {
        let degrees = xs.iter().all(|x| x.abs() <= 360.0) && ys.iter().all(|y| y.abs() <= 90.0);
        if !degrees || terrain.frame.lonlat_to_map(&mut xs, &mut ys).is_err() {
            return None;
        }
    }
    let g = terrain.dtm.grid.geotransform;
    Some(
        xs.iter()
            .zip(&ys)
            .map(|(&x, &y)| ((y - g[3]) / g[5], (x - g[0]) / g[1]))
            .collect(),
    )
}

/// Builds the dataset of the drives of `input`.
pub fn build(input: &DrivesInput) -> Result<Drives> {
    if input.coords == Coords::Cell {
        bail!("--coords cell is not a traverse's: give lonlat or map");
    }
    let units = svin_worlds::units::input_units(&input.channels);
    let conv = conventions_of(&input.channels, units);
    let drives = read_traverse(input.traverse)?;
    let mut terrain = read_terrain(input.dem, input.image, &conv)?;
    let g = terrain.dtm.grid.clone();
    let (h, w, n) = (g.height, g.width, input.tile);
    if h < n || w < n {
        bail!(
            "{}: the DTM is {h}x{w} cells of {} m, smaller than one {n}x{n} tile (--tile)",
            input.dem.display(),
            units.cell_size_m
        );
    }
    let dtm = Dtm {
        height: h,
        width: w,
        cell_m: terrain.cell_m,
        elevation: std::mem::take(&mut terrain.dtm.data),
    };
    let slopes = dtm.slope_deg();
    let cost: Vec<f32> = slopes
        .iter()
        .map(|&s| slope_cost(s, DEFAULT_MAX_SLOPE_DEG))
        .collect();
    let nodata: Vec<bool> = dtm.elevation.iter().map(|v| !v.is_finite()).collect();
    let passable: Vec<bool> = cost.iter().map(|c| c.is_finite()).collect();
    let (layers, _) = map_layers(&input.channels, dtm, terrain.image.take(), &passable)?;
    let mut skipped = Skipped::default();
    let (mut maps, mut demos, mut features, mut steep_cells) = (vec![], vec![], vec![], 0);
    let mut any_on_map = false;
    for d in &drives {
        let Some(pos) = positions(d, &terrain, input.coords) else {
            skipped.off_map += 1;
            continue;
        };
        let on = |&(r, c): &(f64, f64)| r >= 0.0 && c >= 0.0 && r < h as f64 && c < w as f64;
        any_on_map |= pos.iter().any(on);
        if !pos.iter().all(on) {
            skipped.off_map += 1;
            continue;
        }
        let cells: Vec<(usize, usize)> = rasterise_polyline(&pos)
            .into_iter()
            .map(|(r, c)| (r as usize, c as usize))
            .collect();
        if cells.iter().any(|&(r, c)| nodata[r * w + c]) {
            skipped.nodata += 1;
            continue;
        }
        if cells.len() < 3 {
            skipped.short += 1;
            continue;
        }
        let span = |f: fn(&(usize, usize)) -> usize| {
            let v = cells.iter().map(f);
            (v.clone().min().unwrap_or(0), v.max().unwrap_or(0))
        };
        let ((r0, r1), (c0, c1)) = (span(|p| p.0), span(|p| p.1));
        if r1 - r0 >= n || c1 - c0 >= n {
            skipped.too_long += 1;
            continue;
        }
        // Centred on the drive, inside the DTM, and holding the whole drive.
        let (tr, tc) = window_around(((r0 + r1) / 2, (c0 + c1) / 2), n, n, h, w);
        let hold = |t: usize, lo: usize, hi: usize, side: usize| {
            t.clamp((hi + 1).saturating_sub(n), lo.min(side - n))
        };
        let (tr, tc) = (hold(tr, r0, r1, h), hold(tc, c0, c1, w));
        let mut tile_cost: Vec<f32> = (0..n)
            .flat_map(|r| cost[(tr + r) * w + tc..][..n].iter().copied())
            .collect();
        let path: Vec<(usize, usize)> = cells.iter().map(|&(r, c)| (r - tr, c - tc)).collect();
        for &(r, c) in &path {
            let k = r * n + c;
            if !tile_cost[k].is_finite() {
                steep_cells += 1;
                tile_cost[k] = slope_cost(slopes[(tr + r) * w + tc + c], f32::INFINITY);
            }
        }
        maps.push(Map {
            layers: layers.window(tr, tc, n, n, units.elevation_unit_m),
            cost: tile_cost,
        });
        demos.push(Demo::from_cells(
            maps.len() - 1,
            *path.last().expect("3 cells"),
            &path,
        ));
        features.push(d.feature);
    }
    if !any_on_map {
        bail!(
            "{}: no drive lies on the DTM {} (every vertex of its {} drives is off the map; \
             wrong body, CRS or --coords?)",
            input.traverse.display(),
            input.dem.display(),
            drives.len()
        );
    }
    if demos.is_empty() {
        bail!(
            "{}: no drive is usable as a demonstration on {}: {}",
            input.traverse.display(),
            input.dem.display(),
            summary(0, drives.len(), skipped)
        );
    }
    let mut dataset = Dataset {
        meta: DatasetMeta {
            kind: DatasetKind::Terrain,
            height: n,
            width: n,
            map_channels: input.channels.clone(),
            step_weights: svin_worlds::DEFAULT_STEP_WEIGHTS,
            seed: input.seed,
            generator: format!(
                "drives of {} on {} (image {}), {n}x{n} tiles of {} m; cost: DTM slope cost, \
                 impassable past {DEFAULT_MAX_SLOPE_DEG} deg",
                file_name(input.traverse),
                file_name(input.dem),
                input.image.map_or("hillshade".into(), file_name),
                units.cell_size_m
            ),
        },
        maps,
        train: vec![],
        test: vec![],
    };
    split(
        &mut dataset,
        demos,
        input.test_fraction,
        input.fold,
        input.seed,
    );
    Ok(Drives {
        dataset,
        features,
        skipped,
        total: drives.len(),
        steep_cells,
    })
}

/// The one summary line of what was kept and left out.
fn summary(kept: usize, total: usize, s: Skipped) -> String {
    format!(
        "{kept} of {total} drives kept; skipped: {} leave the DTM, {} touch nodata, \
         {} shorter than 3 cells, {} larger than a tile",
        s.off_map, s.nodata, s.short, s.too_long
    )
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(|| p.display().to_string(), |f| f.to_string_lossy().into())
}

/// Puts `round(test_fraction * n)` demos (at least one when the fraction is
/// positive) into the test split, the rest into train, by a seeded shuffle;
/// with `fold` (k, n) the demos at shuffled positions k, k + n, k + 2n, ...
fn split(
    ds: &mut Dataset,
    demos: Vec<Demo>,
    test_fraction: f64,
    fold: Option<(usize, usize)>,
    seed: u64,
) {
    let n = demos.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut svin_worlds::gridworld::item_rng(seed, 0));
    let mut is_test = vec![false; n];
    match fold {
        Some((k, folds)) => order
            .iter()
            .enumerate()
            .filter(|(pos, _)| pos % folds == k)
            .for_each(|(_, &i)| is_test[i] = true),
        None => {
            let k = ((test_fraction * n as f64).round() as usize)
                .clamp((test_fraction > 0.0) as usize, n);
            order[..k].iter().for_each(|&i| is_test[i] = true);
        }
    }
    for (i, d) in demos.into_iter().enumerate() {
        if is_test[i] {
            ds.test.push(d);
        } else {
            ds.train.push(d);
        }
    }
}

/// The `gen drives` options as given on the command line.
pub fn input_of<'a>(
    args: &'a super::gen::Args,
    channels: Vec<MapChannel>,
    test_fraction: f64,
) -> Result<DrivesInput<'a>> {
    let need = |v: &'a Option<PathBuf>, name: &str| -> Result<&'a Path> {
        v.as_deref()
            .ok_or_else(|| anyhow::anyhow!("gen drives needs {name}"))
    };
    let tile = args.tile.unwrap_or(64);
    if !(16..=1024).contains(&tile) {
        bail!("--tile must be in 16..=1024 cells, got {tile}");
    }
    let fold = match args.fold.as_deref() {
        None => None,
        Some(f) => Some(parse_fold(f)?),
    };
    if fold.is_some() && args.test_fraction.is_some() {
        bail!("--fold and --test-fraction both choose the test split: give one");
    }
    Ok(DrivesInput {
        fold,
        dem: need(&args.dem, "--dem DTM")?,
        image: args.image.as_deref(),
        traverse: need(&args.traverse, "--traverse T.geojson")?,
        coords: args.coords,
        tile,
        channels,
        test_fraction,
        seed: args.seed,
    })
}

/// `K/N`: fold K (0-based) of N.
fn parse_fold(s: &str) -> Result<(usize, usize)> {
    let parsed = s
        .split_once('/')
        .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((k, n)) if n >= 2 && k < n => Ok((k, n)),
        _ => bail!("--fold {s:?}: expected K/N with N >= 2 and 0 <= K < N (e.g. 0/4)"),
    }
}
