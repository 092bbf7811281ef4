//! Evaluation of exported `.svin` models through svin-core's f32 and
//! Q16.16 backends (the deployed arithmetic, greedy policy included).
//!
//! Q values are converted to f32 for the loss only; accuracy and rollouts
//! use svin-core's own greedy policy, so Q16.16 ties break exactly as on
//! the rover.

use super::eval::Backend;
use crate::data::{Dataset, Demo, Map};
use crate::metrics::{evaluate_with, EvalResult, PlanOut};
use anyhow::{anyhow, ensure, Result};
use svin_core::{Cell, MapInput, Model, PlanOptions, Scalar, Workspace};

/// Largest grid side the evaluation workspace holds.
pub const MAX_SIDE: usize = 64;
/// Line-buffer rows of the evaluation workspace.
pub const MAX_LINES: usize = 512;

fn plan_one<S: Scalar>(
    model: &Model,
    map: &Map,
    h: usize,
    w: usize,
    goal: (usize, usize),
) -> Result<PlanOut> {
    let mut ws: Box<Workspace<S, MAX_SIDE, MAX_SIDE, MAX_LINES>> = Box::default();
    let goal = Cell::new(goal.0 as u16, goal.1 as u16);
    ws.plan(
        model,
        &MapInput::new(h, w, &map.layers),
        goal,
        &PlanOptions::default(),
    )
    .map_err(|e| anyhow!("svin-core plan: {e}"))?;
    let mut q = Vec::with_capacity(9 * h * w);
    let mut policy = Vec::with_capacity(h * w);
    for r in 0..h {
        for c in 0..w {
            let cell = Cell::new(r as u16, c as u16);
            let qv = ws
                .q_values(cell)
                .map_err(|e| anyhow!("svin-core q_values: {e}"))?;
            for a in 0..9 {
                q.push(qv.get(a).map_or(f32::NEG_INFINITY, |v| v.to_f32()));
            }
            policy.push(qv.greedy());
        }
    }
    Ok(PlanOut { q, policy })
}

/// Metrics of an exported model on `demos`.
pub fn evaluate_svin(
    bytes: &[u8],
    backend: Backend,
    data: &Dataset,
    demos: &[Demo],
) -> Result<EvalResult> {
    let model = Model::parse(bytes).map_err(|e| anyhow!("invalid model file: {e}"))?;
    let (h, w) = (data.meta.height, data.meta.width);
    ensure!(
        h <= MAX_SIDE && w <= MAX_SIDE,
        "grid {h}x{w} is larger than the evaluation workspace ({MAX_SIDE}x{MAX_SIDE})"
    );
    ensure!(
        model.map_channels() == data.meta.map_channels.len(),
        "model reads {} map layers, the dataset has {}",
        model.map_channels(),
        data.meta.map_channels.len()
    );
    match backend {
        Backend::F32 => evaluate_with(data, demos, |m, g| plan_one::<f32>(&model, m, h, w, g)),
        Backend::Q16 => evaluate_with(data, demos, |m, g| {
            plan_one::<svin_core::I16F16>(&model, m, h, w, g)
        }),
    }
}
