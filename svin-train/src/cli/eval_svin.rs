//! Evaluation of exported `.svin` models through svin-core's f32 and
//! Q16.16 backends (the deployed arithmetic, greedy policy included).
//!
//! Q values are converted to f32 for the loss only; accuracy and rollouts
//! use svin-core's own greedy policy, so Q16.16 ties break exactly as on
//! the rover.

use anyhow::{anyhow, ensure, Result};
use svin_core::{Model, I16F16};
use svin_host::deployed::{self, Arithmetic, Query, RawBits, CAP};
use svin_metrics::{evaluate_with, EvalResult, PlanOut, PlanRequest, Planner};
use svin_worlds::{Dataset, Demo};

/// Metrics of an exported model on `demos`.
pub fn evaluate_svin(
    bytes: &[u8],
    arith: Arithmetic,
    data: &Dataset,
    demos: &[Demo],
) -> Result<EvalResult> {
    with_svin_planner(bytes, arith, data, |plan| evaluate_with(data, demos, plan))
}

/// The exported model in `bytes`, checked against `data`'s grid and layers.
fn parse_for<'b>(bytes: &'b [u8], data: &Dataset) -> Result<Model<'b>> {
    let model = Model::parse(bytes).map_err(|e| anyhow!("invalid model file: {e}"))?;
    let (h, w) = (data.meta.height, data.meta.width);
    ensure!(
        h <= CAP && w <= CAP,
        "grid {h}x{w} is larger than the evaluation workspace ({CAP}x{CAP})"
    );
    ensure!(
        model.map_channels() == data.meta.map_channels.len(),
        "model reads {} map layers, the dataset has {}",
        model.map_channels(),
        data.meta.map_channels.len()
    );
    Ok(model)
}

/// Runs `run` with the planner of the exported model in `bytes` on `data`'s maps:
/// svin-core's Q_k and greedy policy, one workspace per plan.
pub fn with_svin_planner<R>(
    bytes: &[u8],
    arith: Arithmetic,
    data: &Dataset,
    run: impl FnOnce(&Planner) -> Result<R>,
) -> Result<R> {
    let model = parse_for(bytes, data)?;
    match arith {
        Arithmetic::F32 => run(&planner::<f32>(&model, data)),
        Arithmetic::Q16 => run(&planner::<I16F16>(&model, data)),
    }
}

fn planner<'m, S: RawBits>(
    model: &'m Model<'m>,
    data: &Dataset,
) -> impl Fn(PlanRequest) -> Result<PlanOut> + Sync + 'm {
    let (h, w) = (data.meta.height, data.meta.width);
    move |req| {
        let mut ws = deployed::workspace::<S>();
        deployed::q_and_policy(&mut ws, &Query::new(model, h, w, &req.map.layers, req.goal))
    }
}

/// svin-core's reward map R and value map V_k for one request (as f32).
pub fn svin_fields(
    bytes: &[u8],
    arith: Arithmetic,
    data: &Dataset,
    req: PlanRequest,
) -> Result<(Vec<f32>, Vec<f32>)> {
    let model = parse_for(bytes, data)?;
    let (h, w) = (data.meta.height, data.meta.width);
    let q = Query::new(&model, h, w, &req.map.layers, req.goal);
    match arith {
        Arithmetic::F32 => deployed::reward_and_value(&mut deployed::workspace::<f32>(), &q),
        Arithmetic::Q16 => deployed::reward_and_value(&mut deployed::workspace::<I16F16>(), &q),
    }
}
