//! [`plan_route`]: checks, the learned reward, the planner for the map's size.

use super::terrain::{fill_nodata, reachable, Dtm};
use super::tile::{core_plan, greedy_rollout};

use crate::global::{cost_floor, reward_mosaic, WorldLayers, DEFAULT_BLOCK};
use svin_core::model::MapChannel;
use svin_nn::model::FloatModel;
use svin_worlds::planner::CostGrid;

/// What to route on (taken by value: a HiRISE-scale map is gigabytes).
#[derive(Debug, Clone)]
pub struct RouteInput {
    /// The DTM on the model's cell size.
    pub dtm: Dtm,
    /// The orthoimage on the DTM's grid (0..1, NaN for nodata); `None` uses a hillshade.
    pub image: Option<Vec<f32>>,
    /// Start cell (row, col).
    pub start: (usize, usize),
    /// Goal cell (row, col).
    pub goal: (usize, usize),
    /// Steepest slope the route may enter (degrees).
    pub max_slope_deg: f32,
}

/// The deployed (svin-core) model of the same weights, for maps that fit one tile.
#[derive(Debug, Clone, Copy)]
pub struct TileModel<'a>(pub &'a [u8]);

/// Which planner made a route.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Planner {
    /// svin-core on the one tile, greedy rollout.
    CoreTile,
    /// svin-core's rollout stalled; the exact planner on its learned reward.
    CoreTileExactFallback,
    /// The learned reward's global value map (mosaic + exact planner), descent.
    GlobalValueMap,
}

impl Planner {
    /// Name for files and the JSON line.
    pub fn name(self) -> &'static str {
        match self {
            Planner::CoreTile => "svin-core-tile",
            Planner::CoreTileExactFallback => "svin-core-tile+exact-fallback",
            Planner::GlobalValueMap => "global-value-map",
        }
    }
}

/// A planned route and the maps it was planned on.
#[derive(Debug, Clone)]
pub struct Route {
    /// Cells from start to goal, both included.
    pub path: Vec<(usize, usize)>,
    /// Per-cell step cost the route was planned on (moving with action a costs
    /// `l_a` times it), NaN where impassable.
    pub cost_map: Vec<f32>,
    /// The value map (reward units, 0 at the goal), NaN where impassable or unreachable.
    pub value: Vec<f32>,
    /// The route's cost on `cost_map`.
    pub cost: f64,
    /// Which planner made it.
    pub planner: Planner,
    /// The model's input layers (image and absolute elevation, nodata filled).
    pub layers: WorldLayers,
    /// Slope (degrees) of each route cell.
    pub slopes: Vec<f32>,
    /// Elevation (metres) of each route cell.
    pub elevations: Vec<f32>,
    /// Whether the image layer is a hillshade (no orthoimage given).
    pub hillshade: bool,
    /// Wall-clock seconds of each phase (checks, reward, planner).
    pub phases: Vec<(&'static str, f64)>,
}

/// Why no route was planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RouteError {
    /// The start or goal cell is outside the map.
    #[error("the {which} cell (row {}, col {}) is outside the {h}x{w} map", cell.0, cell.1)]
    Outside {
        /// "start" or "goal".
        which: &'static str,
        /// The cell.
        cell: (usize, usize),
        /// Map rows.
        h: usize,
        /// Map columns.
        w: usize,
    },
    /// The start or goal cell has no elevation.
    #[error("the {which} cell (row {}, col {}) is a nodata cell of the DTM", cell.0, cell.1)]
    Nodata {
        /// "start" or "goal".
        which: &'static str,
        /// The cell.
        cell: (usize, usize),
    },
    /// The start or goal cell is steeper than the limit.
    #[error("the {which} cell (row {}, col {}) has a slope of {slope:.1} deg, steeper than the limit {limit} deg", cell.0, cell.1)]
    TooSteep {
        /// "start" or "goal".
        which: &'static str,
        /// The cell.
        cell: (usize, usize),
        /// Its slope.
        slope: f32,
        /// The limit.
        limit: f32,
    },
    /// No passable route joins start and goal.
    #[error("the goal cannot be reached from the start without crossing cells steeper than {limit} deg or without data")]
    Unreachable {
        /// The limit.
        limit: f32,
    },
    /// The model could not run on the map.
    #[error("{0}")]
    Model(String),
}

