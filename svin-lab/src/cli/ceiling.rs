//! `svin-lab ceiling`: what a planner can reach on a terrain dataset's held-out split when
//! it knows more than a reward net can learn, to tell how much of the gap between the
//! trained models and the expert is the net's and how much is the visible layers': (a) the expert planner on the true
//! hidden cost (only ties keep it below 100%), (b) the expert planner on the cost that the
//! terrain reward net regresses from the visible layers when trained on the true cost of
//! every training map ([`crate::regress`], [`super::ceiling_regress`]): what IRL could reach
//! with that net if it recovered the cost exactly, (c) the generator's own cost formula fed
//! with only what the input layers show ([`visible_cost`]), and, with `--mix-model`, (d) the
//! exact planner on a trained model's reward plus lambda times (b)'s cost
//! ([`super::ceiling_mix`]). The metrics are `eval`'s.

use super::ceiling_mix::{self, MixArgs, MixRow};
use super::ceiling_regress::{self, RegressArgs, RegressReport};
use anyhow::{ensure, Context, Result};
use serde::Serialize;
use std::path::PathBuf;
use svin_core::model::MapChannel;
use svin_metrics::{evaluate_with, EvalResult, PlanOut, PlanRequest};
use svin_train::cli::eval::DemoArgs;
use svin_worlds::dataset_file::load_dataset;
use svin_worlds::planner::CostGrid;
use svin_worlds::terrain::{visible_cost, TerrainParams};
use svin_worlds::{Dataset, DatasetKind};

/// Options of `svin-lab ceiling`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Terrain dataset file.
    #[arg(long)]
    pub dataset: PathBuf,
    /// The demonstrations to evaluate.
    #[command(flatten)]
    pub demos: DemoArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Ceiling (b)'s regression.
    #[command(flatten)]
    pub regress: RegressArgs,
    /// Ceiling (d): a trained model's reward mixed with (b)'s cost.
    #[command(flatten)]
    pub mix: MixArgs,
    /// Worker threads [default: all cores]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Serialize)]
struct Ceilings<'a> {
    dataset: String,
    demos: usize,
    true_cost: &'a EvalResult,
    /// `None` with `--regress-steps 0`.
    regressed_cost: Option<&'a EvalResult>,
    regression: Option<&'a RegressReport>,
    visible_formula: &'a EvalResult,
    /// `None` without `--mix-model`.
    mixed: Option<&'a [MixRow]>,
    /// What (d)'s second cost is: `(b)`, or the `--mix-partner` file.
    mix_partner: Option<String>,
}

