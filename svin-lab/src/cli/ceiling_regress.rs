//! Ceiling (b) of `svin-lab ceiling`: runs the supervised cost regression
//! ([`crate::regress`]) on the training maps with progress and a logged
//! MSE curve, and predicts the cost of the maps the scored demos use.

use crate::regress::{CostRegressor, RegressConfig};
use anyhow::{ensure, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;
use svin_host::progress::Progress;
use svin_nn::net::presets::NetPreset;
use svin_train::cli::names;
use svin_worlds::{Dataset, Demo};

/// The regression options of `svin-lab ceiling`.
#[derive(clap::Args, Debug)]
pub struct RegressArgs {
    /// Ceiling (b): Adam steps of the supervised regression of the terrain net
    /// (`--regress-net`) from the visible layers to ln(true cost) on every training map,
    /// before the split is scored with the regressed cost (0 = skip (b)). The default
    /// takes about 2.5 minutes of one idle core on 64x64 tiles (48 ms per step of 8 maps).
    #[arg(long, default_value_t = 3000)]
    pub regress_steps: u64,
    /// Training maps per regression step.
    #[arg(long, default_value_t = 8)]
    pub regress_batch: usize,
    /// The reward-net architecture regressed: ceiling (b) for a net of that size.
    #[arg(
        long,
        value_parser = names::parser::<NetPreset>(NetPreset::NAMES),
        default_value = "terrain"
    )]
    pub regress_net: NetPreset,
    /// Base Adam learning rate of the regression (cosine decay to 1% of it over the steps).
    #[arg(long, default_value_t = 3e-3)]
    pub regress_lr: f32,
    /// The cost impassable cells are regressed to (target ln(min(cost, cap))), which is
    /// also the largest cost the planner is given. The default is just above the dearest
    /// passable terrain cell (~28: steep rocky sand).
    #[arg(long, default_value_t = 30.0)]
    pub regress_cap: f32,
    /// Log the regression's training MSE (ln cost, mean over the last N steps' batches)
    /// every N steps (0 = never).
    #[arg(long, default_value_t = 100)]
    pub regress_log_every: u64,
    /// Seed of the regression's initial weights and batch order; the same seed gives the
    /// same weights whatever --threads.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// No progress (the regression's MSE lines are still printed).
    #[arg(long)]
    pub quiet: bool,
}

impl RegressArgs {
    /// Checks the options; the message names the bad one.
    pub fn validate(&self) -> Result<()> {
        ensure!(self.regress_batch >= 1, "--regress-batch must be >= 1");
        let lr = self.regress_lr;
        ensure!(
            lr.is_finite() && lr > 0.0,
            "--regress-lr must be positive, got {lr}"
        );
        let cap = self.regress_cap;
        ensure!(
            cap.is_finite() && cap > 1.0,
            "--regress-cap must be a finite cost > 1 (every cost is >= 1), got {cap}"
        );
        Ok(())
    }

    fn config(&self) -> RegressConfig {
        RegressConfig {
            steps: self.regress_steps,
            batch: self.regress_batch,
            lr: self.regress_lr,
            cap: self.regress_cap,
            seed: self.seed,
            net: self.regress_net,
        }
    }
}

/// The training MSE (ln cost) over the `every` steps before `step`.
#[derive(Serialize, Debug, Clone, Copy)]
pub struct CurvePoint {
    /// Steps done.
    pub step: u64,
    /// Mean batch MSE of those steps (each batch's before its update).
    pub train_mse: f64,
}

/// How the regression of ceiling (b) went.
#[derive(Serialize, Debug, Clone)]
pub struct RegressReport {
    /// Adam steps.
    pub steps: u64,
    /// Maps per step.
    pub batch: usize,
    /// Base learning rate (cosine).
    pub lr: f32,
    /// Impassable cells' regression cost.
    pub cap: f32,
    /// Seed.
    pub seed: u64,
    /// Training maps regressed on.
    pub train_maps: usize,
    /// Wall-clock seconds of the training.
    pub wall_s: f64,
    /// MSE (ln cost) of the first batch, before any update.
    pub initial_mse: f64,
    /// The logged curve.
    pub curve: Vec<CurvePoint>,
    /// MSE (ln cost) over every cell of the scored split's maps.
    pub split_mse: f64,
}

/// Trains the regression on `data`'s training maps; the report's `split_mse` is
/// still NaN (see [`predicted_costs`]).
pub fn train(args: &RegressArgs, data: &Dataset) -> Result<(CostRegressor, RegressReport)> {
    let mut r = CostRegressor::new(args.config(), data)?;
    let bar = Progress::new(
        "ceiling (b): regression step",
        args.regress_steps,
        args.quiet,
    );
    let say = |line: String| match bar.is_hidden() {
        true => eprintln!("{line}"),
        false => bar.println(line),
    };
    let start = Instant::now();
    let (mut initial, mut window, mut curve) = (f64::NAN, (0.0, 0u64), Vec::new());
    while r.step < args.regress_steps {
        let mse = r.train_step(data);
        ensure!(
            mse.is_finite(),
            "cost regression diverged at step {} (MSE {mse})",
            r.step
        );
        if r.step == 1 {
            initial = mse;
            say(format!("regress step 0: batch MSE (ln cost) {mse:.4}"));
        }
        window = (window.0 + mse, window.1 + 1);
        bar.set_message(format!("MSE {mse:.4}"));
        bar.inc(1);
        let every = args.regress_log_every;
        if every > 0 && (r.step % every == 0 || r.step == args.regress_steps) {
            let p = CurvePoint {
                step: r.step,
                train_mse: window.0 / window.1 as f64,
            };
            say(format!(
                "regress step {}: train MSE (ln cost) {:.4} over the last {} steps, {:.0} s",
                p.step,
                p.train_mse,
                window.1,
                start.elapsed().as_secs_f64()
            ));
            curve.push(p);
            window = (0.0, 0);
        }
    }
    bar.finish();
    let report = RegressReport {
        steps: r.step,
        batch: args.regress_batch,
        lr: args.regress_lr,
        cap: args.regress_cap,
        seed: args.seed,
        train_maps: r.train_maps(),
        wall_s: start.elapsed().as_secs_f64(),
        initial_mse: initial,
        curve,
        split_mse: f64::NAN,
    };
    Ok((r, report))
}

/// The regressed cost of every map that `demos` use (`None` for the others), and the
/// MSE (ln cost) over those maps.
pub fn predicted_costs(
    r: &CostRegressor,
    data: &Dataset,
    demos: &[Demo],
) -> (Vec<Option<Vec<f32>>>, f64) {
    let mut maps: Vec<usize> = demos.iter().map(|d| d.map).collect();
    maps.sort_unstable();
    maps.dedup();
    let preds: Vec<(Vec<f32>, f64)> = maps.par_iter().map(|&m| r.predict(data, m)).collect();
    let sse: Vec<f64> = preds.iter().map(|p| p.1).collect();
    let mse = r.mean_error(&sse);
    let mut out = vec![None; data.maps.len()];
    for (&m, (cost, _)) in maps.iter().zip(preds) {
        out[m] = Some(cost);
    }
    (out, mse)
}
