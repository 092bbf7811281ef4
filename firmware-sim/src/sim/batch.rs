//! A batch: every method drives every scenario (rayon-parallel; the results do not depend on
//! the thread count), then the traverses are summarised.
//!
//! Steps of [`simulate`]: draw the scenarios, calibrate each method's value scale, drive the
//! (scenario, method) jobs (writing a PNG per traverse if asked), gather the summary.

use super::backend::Planner;
use super::calibrate::{self, Calibration};
use super::methods::{self, MethodSpec};
use super::render;
use super::summary::{MethodSummary, RunSummary, ScenarioSummary, Summary};
use super::traverse::{self, Guide, LoopConfig, TraverseResult};
use super::world::{self, Scenario};
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use svin_host::global::{self, WorldLayers};
use svin_host::progress::Progress;
use svin_nn::model::FloatModel;

/// A batch to simulate.
pub struct SimSetup {
    /// Methods, in table order.
    pub methods: Vec<MethodSpec>,
    /// Scenarios.
    pub scenarios: usize,
    /// Batch seed.
    pub seed: u64,
    /// World side.
    pub size: usize,
    /// Minimum start-goal distance as a share of the side.
    pub min_dist_fraction: f64,
    /// Loop settings.
    pub loop_cfg: LoopConfig,
    /// Where to write PNGs (`None` = none).
    pub png_dir: Option<PathBuf>,
    /// Show progress (a bar on a terminal, plain lines otherwise).
    pub progress: bool,
}

