//! A learned planner's Q values on a set of demonstrations, computed once and read
//! out under several tie rules ([`crate::bearing`]): the model file as `svin-train eval`
//! runs it (a float model JSON by the trainer's forward pass and VI, an exported `.svin`
//! by svin-core's f32 backend), on a dataset cut down to the layers the model reads.

use crate::bearing::{q_policy, TieRule};
use anyhow::{ensure, Context, Result};
use rayon::prelude::*;
use std::collections::HashMap;
use svin_core::model::MapChannel;
use svin_host::progress::Progress;
use svin_metrics::{evaluate_with, request, EvalResult, PlanOut};
use svin_train::cli::eval_model::EvalModel;
use svin_worlds::{Dataset, Demo, Map};

/// Plans every demo of `demos` once with `model` on `data` (already cut to the model's
/// layers, [`with_channels`]), behind a progress bar named `label`.
pub fn plan_all(
    model: &EvalModel,
    data: &Dataset,
    demos: &[Demo],
    label: &str,
    quiet: bool,
) -> Result<Plans> {
    let bar = Progress::new(label, demos.len() as u64, quiet);
    let plans = model.with_planner(data, |plan| {
        demos
            .par_iter()
            .map(|d| {
                let req = request(data, d);
                let out = plan(req)?;
                bar.inc(1);
                Ok(((req.map_index, req.goal), out))
            })
            .collect::<Result<HashMap<_, _>>>()
    })?;
    bar.finish();
    Ok(Plans { plans })
}

/// Key of a plan: map index and goal cell.
type PlanKey = (usize, (usize, usize));

/// The plans of [`plan_all`], by map and goal.
pub struct Plans {
    plans: HashMap<PlanKey, PlanOut>,
}

impl Plans {
    /// The metrics of `demos` (those planned) with the greedy action read by `rule`.
    pub fn evaluate(&self, data: &Dataset, demos: &[Demo], rule: TieRule) -> Result<EvalResult> {
        let (h, w) = (data.meta.height, data.meta.width);
        evaluate_with(data, demos, |req| {
            let out = self
                .plans
                .get(&(req.map_index, req.goal))
                .context("a demo that was not planned")?;
            let q = out.q.as_deref().context("the planner gave no Q values")?;
            Ok(PlanOut::policy_only(q_policy(
                q,
                &out.policy,
                h,
                w,
                req.goal,
                rule,
            )))
        })
    }
}

/// `data` with only the map layers `channels`, in that order (the layers a model reads).
pub fn with_channels(data: &Dataset, channels: &[MapChannel], name: &str) -> Result<Dataset> {
    let have = &data.meta.map_channels;
    if have == channels {
        return Ok(data.clone());
    }
    let pick: Vec<usize> = channels
        .iter()
        .map(|c| {
            have.iter()
                .position(|h| h == c)
                .with_context(|| format!("{name}: no {c:?} layer for the model (layers {have:?})"))
        })
        .collect::<Result<_>>()?;
    ensure!(!pick.is_empty(), "{name}: the model reads no map layer");
    let (h, w) = (data.meta.height, data.meta.width);
    let maps = data
        .maps
        .iter()
        .map(|m| Map {
            layers: pick
                .iter()
                .flat_map(|&i| m.layer(i, h, w).iter().copied())
                .collect(),
            cost: m.cost.clone(),
        })
        .collect();
    let mut meta = data.meta.clone();
    meta.map_channels = channels.to_vec();
    Ok(Dataset {
        meta,
        maps,
        train: data.train.clone(),
        test: data.test.clone(),
    })
}
