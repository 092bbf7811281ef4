//! `svin-train train`: fits a reward net to a dataset's training demos.
//!
//! A share of the training maps (`--val-fraction`, seeded by `--val-seed`)
//! is held out as a validation split. Writes into `--out`: `model.json` (the
//! [`svin_nn::model::FloatModel`] as JSON), `checkpoint` (see
//! [`crate::checkpoint::Checkpoint`]), `metrics.jsonl` (one line per split at every
//! evaluation, [`super::train_log::MetricsLine`]), and, with a validation
//! split, `best-model.json` and `best.json`: the model and metrics of the
//! evaluation with the best validation accuracy. All are rewritten
//! atomically at every evaluation (every `--eval-every` steps, at step 0 of
//! a fresh run and at the end).
//!
//! An `--out` folder that already holds files is refused unless `--force` (which removes
//! the earlier run's files first), except when `--resume` continues the run of that very
//! folder (its own `checkpoint`).

use super::names;
use super::outputs;
use super::train_log::{RunLog, WarmStart, BEST_LINE_FILE, BEST_MODEL_FILE, INIT_FILE};
use crate::checkpoint::Checkpoint;
use crate::schedule::{LrSchedule, ScheduleKind};
use crate::selection::ValidationSplit;
use crate::train::{TrainConfig, Trainer};
use anyhow::{ensure, Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;
use svin_host::progress::Progress;
use svin_nn::float_model::load_float_model_with_crc;
use svin_nn::net::presets::NetPreset;
use svin_worlds::dataset_file::load_dataset;
use svin_worlds::{Dataset, DatasetKind};

/// Options of `svin-train train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset file (ours, or a VIN `.npz`).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Output folder of the run (created if missing). One that already holds files is
    /// refused unless --force, or unless --resume continues this folder's own run.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace the earlier run in --out: its run files (model.json, checkpoint,
    /// metrics.jsonl, best-model.json, best.json, init.json) are removed before this run
    /// starts.
    #[arg(long)]
    pub force: bool,
    /// Train the hard-max VIN baseline instead of SVIN.
    #[arg(long)]
    pub hard: bool,
    /// Architecture [default: gridworld for grid worlds, terrain for terrain].
    #[arg(long, value_parser = names::parser::<NetPreset>(NetPreset::NAMES))]
    pub net: Option<NetPreset>,
    /// Epochs to train (passes over the training demos) [default: 10].
    #[arg(long, conflicts_with = "steps")]
    pub epochs: Option<f64>,
    /// Optimizer steps to train (total, including resumed ones).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Adam learning rate [default: 0.005 grid world, 1e-4 terrain].
    #[arg(long)]
    pub lr: Option<f32>,
    /// Learning-rate schedule over the planned steps: `constant`, `cosine` (down
    /// to 1% of --lr at the last step) or `step` (x0.1 at half, x0.01 at three quarters).
    #[arg(
        long,
        value_parser = names::parser::<ScheduleKind>(ScheduleKind::NAMES),
        default_value = "constant"
    )]
    pub lr_schedule: ScheduleKind,
    /// Share of the training maps held out as the validation split that picks
    /// best-model.json (0 = none; every training demo is trained on).
    #[arg(long, default_value_t = ValidationSplit::DEFAULT.fraction)]
    pub val_fraction: f64,
    /// Seed of the choice of validation maps.
    #[arg(long, default_value_t = ValidationSplit::DEFAULT.seed)]
    pub val_seed: u64,
    /// Demonstrations per step.
    #[arg(long, default_value_t = 20)]
    pub batch: usize,
    /// Value-iteration updates [default: 64 grid world, 150 terrain].
    #[arg(long)]
    pub k: Option<usize>,
    /// Discount [default: 1].
    #[arg(long)]
    pub gamma: Option<f32>,
    /// Soft-update inverse temperature.
    #[arg(long, default_value_t = 1.0)]
    pub beta: f32,
    /// Seed of initialization and batch order.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Evaluate, log and checkpoint every N steps [default: once per epoch].
    #[arg(long)]
    pub eval_every: Option<u64>,
    /// Demos per split (validation, test, trained-on) used by periodic evaluations
    /// (the first N of each; 0 = all).
    #[arg(long, default_value_t = 1000)]
    pub eval_limit: usize,
    /// Resume from this checkpoint (its hyper-parameters win over the flags). The
    /// evaluation cadence is not stored in it: pass the run's own --eval-every and
    /// --eval-limit to keep its metrics log uniform.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Start from the reward-net weights of this float model (`model.json` or
    /// `best-model.json` of an earlier run, of the same net) instead of a random
    /// initialization: a warm start, for example an SVIN fine-tuned from a trained VIN.
    /// The VI settings come from this run's flags, the optimizer starts fresh.
    #[arg(long, conflicts_with = "resume")]
    pub init: Option<PathBuf>,
    /// Quantization-aware training: every step computes the loss and its gradient on the
    /// weights as export deploys them (per-output-channel int8, `export --scales
    /// max-abs`) and moves the float weights (straight-through). The saved models and the
    /// logged metrics are then those rounded weights, so export loses nothing to rounding
    /// (use `export --bias-correction 0`). Best as a short fine-tune: `--init` a trained
    /// model, a low `--lr`.
    #[arg(long)]
    pub qat: bool,
    /// Weight of the wall term: besides reproducing the demonstrations, the policy is
    /// trained to keep off impassable cells, at every cell next to one, using the
    /// training maps' true cost (every generated set has it). 0 = the paper's loss
    /// alone. An experiment: on our terrain, whose walls the layers hardly show, it
    /// cost accuracy and did not lift rollout success (lab/README.md, "Walls: a reward
    /// floor and a wall term").
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub wall_weight: f32,
    /// Worker threads [default: all cores]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress: neither the bar (on a terminal) nor the progress and evaluation lines
    /// (otherwise).
    #[arg(long)]
    pub quiet: bool,
}

