//! `svin-lab drives-ceiling`: what stands between a cost-minimising planner and real
//! drives that are nearly straight, and by how much. On an 8-connected grid many king-move
//! paths have the same length; the planners' argmax with the lowest index on ties takes
//! one arbitrary interleaving of axis and diagonal moves, where a rasterised straight drive
//! takes the move nearest the goal's bearing. Measured here: (1) the tie structure of the
//! drives under a uniform and the slope cost, and the exact planner on the uniform cost
//! under both tie rules; (2) the best cost of the `1 + (slope / s)^p` family fitted on the
//! scored drives themselves (an optimistic bound on any DTM-slope cost); (3) learned
//! planners read out with the bearing tie-break among actions within `eps` of the best Q,
//! `eps` chosen per model on synthetic tiles before the drives are scored. Metrics are
//! `svin-train eval`'s, with its bootstrap intervals over drives.

use super::drives_ceiling_report::{print_table, Bars, ModelReport, Report, Row, Synthetic};
use crate::bearing::TieRule;
use crate::cached_plans::{plan_all, with_channels};
use crate::slope_fit::{score, tie_structure, DtmCost};
use anyhow::{ensure, Context, Result};
use std::path::PathBuf;
use svin_core::model::MapChannel;
use svin_host::deployed::Arithmetic;
use svin_host::route::DEFAULT_MAX_SLOPE_DEG;
use svin_metrics::baselines::baselines;
use svin_train::cli::eval_model::EvalModel;
use svin_worlds::dataset_file::load_dataset;
use svin_worlds::Dataset;

/// Options of `svin-lab drives-ceiling`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The drives (`svin-train gen drives`, with the elevation layer); every test demo
    /// is scored.
    #[arg(long)]
    pub drives: PathBuf,
    /// A learned planner to read out with the bearing tie-break (float model JSON or
    /// `.svin`, run as `svin-train eval` runs it, `.svin` on the f32 backend); repeat for
    /// several. Each is given only the layers it reads.
    #[arg(long = "model")]
    pub models: Vec<PathBuf>,
    /// Synthetic terrain tiles (`svin-train gen terrain`) on which each model's `eps` is
    /// chosen; required with --model.
    #[arg(long)]
    pub synthetic: Option<PathBuf>,
    /// The first N test demos of --synthetic choose `eps`.
    #[arg(long, default_value_t = 200)]
    pub synthetic_limit: usize,
    /// The `eps` grid (Q units), comma-separated: the chosen one is the largest whose
    /// synthetic accuracy is at most --max-drop below the model's own argmax.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,0.001,0.003,0.01,0.03,0.1,0.3,1"
    )]
    pub eps: Vec<f32>,
    /// Synthetic accuracy (share, 0.01 = 1 point) the bearing readout may cost.
    #[arg(long, default_value_t = 0.01)]
    pub max_drop: f64,
    /// The exact planner's tolerances (cost units, a flat axis step costing 1) of its
    /// bearing readout, comma-separated: moves within it of the optimum are candidates.
    #[arg(long, value_delimiter = ',', default_value = "0,0.03,0.1,0.3,1")]
    pub exact_eps: Vec<f32>,
    /// Slope scales (degrees) of the fitted cost family, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "5,10,15,20,25,30,35,40,60,80"
    )]
    pub slope_scales: Vec<f32>,
    /// Exponents of the fitted cost family, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4")]
    pub slope_exponents: Vec<f32>,
    /// Steepest passable slope of the family (degrees).
    #[arg(long, default_value_t = DEFAULT_MAX_SLOPE_DEG)]
    pub max_slope: f32,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Worker threads [default: all cores]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

impl Args {
    fn validate(&self) -> Result<()> {
        ensure!(
            self.models.is_empty() || self.synthetic.is_some(),
            "--model needs --synthetic (the tiles that choose eps)"
        );
        for (name, v) in [("--eps", &self.eps), ("--exact-eps", &self.exact_eps)] {
            ensure!(!v.is_empty(), "{name} needs at least one value");
            ensure!(
                v.iter().all(|e| e.is_finite() && *e >= 0.0),
                "{name} values must be finite and >= 0"
            );
        }
        ensure!(
            (0.0..1.0).contains(&self.max_drop),
            "--max-drop must be in [0, 1) (got {})",
            self.max_drop
        );
        ensure!(
            self.slope_scales.iter().all(|s| s.is_finite() && *s > 0.0)
                && self
                    .slope_exponents
                    .iter()
                    .all(|p| p.is_finite() && *p > 0.0),
            "--slope-scales and --slope-exponents must be finite and > 0"
        );
        ensure!(
            self.max_slope > 0.0 && self.max_slope <= 90.0,
            "--max-slope must be in (0, 90] degrees (got {})",
            self.max_slope
        );
        ensure!(self.synthetic_limit > 0, "--synthetic-limit must be > 0");
        Ok(())
    }
}

/// Runs `svin-lab drives-ceiling`.
pub fn run(args: Args) -> Result<()> {
    args.validate()?;
    svin_host::threads::with_threads(args.threads, || run_inner(&args))
}

