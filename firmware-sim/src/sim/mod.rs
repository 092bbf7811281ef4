//! The closed replanning loop (issue 5): an onboard SVIN value map from orbit guides a local
//! planner that knows the true cost near the rover, driving across Mars-like worlds much
//! larger than the model's tiles; measured against baselines.
//!
//! Modules: [`world`] (scenarios), [`tile`] (tile cutting and tile goal), [`backend`]
//! (svin-core Q16.16 / f32 and the float model), [`local`] (the local planner),
//! [`traverse`] (the loop and the value-scale calibration), [`render`] (PNG per traverse).
//! [`simulate`] runs a batch; [`run`] is the command line.

pub mod backend;
pub mod local;
pub mod render;
pub mod tile;
pub mod traverse;
pub mod world;

use anyhow::{bail, Context, Result};
use backend::{Arith, Planner, Source};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use svin_core::model::{
    ActionModel, Activation, LayerSpec, MapChannel, ModelConfig, ModelFile, UpdateRule, MODEL_CRC,
    MODEL_FORMAT_VERSION, MODEL_MAGIC,
};
use traverse::{Calibration, Guide, LoopConfig, TraverseResult};
use world::Scenario;

/// Default l_a (1 straight and stay, sqrt 2 diagonal), the true-cost model of the expert.
pub const STEP_WEIGHTS: [f32; 9] = svin_train::data::DEFAULT_STEP_WEIGHTS;

/// Built-in seed of the default run.
pub const DEFAULT_SEED: u64 = 2026;

/// Options of the simulator (`firmware-sim` with no subcommand, or `firmware-sim sim`).
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Print the summary as one JSON object on stdout (nothing else on stdout).
    #[arg(long)]
    pub json: bool,
    /// Scenarios (seeded worlds), each driven by every method.
    #[arg(long, default_value_t = 3)]
    pub scenarios: usize,
    /// Batch seed; scenario i is the same for any batch size.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// World side (cells, >= the model's tile).
    #[arg(long, default_value_t = 256)]
    pub size: usize,
    /// Folder of the shipped models [default: ./weights, else the repository's weights/].
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// Terrain SVIN model file [default: <weights>/terrain-svin.svin].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Float model JSON for `svin_float` [default: <weights>/terrain-svin.float.json, skipped if absent].
    #[arg(long)]
    pub float_model: Option<PathBuf>,
    /// Terrain VIN model file for `vin_q16` [default: <weights>/terrain-vin.svin; if absent,
    /// `hard_vi_q16` (the SVIN reward net with the hard update) stands in].
    #[arg(long)]
    pub vin_model: Option<PathBuf>,
    /// Methods to run, comma separated [default: all available].
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// Output folder for the PNGs and summary.json.
    #[arg(long, default_value = "out/sim")]
    pub out: PathBuf,
    /// No PNGs (summary only).
    #[arg(long)]
    pub no_png: bool,
    /// Sensor radius of the local planner (cells).
    #[arg(long, default_value_t = 10)]
    pub sensor_radius: usize,
    /// Cells driven per replan.
    #[arg(long, default_value_t = 5)]
    pub drive_steps: usize,
    /// Give up after this many cells driven without getting closer to the goal.
    #[arg(long, default_value_t = 150)]
    pub stall_cells: usize,
    /// Local-planner cost added per earlier visit of a cell (cost units; 0 = off).
    #[arg(long, default_value_t = 2.0)]
    pub revisit_penalty: f64,
    /// Largest orbital slope a tile goal may have (degrees).
    #[arg(long, default_value_t = 15.0)]
    pub safe_slope: f32,
    /// Worker threads [default: all cores]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// A method of the comparison.
pub struct MethodSpec {
    /// Short name (JSON key).
    pub name: String,
    /// What it is.
    pub description: String,
    /// Value-map source; `None` = straight-line heuristic.
    pub source: Option<Source>,
}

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
    /// Show a progress bar.
    pub progress: bool,
}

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

