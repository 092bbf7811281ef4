//! `svin-lab augment`: a dataset with on-policy demonstrations added (one DAgger
//! round, [`crate::augment`]): the expert's paths from the states where a trained
//! model's greedy rollouts on the training demos left the expert's choices.

use crate::augment::{on_policy_demos, Picks};
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::time::Instant;
use svin_host::deployed::Arithmetic;
use svin_host::progress::Progress;
use svin_train::cli::eval_model::EvalModel;
use svin_train::cli::names;
use svin_train::cli::outputs;
use svin_train::selection::ValidationSplit;
use svin_worlds::dataset_file::load_dataset;
use svin_worlds::dataset_file::save_dataset;

/// Options of `svin-lab augment`.
///
/// Only the demos `train` would train on get rollouts: the maps its validation split
/// holds out (`--val-fraction`, `--val-seed`, as `train` will take them) get no new
/// demos, so `eval --split val` scores the same demos on the new file. The new demos
/// follow the old ones in the training split; the held-out split is unchanged.
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  \
    svin-lab augment --dataset data/terrain.svds --model runs/svin/best-model.json --out data/terrain-dagger.svds\n  \
    svin-train train --dataset data/terrain-dagger.svds --init runs/svin/best-model.json ...")]
pub struct Args {
    /// Dataset file the model was trained on.
    #[arg(long)]
    pub dataset: PathBuf,
    /// The model whose greedy rollouts are corrected: float model JSON, or an exported
    /// `.svin` (run by svin-core, `--backend`).
    #[arg(long)]
    pub model: PathBuf,
    /// svin-core arithmetic for a `.svin` model (ignored for a float model).
    #[arg(long, value_parser = names::parser::<Arithmetic>(Arithmetic::NAMES), default_value = "f32")]
    pub backend: Arithmetic,
    /// Output dataset file (written atomically); an existing one is refused unless
    /// --force.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// Per rollout, expert paths from at most this many of its first deviating states.
    #[arg(long, default_value_t = 1)]
    pub first: usize,
    /// Per rollout, expert paths from at most this many of its last deviating states
    /// (the ones before a failure), besides the first ones.
    #[arg(long, default_value_t = 2)]
    pub last: usize,
    /// Share of the training maps `train` will hold out for validation (no new demos there).
    #[arg(long, default_value_t = ValidationSplit::DEFAULT.fraction)]
    pub val_fraction: f64,
    /// Seed of the choice of validation maps.
    #[arg(long, default_value_t = ValidationSplit::DEFAULT.seed)]
    pub val_seed: u64,
    /// No progress.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `svin-lab augment`.
pub fn run(args: Args) -> Result<()> {
    let split = ValidationSplit {
        fraction: args.val_fraction,
        seed: args.val_seed,
    };
    split.check().context("--val-fraction")?;
    let mut data = load_dataset(&args.dataset)?;
    let model = EvalModel::load(&args.model, args.backend)?;
    outputs::check_new_file(&args.out, "--out", args.force)?;
    let (train_idx, _) = split.carve(&data.train);
    let demos: Vec<_> = train_idx.iter().map(|&i| data.train[i].clone()).collect();
    let picks = Picks {
        first: args.first,
        last: args.last,
    };
    let t0 = Instant::now();
    let bar = Progress::new("augment: rollout", demos.len() as u64, args.quiet);
    let mut added = Vec::new();
    let mut failed = 0usize;
    for chunk in demos.chunks(500) {
        let rollouts = model.rollouts(&data, chunk)?;
        failed += rollouts
            .iter()
            .filter(|r| r.trace.failure.is_some())
            .count();
        added.extend(on_policy_demos(&data, chunk, &rollouts, picks));
        bar.inc(chunk.len() as u64);
    }
    bar.finish();
    let n_added = added.len();
    data.meta.generator += &format!(
        "; + {n_added} on-policy demos (svin-lab augment, model {}, {}, first {} last {})",
        args.model.display(),
        model.backend(),
        args.first,
        args.last
    );
    data.train.extend(added);
    save_dataset(&data, &args.out)?;
    eprintln!(
        "{} training demos rolled out in {:.1} s ({failed} failed); added {n_added} expert demos from their deviating states; wrote {} ({} training demos)",
        demos.len(),
        t0.elapsed().as_secs_f64(),
        args.out.display(),
        data.train.len()
    );
    Ok(())
}
