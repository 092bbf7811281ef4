//! A learned planner's Q values on a set of demonstrations, computed once and read
//! out under several tie rules ([`crate::bearing`]): the model file as `svin-train eval`
//! runs it (a float model JSON by the trainer's forward pass and VI, an exported `.svin`
//! by svin-core's f32 backend), on a dataset cut down to the layers the model reads.

use crate::bearing::{q_policy, TieRule};
use anyhow::{anyhow, ensure, Context, Result};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use svin_core::model::{MapChannel, MODEL_MAGIC};
use svin_core::Model;
use svin_host::deployed::Arithmetic;
use svin_host::progress::Progress;
use svin_metrics::{evaluate_with, request, with_float_planner, EvalResult, PlanOut, Planner};
use svin_nn::float_model::parse_float_model;
use svin_nn::model::FloatModel;
use svin_train::cli::eval_svin::with_svin_planner;
use svin_worlds::fs::read_file;
use svin_worlds::{Dataset, Demo, Map};

/// What a model file holds.
enum Kind {
    Float(Box<FloatModel>),
    Svin(Vec<u8>),
}

/// A model file read for scoring; errors name the file.
pub struct LabModel {
    /// The file.
    pub path: PathBuf,
    /// The map layers it reads, in order.
    pub channels: Vec<MapChannel>,
    kind: Kind,
}

impl LabModel {
    /// Reads `path`: an exported `.svin` (by its magic) or a float model JSON.
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = read_file(path)?;
        let (channels, kind) = if bytes.starts_with(&MODEL_MAGIC) {
            let ch = Model::parse(&bytes)
                .map_err(|e| anyhow!("{}: invalid model file: {e}", path.display()))?
                .file()
                .config
                .map_channels
                .to_vec();
            (ch, Kind::Svin(bytes))
        } else {
            let m = parse_float_model(&bytes, path)?;
            (m.map_channels.clone(), Kind::Float(Box::new(m)))
        };
        Ok(LabModel {
            path: path.to_path_buf(),
            channels,
            kind,
        })
    }

    /// The backend name of reports: `float` or `svin-f32`.
    pub fn backend(&self) -> &'static str {
        match self.kind {
            Kind::Float(_) => "float",
            Kind::Svin(_) => "svin-f32",
        }
    }

    /// Runs `run` with this model's planner on `data` (already cut to its layers).
    fn with_planner<R>(
        &self,
        data: &Dataset,
        run: impl FnOnce(&Planner) -> Result<R>,
    ) -> Result<R> {
        match &self.kind {
            Kind::Svin(bytes) => with_svin_planner(bytes, Arithmetic::F32, data, run),
            Kind::Float(m) => with_float_planner(m, data, run),
        }
        .with_context(|| format!("model {}", self.path.display()))
    }

    /// Plans every demo of `demos` once (a progress bar named `label`).
    pub fn plan_all(
        &self,
        data: &Dataset,
        demos: &[Demo],
        label: &str,
        quiet: bool,
    ) -> Result<Plans> {
        let bar = Progress::new(label, demos.len() as u64, quiet);
        let plans = self.with_planner(data, |plan| {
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
}

/// Key of a plan: map index and goal cell.
type PlanKey = (usize, (usize, usize));

/// The plans of [`LabModel::plan_all`], by map and goal.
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
