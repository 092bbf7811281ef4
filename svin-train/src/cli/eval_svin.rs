//! Evaluation of exported `.svin` models through svin-core's f32 and
//! Q16.16 backends (the deployed arithmetic, greedy policy included).
//!
//! Q values are converted to f32 for the loss only; accuracy and rollouts
//! use svin-core's own greedy policy, so Q16.16 ties break exactly as on
//! the rover.

use crate::data::{Dataset, Demo};
use crate::deployed::{self, Arithmetic, Query, RawBits, CAP};
use crate::metrics::{evaluate_with, EvalResult};
use anyhow::{anyhow, ensure, Result};
use svin_core::{Model, I16F16};

/// Metrics of an exported model on `demos`.
pub fn evaluate_svin(
    bytes: &[u8],
    arith: Arithmetic,
    data: &Dataset,
    demos: &[Demo],
) -> Result<EvalResult> {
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
    match arith {
        Arithmetic::F32 => evaluate_on::<f32>(&model, data, demos),
        Arithmetic::Q16 => evaluate_on::<I16F16>(&model, data, demos),
    }
}

fn evaluate_on<S: RawBits>(model: &Model, data: &Dataset, demos: &[Demo]) -> Result<EvalResult> {
    let (h, w) = (data.meta.height, data.meta.width);
    evaluate_with(data, demos, |req| {
        let mut ws = deployed::workspace::<S>();
        deployed::q_and_policy(&mut ws, &Query::new(model, h, w, &req.map.layers, req.goal))
    })
}