/// Block side of the reward mosaic on maps larger than a tile: the model's
/// grid side less a 8-cell margin on each side (48 for the 64-cell terrain
/// models), twice the terrain net's receptive radius, so zero padding never
/// reaches a kept cell inside the map, with 1.8 times the block's work instead
/// of the 4 times of `DEFAULT_BLOCK`'s 16-cell margin: what makes a
/// HiRISE-scale map fit in minutes.
pub fn route_block(model: &FloatModel) -> usize {
    let side = model.grid_height.min(model.grid_width);
    side.saturating_sub(16).clamp(DEFAULT_BLOCK.min(side), side)
}

/// Checks one end of the route.
fn check_end(
    dtm: &Dtm,
    which: &'static str,
    cell: (usize, usize),
    limit: f32,
) -> Result<(), RouteError> {
    let (h, w) = (dtm.height, dtm.width);
    if cell.0 >= h || cell.1 >= w {
        return Err(RouteError::Outside { which, cell, h, w });
    }
    let slope = dtm.slope_at(cell.0, cell.1);
    if slope.is_nan() {
        return Err(RouteError::Nodata { which, cell });
    }
    if slope > limit {
        return Err(RouteError::TooSteep {
            which,
            cell,
            slope,
            limit,
        });
    }
    Ok(())
}

/// A map's input layers in `channels`' order, in physical units (image 0..1,
/// ABSOLUTE elevation in metres, obstacles 1 where not `passable`), nodata
/// filled with the map's mean (image: 0.5 when it has none); without an image a
/// hillshade of the DTM stands in (the flag says so). Routes and the
/// demonstrations of real drives (`svin-train gen drives`) both cut their
/// model windows from these ([`WorldLayers::window`]).
pub fn map_layers(
    channels: &[MapChannel],
    dtm: Dtm,
    image: Option<Vec<f32>>,
    passable: &[bool],
) -> Result<(WorldLayers, bool), RouteError> {
    let (h, w) = (dtm.height, dtm.width);
    let wants_image = channels.contains(&MapChannel::OrbitalImage);
    let hillshade = image.is_none() && wants_image;
    let mut image = match image {
        Some(i) => Some(i),
        None if wants_image => Some(dtm.hillshade()),
        None => None,
    };
    let mut elevation = dtm.elevation;
    fill_nodata(&mut elevation, 0.0);
    let mut data = Vec::with_capacity(channels.len() * h * w);
    for ch in channels {
        match ch {
            MapChannel::OrbitalImage => {
                let mut i = image.take().unwrap_or_else(|| vec![0.5; h * w]);
                fill_nodata(&mut i, 0.5);
                data.extend_from_slice(&i);
            }
            MapChannel::Elevation => data.extend_from_slice(&elevation),
            MapChannel::Obstacle => {
                data.extend(passable.iter().map(|&p| if p { 0.0 } else { 1.0 }))
            }
        }
    }
    drop(elevation);
    let layers = WorldLayers::new(h, w, channels.to_vec(), data)
        .map_err(|e| RouteError::Model(format!("{e:#}")))?;
    Ok((layers, hillshade))
}

