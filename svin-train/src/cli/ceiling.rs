//! `svin-train ceiling`: what a planner can reach on a terrain dataset's held-out split when
//! it knows more than a reward net can learn (issue 13): (a) the expert planner on the true
//! hidden cost (only ties keep it below 100%), (c) the generator's own cost formula fed with
//! only what the input layers show ([`visible_cost`]). The metrics are `eval`'s.

use super::eval::Split;
use crate::data::terrain::{visible_cost, TerrainParams};
use crate::data::{Dataset, DatasetKind};
use crate::io::load_dataset;
use crate::metrics::{evaluate_with, EvalResult, PlanOut, PlanRequest};
use crate::planner::CostGrid;
use anyhow::{ensure, Result};
use serde::Serialize;
use std::path::PathBuf;
use svin_core::model::MapChannel;

/// Options of `svin-train ceiling`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Terrain dataset file.
    #[arg(long)]
    pub dataset: PathBuf,
    /// Split to evaluate.
    #[arg(long, value_enum, default_value_t = Split::Test)]
    pub split: Split,
    /// Evaluate only the first N demos (0 = all).
    #[arg(long, default_value_t = 0)]
    pub limit: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Ceilings<'a> {
    dataset: String,
    demos: usize,
    true_cost: &'a EvalResult,
    visible_formula: &'a EvalResult,
}

/// Scores the exact planner on the cost map that `cost_of` gives for each request.
fn score(
    data: &Dataset,
    demos: &[crate::data::Demo],
    cost_of: impl Fn(&PlanRequest) -> Vec<f32> + Sync,
) -> Result<EvalResult> {
    let (h, w) = (data.meta.height, data.meta.width);
    let l = data.meta.step_weights;
    evaluate_with(data, demos, |req| {
        let cost = cost_of(&req);
        Ok(PlanOut::policy_only(
            CostGrid::new(&cost, h, w, &l).optimal_policy(req.goal),
        ))
    })
}

/// Runs `svin-train ceiling`.
pub fn run(args: Args) -> Result<()> {
    let data = load_dataset(&args.dataset)?;
    let name = args.dataset.display().to_string();
    ensure!(
        data.meta.kind == DatasetKind::Terrain
            && data.meta.map_channels == [MapChannel::OrbitalImage, MapChannel::Elevation],
        "{name}: not a terrain dataset with the orbital image and elevation layers"
    );
    let demos = match args.split {
        Split::Test => &data.test,
        Split::Train => &data.train,
    };
    let demos = match args.limit {
        0 => &demos[..],
        n => &demos[..n.min(demos.len())],
    };
    let (h, w) = (data.meta.height, data.meta.width);
    let p = TerrainParams::default();
    let truth = score(&data, demos, |r| r.map.cost.clone())?;
    let visible = score(&data, demos, |r| visible_cost(&r.map.layers, h, w, &p))?;
    if args.json {
        let c = Ceilings {
            dataset: name,
            demos: demos.len(),
            true_cost: &truth,
            visible_formula: &visible,
        };
        println!("{}", serde_json::to_string(&c)?);
        return Ok(());
    }
    println!("{name}: {} demos ({:?} split)", demos.len(), args.split);
    println!(
        "planner                                  accuracy  tie-aware  rollout  cost ratio  failed: blocked/loop/impassable"
    );
    for (label, r) in [
        ("(a) expert on the true cost", &truth),
        ("(c) generator formula on visible layers", &visible),
    ] {
        let f = &r.rollout_failures;
        println!(
            "{label:<40} {:>7.2}%  {:>8.2}%  {:>6.1}%  {:>10.4}  {}/{}/{}",
            100.0 * r.accuracy,
            100.0 * r.tie_aware_accuracy,
            100.0 * r.rollout_success,
            r.cost_ratio,
            f.blocked,
            f.looped,
            f.impassable
        );
    }
    Ok(())
}