/// Runs every method on every scenario (rayon-parallel; results do not depend on threads).
/// Returns the summary, the scenarios and the traverses (`[scenario][method]`).
pub fn simulate(setup: &SimSetup) -> Result<(Summary, Vec<Scenario>, Vec<Vec<TraverseResult>>)> {
    let t0 = Instant::now();
    let scenarios = make_scenarios(setup);
    let calibrations = calibrate_methods(setup)?;
    if let Some(d) = &setup.png_dir {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let results = drive_all(setup, &scenarios, &calibrations)?;
    let (per_scenario, traverses) = gather_scenarios(setup, &scenarios, results);
    let by_method = setup
        .methods
        .iter()
        .enumerate()
        .map(|(mi, m)| {
            let runs: Vec<&TraverseResult> = traverses.iter().map(|row| &row[mi]).collect();
            let summary = MethodSummary::new(m, &runs, &scenarios, calibrations[mi]);
            (m.name.clone(), summary)
        })
        .collect();
    let first = methods::first_model_info(&setup.methods);
    let summary = Summary {
        seed: setup.seed,
        scenarios: setup.scenarios,
        world_size: setup.size,
        tile: first.as_ref().map(|i| i.grid),
        k: first.as_ref().map(|i| i.k),
        sensor_radius: setup.loop_cfg.sensor_radius,
        drive_steps: setup.loop_cfg.drive_steps,
        method_order: setup.methods.iter().map(|m| m.name.clone()).collect(),
        methods: by_method,
        skipped: BTreeMap::new(),
        per_scenario,
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    Ok((summary, scenarios, traverses))
}

/// The batch's scenarios, in index order.
fn make_scenarios(setup: &SimSetup) -> Vec<Scenario> {
    (0..setup.scenarios)
        .into_par_iter()
        .map(|i| {
            world::make_scenario(
                setup.seed,
                i,
                setup.size,
                setup.min_dist_fraction,
                &setup.loop_cfg.step_weights,
            )
        })
        .collect()
}

/// Each method's value-scale calibration (`None` for the straight-line baseline).
fn calibrate_methods(setup: &SimSetup) -> Result<Vec<Option<Calibration>>> {
    setup
        .methods
        .par_iter()
        .map(|m| match &m.source {
            Some(src) => calibrate::calibrate(src, &setup.loop_cfg, &mut Planner::new())
                .with_context(|| format!("method {}", m.name))
                .map(Some),
            None => Ok(None),
        })
        .collect()
}

/// Drives every (scenario, method) job; results in scenario-major order, each with the path
/// of its PNG if one was written.
fn drive_all(
    setup: &SimSetup,
    scenarios: &[Scenario],
    calibrations: &[Option<Calibration>],
) -> Result<Vec<(TraverseResult, Option<String>)>> {
    let nm = setup.methods.len();
    let jobs: Vec<(usize, usize)> = (0..scenarios.len())
        .flat_map(|s| (0..nm).map(move |m| (s, m)))
        .collect();
    let bar = Progress::new("firmware-sim: traverse", jobs.len() as u64, !setup.progress);
    let results = jobs
        .par_iter()
        .map_init(Planner::new, |backend, &(s, m)| {
            let method = &setup.methods[m];
            let scn = &scenarios[s];
            let global = match &method.ground {
                Some(g) => Some(
                    global_values(g, scn).with_context(|| format!("ground map of scenario {s}"))?,
                ),
                None => None,
            };
            let guide = match (&method.source, calibrations[m]) {
                (Some(source), Some(c)) => Guide::Value {
                    source,
                    scale: c.scale,
                    global: global.as_deref(),
                },
                _ => Guide::StraightLine,
            };
            let r = traverse::drive(scn, &guide, &setup.loop_cfg, backend)
                .with_context(|| format!("method {} on scenario {s}", method.name))?;
            let png = match &setup.png_dir {
                Some(d) => Some(write_png(d, (s, scn), &method.name, &r, global.as_deref())?),
                None => None,
            };
            bar.inc(1);
            Ok((r, png))
        })
        .collect::<Result<_>>()?;
    bar.finish();
    Ok(results)
}

/// The ground segment's global value map of a scenario's world toward its goal: the
/// ground model's reward mosaic over the whole orbital map, then the converged value on it
/// ([`svin_host::global`]), in the model's reward units.
fn global_values(ground: &FloatModel, scn: &Scenario) -> Result<Vec<f32>> {
    let world = &scn.world;
    let layers = WorldLayers::from_terrain(world, &ground.map_channels);
    // Blocks of half the model's tile (32 for the shipped 64x64 models): each block's
    // reward comes from a window with a margin of a quarter tile around it.
    let side = ground.grid_height.min(ground.grid_width);
    let block = global::DEFAULT_BLOCK.min(side / 2).max(1);
    let reward = global::reward_mosaic(ground, &layers, block, &|| {})?;
    Ok(global::global_value(
        &reward,
        world.height,
        world.width,
        scn.goal,
        &ground.step_weights,
    ))
}

/// Draws traverse `r` of method `method` on scenario number `s` into `dir`; returns its path.
fn write_png(
    dir: &Path,
    (s, scn): (usize, &Scenario),
    method: &str,
    r: &TraverseResult,
    global: Option<&[f32]>,
) -> Result<String> {
    let path = dir.join(format!("scenario{s:02}_{method}.png"));
    let title = format!(
        "scenario {s} (seed {}), {method}: {}, cost ratio {:.3}, {} replans, {} hazard entries",
        scn.seed,
        if r.success { "reached the goal" } else { r.end },
        r.cost / scn.expert_cost(),
        r.replans,
        r.hazard_entries
    );
    render::render_traverse(&path, &title, scn, r, global)?;
    Ok(path.display().to_string())
}

/// Splits the scenario-major job results into one summary and one row of traverses per
/// scenario.
fn gather_scenarios(
    setup: &SimSetup,
    scenarios: &[Scenario],
    results: Vec<(TraverseResult, Option<String>)>,
) -> (Vec<ScenarioSummary>, Vec<Vec<TraverseResult>>) {
    let mut per_scenario = Vec::new();
    let mut traverses = Vec::new();
    let mut it = results.into_iter();
    for scn in scenarios {
        let mut by_method = BTreeMap::new();
        let mut row = Vec::new();
        for m in &setup.methods {
            let (r, png) = it.next().expect("one result per job");
            by_method.insert(m.name.clone(), RunSummary::new(&r, scn, png));
            row.push(r);
        }
        per_scenario.push(ScenarioSummary::new(scn, by_method));
        traverses.push(row);
    }
    (per_scenario, traverses)
}