/// Default hyper-parameters of a dataset kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KindDefaults {
    /// Architecture.
    pub net: NetPreset,
    /// VI updates.
    pub k: usize,
    /// Adam learning rate.
    pub lr: f32,
    /// Discount: 1 on both kinds, because the expert minimises undiscounted
    /// cost. Grid world: with gamma < 1 the discount breaks ties between
    /// equally long paths toward the one that puts its costly (diagonal) moves
    /// last, against an expert that takes them first, which costs accuracy on
    /// the tied labels. Terrain: the same 10-epoch SVIN run is ahead with gamma 1
    /// at every evaluation (lab/README.md, "Beta and gamma").
    pub gamma: f32,
}

/// Default hyper-parameters per dataset kind.
pub fn defaults(kind: DatasetKind) -> KindDefaults {
    match kind {
        DatasetKind::GridWorld => KindDefaults {
            net: NetPreset::Gridworld,
            k: 64,
            lr: 5e-3,
            gamma: 1.0,
        },
        DatasetKind::Terrain => KindDefaults {
            net: NetPreset::Terrain,
            k: 150,
            lr: 1e-4,
            gamma: 1.0,
        },
    }
}

/// Runs `svin-train train`.
pub fn run(args: Args) -> Result<()> {
    svin_host::threads::with_threads(args.threads, || run_inner(args))
}

fn run_inner(args: Args) -> Result<()> {
    let data = load_dataset(&args.dataset)?;
    // The folder is made only once the run has started, so that a refused --init or
    // --resume leaves nothing behind.
    let (mut trainer, wall0, warm) = start_trainer(&args, &data)?;
    prepare_out(&args)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating output folder {}", args.out.display()))?;
    match warm {
        Some(w) => w.save(&args.out)?,
        None if args.resume.is_none() => WarmStart::clear(&args.out)?,
        None => {}
    }
    let per_epoch = trainer.train_len().div_ceil(trainer.config.batch) as u64;
    let total = total_steps(&args, trainer.train_len(), trainer.config.batch)?;
    let eval_every = args.eval_every.unwrap_or(per_epoch).max(1);
    let mut log = RunLog::open(
        &args.out,
        &data,
        &trainer,
        args.eval_limit,
        args.resume.is_some(),
    )?;
    let start = Instant::now();
    let wall = |s: &Instant| wall0 + s.elapsed().as_secs_f64();
    let progress = Progress::starting_at("train: step", trainer.step, total, args.quiet);
    let evaluating = |step: u64| {
        format!("evaluating at step {step} (validation, test and trained-on demos) ...")
    };
    if args.resume.is_none() {
        progress.during(&evaluating(trainer.step), || {
            log.evaluate(&trainer, wall(&start))
        })?;
        progress.println(progress_line(&log));
    }
    let mut ema = f64::NAN;
    while trainer.step < total {
        let l = trainer.train_step(&data)?;
        ensure!(
            l.is_finite(),
            "training diverged at step {} (loss {l})",
            trainer.step
        );
        ema = if ema.is_nan() {
            l
        } else {
            0.98 * ema + 0.02 * l
        };
        progress.set_message(format!("loss {ema:.4}"));
        progress.inc(1);
        if trainer.step % eval_every == 0 || trainer.step == total {
            progress.during(&evaluating(trainer.step), || {
                log.evaluate(&trainer, wall(&start))
            })?;
            progress.println(progress_line(&log));
        }
    }
    progress.finish();
    eprintln!(
        "trained {} steps ({:.2} epochs); wrote {}",
        trainer.step,
        trainer.epoch(),
        args.out.display()
    );
    if let Some((step, acc)) = log.best() {
        eprintln!(
            "best validation accuracy {acc:.4} at step {step}: {}",
            args.out.join(super::train_log::BEST_MODEL_FILE).display()
        );
    }
    Ok(())
}

