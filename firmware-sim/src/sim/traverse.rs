//! One traverse: the closed replanning loop.
//!
//! Each cycle: cut the orbital tile around the rover ([`Tile::around`]), pick the tile goal
//! ([`tile_goal`]), compute the value map V (svin-core or the float model), run the local
//! planner on the true cost of the sensor window with terminal cost
//! `T(t) = max(0, scale * (V(tile goal) - V(t)))` at the horizon, drive the first
//! `drive_steps` cells of the chosen path, replan. `scale` converts V's reward units into the
//! planner's cost units ([`super::calibrate`]).

use super::backend::{ModelInfo, Planner, Source, TileTarget};
use super::local::{self, octile, LocalPlan, Window};
use super::tile::{tile_goal, Tile};
use super::world::Scenario;
use anyhow::{bail, Result};
use std::time::Instant;
use svin_host::global::border_ring;
use svin_worlds::planner::CostGrid;
use svin_worlds::terrain::{tile_layers, TerrainWorld};

/// Loop settings shared by every method.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConfig {
    /// Sensor radius (cells): the rover knows the true cost within this disk.
    pub sensor_radius: usize,
    /// Cells driven per replan.
    pub drive_steps: usize,
    /// Give up after `max_steps_factor * (expert path cells)` driven cells.
    pub max_steps_factor: f64,
    /// Give up ("stalled") after this many driven cells without getting closer (octile
    /// distance) to the goal than ever before: a rover circling in a dead end.
    pub stall_cells: usize,
    /// Revisit penalty per earlier visit (cost units), see [`local::Revisit`].
    pub revisit_penalty: f64,
    /// Tile goal: largest orbital slope that looks passable (degrees).
    pub safe_slope_deg: f32,
    /// Step weights l_a of the true-cost model.
    pub step_weights: [f32; 9],
}

/// How the local planner values the horizon.
pub enum Guide<'a> {
    /// A value map from `source`, converted to cost units by `scale`.
    Value {
        /// Model.
        source: &'a Source,
        /// Cost units per value unit.
        scale: f64,
        /// The world's global value map (`row * world_w + col`, reward units): tiles the
        /// goal lies beyond are planned toward its values on their border ring.
        global: Option<&'a [f32]>,
    },
    /// Octile straight-line distance to the goal (no map knowledge beyond the sensor).
    StraightLine,
}

/// What happened on one traverse.
#[derive(Debug, Clone)]
pub struct TraverseResult {
    /// Cells driven, start first.
    pub path: Vec<(usize, usize)>,
    /// Reached the goal.
    pub success: bool,
    /// Why it stopped: "goal", "step limit", "stalled" or "walled in".
    pub end: &'static str,
    /// True cost of `path`.
    pub cost: f64,
    /// Replans (cycles).
    pub replans: usize,
    /// Cells entered whose true cost is infinite (must stay 0).
    pub hazard_entries: usize,
    /// Sum over replans of value-map wall time (s).
    pub value_seconds: f64,
    /// Sum over replans of whole-cycle wall time (tile cut, value map, local plan) (s).
    pub cycle_seconds: f64,
    /// Sum over replans of value-iteration updates.
    pub iterations: u64,
    /// Sum over replans of cell updates.
    pub cell_updates: u64,
    /// Sum over replans of Q16.16 saturations.
    pub saturations: u64,
    /// The last tile, its value map (`row * w + col`) and tile goal (tile-local).
    pub last_tile: Option<(Tile, Vec<f32>, (usize, usize))>,
    /// Every tile planned on, in replan order (for the figures).
    pub tiles: Vec<Tile>,
}

/// Where the rover is and has been.
struct Rover {
    /// Current cell.
    cell: (usize, usize),
    /// Cells driven, start first.
    path: Vec<(usize, usize)>,
    /// Times each world cell was entered (`row * world_w + col`), for the revisit penalty.
    visits: Vec<u16>,
    /// Smallest octile distance to the goal so far.
    best_dist: f64,
    /// Cells driven since `best_dist` last shrank.
    since_best: usize,
}