/// Runs every method on every scenario (rayon-parallel; results do not depend on threads).
pub fn simulate(setup: &SimSetup) -> Result<(Summary, Vec<Scenario>, Vec<Vec<TraverseResult>>)> {
    let t0 = Instant::now();
    let cfg = &setup.loop_cfg;
    let scenarios: Vec<Scenario> = (0..setup.scenarios)
        .into_par_iter()
        .map(|i| {
            world::make_scenario(
                setup.seed,
                i,
                setup.size,
                setup.min_dist_fraction,
                &cfg.step_weights,
            )
        })
        .collect();
    let calib: Vec<Option<Calibration>> = setup
        .methods
        .par_iter()
        .map(|m| match &m.source {
            Some(src) => traverse::calibrate(src, cfg, &mut Planner::new())
                .with_context(|| format!("method {}", m.name))
                .map(Some),
            None => Ok(None),
        })
        .collect::<Result<_>>()?;
    let nm = setup.methods.len();
    let jobs: Vec<(usize, usize)> = (0..scenarios.len())
        .flat_map(|s| (0..nm).map(move |m| (s, m)))
        .collect();
    let bar = if setup.progress {
        let b = ProgressBar::new(jobs.len() as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} traverses {bar:30} {pos}/{len} [{elapsed} < {eta}] {msg}",
            )
            .expect("valid template"),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    if let Some(d) = &setup.png_dir {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let results: Vec<(TraverseResult, Option<String>)> = jobs
        .par_iter()
        .map_init(Planner::new, |planner, &(s, m)| {
            let method = &setup.methods[m];
            let scn = &scenarios[s];
            let guide = match (&method.source, calib[m]) {
                (Some(source), Some(c)) => Guide::Value {
                    source,
                    scale: c.scale,
                },
                _ => Guide::StraightLine,
            };
            let r = traverse::run(scn, &guide, cfg, planner)
                .with_context(|| format!("method {} on scenario {s}", method.name))?;
            let png = match &setup.png_dir {
                Some(d) => {
                    let name = format!("scenario{s:02}_{}.png", method.name);
                    let title = format!(
                        "scenario {s} (seed {}), {}: {}, cost ratio {:.3}, {} replans, {} hazard entries",
                        scn.seed,
                        method.name,
                        if r.success { "reached the goal" } else { r.end },
                        r.cost / scn.expert_cost(),
                        r.replans,
                        r.hazard_entries
                    );
                    render::render_traverse(&d.join(&name), &title, scn, &r)?;
                    Some(d.join(&name).display().to_string())
                }
                None => None,
            };
            bar.inc(1);
            Ok((r, png))
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();

    let mut per_scenario = Vec::new();
    let mut traverses: Vec<Vec<TraverseResult>> = Vec::new();
    let mut it = results.into_iter();
    for scn in &scenarios {
        let mut res = BTreeMap::new();
        let mut row = Vec::new();
        for m in &setup.methods {
            let (r, png) = it.next().expect("one result per job");
            res.insert(
                m.name.clone(),
                RunSummary {
                    success: r.success,
                    end: r.end.to_string(),
                    cost: r.cost,
                    cost_ratio: r.cost / scn.expert_cost(),
                    cells: r.path.len(),
                    replans: r.replans,
                    hazard_entries: r.hazard_entries,
                    png,
                },
            );
            row.push(r);
        }
        per_scenario.push(ScenarioSummary {
            index: scn.index,
            seed: scn.seed,
            start: scn.start,
            goal: scn.goal,
            expert_cost: scn.expert_cost(),
            expert_cells: scn.expert_path.len(),
            results: res,
        });
        traverses.push(row);
    }
    let mut methods = BTreeMap::new();
    for (mi, m) in setup.methods.iter().enumerate() {
        let runs: Vec<&TraverseResult> = traverses.iter().map(|row| &row[mi]).collect();
        let n = runs.len().max(1) as f64;
        let replans: usize = runs.iter().map(|r| r.replans).sum();
        let rp = replans.max(1) as f64;
        let ratios: Vec<f64> = runs
            .iter()
            .zip(&scenarios)
            .filter(|(r, _)| r.success)
            .map(|(r, s)| r.cost / s.expert_cost())
            .collect();
        methods.insert(
            m.name.clone(),
            MethodSummary {
                description: m.description.clone(),
                success_rate: ratios.len() as f64 / n,
                successes: ratios.len(),
                cost_ratio: (!ratios.is_empty())
                    .then(|| ratios.iter().sum::<f64>() / ratios.len() as f64),
                hazard_entries: runs.iter().map(|r| r.hazard_entries).sum(),
                replans: replans as f64 / n,
                iterations_per_replan: runs.iter().map(|r| r.iterations).sum::<u64>() as f64 / rp,
                cell_updates_per_replan: runs.iter().map(|r| r.cell_updates).sum::<u64>() as f64
                    / rp,
                saturations: runs.iter().map(|r| r.saturations).sum(),
                calibration: calib[mi],
                timing: Timing {
                    value_ms_per_replan: 1e3 * runs.iter().map(|r| r.value_seconds).sum::<f64>()
                        / rp,
                    cycle_ms_per_replan: 1e3 * runs.iter().map(|r| r.cycle_seconds).sum::<f64>()
                        / rp,
                },
            },
        );
    }
    let first = setup
        .methods
        .iter()
        .find_map(|m| m.source.as_ref().map(|s| s.info()));
    let summary = Summary {
        seed: setup.seed,
        scenarios: setup.scenarios,
        world_size: setup.size,
        tile: first.as_ref().map(|i| i.grid),
        k: first.as_ref().map(|i| i.k),
        sensor_radius: cfg.sensor_radius,
        drive_steps: cfg.drive_steps,
        method_order: setup.methods.iter().map(|m| m.name.clone()).collect(),
        methods,
        skipped: BTreeMap::new(),
        per_scenario,
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    Ok((summary, scenarios, traverses))
}

/// The summary as a fixed-width table.
pub fn table(s: &Summary) -> String {
    let mut out = format!(
        "{:<14} {:>8} {:>10} {:>8} {:>11} {:>12} {:>10} {:>9} {:>8}\n",
        "method",
        "success",
        "cost ratio",
        "replans",
        "ms/replan",
        "cycle ms",
        "iters",
        "cell upd",
        "hazards"
    );
    for name in &s.method_order {
        let m = &s.methods[name];
        out += &format!(
            "{:<14} {:>7.0}% {:>10} {:>8.1} {:>11.2} {:>12.2} {:>10.0} {:>9.0} {:>8}\n",
            name,
            100.0 * m.success_rate,
            m.cost_ratio.map_or("-".to_string(), |c| format!("{c:.3}")),
            m.replans,
            m.timing.value_ms_per_replan,
            m.timing.cycle_ms_per_replan,
            m.iterations_per_replan,
            m.cell_updates_per_replan,
            m.hazard_entries
        );
    }
    out
}

/// A tiny hand-set terrain model (1x1 net on the orbital image and the goal layer:
/// `R = 0.47 * image + 10 * goal - 1.5`, soft update), for tests and smoke runs that must
/// not depend on shipped weights.
pub fn synthetic_model(grid: u16, k: u16) -> Vec<u8> {
    let scale = 10.0f32 / 127.0;
    let w = [6i8 as u8, 127i8 as u8];
    let file = ModelFile {
        magic: MODEL_MAGIC,
        version: MODEL_FORMAT_VERSION,
        config: ModelConfig {
            grid_height: grid,
            grid_width: grid,
            map_channels: heapless::Vec::from_slice(&[MapChannel::OrbitalImage])
                .expect("one channel fits"),
            gamma: 0.98,
            iterations: k,
            beta: 1.0,
            step_weights: STEP_WEIGHTS,
            update: UpdateRule::Soft,
            action_model: ActionModel::KingWithStay,
        },
        layers: heapless::Vec::from_slice(&[LayerSpec {
            in_channels: 2,
            out_channels: 1,
            kernel: 1,
            activation: Activation::Identity,
            weights: &w,
            scales: heapless::Vec::from_slice(&[scale]).expect("one scale fits"),
            biases: heapless::Vec::from_slice(&[-1.5]).expect("one bias fits"),
        }])
        .expect("one layer fits"),
    };
    postcard::to_allocvec_crc32(&file, MODEL_CRC.digest()).expect("encoding a small model")
}

fn read_model(path: &Path, what: &str, flag: &str) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            anyhow::anyhow!(
                "{}: file not found ({what}; pass another path with {flag} FILE)",
                path.display()
            )
        } else {
            anyhow::anyhow!("{}: cannot read: {e}", path.display())
        }
    })
}