/// Scores the exact planner on the cost map that `cost_of` gives for each request.
fn score(
    data: &Dataset,
    demos: &[svin_worlds::Demo],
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

/// Runs `svin-lab ceiling`.
pub fn run(args: Args) -> Result<()> {
    svin_host::threads::with_threads(args.threads, || run_inner(args))
}

/// Ceiling (b)'s result and report, and its cost of every map a scored demo uses.
type Regressed = (EvalResult, RegressReport, Vec<Option<Vec<f32>>>);

/// Ceiling (b): regression on the training maps, then the planner on its cost over `demos`.
fn regressed(
    args: &RegressArgs,
    name: &str,
    data: &Dataset,
    demos: &[svin_worlds::Demo],
) -> Result<Option<Regressed>> {
    if args.regress_steps == 0 {
        return Ok(None);
    }
    let (r, mut report) = ceiling_regress::train(args, data).with_context(|| name.to_string())?;
    let (costs, mse) = ceiling_regress::predicted_costs(&r, data, demos);
    report.split_mse = mse;
    let result = score(data, demos, |req| {
        costs[req.map_index]
            .clone()
            .expect("predicted for every scored map")
    })?;
    Ok(Some((result, report, costs)))
}

fn run_inner(args: Args) -> Result<()> {
    args.regress.validate()?;
    args.mix.validate(&args.regress)?;
    let data = load_dataset(&args.dataset)?;
    let name = args.dataset.display().to_string();
    ensure!(
        data.meta.kind == DatasetKind::Terrain
            && data.meta.map_channels == [MapChannel::OrbitalImage, MapChannel::Elevation],
        "{name}: not a terrain dataset with the orbital image and elevation layers"
    );
    let demos = args.demos.demos(&data)?;
    let demos = &demos[..];
    let (h, w) = (data.meta.height, data.meta.width);
    let p = TerrainParams::default();
    let truth = score(&data, demos, |r| r.map.cost.clone())?;
    let visible = score(&data, demos, |r| visible_cost(&r.map.layers, h, w, &p))?;
    let model_costs = ceiling_mix::model_costs(&args.mix, &data, demos)?;
    let reg = regressed(&args.regress, &name, &data, demos)?;
    let mixed = match &model_costs {
        Some((m, partner)) => {
            // Without a partner, MixArgs::validate made (b) run.
            let b = reg.as_ref().map(|r| &r.2);
            let second = |req: &PlanRequest| -> &[f32] {
                match partner {
                    Some(p) => p.of(req),
                    None => b
                        .and_then(|c| c[req.map_index].as_deref())
                        .expect("(b) ran and predicted every scored map"),
                }
            };
            Some(ceiling_mix::rows(&args.mix.mix_lambda, m, &second, |f| {
                score(&data, demos, f)
            })?)
        }
        None => None,
    };
    if args.json {
        let c = Ceilings {
            dataset: name,
            demos: demos.len(),
            true_cost: &truth,
            regressed_cost: reg.as_ref().map(|r| &r.0),
            regression: reg.as_ref().map(|r| &r.1),
            visible_formula: &visible,
            mixed: mixed.as_deref(),
            mix_partner: mixed.as_ref().map(|_| partner_name(&args.mix)),
        };
        println!("{}", serde_json::to_string(&c)?);
        return Ok(());
    }
    println!(
        "{name}: {} demos ({:?} split)",
        demos.len(),
        args.demos.split
    );
    if reg.is_some() {
        let net = args.regress.regress_net.name();
        println!("(b) regresses the `{net}` net");
    }
    println!(
        "planner                                  accuracy  tie-aware  rollout  cost ratio  failed: blocked/loop/impassable"
    );
    let mut rows: Vec<(String, &EvalResult)> = vec![("(a) expert on the true cost".into(), &truth)];
    if let Some((r, _, _)) = &reg {
        rows.push(("(b) terrain net regressed on true cost".into(), r));
    }
    rows.push(("(c) generator formula on visible layers".into(), &visible));
    let second = match &args.mix.mix_partner {
        Some(_) => "-R2",
        None => "(b)",
    };
    for m in mixed.iter().flatten() {
        rows.push((format!("(d) -R + {} x {second}", m.lambda), &m.result));
    }
    for (label, r) in rows {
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
    if let Some((_, rep, _)) = &reg {
        println!("{}", describe(rep));
    }
    if let Some(m) = &args.mix.mix_model {
        println!("(d): R of {}", m.display());
    }
    if let Some(p) = &args.mix.mix_partner {
        println!("(d): R2 of {}", p.display());
    }
    Ok(())
}

/// What ceiling (d)'s second cost is, for the JSON output.
fn partner_name(a: &MixArgs) -> String {
    a.mix_partner
        .as_ref()
        .map_or_else(|| "(b)".to_string(), |p| p.display().to_string())
}

/// One line on ceiling (b)'s regression run.
fn describe(r: &RegressReport) -> String {
    let last = r.curve.last().map_or(f64::NAN, |p| p.train_mse);
    format!(
        "(b): {} steps x {} of {} training maps, lr {} cosine, cap {}, seed {}, {:.0} s; \
         MSE of ln cost: first batch {:.4}, training at step {} {:.4}, scored split {:.4}",
        r.steps,
        r.batch,
        r.train_maps,
        r.lr,
        r.cap,
        r.seed,
        r.wall_s,
        r.initial_mse,
        r.curve.last().map_or(0, |p| p.step),
        last,
        r.split_mse
    )
}