impl Rover {
    fn new(scn: &Scenario) -> Rover {
        let ww = scn.world.width;
        let mut visits = vec![0u16; scn.world.height * ww];
        visits[scn.start.0 * ww + scn.start.1] = 1;
        Rover {
            cell: scn.start,
            path: vec![scn.start],
            visits,
            best_dist: octile(scn.start, scn.goal),
            since_best: 0,
        }
    }

    /// Drives up to `steps` cells of `plan` (after its first, the rover's own), stopping at
    /// the goal; returns the impassable cells entered.
    fn drive(&mut self, plan: &[(usize, usize)], steps: usize, scn: &Scenario) -> usize {
        let ww = scn.world.width;
        let mut hazards = 0;
        for &cell in plan.iter().skip(1).take(steps) {
            if !scn.world.cost[cell.0 * ww + cell.1].is_finite() {
                hazards += 1;
            }
            self.cell = cell;
            self.path.push(cell);
            let vc = &mut self.visits[cell.0 * ww + cell.1];
            *vc = vc.saturating_add(1);
            let d = octile(cell, scn.goal);
            if d < self.best_dist {
                self.best_dist = d;
                self.since_best = 0;
            } else {
                self.since_best += 1;
            }
            if cell == scn.goal {
                break;
            }
        }
        hazards
    }
}

/// Drives one traverse of `scn` with `guide`; `backend` computes the value maps.
pub fn drive(
    scn: &Scenario,
    guide: &Guide,
    cfg: &LoopConfig,
    backend: &mut Planner,
) -> Result<TraverseResult> {
    let info = match guide {
        Guide::Value { source, .. } => Some(source.info()),
        Guide::StraightLine => None,
    };
    check_sizes(info, cfg, &scn.world)?;
    let max_steps = ((cfg.max_steps_factor * scn.expert_path.len() as f64).ceil() as usize).max(20);
    let mut rover = Rover::new(scn);
    let mut r = TraverseResult {
        path: Vec::new(),
        success: false,
        end: "step limit",
        cost: 0.0,
        replans: 0,
        hazard_entries: 0,
        value_seconds: 0.0,
        cycle_seconds: 0.0,
        iterations: 0,
        cell_updates: 0,
        saturations: 0,
        last_tile: None,
        tiles: Vec::new(),
    };
    let mut v = Vec::new();
    while rover.cell != scn.goal && rover.path.len() - 1 < max_steps {
        if rover.since_best > cfg.stall_cells {
            r.end = "stalled";
            break;
        }
        let t0 = Instant::now();
        r.replans += 1;
        let plan = match (guide, &info) {
            (
                Guide::Value {
                    source,
                    scale,
                    global,
                },
                Some(info),
            ) => {
                let cycle = ValueCycle {
                    source,
                    info,
                    scale: *scale,
                    global: *global,
                };
                cycle.plan(scn, cfg, &rover, backend, &mut v, &mut r)?
            }
            _ => {
                let goal = scn.goal;
                local_plan(scn, cfg, &rover, &|c| Some(octile(c, goal)))
            }
        };
        r.cycle_seconds += t0.elapsed().as_secs_f64();
        let Some(plan) = plan else {
            r.end = "walled in";
            break;
        };
        r.hazard_entries += rover.drive(&plan.path, cfg.drive_steps, scn);
    }
    r.success = rover.cell == scn.goal;
    if r.success {
        r.end = "goal";
    }
    let world = &scn.world;
    r.cost = CostGrid::new(&world.cost, world.height, world.width, &cfg.step_weights)
        .path_cost(&rover.path);
    r.path = rover.path;
    Ok(r)
}