/// One line per evaluation: validation and test metrics.
fn progress_line(log: &RunLog) -> String {
    let mut s = String::new();
    for split in ["val", "test"] {
        if let Some(l) = log.last(split) {
            if s.is_empty() {
                s = format!("step {} epoch {:.2}:", l.step, l.epoch);
            }
            s += &format!(
                " {split} loss {:.4} acc {:.4} tie-acc {:.4} success {:.4};",
                l.loss, l.accuracy, l.tie_aware_accuracy, l.rollout_success
            );
        }
    }
    s
}

/// A new run from the command line, or the run of `--resume`, with the wall-clock
/// seconds already spent and, for a new run with `--init`, its warm start (for
/// `init.json`).
fn start_trainer(args: &Args, data: &Dataset) -> Result<(Trainer, f64, Option<WarmStart>)> {
    Ok(match &args.resume {
        Some(p) => {
            let ck = Checkpoint::load(p)?;
            let w = ck.wall_s;
            let t =
                Trainer::resume(ck, data).with_context(|| format!("resuming {}", p.display()))?;
            (t, w, None)
        }
        None => {
            let d = defaults(data.meta.kind);
            let validation = ValidationSplit {
                fraction: args.val_fraction,
                seed: args.val_seed,
            };
            let (train_idx, _) = validation.carve(&data.train);
            let steps = total_steps(args, train_idx.len(), args.batch)?;
            let config = TrainConfig {
                net: args.net.unwrap_or(d.net),
                lr: args.lr.unwrap_or(d.lr),
                batch: args.batch,
                k: args.k.unwrap_or(d.k),
                gamma: args.gamma.unwrap_or(d.gamma),
                beta: args.beta,
                hard: args.hard,
                seed: args.seed,
                schedule: LrSchedule::new(args.lr_schedule, steps),
                validation,
                qat: args.qat,
                wall_weight: args.wall_weight,
            };
            let mut t = Trainer::new(config, data)
                .with_context(|| format!("dataset {}", args.dataset.display()))?;
            let warm = match &args.init {
                Some(p) => {
                    let (init, crc) = load_float_model_with_crc(p)?;
                    t.init_weights_from(&init)
                        .with_context(|| format!("--init {}", p.display()))?;
                    Some(WarmStart::of(p, crc, &init))
                }
                None => None,
            };
            (t, 0.0, warm)
        }
    })
}

/// Steps to run in total: `--steps`, or `--epochs` (default 10) of `train_len`
/// training demos in batches of `batch`.
fn total_steps(args: &Args, train_len: usize, batch: usize) -> Result<u64> {
    Ok(match (args.steps, args.epochs) {
        (Some(s), _) => s,
        (None, e) => {
            let e = e.unwrap_or(10.0);
            ensure!(e.is_finite() && e >= 0.0, "--epochs must be >= 0");
            (e * train_len as f64 / batch.max(1) as f64).ceil() as u64
        }
    })
}

/// The files of a run folder that `--force` removes before a new run.
const RUN_FILES: [&str; 6] = [
    "model.json",
    "checkpoint",
    "metrics.jsonl",
    BEST_MODEL_FILE,
    BEST_LINE_FILE,
    INIT_FILE,
];

/// Whether `--resume` continues the run of the `--out` folder itself.
fn resumes_own_run(args: &Args) -> bool {
    let Some(ck) = &args.resume else {
        return false;
    };
    let parent = match ck.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    matches!(
        (parent.canonicalize(), args.out.canonicalize()),
        (Ok(a), Ok(b)) if a == b
    )
}

/// Refuses an `--out` folder that holds files unless `--force` or it is the resumed run's;
/// with `--force`, removes the earlier run's files.
fn prepare_out(args: &Args) -> Result<()> {
    if resumes_own_run(args) {
        return Ok(());
    }
    outputs::check_new_dir(&args.out, "--out", "earlier files", args.force)?;
    if args.force {
        for f in RUN_FILES {
            let p = args.out.join(f);
            match std::fs::remove_file(&p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(e).with_context(|| format!("removing {}", p.display()))
                }
                _ => {}
            }
        }
    }
    Ok(())
}
