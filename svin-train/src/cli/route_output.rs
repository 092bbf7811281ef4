//! `route`'s outputs: waypoints in lon, lat and map coordinates, route.geojson,
//! route.csv, value.tif and cost.tif on the DTM's grid, route.png, and the
//! summary that `--json` prints.

use super::route_input::Terrain;
use anyhow::Result;
use serde_json::{json, Map, Value};
use std::path::Path;
use svin_figures::{render_route_figure, RouteFigure};
use svin_geo::{warp_onto, write_csv, write_geojson, write_geotiff, GeoRaster, Waypoint};
use svin_host::route::Route;

/// The route's figures of merit.
pub struct Summary {
    /// Waypoints, start first.
    pub points: Vec<Waypoint>,
    /// Length on the body (metres).
    pub length_m: f64,
    /// Sum of the climbs (metres).
    pub elevation_gain_m: f64,
    /// Steepest route cell (degrees).
    pub max_slope_deg: f64,
}

/// The waypoints of `route` on `t`'s planning grid.
pub fn summarise(t: &Terrain, route: &Route) -> Result<Summary> {
    let g = &t.dtm.grid;
    let (mut xs, mut ys): (Vec<f64>, Vec<f64>) =
        route.path.iter().map(|&(r, c)| g.cell_center(r, c)).unzip();
    let (ex, ny) = (xs.clone(), ys.clone());
    t.frame.map_to_lonlat(&mut xs, &mut ys)?;
    let mut points = Vec::with_capacity(xs.len());
    let mut dist = 0.0;
    let mut gain = 0.0;
    for i in 0..xs.len() {
        if i > 0 {
            dist += t.frame.distance_m((xs[i - 1], ys[i - 1]), (xs[i], ys[i]));
            gain += (route.elevations[i] as f64 - route.elevations[i - 1] as f64).max(0.0);
        }
        points.push(Waypoint {
            lon: xs[i],
            lat: ys[i],
            easting: ex[i],
            northing: ny[i],
            elevation_m: route.elevations[i] as f64,
            distance_m: dist,
        });
    }
    let max_slope_deg = route.slopes.iter().fold(0f64, |a, &s| a.max(s as f64));
    Ok(Summary {
        points,
        length_m: dist,
        elevation_gain_m: gain,
        max_slope_deg,
    })
}

/// `data` on the planning grid, brought back onto the DTM's own grid.
fn on_dtm_grid(t: &Terrain, data: Vec<f32>) -> Result<Vec<f32>> {
    if !t.resampled {
        return Ok(data);
    }
    let r = GeoRaster {
        path: t.dtm.path.clone(),
        grid: t.dtm.grid.clone(),
        data,
    };
    Ok(warp_onto(&r, &t.source_frame.grid)?.data)
}

/// Writes the five outputs into `out` (each atomically).
pub fn write_all(
    out: &Path,
    t: &Terrain,
    route: Route,
    s: &Summary,
    props: Map<String, Value>,
    title: String,
) -> Result<()> {
    std::fs::create_dir_all(out)
        .map_err(|e| anyhow::anyhow!("creating output folder {}: {e}", out.display()))?;
    let grid = &t.source_frame.grid;
    let n = route.layers.height * route.layers.width;
    let image = route
        .layers
        .channels
        .iter()
        .position(|&c| c == svin_core::model::MapChannel::OrbitalImage);
    let fig = RouteFigure {
        title,
        height: route.layers.height,
        width: route.layers.width,
        cell_m: t.cell_m.0,
        image: image.map_or(&route.value[..], |i| &route.layers.data[i * n..(i + 1) * n]),
        image_label: if route.hillshade {
            "hillshade"
        } else {
            "orthoimage"
        },
        value: &route.value,
        path: &route.path,
    };
    render_route_figure(&out.join("route.png"), &fig)?;
    write_geojson(&out.join("route.geojson"), &s.points, props)?;
    write_csv(&out.join("route.csv"), &s.points)?;
    let Route {
        value,
        cost_map,
        layers,
        ..
    } = route;
    drop(layers);
    write_geotiff(&out.join("value.tif"), grid, &on_dtm_grid(t, value)?)?;
    write_geotiff(&out.join("cost.tif"), grid, &on_dtm_grid(t, cost_map)?)?;
    Ok(())
}

/// The GeoJSON feature's properties.
pub fn properties(s: &Summary, route: &Route, model: &str) -> Map<String, Value> {
    let v = json!({
        "length_m": round(s.length_m, 2),
        "cost": round(route.cost, 4),
        "model": model,
        "planner": route.planner.name(),
        "cells": route.path.len(),
        "elevation_gain_m": round(s.elevation_gain_m, 2),
        "max_slope_deg": round(s.max_slope_deg, 2),
    });
    match v {
        Value::Object(m) => m,
        _ => Map::new(),
    }
}

/// Rounds to `d` decimals for printing.
pub fn round(v: f64, d: i32) -> f64 {
    let s = 10f64.powi(d);
    (v * s).round() / s
}
