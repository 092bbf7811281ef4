//! `svin-train route`: a route from a start to a goal on a terrain model
//! (a DTM as GeoTIFF, PDS3 `.IMG` or any raster GDAL reads, with an optional
//! orthoimage), planned by a learned model, never entering a cell steeper
//! than `--max-slope` or without data. Writes route.geojson, route.csv,
//! value.tif, cost.tif and route.png into `--out` ([`super::route_output`]).
//! Every input is read and checked (including that the goal can be reached)
//! before anything is written.

use super::outputs;
use super::route_input::{parse_pair, read_terrain, Coords};
use super::route_output::{properties, round, summarise, write_all};
use crate::quant::{quantize, ScaleRule};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;
use svin_host::conventions::input_conventions;
use svin_host::global::block_count;
use svin_host::progress::Progress;
use svin_host::route::{
    plan_route, route_block, snap_to_passable, Dtm, RouteError, RouteInput, TileModel,
    DEFAULT_MAX_SLOPE_DEG,
};
use svin_nn::float_model::{load_float_model_with_crc, parse_float_model};
use svin_nn::model::FloatModel;

/// The shipped terrain SVIN, float (reward net for any map size) and deployed
/// (svin-core, for maps of one tile): the default `--model`.
const SHIPPED_FLOAT: &[u8] = include_bytes!("../../../weights/terrain-svin.float.json");
const SHIPPED_CORE: &[u8] = include_bytes!("../../../weights/terrain-svin.svin");

/// Options of `svin-train route`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example (a HiRISE DTM and its orthoimage, lon,lat in degrees):\n  \
    svin-train route --dem gale_dtm.tif --image gale_ortho.tif \\\n    \
    --start 137.3685,-4.6688 --goal 137.3722,-4.6648 --out gale-route\n\