/// The tile must fit the world and hold the sensor disk; the loop needs a sensor and steps.
fn check_sizes(info: Option<&ModelInfo>, cfg: &LoopConfig, world: &TerrainWorld) -> Result<()> {
    let (wh, ww) = (world.height, world.width);
    if let Some(i) = info {
        let (gh, gw) = i.grid;
        if gh > wh || gw > ww {
            bail!("tile {gh}x{gw} larger than the {wh}x{ww} world");
        }
        if cfg.sensor_radius + 1 > gh.min(gw) / 2 {
            bail!(
                "sensor radius {} too large for {gh}x{gw} tiles (at most {})",
                cfg.sensor_radius,
                gh.min(gw) / 2 - 1
            );
        }
    }
    if cfg.sensor_radius < 2 || cfg.drive_steps == 0 {
        bail!("sensor radius must be >= 2 and drive steps >= 1");
    }
    Ok(())
}

/// The local plan from the rover's cell over its sensor window, with terminal cost-to-go
/// `terminal` at the horizon and the revisit penalty of the loop settings.
fn local_plan(
    scn: &Scenario,
    cfg: &LoopConfig,
    rover: &Rover,
    terminal: &dyn Fn((usize, usize)) -> Option<f64>,
) -> Option<LocalPlan> {
    let revisit = (cfg.revisit_penalty > 0.0).then_some(local::Revisit {
        visits: &rover.visits,
        per_visit: cfg.revisit_penalty,
    });
    let window = Window {
        center: rover.cell,
        radius: cfg.sensor_radius,
        world_h: scn.world.height,
        world_w: scn.world.width,
    };
    local::plan_window(
        &scn.world.cost,
        &window,
        &cfg.step_weights,
        scn.goal,
        terminal,
        revisit,
    )
}

/// One cycle guided by a value map.
struct ValueCycle<'a> {
    source: &'a Source,
    info: &'a ModelInfo,
    /// Cost units per value unit.
    scale: f64,
    /// Global value map for the border values, if the method has one.
    global: Option<&'a [f32]>,
}

impl ValueCycle<'_> {
    /// Cuts the tile around the rover, computes its value map into `v` (accounting the
    /// compute in `r`, keeping it as `r.last_tile`) and plans with
    /// `T(t) = max(0, scale * (V(tile goal) - V(t)))` at the horizon.
    fn plan(
        &self,
        scn: &Scenario,
        cfg: &LoopConfig,
        rover: &Rover,
        backend: &mut Planner,
        v: &mut Vec<f32>,
        r: &mut TraverseResult,
    ) -> Result<Option<LocalPlan>> {
        let world = &scn.world;
        let (gh, gw) = self.info.grid;
        let tile = Tile::around(rover.cell, gh, gw, world.height, world.width);
        let tg = tile_goal(
            &tile,
            rover.cell,
            scn.goal,
            &world.slope_deg,
            world.width,
            cfg.safe_slope_deg,
        );
        let layers = tile_layers(world, tile.row0, tile.col0, gh, gw, &self.info.channels);
        let border = self
            .global
            .filter(|_| !tile.contains(scn.goal))
            .and_then(|g| border_ring(g, world.height, world.width, tile.row0, tile.col0, gh, gw));
        let target = match &border {
            Some(b) => TileTarget::Border(b),
            None => TileTarget::Goal(tg),
        };
        let st = backend.value_map(self.source, &layers, gh, gw, target, v)?;
        r.value_seconds += st.seconds;
        r.iterations += st.iterations as u64;
        r.cell_updates += st.cell_updates;
        r.saturations += st.saturations as u64;
        // The reference value: the tile goal's, or toward a border the tile's best.
        let vg = match border {
            Some(_) => v.iter().copied().fold(f32::MIN, f32::max) as f64,
            None => v[tg.0 * gw + tg.1] as f64,
        };
        r.last_tile = Some((tile, v.clone(), tg));
        r.tiles.push(tile);
        let scale = self.scale;
        let terminal = |c: (usize, usize)| {
            debug_assert!(tile.contains(c));
            let (lr, lc) = tile.local(c);
            Some((scale * (vg - v[lr * gw + lc] as f64)).max(0.0))
        };
        Ok(local_plan(scn, cfg, rover, &terminal))
    }
}