/// Plans the route of `input` with `model` (its reward net; `tile` its
/// deployed build for maps that fit one tile). `on_block` is called once per
/// reward-mosaic block on larger maps (`crate::global::block_count` of them,
/// block [`route_block`]); `on_phase` names each phase as it starts (for
/// a command's progress lines: the planner phase of a large map takes a minute).
pub fn plan_route(
    model: &FloatModel,
    tile: Option<TileModel>,
    input: RouteInput,
    on_block: &(dyn Fn() + Sync),
    on_phase: &dyn Fn(&'static str),
) -> Result<Route, RouteError> {
    let conv = crate::conventions::input_conventions(model);
    let mut clock = std::time::Instant::now();
    let mut phases = Vec::new();
    let mut lap = |name: &'static str| {
        phases.push((name, clock.elapsed().as_secs_f64()));
        clock = std::time::Instant::now();
    };
    let (h, w) = (input.dtm.height, input.dtm.width);
    on_phase("slopes, passable cells and reachability");
    let (start, goal, limit) = (input.start, input.goal, input.max_slope_deg);
    check_end(&input.dtm, "start", start, limit)?;
    check_end(&input.dtm, "goal", goal, limit)?;
    let passable = input.dtm.passable(limit);
    if !reachable(&passable, h, w, start, goal) {
        return Err(RouteError::Unreachable { limit });
    }
    let cell_m = input.dtm.cell_m;
    let nodata: Vec<bool> = input.dtm.elevation.iter().map(|v| !v.is_finite()).collect();
    let RouteInput { dtm, image, .. } = input;
    let (layers, hillshade) = map_layers(&model.map_channels, dtm, image, &passable)?;
    lap("checks_s");
    on_phase("the learned reward");
    let fits = h <= model.grid_height && w <= model.grid_width;
    let mut reward = Vec::new();
    let mut tile_plan = None;
    if let (true, Some(TileModel(bytes))) = (fits, tile) {
        let (r, v) = core_plan(
            bytes,
            &layers.window(0, 0, h, w, model.units().elevation_unit_m),
            h,
            w,
            goal,
        )
        .map_err(|e| RouteError::Model(format!("{e:#}")))?;
        let path = greedy_rollout(
            &r,
            &v,
            &passable,
            (h, w),
            &model.step_weights,
            model.gamma,
            start,
            goal,
        );
        reward = r;
        tile_plan = Some((path, v));
    }
    if reward.is_empty() {
        reward = reward_mosaic(model, &layers, route_block(model), on_block)
            .map_err(|e| RouteError::Model(format!("{e:#}")))?;
    }
    lap("reward_s");
    on_phase("the planner");
    // The step cost: -R floored positive (as the global value map), blocked cells impassable.
    let floor = cost_floor(&reward);
    let mut cost = reward;
    for (c, &p) in cost.iter_mut().zip(&passable) {
        *c = if p { (-*c).max(floor) } else { f32::INFINITY };
    }
    drop(passable);
    let grid = CostGrid::new(&cost, h, w, &model.step_weights);
    let (path, value, planner) = match tile_plan {
        Some((Some(path), v)) => (path, v, Planner::CoreTile),
        other => {
            let ctg = grid.cost_to_go(goal);
            let path = grid
                .expert_path(&ctg, start)
                .ok_or(RouteError::Unreachable { limit })?;
            let v: Vec<f32> = ctg
                .iter()
                .map(|&c| if c.is_finite() { -(c as f32) } else { f32::NAN })
                .collect();
            let planner = if other.is_some() {
                Planner::CoreTileExactFallback
            } else {
                Planner::GlobalValueMap
            };
            (path, v, planner)
        }
    };
    let route_cost = grid.path_cost(&path);
    lap("planner_s");
    let mut value = value;
    for (v, c) in value.iter_mut().zip(&cost) {
        if !c.is_finite() {
            *v = f32::NAN;
        }
    }
    let n = h * w;
    let elev = conv
        .elevation_channel
        .map(|i| &layers.data[i * n..(i + 1) * n]);
    let elevations = path
        .iter()
        .map(|&(r, c)| elev.map_or(f32::NAN, |e| e[r * w + c]))
        .collect();
    let slopes = elev.map_or_else(Vec::new, |e| path_slopes(e, &nodata, (h, w), cell_m, &path));
    for c in cost.iter_mut().filter(|c| !c.is_finite()) {
        *c = f32::NAN;
    }
    Ok(Route {
        path,
        cost_map: cost,
        value,
        cost: route_cost,
        planner,
        layers,
        slopes,
        elevations,
        hillshade,
        phases,
    })
}

/// The slope of each path cell from the (filled) elevation layer with the
/// DTM's nodata cells restored: exactly [`Dtm::slope_at`] of the original DTM.
fn path_slopes(
    elev: &[f32],
    nodata: &[bool],
    (h, w): (usize, usize),
    cell_m: (f64, f64),
    path: &[(usize, usize)],
) -> Vec<f32> {
    path.iter()
        .map(|&(r, c)| {
            let mut e = [0f32; 9];
            for (k, v) in e.iter_mut().enumerate() {
                let rr = (r as isize + k as isize / 3 - 1).clamp(0, h as isize - 1) as usize;
                let cc = (c as isize + k as isize % 3 - 1).clamp(0, w as isize - 1) as usize;
                let i = rr * w + cc;
                *v = if nodata[i] { f32::NAN } else { elev[i] };
            }
            Dtm {
                height: 3,
                width: 3,
                cell_m,
                elevation: e.to_vec(),
            }
            .slope_at(1, 1)
        })
        .collect()
}
