//! `svin-lab inspect`: how a float model's reward net uses its ReLUs on a dataset's maps
//! ([`crate::activity`]): per channel the share of cells where it is active, and the
//! spread of the reward. A net active everywhere is a linear filter (a training plateau);
//! a channel active nowhere is dead.

use crate::activity::net_activity;
use anyhow::{ensure, Result};
use std::path::PathBuf;
use svin_nn::float_model::load_float_model;
use svin_train::cli::eval::DemoArgs;
use svin_train::cli::export::held_out_sample;
use svin_worlds::dataset_file::load_dataset;

/// Options of `svin-lab inspect`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The float model whose reward net is inspected: `model.json` or `best-model.json`
    /// of a `svin-train train` run (an exported `.svin` is not read: its int8 weights
    /// are not the net's float activations).
    #[arg(long)]
    pub model: PathBuf,
    /// The dataset whose maps and goals are fed to the net (`.svds`, or a VIN `.npz`);
    /// its layers and grid must be the model's.
    #[arg(long)]
    pub dataset: PathBuf,
    /// The split (and for `val` its carve) whose maps and goals are fed to the net.
    #[command(flatten)]
    pub split: DemoArgs,
    /// Demonstrations inspected, evenly spaced over the split (after `--limit`; 0 = all).
    #[arg(long, default_value_t = 100)]
    pub demos: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `svin-lab inspect`.
pub fn run(args: Args) -> Result<()> {
    let path = &args.model;
    let m = load_float_model(path)?;
    let data = load_dataset(&args.dataset)?;
    ensure!(
        m.map_channels == data.meta.map_channels
            && (m.grid_height, m.grid_width) == (data.meta.height, data.meta.width),
        "{}: model inputs/grid do not match dataset {}",
        path.display(),
        args.dataset.display()
    );
    let split = args.split.demos(&data)?;
    let demos = held_out_sample(&split, (args.demos > 0).then_some(args.demos));
    let a = net_activity(&m, &data, &demos)?;
    if args.json {
        println!("{}", serde_json::to_string(&a)?);
        return Ok(());
    }
    println!(
        "{}: {} {} maps and goals x {} cells",
        path.display(),
        a.inputs,
        args.split.split.name(),
        a.cells
    );
    for l in &a.relu_layers {
        let shares: Vec<String> = l
            .active_share
            .iter()
            .map(|s| format!("{:.1}", 100.0 * s))
            .collect();
        let dead = l.active_share.iter().filter(|&&s| s == 0.0).count();
        let always = l.active_share.iter().filter(|&&s| s == 1.0).count();
        println!(
            "layer {} ReLU, % of cells active per channel: {} ({dead} dead, {always} always active)",
            l.layer,
            shares.join(" ")
        );
    }
    let r = &a.reward;
    println!(
        "reward: mean {:.4}, std {:.4}, min {:.4}, max {:.4}",
        r.mean, r.std, r.min, r.max
    );
    Ok(())
}
