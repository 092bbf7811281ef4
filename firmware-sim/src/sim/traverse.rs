//! One traverse: the closed replanning loop, and the value-scale calibration.
//!
//! Each cycle: cut the orbital tile around the rover ([`Tile::around`]), pick the tile goal
//! ([`tile_goal`]), compute the value map V (svin-core or the float model), run the local
//! planner on the true cost of the sensor window with terminal cost
//! `T(t) = max(0, scale * (V(tile goal) - V(t)))` at the horizon, drive the first
//! `drive_steps` cells of the chosen path, replan.
//!
//! Units: V is in reward units (whatever the reward net learned, discounted and with the soft
//! update's entropy bonus); the local planner works in true cost units (time per metre times
//! l_a). `scale` converts one into the other; it is the slope of an affine least-squares fit
//! `true cost-to-go(s) ~ a + scale * (V(goal) - V(s))` over every reachable cell of a fixed
//! set of calibration tiles (their own world, seed [`CALIBRATION_SEED`], never a test
//! scenario), made once per method with that method's own value maps. The offset `a` is the
//! same for every horizon cell, so it cannot change which one wins and is dropped.

use super::backend::{Planner, Source};
use super::local::{self, octile, Window};
use super::tile::{tile_goal, Tile};
use super::world::Scenario;
use anyhow::{bail, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;
use svin_train::data::terrain::{generate_world, tile_layers, TerrainParams};
use svin_train::planner;

/// Seed of the calibration world (fixed: the scale is a property of the model).
pub const CALIBRATION_SEED: u64 = 0x5EED_CA1B;
/// Calibration tiles per method.
pub const CALIBRATION_TILES: usize = 6;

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
}

/// Drives one traverse of `scn` with `guide`.
pub fn run(
    scn: &Scenario,
    guide: &Guide,
    cfg: &LoopConfig,
    planner: &mut Planner,
) -> Result<TraverseResult> {
    let world = &scn.world;
    let (wh, ww) = (world.height, world.width);
    let info = match guide {
        Guide::Value { source, .. } => Some(source.info()),
        Guide::StraightLine => None,
    };
    if let Some(i) = &info {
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
    let max_steps = ((cfg.max_steps_factor * scn.expert_path.len() as f64).ceil() as usize).max(20);
    let mut rover = scn.start;
    let mut path = vec![rover];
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
    };
    let mut v = Vec::new();
    let mut visits = vec![0u16; wh * ww];
    visits[rover.0 * ww + rover.1] = 1;
    let mut best_dist = octile(rover, scn.goal);
    let mut since_best = 0usize;
    while rover != scn.goal && path.len() - 1 < max_steps {
        if since_best > cfg.stall_cells {
            r.end = "stalled";
            break;
        }
        let t0 = Instant::now();
        r.replans += 1;
        let revisit = (cfg.revisit_penalty > 0.0).then_some(local::Revisit {
            visits: &visits,
            per_visit: cfg.revisit_penalty,
        });
        let window = Window {
            center: rover,
            radius: cfg.sensor_radius,
            world_h: wh,
            world_w: ww,
        };
        // Terminal cost-to-go at the sensor horizon: from the value map, or the
        // straight-line distance.
        let terminal: Box<dyn Fn((usize, usize)) -> Option<f64> + '_> = match (guide, &info) {
            (Guide::Value { source, scale }, Some(info)) => {
                let (gh, gw) = info.grid;
                let tile = Tile::around(rover, gh, gw, wh, ww);
                let tg = tile_goal(&tile, scn.goal, &world.slope_deg, ww, cfg.safe_slope_deg);
                let layers = tile_layers(world, tile.row0, tile.col0, gh, gw, &info.channels);
                let st = planner.value_map(source, &layers, gh, gw, tg, &mut v)?;
                r.value_seconds += st.seconds;
                r.iterations += st.iterations as u64;
                r.cell_updates += st.cell_updates;
                r.saturations += st.saturations as u64;
                let vg = v[tg.0 * gw + tg.1] as f64;
                r.last_tile = Some((tile, v.clone(), tg));
                let vref = &v;
                Box::new(move |c: (usize, usize)| {
                    debug_assert!(tile.contains(c));
                    let (lr, lc) = tile.local(c);
                    Some((scale * (vg - vref[lr * gw + lc] as f64)).max(0.0))
                })
            }
            _ => {
                let goal = scn.goal;
                Box::new(move |c: (usize, usize)| Some(octile(c, goal)))
            }
        };
        let plan = local::plan(
            &world.cost,
            &window,
            &cfg.step_weights,
            scn.goal,
            &*terminal,
            revisit,
        );
        r.cycle_seconds += t0.elapsed().as_secs_f64();
        let Some(plan) = plan else {
            r.end = "walled in";
            break;
        };
        for &cell in plan.path.iter().skip(1).take(cfg.drive_steps) {
            if !world.cost[cell.0 * ww + cell.1].is_finite() {
                r.hazard_entries += 1;
            }
            rover = cell;
            path.push(cell);
            let vc = &mut visits[cell.0 * ww + cell.1];
            *vc = vc.saturating_add(1);
            let d = octile(rover, scn.goal);
            if d < best_dist {
                best_dist = d;
                since_best = 0;
            } else {
                since_best += 1;
            }
            if cell == scn.goal {
                break;
            }
        }
    }
    r.success = rover == scn.goal;
    if r.success {
        r.end = "goal";
    }
    r.cost = planner::path_cost(&world.cost, ww, &path, &cfg.step_weights);
    r.path = path;
    Ok(r)
}

