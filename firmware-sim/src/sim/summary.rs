//! The batch's results: per traverse, per scenario, per method, and the JSON summary that
//! holds them all. Everything but the [`Timing`] objects and `wall_seconds` is deterministic
//! in the seed.

use super::calibrate::Calibration;
use super::methods::MethodSpec;
use super::traverse::TraverseResult;
use super::world::Scenario;
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Per-method timing (excluded from determinism checks).
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    /// Mean wall time of the value map per replan (ms).
    pub value_ms_per_replan: f64,
    /// Mean wall time of a whole cycle per replan: tile, value map, local plan (ms).
    pub cycle_ms_per_replan: f64,
}

/// Per-method results.
#[derive(Debug, Clone, Serialize)]
pub struct MethodSummary {
    /// What it is.
    pub description: String,
    /// The model file its value maps came from (`--model`, `--float-model`, `--vin-model`
    /// or the shipped default); null for the straight-line baseline.
    pub model: Option<String>,
    /// The float model file of its ground-computed global value map, if any.
    pub ground_model: Option<String>,
    /// Share of scenarios that reached the goal.
    pub success_rate: f64,
    /// Traverses that reached the goal.
    pub successes: usize,
    /// Mean over successes of driven true cost / expert optimal cost (null if none).
    pub cost_ratio: Option<f64>,
    /// Cells entered with infinite true cost, summed over traverses (must be 0).
    pub hazard_entries: usize,
    /// Mean replans per traverse.
    pub replans: f64,
    /// Value-iteration updates per replan (fixed budget: the model's k).
    pub iterations_per_replan: f64,
    /// Cell updates per replan (`k * tile cells`).
    pub cell_updates_per_replan: f64,
    /// Q16.16 saturations over all replans.
    pub saturations: u64,
    /// Value-scale calibration (null for the straight-line baseline).
    pub calibration: Option<Calibration>,
    /// Wall-clock timing.
    pub timing: Timing,
}

/// One method on one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Reached the goal.
    pub success: bool,
    /// "goal", "step limit", "stalled" or "walled in".
    pub end: String,
    /// True cost driven.
    pub cost: f64,
    /// cost / expert cost.
    pub cost_ratio: f64,
    /// Cells driven.
    pub cells: usize,
    /// Replans.
    pub replans: usize,
    /// Hazard entries.
    pub hazard_entries: usize,
    /// PNG written, if any.
    pub png: Option<String>,
}

/// One scenario.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioSummary {
    /// Index in the batch.
    pub index: usize,
    /// World seed.
    pub seed: u64,
    /// Start (row, col).
    pub start: (usize, usize),
    /// Goal (row, col).
    pub goal: (usize, usize),
    /// Expert optimal true cost.
    pub expert_cost: f64,
    /// Expert path cells.
    pub expert_cells: usize,
    /// Per method.
    pub results: BTreeMap<String, RunSummary>,
}

/// The JSON summary.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Batch seed.
    pub seed: u64,
    /// Scenarios.
    pub scenarios: usize,
    /// World side.
    pub world_size: usize,
    /// Tile (model grid) rows and columns.
    pub tile: Option<(usize, usize)>,
    /// Value-iteration updates per replan.
    pub k: Option<usize>,
    /// Sensor radius (cells).
    pub sensor_radius: usize,
    /// Cells driven per replan.
    pub drive_steps: usize,
    /// Method names in table order.
    pub method_order: Vec<String>,
    /// Per method.
    pub methods: BTreeMap<String, MethodSummary>,
    /// Methods not run, and why.
    pub skipped: BTreeMap<String, String>,
    /// Per scenario.
    pub per_scenario: Vec<ScenarioSummary>,
    /// Wall time of the whole batch (s).
    pub wall_seconds: f64,
}

impl RunSummary {
    /// The summary of traverse `r` of scenario `scn`, with its PNG path if one was written.
    pub fn new(r: &TraverseResult, scn: &Scenario, png: Option<String>) -> RunSummary {
        RunSummary {
            success: r.success,
            end: r.end.to_string(),
            cost: r.cost,
            cost_ratio: r.cost / scn.expert_cost(),
            cells: r.path.len(),
            replans: r.replans,
            hazard_entries: r.hazard_entries,
            png,
        }
    }
}

impl ScenarioSummary {
    /// The summary of `scn` with one result per method name.
    pub fn new(scn: &Scenario, results: BTreeMap<String, RunSummary>) -> ScenarioSummary {
        ScenarioSummary {
            index: scn.index,
            seed: scn.seed,
            start: scn.start,
            goal: scn.goal,
            expert_cost: scn.expert_cost(),
            expert_cells: scn.expert_path.len(),
            results,
        }
    }
}

impl MethodSummary {
    /// Aggregates the traverses `runs` of `method` (one per scenario, in `scenarios` order).
    pub fn new(
        method: &MethodSpec,
        runs: &[&TraverseResult],
        scenarios: &[Scenario],
        calibration: Option<Calibration>,
    ) -> MethodSummary {
        let n = runs.len().max(1) as f64;
        let replans: usize = runs.iter().map(|r| r.replans).sum();
        let rp = replans.max(1) as f64;
        let ratios: Vec<f64> = runs
            .iter()
            .zip(scenarios)
            .filter(|(r, _)| r.success)
            .map(|(r, s)| r.cost / s.expert_cost())
            .collect();
        MethodSummary {
            description: method.description.clone(),
            model: method.model.clone(),
            ground_model: method.ground_model.clone(),
            success_rate: ratios.len() as f64 / n,
            successes: ratios.len(),
            cost_ratio: (!ratios.is_empty())
                .then(|| ratios.iter().sum::<f64>() / ratios.len() as f64),
            hazard_entries: runs.iter().map(|r| r.hazard_entries).sum(),
            replans: replans as f64 / n,
            iterations_per_replan: runs.iter().map(|r| r.iterations).sum::<u64>() as f64 / rp,
            cell_updates_per_replan: runs.iter().map(|r| r.cell_updates).sum::<u64>() as f64 / rp,
            saturations: runs.iter().map(|r| r.saturations).sum(),
            calibration,
            timing: Timing {
                value_ms_per_replan: 1e3 * runs.iter().map(|r| r.value_seconds).sum::<f64>() / rp,
                cycle_ms_per_replan: 1e3 * runs.iter().map(|r| r.cycle_seconds).sum::<f64>() / rp,
            },
        }
    }
}

impl Summary {
    /// Hazard entries over every method and traverse (the run fails unless 0).
    pub fn hazard_entries(&self) -> usize {
        self.methods.values().map(|m| m.hazard_entries).sum()
    }

    /// The summary as one line of JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string(self).context("encoding the summary")
    }

    /// Writes `summary.json` (pretty, atomically) into `dir`; returns its path.
    pub fn write_json(&self, dir: &Path) -> Result<PathBuf> {
        let json = serde_json::to_string_pretty(self).context("encoding the summary")?;
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join("summary.json");
        svin_worlds::fs::atomic_write_bytes(&path, json.as_bytes())?;
        Ok(path)
    }
}
