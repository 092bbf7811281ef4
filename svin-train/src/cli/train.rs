//! `svin-train train`: fits a reward net to a dataset's training demos.
//!
//! Writes into `--out`: `model.json` (the [`crate::model::FloatModel`] as
//! JSON), `checkpoint` (see [`crate::io::Checkpoint`]) and
//! `metrics.jsonl`, one JSON object per split at every evaluation:
//! `{"step","epoch","split":"test"|"train","loss","accuracy",
//! "tie_aware_accuracy","rollout_success","cost_ratio","wall_s"}`.
//! All three are rewritten atomically at every evaluation (every
//! `--eval-every` steps, at step 0 of a fresh run and at the end).

use crate::data::{Dataset, DatasetKind};
use crate::io::load_dataset;
use crate::io::{save_float_model, Checkpoint};
use crate::metrics::{evaluate_float, EvalResult};
use crate::nn::presets::NetPreset;
use crate::train::{TrainConfig, Trainer};
use anyhow::{ensure, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `svin-train train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset file (ours, or a VIN `.npz`).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Train the hard-max VIN baseline instead of SVIN.
    #[arg(long)]
    pub hard: bool,
    /// Architecture [default: gridworld for grid worlds, terrain for terrain].
    #[arg(long, value_enum)]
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
    /// Demonstrations per step.
    #[arg(long, default_value_t = 20)]
    pub batch: usize,
    /// Value-iteration updates [default: 64 grid world, 150 terrain].
    #[arg(long)]
    pub k: Option<usize>,
    /// Discount.
    #[arg(long, default_value_t = 0.98)]
    pub gamma: f32,
    /// Soft-update inverse temperature.
    #[arg(long, default_value_t = 1.0)]
    pub beta: f32,
    /// Seed of initialization and batch order.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Evaluate, log and checkpoint every N steps [default: once per epoch].
    #[arg(long)]
    pub eval_every: Option<u64>,
    /// Demos per split used by periodic evaluations (the first N of each; 0 = all).
    #[arg(long, default_value_t = 1000)]
    pub eval_limit: usize,
    /// Resume from this checkpoint (its hyper-parameters win over the flags).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Worker threads [default: all cores]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// One line of `metrics.jsonl`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct MetricsLine {
    /// Optimizer steps taken.
    pub step: u64,
    /// Epochs done (fractional).
    pub epoch: f64,
    /// "test" or "train".
    pub split: String,
    /// Mean Eq. 7 loss.
    pub loss: f64,
    /// Paper accuracy.
    pub accuracy: f64,
    /// Tie-aware accuracy.
    pub tie_aware_accuracy: f64,
    /// Rollout success rate.
    pub rollout_success: f64,
    /// Mean cost ratio over successful rollouts (null if none).
    pub cost_ratio: Option<f64>,
    /// Accuracy on labels where the expert had several optimal actions.
    #[serde(default)]
    pub accuracy_on_ties: Option<f64>,
    /// Accuracy on the other labels.
    #[serde(default)]
    pub accuracy_off_ties: Option<f64>,
    /// Share of labels with several optimal actions.
    #[serde(default)]
    pub tie_share: Option<f64>,
    /// Wall-clock seconds since the run started (resumes included).
    pub wall_s: f64,
}

impl MetricsLine {
    fn new(step: u64, epoch: f64, split: &str, e: &EvalResult, wall_s: f64) -> Self {
        MetricsLine {
            step,
            epoch,
            split: split.into(),
            loss: e.loss,
            accuracy: e.accuracy,
            tie_aware_accuracy: e.tie_aware_accuracy,
            rollout_success: e.rollout_success,
            cost_ratio: finite(e.cost_ratio),
            accuracy_on_ties: finite(e.ties.accuracy_on_ties),
            accuracy_off_ties: finite(e.ties.accuracy_off_ties),
            tie_share: finite(e.ties.tie_share),
            wall_s,
        }
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn first_n<T>(v: &[T], n: usize) -> &[T] {
    if n == 0 {
        v
    } else {
        &v[..n.min(v.len())]
    }
}

/// Default hyper-parameters per dataset kind: (net, k, lr).
pub fn defaults(kind: DatasetKind) -> (NetPreset, usize, f32) {
    match kind {
        DatasetKind::GridWorld => (NetPreset::Gridworld, 64, 5e-3),
        DatasetKind::Terrain => (NetPreset::Terrain, 150, 1e-4),
    }
}

/// Runs `svin-train train`.
pub fn run(args: Args) -> Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("starting worker threads")?;
    pool.install(|| run_inner(args))
}

fn run_inner(args: Args) -> Result<()> {
    let data = load_dataset(&args.dataset)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating output folder {}", args.out.display()))?;
    let (mut trainer, wall0) = start_trainer(&args, &data)?;
    let per_epoch = trainer.train_len().div_ceil(trainer.config.batch) as u64;
    let total = total_steps(&args, &trainer)?;
    let eval_every = args.eval_every.unwrap_or(per_epoch).max(1);
    let metrics_path = args.out.join("metrics.jsonl");
    let mut lines = if args.resume.is_some() {
        read_metrics(&metrics_path, trainer.step)?
    } else {
        Vec::new()
    };
    let start = Instant::now();
    let wall = |s: &Instant| wall0 + s.elapsed().as_secs_f64();
    let log = |t: &Trainer, lines: &mut Vec<MetricsLine>, wall_s: f64| -> Result<()> {
        let model = t.model();
        for (split, demos) in [("test", &data.test), ("train", &data.train)] {
            let demos = first_n(demos, args.eval_limit);
            if demos.is_empty() {
                continue;
            }
            let e = evaluate_float(&model, &data, demos)?;
            lines.push(MetricsLine::new(t.step, t.epoch(), split, &e, wall_s));
        }
        write_metrics(&metrics_path, lines)?;
        save_float_model(&args.out.join("model.json"), &model)?;
        t.checkpoint(wall_s).save(&args.out.join("checkpoint"))
    };
    if args.resume.is_none() {
        log(&trainer, &mut lines, wall(&start))?;
    }
    let bar = progress_bar(args.quiet, total.saturating_sub(trainer.step));
    let mut ema = f64::NAN;
    while trainer.step < total {
        let l = trainer.train_step(&data);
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
        bar.set_message(format!("loss {ema:.4}"));
        bar.inc(1);
        if trainer.step % eval_every == 0 || trainer.step == total {
            log(&trainer, &mut lines, wall(&start))?;
            if let Some(last) = lines.iter().rev().find(|l| l.split == "test") {
                bar.println(format!(
                    "step {} epoch {:.2}: test loss {:.4} acc {:.4} tie-acc {:.4} success {:.4}",
                    last.step,
                    last.epoch,
                    last.loss,
                    last.accuracy,
                    last.tie_aware_accuracy,
                    last.rollout_success
                ));
            }
        }
    }
    bar.finish_and_clear();
    eprintln!(
        "trained {} steps ({:.2} epochs); wrote {}",
        trainer.step,
        trainer.epoch(),
        args.out.display()
    );
    Ok(())
}

/// A new run from the command line, or the run of `--resume`, with the wall-clock
/// seconds already spent.
fn start_trainer(args: &Args, data: &Dataset) -> Result<(Trainer, f64)> {
    Ok(match &args.resume {
        Some(p) => {
            let ck = Checkpoint::load(p)?;
            let w = ck.wall_s;
            let t =
                Trainer::resume(ck, data).with_context(|| format!("resuming {}", p.display()))?;
            (t, w)
        }
        None => {
            let (net, k, lr) = defaults(data.meta.kind);
            let config = TrainConfig {
                net: args.net.unwrap_or(net),
                lr: args.lr.unwrap_or(lr),
                batch: args.batch,
                k: args.k.unwrap_or(k),
                gamma: args.gamma,
                beta: args.beta,
                hard: args.hard,
                seed: args.seed,
            };
            let t = Trainer::new(config, data)
                .with_context(|| format!("dataset {}", args.dataset.display()))?;
            (t, 0.0)
        }
    })
}

/// Steps to run in total: `--steps`, or `--epochs` (default 10) of training demos.
fn total_steps(args: &Args, trainer: &Trainer) -> Result<u64> {
    Ok(match (args.steps, args.epochs) {
        (Some(s), _) => s,
        (None, e) => {
            let e = e.unwrap_or(10.0);
            ensure!(e.is_finite() && e >= 0.0, "--epochs must be >= 0");
            (e * trainer.train_len() as f64 / trainer.config.batch as f64).ceil() as u64
        }
    })
}

/// The step progress bar (hidden with `--quiet`).
fn progress_bar(quiet: bool, steps: u64) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(steps)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps, ETA {eta} {msg}",
        )
        .expect("valid template"),
    );
    bar
}

fn read_metrics(path: &Path, upto: u64) -> Result<Vec<MetricsLine>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let mut out = Vec::new();
    for (i, l) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let m: MetricsLine = serde_json::from_str(l).with_context(|| {
            format!("{}: line {} is not a metrics record", path.display(), i + 1)
        })?;
        if m.step <= upto {
            out.push(m);
        }
    }
    Ok(out)
}

fn write_metrics(path: &Path, lines: &[MetricsLine]) -> Result<()> {
    let mut s = String::new();
    for l in lines {
        s.push_str(&serde_json::to_string(l).context("encoding metrics")?);
        s.push('\n');
    }
    crate::io::atomic_write_bytes(path, s.as_bytes())
}