/// Result of the value-scale calibration.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// Cost units per value unit (slope of the fit).
    pub scale: f64,
    /// Offset of the fit (cost units; unused by the planner).
    pub offset: f64,
    /// Coefficient of determination of the fit.
    pub r2: f64,
    /// Cells used.
    pub cells: usize,
}

/// Fits the value scale of `source` (see the module docs). Tile goals: one interior cell and
/// border-ring cells (as the tile goal projection produces), all passable.
pub fn calibrate(source: &Source, cfg: &LoopConfig, planner: &mut Planner) -> Result<Calibration> {
    let info = source.info();
    let (gh, gw) = info.grid;
    let size = 2 * gh.max(gw);
    let mut rng = ChaCha8Rng::seed_from_u64(CALIBRATION_SEED);
    let world = generate_world(size, size, &TerrainParams::default(), &mut rng);
    let (mut sx, mut sy, mut sxx, mut sxy, mut syy, mut n) = (0f64, 0f64, 0f64, 0f64, 0f64, 0usize);
    let mut v = Vec::new();
    for i in 0..CALIBRATION_TILES {
        let tile = Tile {
            row0: rng.random_range(0..=size - gh),
            col0: rng.random_range(0..=size - gw),
            h: gh,
            w: gw,
        };
        let cost: Vec<f32> = (0..gh)
            .flat_map(|r| {
                world.cost[(tile.row0 + r) * size + tile.col0..][..gw]
                    .iter()
                    .copied()
            })
            .collect();
        // A passable goal: interior for the first tile, on the ring for the others.
        let mut goal = None;
        for _ in 0..1000 {
            let g = if i == 0 {
                (
                    rng.random_range(gh / 4..3 * gh / 4),
                    rng.random_range(gw / 4..3 * gw / 4),
                )
            } else {
                tile.ring_cell(rng.random_range(0..tile.ring_len()))
            };
            if cost[g.0 * gw + g.1].is_finite() {
                goal = Some(g);
                break;
            }
        }
        let Some(goal) = goal else { continue };
        let ctg = planner::cost_to_go(&cost, gh, gw, goal, &cfg.step_weights);
        let layers = tile_layers(&world, tile.row0, tile.col0, gh, gw, &info.channels);
        planner.value_map(source, &layers, gh, gw, goal, &mut v)?;
        let vg = v[goal.0 * gw + goal.1] as f64;
        for (s, &y) in ctg.iter().enumerate() {
            if y.is_finite() {
                let x = vg - v[s] as f64;
                sx += x;
                sy += y;
                sxx += x * x;
                sxy += x * y;
                syy += y * y;
                n += 1;
            }
        }
    }
    if n < 2 {
        bail!("calibration: no reachable cells");
    }
    let nf = n as f64;
    let vx = sxx - sx * sx / nf;
    let vy = syy - sy * sy / nf;
    let cxy = sxy - sx * sy / nf;
    if vx <= 0.0 {
        bail!("calibration: the value map is flat");
    }
    let scale = cxy / vx;
    let offset = (sy - scale * sx) / nf;
    let r2 = if vy > 0.0 { cxy * cxy / (vx * vy) } else { 0.0 };
    if !(scale.is_finite() && scale > 0.0) {
        bail!("calibration: value does not decrease with true cost-to-go (slope {scale:.3e}); the model is not usable as a guide");
    }
    Ok(Calibration {
        scale,
        offset,
        r2,
        cells: n,
    })
}