fn weights_dir(args: &Args) -> PathBuf {
    if let Some(w) = &args.weights {
        return w.clone();
    }
    let local = PathBuf::from("weights");
    if local.is_dir() {
        return local;
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../weights");
    if repo.is_dir() {
        repo
    } else {
        local
    }
}

/// Builds the methods of the command line: always `svin_q16`, `svin_f32` and
/// `straight_line`; `svin_float` when a float model is found; `vin_q16` when a terrain VIN is
/// found, else `hard_vi_q16`. Returns the skipped ones with the reason.
pub fn cli_methods(args: &Args) -> Result<(Vec<MethodSpec>, BTreeMap<String, String>)> {
    let dir = weights_dir(args);
    let model_path = args
        .model
        .clone()
        .unwrap_or_else(|| dir.join("terrain-svin.svin"));
    let mname = model_path.display().to_string();
    let bytes = read_model(&model_path, "the shipped terrain SVIN model", "--model")?;
    let mut methods = vec![
        MethodSpec {
            name: "svin_q16".into(),
            description: format!("SVIN loop, svin-core Q16.16 on {mname}"),
            source: Some(Source::core(bytes.clone(), Arith::Q16, &mname)?),
        },
        MethodSpec {
            name: "svin_f32".into(),
            description: format!("SVIN loop, svin-core f32 on {mname}"),
            source: Some(Source::core(bytes.clone(), Arith::F32, &mname)?),
        },
    ];
    let mut skipped = BTreeMap::new();
    let float_path = args
        .float_model
        .clone()
        .unwrap_or_else(|| dir.join("terrain-svin.float.json"));
    if args.float_model.is_some() || float_path.exists() {
        let fname = float_path.display().to_string();
        let m = svin_train::io::load_float_model(&float_path)?;
        methods.push(MethodSpec {
            name: "svin_float".into(),
            description: format!("SVIN loop, svin-train float model {fname}"),
            source: Some(Source::float(m, &fname)?),
        });
    } else {
        skipped.insert(
            "svin_float".into(),
            format!(
                "{}: not found (pass --float-model FILE)",
                float_path.display()
            ),
        );
    }
    let vin_path = args
        .vin_model
        .clone()
        .unwrap_or_else(|| dir.join("terrain-vin.svin"));
    if args.vin_model.is_some() || vin_path.exists() {
        let vname = vin_path.display().to_string();
        let b = read_model(&vin_path, "a terrain VIN model", "--vin-model")?;
        methods.push(MethodSpec {
            name: "vin_q16".into(),
            description: format!("VIN loop (hard max), svin-core Q16.16 on {vname}"),
            source: Some(Source::core(b, Arith::Q16, &vname)?),
        });
    } else {
        skipped.insert(
            "vin_q16".into(),
            format!(
                "{}: not found (no terrain VIN shipped); hard_vi_q16 stands in",
                vin_path.display()
            ),
        );
        let hard = backend::with_hard_update(&bytes, &mname)?;
        methods.push(MethodSpec {
            name: "hard_vi_q16".into(),
            description: format!(
                "ablation: reward net of {mname} with the hard (VIN) update, Q16.16"
            ),
            source: Some(Source::core(hard, Arith::Q16, &mname)?),
        });
    }
    methods.push(MethodSpec {
        name: "straight_line".into(),
        description:
            "local planner alone, octile straight-line distance to the goal at the horizon".into(),
        source: None,
    });
    if let Some(want) = &args.methods {
        for w in want {
            if !methods.iter().any(|m| &m.name == w) && !skipped.contains_key(w) {
                bail!("unknown method {w:?}");
            }
        }
        methods.retain(|m| want.contains(&m.name));
    }
    Ok((methods, skipped))
}

/// The command: loads the shipped models, simulates, prints the table (or the JSON summary)
/// and writes the PNGs and `summary.json`.
pub fn run(args: Args) -> Result<bool> {
    if let Some(t) = args.threads {
        // Ignore "already initialised" (only possible when embedded).
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let (methods, skipped) = cli_methods(&args)?;
    if methods.is_empty() {
        bail!("no methods to run");
    }
    let setup = SimSetup {
        methods,
        scenarios: args.scenarios,
        seed: args.seed,
        size: args.size,
        min_dist_fraction: 0.6,
        loop_cfg: LoopConfig {
            sensor_radius: args.sensor_radius,
            drive_steps: args.drive_steps,
            max_steps_factor: 4.0,
            stall_cells: args.stall_cells,
            revisit_penalty: args.revisit_penalty,
            safe_slope_deg: args.safe_slope,
            step_weights: STEP_WEIGHTS,
        },
        png_dir: (!args.no_png).then(|| args.out.clone()),
        progress: !args.quiet,
    };
    if setup.scenarios == 0 {
        bail!("--scenarios must be at least 1");
    }
    if let Some(info) = setup
        .methods
        .iter()
        .find_map(|m| m.source.as_ref().map(|s| s.info()))
    {
        if args.size < info.grid.0.max(info.grid.1) {
            bail!(
                "--size {} is smaller than the model's {}x{} tile",
                args.size,
                info.grid.0,
                info.grid.1
            );
        }
    }
    if !args.quiet && !args.json {
        for (k, v) in &skipped {
            eprintln!("note: {k} skipped: {v}");
        }
        eprintln!(
            "simulating {} scenarios ({}x{} worlds, seed {}) x {} methods",
            setup.scenarios,
            args.size,
            args.size,
            args.seed,
            setup.methods.len()
        );
    }
    let (mut summary, _, _) = simulate(&setup)?;
    summary.skipped = skipped;
    let json = serde_json::to_string_pretty(&summary).context("encoding the summary")?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let summary_path = args.out.join("summary.json");
    svin_train::io::atomic_write_bytes(&summary_path, json.as_bytes())?;
    let hazards: usize = summary.methods.values().map(|m| m.hazard_entries).sum();
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&summary).context("encoding the summary")?
        );
    } else {
        print!("{}", table(&summary));
        println!(
            "{} scenarios x {} methods in {:.1} s; tile {:?}, k {:?}, sensor radius {}, {} cells per replan",
            summary.scenarios,
            summary.method_order.len(),
            summary.wall_seconds,
            summary.tile.unwrap_or((0, 0)),
            summary.k.unwrap_or(0),
            summary.sensor_radius,
            summary.drive_steps
        );
        println!("summary: {}", summary_path.display());
        if !args.no_png {
            println!(
                "pictures: {}/scenario*_<method>.png (e.g. {})",
                args.out.display(),
                args.out
                    .join(format!("scenario00_{}.png", summary.method_order[0]))
                    .display()
            );
        }
    }
    Ok(hazards == 0)
}
