//! The model file that `eval` and `render failures` score: a float model JSON
//! (`model.json` or `best-model.json` from `train`) running the trainer's own
//! forward pass and VI, or an exported `.svin` (recognized by its magic)
//! running svin-core's f32 or Q16.16 backend.

use anyhow::{anyhow, Context, Result};
use std::path::{Path, PathBuf};
use svin_core::model::MapChannel;
use svin_host::deployed::Arithmetic;
use svin_metrics::{
    evaluate_with, float_setup, rollouts_with, with_float_planner, DemoRollout, EvalResult,
    PlanRequest, Planner,
};
use svin_nn::float_model::load_float_model;
use svin_nn::float_plan::float_value_map;
use svin_nn::model::FloatModel;
use svin_worlds::fs::read_file;
use svin_worlds::{Dataset, Demo};

/// What a model file holds.
enum Kind {
    Float(FloatModel),
    Svin(Vec<u8>, Arithmetic),
}

/// A model file read for evaluation; errors of its methods name the file.
pub struct EvalModel {
    path: PathBuf,
    kind: Kind,
}

/// The reward map R and value map V_k of one plan (`row * W + col`).
pub struct PlanFields {
    /// R.
    pub reward: Vec<f32>,
    /// V_k.
    pub value: Vec<f32>,
}

impl EvalModel {
    /// Reads `path`; `arith` is the backend for a `.svin` (a float model ignores it).
    pub fn load(path: &Path, arith: Arithmetic) -> Result<Self> {
        let bytes = read_file(path)?;
        let kind = if bytes.starts_with(&svin_core::model::MODEL_MAGIC) {
            Kind::Svin(bytes, arith)
        } else {
            Kind::Float(load_float_model(path)?)
        };
        Ok(EvalModel {
            path: path.to_path_buf(),
            kind,
        })
    }

    /// The backend name of reports: `float`, `svin-f32` or `svin-q16`.
    pub fn backend(&self) -> &'static str {
        match &self.kind {
            Kind::Float(_) => "float",
            Kind::Svin(_, Arithmetic::F32) => "svin-f32",
            Kind::Svin(_, Arithmetic::Q16) => "svin-q16",
        }
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The map layers the model reads, in order (a dataset scored by it must have them
    /// in that order).
    pub fn channels(&self) -> Result<Vec<MapChannel>> {
        Ok(match &self.kind {
            Kind::Svin(bytes, _) => svin_core::Model::parse(bytes)
                .map_err(|e| anyhow!("{}: invalid model file: {e}", self.path.display()))?
                .file()
                .config
                .map_channels
                .to_vec(),
            Kind::Float(m) => m.map_channels.clone(),
        })
    }

    /// Runs `run` with this model's planner on `data`'s maps.
    pub fn with_planner<R>(
        &self,
        data: &Dataset,
        run: impl FnOnce(&Planner) -> Result<R>,
    ) -> Result<R> {
        let r = match &self.kind {
            Kind::Svin(bytes, arith) => {
                super::eval_svin::with_svin_planner(bytes, *arith, data, run)
            }
            Kind::Float(m) => with_float_planner(m, data, run),
        };
        r.with_context(|| format!("model {}", self.path.display()))
    }

    /// The held-out metrics of `demos` (what `eval` prints).
    pub fn evaluate(&self, data: &Dataset, demos: &[Demo]) -> Result<EvalResult> {
        self.with_planner(data, |plan| evaluate_with(data, demos, plan))
    }

    /// The greedy rollout of every demo, in order: the ones `evaluate` scores.
    pub fn rollouts(&self, data: &Dataset, demos: &[Demo]) -> Result<Vec<DemoRollout>> {
        self.with_planner(data, |plan| rollouts_with(data, demos, plan))
    }

    /// The reward and value maps of one plan, for figures.
    pub fn fields(&self, data: &Dataset, req: PlanRequest) -> Result<PlanFields> {
        let (reward, value) = match &self.kind {
            Kind::Svin(bytes, arith) => super::eval_svin::svin_fields(bytes, *arith, data, req),
            Kind::Float(m) => float_setup(m, data).map(|setup| {
                let params = setup.net.params_of(m);
                let p = float_value_map(&setup, &params, &req.map.layers, req.goal);
                (p.reward, p.value)
            }),
        }
        .with_context(|| format!("model {}", self.path.display()))?;
        Ok(PlanFields { reward, value })
    }
}
