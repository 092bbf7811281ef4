//! The simulator's command line: options, where the shipped models are found, reading them
//! into the method set, and turning the options into a batch.

use super::batch::SimSetup;
use super::methods::{self, MethodSpec};
use super::traverse::LoopConfig;
use super::STEP_WEIGHTS;
use anyhow::{bail, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Built-in seed of the default run.
pub const DEFAULT_SEED: u64 = 2026;

/// The default output folder: the simulator's scratch folder, replaced by every run.
pub const DEFAULT_OUT: &str = "out/sim";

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
    /// Terrain SVIN model file (default: terrain-svin.svin in the --weights folder).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Float model JSON for `svin_float` (default: terrain-svin.float.json in the --weights folder,
    /// skipped if absent).
    #[arg(long)]
    pub float_model: Option<PathBuf>,
    /// Terrain VIN model file for `vin_q16` (default: terrain-vin.svin in the --weights
    /// folder; if absent, `hard_vi_q16`, the SVIN reward net with the hard update, stands in).
    #[arg(long)]
    pub vin_model: Option<PathBuf>,
    /// Methods to run, comma separated [default: all available]: svin_q16, svin_f32,
    /// svin_q16_global, svin_float, vin_q16 (or hard_vi_q16 without a terrain VIN),
    /// straight_line.
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// Output folder for the PNGs and summary.json (also written with --json). The default
    /// folder is scratch, replaced by every run; in any other folder an earlier run's
    /// summary.json or PNGs are refused unless --force.
    #[arg(long, default_value = DEFAULT_OUT)]
    pub out: PathBuf,
    /// Replace the summary.json and PNGs of an earlier run in --out.
    #[arg(long)]
    pub force: bool,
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
    /// No progress (bar or lines).
    #[arg(long)]
    pub quiet: bool,
}

/// Reads a model file; a missing file names the flag that points elsewhere.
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

/// `--weights`, else `./weights` when it exists, else the repository's `weights/`.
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

/// An optional model file: `flag` when given, else `<weights>/default` when it exists;
/// `Err(default path)` when neither (its method is skipped).
fn optional_model(flag: &Option<PathBuf>, dir: &Path, default: &str) -> Result<PathBuf, PathBuf> {
    match flag {
        Some(path) => Ok(path.clone()),
        None => {
            let path = dir.join(default);
            if path.exists() {
                Ok(path)
            } else {
                Err(path)
            }
        }
    }
}

/// Builds the methods of the command line: always `svin_q16`, `svin_f32` and
/// `straight_line`; `svin_q16_global` and `svin_float` when a float model is found; `vin_q16` when a terrain VIN is
/// found, else `hard_vi_q16`. Returns the skipped ones with the reason.
pub fn cli_methods(args: &Args) -> Result<(Vec<MethodSpec>, BTreeMap<String, String>)> {
    let dir = weights_dir(args);
    let model_path = args
        .model
        .clone()
        .unwrap_or_else(|| dir.join("terrain-svin.svin"));
    let mname = model_path.display().to_string();
    let bytes = read_model(&model_path, "the shipped terrain SVIN model", "--model")?;
    let mut all = methods::svin_core(&bytes, &mname)?;
    let mut skipped = BTreeMap::new();
    match optional_model(&args.float_model, &dir, "terrain-svin.float.json") {
        Ok(path) => {
            let m = svin_nn::float_model::load_float_model(&path)?;
            let fname = path.display().to_string();
            all.push(methods::svin_q16_global(&bytes, &mname, m.clone(), &fname)?);
            all.push(methods::svin_float(m, &fname)?);
        }
        Err(missing) => {
            let why = format!("{}: not found (pass --float-model FILE)", missing.display());
            skipped.insert("svin_q16_global".into(), why.clone());
            skipped.insert("svin_float".into(), why);
        }
    }
    match optional_model(&args.vin_model, &dir, "terrain-vin.svin") {
        Ok(path) => {
            let b = read_model(&path, "a terrain VIN model", "--vin-model")?;
            all.push(methods::vin_q16(b, &path.display().to_string())?);
        }
        Err(missing) => {
            let why = format!(
                "{}: not found (no terrain VIN shipped); hard_vi_q16 stands in",
                missing.display()
            );
            skipped.insert("vin_q16".into(), why);
            all.push(methods::hard_vi_q16(&bytes, &mname)?);
        }
    }
    all.push(methods::straight_line());
    if let Some(want) = &args.methods {
        all = methods::select(all, &skipped, want)?;
    }
    Ok((all, skipped))
}

/// Refuses (unless `--force`, or the default scratch folder) to replace the files of an
/// earlier run in `--out`: `summary.json` and the PNGs this run would write.
fn check_out(args: &Args, setup: &SimSetup) -> Result<()> {
    let dir = &args.out;
    if args.force || dir == Path::new(DEFAULT_OUT) {
        return Ok(());
    }
    if let Ok(m) = std::fs::metadata(dir) {
        if !m.is_dir() {
            bail!(
                "--out {}: is a file, not a folder; give a folder path",
                dir.display()
            );
        }
    }
    let mut files = vec!["summary.json".to_string()];
    if setup.png_dir.is_some() {
        for s in 0..setup.scenarios {
            for m in &setup.methods {
                files.push(format!("scenario{s:02}_{}.png", m.name));
            }
        }
    }
    if let Some(f) = files.iter().map(|f| dir.join(f)).find(|p| p.exists()) {
        bail!(
            "--out {}: {} of an earlier run already exists; pass --force to replace it",
            dir.display(),
            f.display()
        );
    }
    Ok(())
}

/// The batch the options describe, checked against the methods' tile size and the
/// earlier outputs in `--out`.
pub fn batch_setup(args: &Args, methods: Vec<MethodSpec>) -> Result<SimSetup> {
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
    if let Some(info) = methods::first_model_info(&setup.methods) {
        if args.size < info.grid.0.max(info.grid.1) {
            bail!(
                "--size {} is smaller than the model's {}x{} tile",
                args.size,
                info.grid.0,
                info.grid.1
            );
        }
    }
    check_out(args, &setup)?;
    Ok(setup)
}
