//! `svin-train eval`: metrics of a model file on a dataset split.
//!
//! Float models (`model.json` from `train`) run the trainer's own forward
//! pass and VI. Exported `.svin` files (recognized by their magic) run
//! svin-core's f32 or Q16.16 backend ([`super::eval_model`]). Beside the
//! model, two planners without learning are scored on the same demos
//! ([`svin_metrics::baselines`]: straight line, exact planner on the slope
//! cost), with 95% intervals over demos ([`svin_metrics::bootstrap`]).

use super::eval_model::EvalModel;
use super::names;
use crate::selection::ValidationSplit;
use anyhow::{ensure, Context, Result};
use serde::Serialize;
use std::borrow::Cow;
use std::path::PathBuf;
use svin_host::deployed::Arithmetic;
use svin_metrics::baselines::{baselines, BaselineReport, Baselines};
use svin_metrics::bootstrap::{intervals, Intervals};
use svin_metrics::{EvalResult, TieBreakdown};
use svin_worlds::dataset_file::load_dataset;
use svin_worlds::{Dataset, Demo};

/// Which demonstrations to evaluate.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Held-out demonstrations.
    Test,
    /// Training demonstrations, those of the validation maps included.
    Train,
    /// The validation demonstrations `train` carves from the training maps
    /// (`--val-fraction`, `--val-seed`), on which it selects best-model.json: choose
    /// export settings here, so that the test split stays unseen.
    Val,
}

/// The demonstrations a command runs on: a split, its validation carve, a limit.
#[derive(clap::Args, Clone, Debug)]
pub struct DemoArgs {
    /// Split to run on.
    #[arg(long, value_enum, default_value_t = Split::Test)]
    pub split: Split,
    /// Only the first N demos of the split (0 = all).
    #[arg(long, default_value_t = 0)]
    pub limit: usize,
    /// `--split val`: the share of training maps held out, as given to `train`.
    #[arg(long, default_value_t = ValidationSplit::DEFAULT.fraction)]
    pub val_fraction: f64,
    /// `--split val`: the seed of the choice of validation maps, as given to `train`.
    #[arg(long, default_value_t = ValidationSplit::DEFAULT.seed)]
    pub val_seed: u64,
}

impl DemoArgs {
    /// The first `limit` demos (0 = all) of the split; `val` keeps the training demos'
    /// order, as the trainer's evaluations do.
    pub fn demos<'a>(&self, data: &'a Dataset) -> Result<Cow<'a, [Demo]>> {
        let len = |n: usize| {
            if self.limit == 0 {
                n
            } else {
                n.min(self.limit)
            }
        };
        Ok(match self.split {
            Split::Test => Cow::Borrowed(&data.test[..len(data.test.len())]),
            Split::Train => Cow::Borrowed(&data.train[..len(data.train.len())]),
            Split::Val => {
                ensure!(
                    self.val_fraction > 0.0 && self.val_fraction < 1.0,
                    "--val-fraction must be in (0, 1) for --split val (got {})",
                    self.val_fraction
                );
                let carve = ValidationSplit {
                    fraction: self.val_fraction,
                    seed: self.val_seed,
                };
                let (_, val) = carve.carve(&data.train);
                let val = &val[..len(val.len())];
                Cow::Owned(val.iter().map(|&i| data.train[i].clone()).collect())
            }
        })
    }
}

/// Options of `svin-train eval`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The model to score: a float model JSON (`model.json` or `best-model.json` of a
    /// `train` run), run by the trainer's own forward pass and value iteration, or an
    /// exported `.svin` file, run by svin-core (`--backend`).
    #[arg(long)]
    pub model: PathBuf,
    /// The dataset whose `--split` is scored (`.svds` from `gen`, or a VIN `.npz`); its
    /// maps' layers and grid must be the model's.
    #[arg(long)]
    pub dataset: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The demonstrations to evaluate.
    #[command(flatten)]
    pub demos: DemoArgs,
    /// svin-core arithmetic for a `.svin` model (ignored for a float model).
    #[arg(long, value_parser = names::parser::<Arithmetic>(Arithmetic::NAMES), default_value = "f32")]
    pub backend: Arithmetic,
}

#[derive(Serialize)]
struct Report<'a> {
    model: String,
    dataset: String,
    split: Split,
    backend: &'a str,
    demos: usize,
    #[serde(flatten)]
    result: &'a EvalResult,
    ci95: Intervals,
    baselines: &'a Baselines,
}

impl Split {
    /// The split's name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Split::Test => "test",
            Split::Train => "train",
            Split::Val => "val",
        }
    }
}

/// Runs `svin-train eval`.
pub fn run(args: Args) -> Result<()> {
    let model = EvalModel::load(&args.model, args.backend)?;
    let data = load_dataset(&args.dataset)?;
    let demos = args.demos.demos(&data)?;
    let backend = model.backend();
    let result = model
        .evaluate(&data, &demos)
        .with_context(|| format!("evaluating on {}", args.dataset.display()))?;
    let mut base = baselines(&data, &demos)
        .with_context(|| format!("baselines on {}", args.dataset.display()))?;
    base.straight_line.compare(&result.per_demo);
    if let Some(b) = base.slope_cost.as_mut() {
        b.compare(&result.per_demo);
    }
    if args.json {
        let rep = Report {
            model: args.model.display().to_string(),
            dataset: args.dataset.display().to_string(),
            split: args.demos.split,
            backend,
            demos: result.n,
            result: &result,
            ci95: intervals(&result.per_demo),
            baselines: &base,
        };
        println!("{}", serde_json::to_string(&rep)?);
    } else {
        println!("model               {}", args.model.display());
        println!(
            "dataset             {} ({:?} split, {} demos, {} states)",
            args.dataset.display(),
            args.demos.split,
            result.n,
            result.states
        );
        println!("backend             {backend}");
        println!("loss                {:.4}", result.loss);
        println!("accuracy            {:.4}", result.accuracy);
        println!("tie_aware_accuracy  {:.4}", result.tie_aware_accuracy);
        println!("rollout_success     {:.4}", result.rollout_success);
        let f = &result.rollout_failures;
        println!(
            "rollout_failures    blocked {}, loop {}, impassable {}",
            f.blocked, f.looped, f.impassable
        );
        println!("cost_ratio          {:.4}", result.cost_ratio);
        println!("mean_deviation_m    {:.2}", result.mean_deviation_m);
        print_ties(&result.ties);
        print_baseline("straight_line", &base.straight_line);
        if let Some(b) = &base.slope_cost {
            print_baseline("slope_cost", b);
        }
    }
    Ok(())
}

/// One baseline's line of the table.
fn print_baseline(name: &str, b: &BaselineReport) {
    println!(
        "baseline {name:<10} accuracy {:.4}, rollout_success {:.4}, mean_deviation_m {:.2}",
        b.accuracy, b.rollout_success, b.mean_deviation_m
    );
}

/// The tie analysis lines of the table (see [`svin_metrics::ties`]).
fn print_ties(t: &TieBreakdown) {
    println!(
        "tie_share           {:.4} ({} labels with more than one optimal action)",
        t.tie_share, t.tie_labels
    );
    println!("accuracy_on_ties    {:.4}", t.accuracy_on_ties);
    println!("accuracy_off_ties   {:.4}", t.accuracy_off_ties);
    println!(
        "move_accuracy       {:.4} (goal \"stay\" labels left out)",
        t.move_accuracy
    );
    println!(
        "exact_planner       {:.4} (on ties {:.4}): true cost, lowest index on ties",
        t.exact_planner_accuracy, t.exact_planner_accuracy_on_ties
    );
}
