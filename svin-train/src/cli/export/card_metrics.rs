//! The card's held-out metrics: the float model, and svin-core's f32 and Q16.16
//! backends on the exported file scored by their own greedy policies, plus each
//! backend's agreement with the float policy.

use super::card::CardMetrics;
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use svin_core::{Model, I16F16};
use svin_host::deployed::{self, Query};
use svin_host::progress::Progress;
use svin_metrics::{evaluate_float, evaluate_with, PlanOut};
use svin_nn::float_plan::{float_value_map, Setup};
use svin_nn::model::FloatModel;
use svin_nn::vi::argmax9;
use svin_worlds::{Dataset, Demo};

/// The greedy policies of one held-out (map, goal).
struct DemoPolicies {
    float: Vec<u8>,
    f32: Vec<u8>,
    q16: Vec<u8>,
    q16_sats: u32,
}

/// A held-out plan's key: map index and goal.
type PlanKey = (usize, (u16, u16));

fn key(d: &Demo) -> PlanKey {
    (d.map, d.goal)
}

/// Plans every distinct (map, goal) of `demos` once with the float model and both
/// deployed backends, with progress unless `quiet`.
fn plan_held_out(
    m: &FloatModel,
    core: &Model,
    data: &Dataset,
    demos: &[Demo],
    quiet: bool,
) -> Result<HashMap<PlanKey, DemoPolicies>> {
    let (h, w) = (data.meta.height, data.meta.width);
    let setup = Setup::from_model(m, h, w)?;
    let params = setup.net.params_of(m);
    let mut uniq: Vec<PlanKey> = demos.iter().map(key).collect();
    uniq.sort();
    uniq.dedup();
    let pb = Progress::new("export: held-out plan", uniq.len() as u64, quiet);
    let plans: Vec<DemoPolicies> = uniq
        .par_iter()
        .map_init(
            || {
                (
                    deployed::workspace::<f32>(),
                    deployed::workspace::<I16F16>(),
                )
            },
            |(wf, wq), &(mi, g)| -> Result<DemoPolicies> {
                let map = &data.maps[mi];
                let goal = (g.0 as usize, g.1 as usize);
                let q = float_value_map(&setup, &params, &map.layers, goal).q_map(&setup);
                let float = q.chunks_exact(9).map(|x| argmax9(x) as u8).collect();
                let query = Query::new(core, h, w, &map.layers, goal);
                let (f32p, _) = deployed::core_policy(wf, &query)?;
                let (q16p, sats) = deployed::core_policy(wq, &query)?;
                pb.inc(1);
                Ok(DemoPolicies {
                    float,
                    f32: f32p,
                    q16: q16p,
                    q16_sats: sats,
                })
            },
        )
        .collect::<Result<_>>()?;
    pb.finish();
    Ok(uniq.into_iter().zip(plans).collect())
}

/// Metrics of one deployed backend (`pick` chooses its policy), scored by its own
/// greedy policy, with its agreement with the float policy over every cell.
fn backend_metrics(
    data: &Dataset,
    demos: &[Demo],
    plans: &HashMap<PlanKey, DemoPolicies>,
    pick: fn(&DemoPolicies) -> &Vec<u8>,
) -> Result<CardMetrics> {
    let e = evaluate_with(data, demos, |req| {
        let k = (req.map_index, (req.goal.0 as u16, req.goal.1 as u16));
        let p = plans.get(&k).context("plan cache miss")?;
        Ok(PlanOut::policy_only(pick(p).clone()))
    })?;
    let mut cm = CardMetrics::from_eval(&e);
    let cells_per_plan = data.meta.height * data.meta.width;
    let (mut same, mut cells) = (0usize, 0usize);
    for d in demos {
        let p = &plans[&key(d)];
        same += p.float.iter().zip(pick(p)).filter(|(a, b)| a == b).count();
        cells += cells_per_plan;
    }
    cm.agreement_with_float = Some(same as f64 / cells.max(1) as f64);
    Ok(cm)
}

/// Computes the card's metrics for the float model and both deployed backends (progress
/// on stderr unless `quiet`).
pub fn deployed_metrics(
    m: &FloatModel,
    model_bytes: &[u8],
    data: &Dataset,
    demos: &[Demo],
    quiet: bool,
) -> Result<BTreeMap<String, CardMetrics>> {
    let core = Model::parse(model_bytes).map_err(|e| anyhow::anyhow!("exported model: {e}"))?;
    let plans = plan_held_out(m, &core, data, demos, quiet)?;
    let mut out = BTreeMap::new();
    out.insert(
        "float".to_string(),
        CardMetrics::from_eval(&evaluate_float(m, data, demos)?),
    );
    out.insert(
        "f32".to_string(),
        backend_metrics(data, demos, &plans, |p| &p.f32)?,
    );
    let mut q16 = backend_metrics(data, demos, &plans, |p| &p.q16)?;
    q16.saturations = Some(
        demos
            .iter()
            .map(|d| u64::from(plans[&key(d)].q16_sats))
            .sum(),
    );
    out.insert("q16".to_string(), q16);
    Ok(out)
}

/// Every `(len / n)`-th demonstration (all of them when `n` is `None` or >= len).
pub fn held_out_sample(test: &[Demo], n: Option<usize>) -> Vec<Demo> {
    match n {
        Some(n) if n > 0 && n < test.len() => {
            (0..n).map(|i| test[i * test.len() / n].clone()).collect()
        }
        _ => test.to_vec(),
    }
}