Inputs are in physical units: elevation in metres, image reflectance 0..1 (8- and \
16-bit counts are scaled); a DTM of another cell size is resampled (GDAL's warper) \
to the model's. On a map of one model tile svin-core plans and the route is its \
greedy rollout; on a larger map the route descends the learned reward's global \
value map (reward mosaic + exact planner). value.tif and cost.tif are on the DTM's grid."
)]
pub struct Args {
    /// Digital terrain model: GeoTIFF, PDS3 .IMG or any raster GDAL reads, with a CRS.
    #[arg(long)]
    pub dem: PathBuf,
    /// Orthoimage covering the DTM (any grid and CRS; resampled onto the DTM's);
    /// without it a hillshade of the DTM stands in.
    #[arg(long)]
    pub image: Option<PathBuf>,
    /// Start as A,B in --coords.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    pub start: (f64, f64),
    /// Goal as A,B in --coords.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    pub goal: (f64, f64),
    /// How --start and --goal are given: lonlat (degrees on the map's body),
    /// map (the CRS's easting,northing) or cell (row,col of the DTM).
    #[arg(long, value_enum, default_value = "lonlat")]
    pub coords: Coords,
    /// Float model file (*.float.json) [default: the shipped terrain SVIN].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Steepest slope the route may enter, degrees (the expert's limit).
    #[arg(long, default_value_t = DEFAULT_MAX_SLOPE_DEG)]
    pub max_slope: f32,
    /// A start or goal on a cell steeper than --max-slope or without data moves to
    /// the nearest passable cell at most this far (metres); 0 refuses such ends.
    #[arg(long, default_value_t = 2.0)]
    pub snap: f64,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace the files of an earlier route in --out.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON line of the route's figures.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The model, its deployed build and its name.
fn load_model(path: Option<&Path>) -> Result<(FloatModel, Vec<u8>, String)> {
    match path {
        None => {
            let m = parse_float_model(SHIPPED_FLOAT, Path::new("weights/terrain-svin.float.json"))?;
            Ok((m, SHIPPED_CORE.to_vec(), "terrain-svin".into()))
        }
        Some(p) => {
            let (m, _) = load_float_model_with_crc(p)?;
            let core = quantize(&m, ScaleRule::default())
                .with_context(|| format!("{}: cannot be deployed", p.display()))?;
            Ok((m, core, p.display().to_string()))
        }
    }
}

/// Runs `svin-train route`.
pub fn run(args: Args) -> Result<()> {
    let t0 = Instant::now();
    anyhow::ensure!(
        args.max_slope.is_finite() && args.max_slope > 0.0 && args.max_slope < 90.0,
        "--max-slope {} must be in (0, 90) degrees",
        args.max_slope
    );
    anyhow::ensure!(
        args.snap.is_finite() && args.snap >= 0.0,
        "--snap {} must be a distance in metres (>= 0)",
        args.snap
    );
    let (model, core, model_name) = load_model(args.model.as_deref())?;
    let conv = input_conventions(&model);
    anyhow::ensure!(
        conv.units.cell_size_m > 0.0 && conv.elevation_channel.is_some(),
        "{model_name}: the model plans on an abstract grid or without elevation; a route needs \
         a terrain model (cell size and elevation layer in its file)"
    );
    let mut terrain = read_terrain(&args.dem, args.image.as_deref(), &conv)?;
    let t_read = t0.elapsed().as_secs_f64();
    let g = &terrain.dtm.grid;
    let (h, w) = (g.height, g.width);
    let dtm = Dtm {
        height: h,
        width: w,
        cell_m: terrain.cell_m,
        // Moved, not copied: a HiRISE-scale map is gigabytes.
        elevation: std::mem::take(&mut terrain.dtm.data),
    };
    let end = |which: &str, p| -> Result<((usize, usize), f64)> {
        let pos = terrain.position_of(which, p, args.coords, &args.dem)?;
        let own = (pos.0 as usize, pos.1 as usize);
        Ok(snap_to_passable(&dtm, pos, args.snap, args.max_slope).unwrap_or((own, f64::NAN)))
    };
    let (start, start_moved) = end("start", args.start)?;
    let (goal, goal_moved) = end("goal", args.goal)?;
    outputs::check_new_dir(&args.out, "--out", "files", args.force)?;
    let fits = h <= model.grid_height && w <= model.grid_width;
    let block = route_block(&model);
    let pb = Progress::new(
        "route: reward-mosaic block",
        if fits {
            0
        } else {
            block_count(h, w, block) as u64
        },
        args.quiet || fits,
    );
    let input = RouteInput {
        dtm,
        image: terrain.image.take(),
        start,
        goal,
        max_slope_deg: args.max_slope,
    };
    let route = plan_route(
        &model,
        Some(TileModel(&core)),
        input,
        &|| pb.inc(1),
        &|phase| {
            if !args.quiet && !fits {
                pb.println(format!("route: {phase} ({h}x{w} cells)"));
            }
        },
    )
    .map_err(|e| {
        let hint = match e {
            RouteError::TooSteep { .. } | RouteError::Nodata { .. } => {
                format!(
                    " and no passable cell lies within --snap {} m of it",
                    args.snap
                )
            }
            _ => String::new(),
        };
        anyhow::anyhow!("{}: {e}{hint}", args.dem.display())
    })?;
    pb.finish();
    let s = summarise(&terrain, &route)?;
    let props = properties(&s, &route, &model_name);
    let title = format!(
        "route {:.0} m, {} cells, max slope {:.1} deg (limit {}), {}",
        s.length_m,
        route.path.len(),
        s.max_slope_deg,
        args.max_slope,
        route.planner.name()
    );
    let (cells, cost, planner) = (route.path.len(), route.cost, route.planner.name());
    let mut phases = serde_json::Map::new();
    phases.insert("read_s".into(), round(t_read, 2).into());
    for &(k, v) in &route.phases {
        phases.insert(k.into(), round(v, 2).into());
    }
    let t_write = Instant::now();
    write_all(&args.out, &terrain, route, &s, props, title)?;
    phases.insert(
        "write_s".into(),
        round(t_write.elapsed().as_secs_f64(), 2).into(),
    );
    let secs = t0.elapsed().as_secs_f64();
    if args.json {
        let j = serde_json::json!({
            "reached": true,
            "length_m": round(s.length_m, 2),
            "cells": cells,
            "elevation_gain_m": round(s.elevation_gain_m, 2),
            "max_slope_deg": round(s.max_slope_deg, 2),
            "cost": round(cost, 4),
            "model": model_name,
            "planner": planner,
            "seconds": round(secs, 2),
            "map_cells": [h, w],
            "start_moved_m": round(start_moved, 2),
            "goal_moved_m": round(goal_moved, 2),
            "resampled": terrain.resampled,
            "image": if args.image.is_some() { "orthoimage" } else { "hillshade" },
            "out": args.out.display().to_string(),
            "phases": phases,
        });
        println!("{j}");
    } else {
        println!(
            "route: {:.0} m over {cells} cells, climb {:.1} m, max slope {:.1} deg, cost {cost:.3}, {planner}, {secs:.1} s; wrote {}",
            s.length_m,
            s.elevation_gain_m,
            s.max_slope_deg,
            args.out.display()
        );
    }
    Ok(())
}
