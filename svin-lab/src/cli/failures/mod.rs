//! `svin-lab failures`: figures of failed held-out greedy rollouts, to see where and
//! why a trained model's rollouts fail (the walls it cannot see, the loops). The model's greedy rollouts are the ones `eval` scores
//! ([`svin_train::cli::eval_model::EvalModel::rollouts`]); the failures to show are
//! chosen by [`select`], drawn by [`figure`].

pub mod figure;
pub mod select;

use anyhow::{Context, Result};
use select::{parse_kind, select_failures, KindFilter, KindRequest, Order};
use std::path::{Path, PathBuf};
use svin_host::deployed::Arithmetic;
use svin_metrics::{DemoRollout, FailureCounts};
use svin_train::cli::eval::DemoArgs;
use svin_train::cli::eval_model::EvalModel;
use svin_train::cli::names;
use svin_train::cli::outputs;
use svin_worlds::dataset_file::load_dataset;

/// Options of `svin-lab failures`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "The model's greedy rollouts over the split's demos are the ones \
`svin-train eval` counts as failed (blocked: \"stay\" before the goal; loop: about to \
enter a cell visited before; impassable: about to enter a cell whose true hidden cost is \
infinite). For each --kind in order, the first N failures of that kind in demo order \
(or, with --seed, N drawn with that seed) are drawn, one column each: row 1 the map's \
first layer with the truly impassable cells in the \"impassable\" colour, row 2 the \
reward R, row 3 the value V_k, each with the demonstrated path, the rollout up to and \
including its failing move, start, goal and an orange cross on the failure cell (the \
cell it stayed in, the impassable cell, or the cell the loop re-enters). With fewer \
failures than asked it draws those there are and says so; with none it says so and \
writes nothing (exit status 0). The PNG is written to a temporary file and renamed; \
an existing --out is refused unless --force.\n\n\
Example:\n  svin-lab failures --model weights/terrain-vin.svin --dataset terrain.svds \\\n    \
--kind impassable:4 --kind blocked:2 --out terrain-vin-failures.png"
)]
pub struct Args {
    /// Model file: float model JSON (`model.json`, `best-model.json` from `train`) or an
    /// exported `.svin`, as `eval` reads it.
    #[arg(long)]
    pub model: PathBuf,
    /// Dataset file (.svds, or a VIN .npz).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// Failures to show per --kind that gives no count.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u16).range(1..=64))]
    pub count: u16,
    /// Kind of failure: impassable, blocked, loop or any, optionally with its own count
    /// (`blocked:2`); repeat for several kinds, drawn in the order given.
    #[arg(long = "kind", value_name = "KIND[:N]", value_parser = parse_kind, default_value = "any")]
    pub kinds: Vec<KindRequest>,
    /// The demonstrations rolled out.
    #[command(flatten)]
    pub demos: DemoArgs,
    /// Draw a seeded sample of each kind's failures instead of the first ones.
    #[arg(long, conflicts_with = "first")]
    pub seed: Option<u64>,
    /// The first failures of each kind in demo order (the default).
    #[arg(long)]
    pub first: bool,
    /// svin-core arithmetic for a `.svin` model (ignored for a float model).
    #[arg(long, value_parser = names::parser::<Arithmetic>(Arithmetic::NAMES), default_value = "f32")]
    pub backend: Arithmetic,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Runs `svin-lab failures`.
pub fn run(args: Args) -> Result<()> {
    svin_host::threads::with_threads(args.threads, || run_inner(&args))
}

fn run_inner(args: &Args) -> Result<()> {
    let model = EvalModel::load(&args.model, args.backend)?;
    let data = load_dataset(&args.dataset)?;
    let demos = args.demos.demos(&data)?;
    let demos = &demos[..];
    outputs::check_new_file(&args.out, "--out", args.force)?;
    let rollouts = model
        .rollouts(&data, demos)
        .with_context(|| format!("rolling out on {}", args.dataset.display()))?;
    let wanted: Vec<(KindFilter, usize)> = args
        .kinds
        .iter()
        .map(|k| (k.kind, k.count.unwrap_or(args.count as usize)))
        .collect();
    let order = args.seed.map_or(Order::First, Order::Seeded);
    let picked = select_failures(&rollouts, &wanted, order);
    let counts = count_failures(&rollouts);
    let split = args.demos.split.name();
    for (&(kind, n), got) in wanted.iter().zip(&picked) {
        if got.len() < n {
            eprintln!(
                "{} of {n} {} failures asked for: there are no more among the {} {split} demos",
                got.len(),
                kind.name(),
                demos.len()
            );
        }
    }
    let chosen: Vec<figure::Chosen> = picked
        .iter()
        .flatten()
        .map(|&i| (i, &demos[i], &rollouts[i]))
        .collect();
    if chosen.is_empty() {
        eprintln!(
            "no rollout failures of the kinds asked for among {} {split} demos; nothing written",
            demos.len()
        );
        return Ok(());
    }
    let title = figure_title(args, &model, chosen.len(), demos.len(), &counts);
    figure::draw(&args.out, title, &model, &data, &chosen)?;
    eprintln!("wrote {} ({} failures)", args.out.display(), chosen.len());
    Ok(())
}

/// The failures of `rollouts` by kind.
fn count_failures(rollouts: &[DemoRollout]) -> FailureCounts {
    let mut c = FailureCounts::default();
    for f in rollouts.iter().filter_map(|r| r.trace.failure) {
        c.add(f.kind);
    }
    c
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into())
}

fn figure_title(
    args: &Args,
    model: &EvalModel,
    shown: usize,
    n: usize,
    c: &FailureCounts,
) -> String {
    format!(
        "{} ({}) on {}, {} split: {shown} of {} failed rollouts in {n} demos \
         (blocked {}, loop {}, impassable {})",
        file_name(&args.model),
        model.backend(),
        file_name(&args.dataset),
        args.demos.split.name(),
        c.blocked + c.looped + c.impassable,
        c.blocked,
        c.looped,
        c.impassable
    )
}
