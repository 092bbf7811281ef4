//! Ceiling (d) of `svin-lab ceiling` (`--mix-model`): the exact planner on a
//! trained model's reward turned into a cost, plus lambda times a second cost,
//! for each lambda given. The second cost is ceiling (b)'s regressed cost, or,
//! with `--mix-partner`, a second trained model's reward turned into a cost.
//!
//! Against (b), it asks whether what the supervised regression knows and the
//! IRL reward misses (where the hidden walls are) can be added to the reward
//! without losing what IRL knows and the regression does not (which of
//! near-equal routes the expert takes). Its rows trace the frontier of the two
//! together, from the model's own reward (lambda 0) towards (b) alone (lambda
//! large). Against a partner model trained on the same demonstrations, it is
//! the control: how much of a gain two nets give by averaging out each other's
//! errors alone. A reward R becomes the cost `max(-R, MIN_COST)`: rewards above
//! `-MIN_COST` (a few cells next to the goal) are clamped so that the exact
//! planner's costs stay positive.

use super::ceiling_regress::RegressArgs;
use anyhow::{ensure, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use svin_host::deployed::Arithmetic;
use svin_metrics::{request, EvalResult, PlanRequest};
use svin_train::cli::eval_model::EvalModel;
use svin_worlds::{Dataset, Demo};

/// The smallest cost the model's reward is turned into.
pub const MIN_COST: f32 = 1e-3;

/// The options of ceiling (d).
#[derive(clap::Args, Debug)]
pub struct MixArgs {
    /// Ceiling (d): a trained model (float model JSON, or an exported .svin run on
    /// svin-core's f32 backend). The exact planner runs on max(-R, 0.001) + lambda times
    /// (b)'s regressed cost (or --mix-partner's), for each --mix-lambda; needs (b)
    /// (--regress-steps > 0) unless a partner is given. The
    /// model plans once per scored map and goal, and its cost maps are held in memory
    /// (16 KiB each on 64x64 tiles: 88 MB for terrain.svds's 5400 test demos).
    #[arg(long)]
    pub mix_model: Option<PathBuf>,
    /// Ceiling (d) against a second trained model instead of (b): the second cost is
    /// its max(-R, 0.001), and (b) need not run.
    #[arg(long, requires = "mix_model")]
    pub mix_partner: Option<PathBuf>,
    /// Ceiling (d)'s weights lambda of the second cost, comma-separated (0 = the
    /// model's own reward under the exact planner).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 0.3, 1.0, 3.0, 10.0])]
    pub mix_lambda: Vec<f32>,
}

impl MixArgs {
    /// Checks the options against (b)'s; the message names the bad one.
    pub fn validate(&self, regress: &RegressArgs) -> Result<()> {
        if self.mix_model.is_none() {
            return Ok(());
        }
        ensure!(
            regress.regress_steps > 0 || self.mix_partner.is_some(),
            "--mix-model needs ceiling (b) (--regress-steps must be > 0) or --mix-partner"
        );
        ensure!(!self.mix_lambda.is_empty(), "--mix-lambda: no value given");
        for &l in &self.mix_lambda {
            ensure!(
                l.is_finite() && l >= 0.0,
                "--mix-lambda values must be finite and >= 0, got {l}"
            );
        }
        Ok(())
    }
}

/// One row of ceiling (d).
#[derive(Serialize, Debug, Clone)]
pub struct MixRow {
    /// The weight of the second cost.
    pub lambda: f32,
    /// The exact planner's metrics on the mixed cost.
    pub result: EvalResult,
}

/// What a model's cost map depends on: the map and the goal.
type Key = (usize, (usize, usize));

fn key(req: &PlanRequest) -> Key {
    (req.map_index, req.goal)
}

/// A model's cost `max(-R, MIN_COST)` for every map and goal of the scored demos.
pub struct ModelCosts(HashMap<Key, Vec<f32>>);

impl ModelCosts {
    /// The cost map of one request (one of the scored demos').
    pub fn of(&self, req: &PlanRequest) -> &[f32] {
        &self.0[&key(req)]
    }
}

/// `--mix-model`'s and `--mix-partner`'s costs, planned for every demo before (b)'s
/// regression runs, so that a bad model file is reported at once; `None` without
/// `--mix-model`.
pub fn model_costs(
    args: &MixArgs,
    data: &Dataset,
    demos: &[Demo],
) -> Result<Option<(ModelCosts, Option<ModelCosts>)>> {
    let Some(path) = &args.mix_model else {
        return Ok(None);
    };
    let partner = match &args.mix_partner {
        Some(p) => Some(costs_of(p, data, demos)?),
        None => None,
    };
    Ok(Some((costs_of(path, data, demos)?, partner)))
}

/// The model at `path`, planned for every map and goal of `demos`.
fn costs_of(path: &Path, data: &Dataset, demos: &[Demo]) -> Result<ModelCosts> {
    let model = EvalModel::load(path, Arithmetic::F32)?;
    let mut reqs: Vec<PlanRequest> = demos.iter().map(|d| request(data, d)).collect();
    reqs.sort_unstable_by_key(key);
    reqs.dedup_by_key(|r| key(r));
    let costs = reqs
        .par_iter()
        .map(|&req| {
            let r = model.fields(data, req)?.reward;
            Ok((key(&req), r.iter().map(|&r| (-r).max(MIN_COST)).collect()))
        })
        .collect::<Result<_>>()?;
    Ok(ModelCosts(costs))
}

/// Ceiling (d)'s rows, one per lambda in the order given. `second` is the second
/// cost map of a request; `score` is the exact planner's evaluation on the cost map
/// a request is given.
pub fn rows<'s>(
    lambdas: &[f32],
    model: &ModelCosts,
    second: &(dyn Fn(&PlanRequest) -> &'s [f32] + Sync),
    score: impl Fn(&(dyn Fn(&PlanRequest) -> Vec<f32> + Sync)) -> Result<EvalResult>,
) -> Result<Vec<MixRow>> {
    lambdas
        .iter()
        .map(|&lambda| {
            let result = score(&|req: &PlanRequest| {
                let (c, b) = (model.of(req), second(req));
                c.iter().zip(b).map(|(&c, &b)| c + lambda * b).collect()
            })?;
            Ok(MixRow { lambda, result })
        })
        .collect()
}