fn run_inner(args: &Args) -> Result<()> {
    let name = args.drives.display().to_string();
    let data = load_dataset(&args.drives)?;
    ensure!(
        data.meta.map_channels.contains(&MapChannel::Elevation),
        "{name}: the drives have no elevation layer"
    );
    let demos = &data.test[..];
    ensure!(!demos.is_empty(), "{name}: no test demos to score");
    let base = baselines(&data, demos).with_context(|| format!("baselines on {name}"))?;
    let slope_base = base.slope_cost.as_ref().context("slope cost baseline")?;
    let bars = Bars {
        line: &base.straight_line.per_demo,
        slope: &slope_base.per_demo,
    };
    let straight = Row::new("straight line", bars.line, None);
    let slope_row = Row::new(
        "slope cost baseline (exact, lowest index)",
        bars.slope,
        Some(bars),
    );
    let slope_cost = DtmCost::Slope {
        scale_deg: svin_host::route::SLOPE_COST_SCALE_DEG,
        exponent: 2.0,
        max_slope_deg: DEFAULT_MAX_SLOPE_DEG,
    };
    let ties_uniform = tie_structure(&data, demos, DtmCost::Uniform)?;
    let ties_slope = tie_structure(&data, demos, slope_cost)?;
    let mut costs = vec![DtmCost::Uniform];
    for &p in &args.slope_exponents {
        for &s in &args.slope_scales {
            costs.push(DtmCost::Slope {
                scale_deg: s,
                exponent: p,
                max_slope_deg: args.max_slope,
            });
        }
    }
    let mut rules = vec![TieRule::Lowest];
    rules.extend(args.exact_eps.iter().map(|&eps| TieRule::Bearing { eps }));
    let mut exact = Vec::new();
    for &cost in &costs {
        for &rule in &rules {
            let r = score(&data, demos, cost, rule)?;
            let label = format!("exact, {}, {}", cost.label(), rule.label());
            exact.push(Row::new(label, &r.per_demo, Some(bars)).with_cost(cost, rule));
        }
    }
    let mut models = Vec::new();
    if let Some(syn_path) = &args.synthetic {
        let syn_name = syn_path.display().to_string();
        let syn = load_dataset(syn_path)?;
        ensure!(
            !syn.test.is_empty(),
            "{syn_name}: no test demos to choose eps on"
        );
        for m in &args.models {
            models.push(model_report(
                args,
                m,
                (&data, &name),
                (&syn, &syn_name),
                bars,
            )?);
        }
    }
    let ties = (ties_uniform, ties_slope);
    let report = Report::new(name, straight, slope_row, ties, exact, models);
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_table(&report);
    }
    Ok(())
}

/// One model: `eps` chosen on the synthetic tiles, then the drives under its own argmax,
/// the chosen readout, and (reported as an in-sample bound only) every `eps` of the grid.
fn model_report(
    args: &Args,
    path: &std::path::Path,
    (drives, drives_name): (&Dataset, &str),
    (syn, syn_name): (&Dataset, &str),
    bars: Bars,
) -> Result<ModelReport> {
    let model = EvalModel::load(path, Arithmetic::F32)?;
    let channels = model.channels()?;
    let label = path.display().to_string();
    let syn = with_channels(syn, &channels, syn_name)?;
    let syn_demos = &syn.test[..args.synthetic_limit.min(syn.test.len())];
    let plans = plan_all(&model, &syn, syn_demos, "synthetic: plan", args.quiet)?;
    let own_syn = plans.evaluate(&syn, syn_demos, TieRule::Lowest)?.accuracy;
    let mut curve = Vec::new();
    for &eps in &args.eps {
        let acc = plans
            .evaluate(&syn, syn_demos, TieRule::Bearing { eps })?
            .accuracy;
        curve.push((eps, acc));
    }
    drop(plans);
    let chosen = curve
        .iter()
        .filter(|(_, acc)| *acc >= own_syn - args.max_drop)
        .map(|&(eps, _)| eps)
        .fold(None, |m: Option<f32>, e| Some(m.map_or(e, |m| m.max(e))));
    let drv = with_channels(drives, &channels, drives_name)?;
    let demos = &drv.test[..];
    let plans = plan_all(&model, &drv, demos, "drives: plan", args.quiet)?;
    let own = plans.evaluate(&drv, demos, TieRule::Lowest)?;
    let own_row = Row::new(format!("{label}, own argmax"), &own.per_demo, Some(bars));
    let bearing_row = match chosen {
        Some(eps) => {
            let rule = TieRule::Bearing { eps };
            let r = plans.evaluate(&drv, demos, rule)?;
            Some(Row::new(
                format!("{label}, {}", rule.label()),
                &r.per_demo,
                Some(bars),
            ))
        }
        None => None,
    };
    let mut in_sample = Vec::new();
    for &eps in &args.eps {
        let rule = TieRule::Bearing { eps };
        let r = plans.evaluate(&drv, demos, rule)?;
        in_sample.push(Row::new(
            format!("{label}, {}", rule.label()),
            &r.per_demo,
            Some(bars),
        ));
    }
    Ok(ModelReport {
        model: label,
        backend: model.backend(),
        synthetic: Synthetic {
            dataset: syn_name.to_string(),
            demos: syn_demos.len(),
            own_accuracy: own_syn,
            eps_accuracy: curve,
            max_drop: args.max_drop,
            chosen_eps: chosen,
        },
        own: own_row,
        bearing: bearing_row,
        drives_every_eps: in_sample,
    })
}
