//! What `svin-train train` writes at each evaluation: `metrics.jsonl`, the
//! current model and checkpoint, and the best model by validation accuracy.
//!
//! Every evaluation scores the first `--eval-limit` demos of the validation
//! split (training maps held out, [`crate::selection`]), the test split and
//! the demos trained on, and logs one line per split. Only the validation
//! split chooses `best-model.json`; the test split is logged for the
//! figures and never read back.

use crate::selection::best_step;
use crate::train::Trainer;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use svin_core::model::UpdateRule;
use svin_metrics::{evaluate_float, EvalResult};
use svin_nn::float_model::save_float_model;
use svin_nn::model::FloatModel;
use svin_worlds::{Dataset, Demo};

/// The best model by validation accuracy, beside `model.json` in a run folder.
pub const BEST_MODEL_FILE: &str = "best-model.json";
/// The validation metrics line `BEST_MODEL_FILE` was saved at.
pub const BEST_LINE_FILE: &str = "best.json";
/// Where a warm-started run's first weights came from ([`WarmStart`]).
pub const INIT_FILE: &str = "init.json";

/// The float model a run's first weights came from (`train --init`), written into the run
/// folder so that the exported model's card can say the run did not start from random
/// weights.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct WarmStart {
    /// File name of that float model.
    pub model: String,
    /// CRC-32 (ISO-HDLC) of its bytes: which version of the file it was.
    pub crc32: u32,
    /// Its update rule (the run's own can differ: an SVIN from a VIN).
    pub update: UpdateRule,
    /// Its value-iteration updates.
    pub iterations: usize,
}

impl WarmStart {
    /// The record of float model `m`, read from `path`, whose bytes have CRC-32 `crc32`.
    pub fn of(path: &Path, crc32: u32, m: &FloatModel) -> Self {
        WarmStart {
            model: path.file_name().map_or_else(
                || path.display().to_string(),
                |n| n.to_string_lossy().into(),
            ),
            crc32,
            update: m.update,
            iterations: m.iterations,
        }
    }

    /// Writes it as `INIT_FILE` into run folder `out` (atomically).
    pub fn save(&self, out: &Path) -> Result<()> {
        let json = serde_json::to_string_pretty(self).context("encoding init.json")?;
        svin_worlds::fs::atomic_write_bytes(&out.join(INIT_FILE), json.as_bytes())
    }

    /// Removes an earlier run's `INIT_FILE` from run folder `out`, for a fresh run from
    /// random weights: every other file of the folder is rewritten by the new run, and a
    /// stale record would make its card claim a warm start.
    pub fn clear(out: &Path) -> Result<()> {
        let p = out.join(INIT_FILE);
        match std::fs::remove_file(&p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(e).with_context(|| format!("removing {}", p.display()))
            }
            _ => Ok(()),
        }
    }
}

/// One line of `metrics.jsonl`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct MetricsLine {
    /// Optimizer steps taken.
    pub step: u64,
    /// Epochs done (fractional).
    pub epoch: f64,
    /// "val", "test" or "train".
    pub split: String,
    /// Mean Eq. 7 loss.
    pub loss: f64,
    /// Paper accuracy.
    pub accuracy: f64,
    /// Tie-aware accuracy.
    pub tie_aware_accuracy: f64,
    /// Rollout success rate.
    pub rollout_success: f64,
    /// Mean cost ratio over successful rollouts (null if none).
    pub cost_ratio: Option<f64>,
    /// Accuracy on labels where the expert had several optimal actions.
    #[serde(default)]
    pub accuracy_on_ties: Option<f64>,
    /// Accuracy on the other labels.
    #[serde(default)]
    pub accuracy_off_ties: Option<f64>,
    /// Share of labels with several optimal actions.
    #[serde(default)]
    pub tie_share: Option<f64>,
    /// Learning rate of the next update.
    #[serde(default)]
    pub lr: Option<f64>,
    /// Wall-clock seconds since the run started (resumes included).
    pub wall_s: f64,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl MetricsLine {
    fn new(t: &Trainer, split: &str, e: &EvalResult, wall_s: f64) -> Self {
        MetricsLine {
            step: t.step,
            epoch: t.epoch(),
            split: split.into(),
            loss: e.loss,
            accuracy: e.accuracy,
            tie_aware_accuracy: e.tie_aware_accuracy,
            rollout_success: e.rollout_success,
            cost_ratio: finite(e.cost_ratio),
            accuracy_on_ties: finite(e.ties.accuracy_on_ties),
            accuracy_off_ties: finite(e.ties.accuracy_off_ties),
            tie_share: finite(e.ties.tie_share),
            lr: Some(t.config.schedule.lr_at(t.config.lr, t.step) as f64),
            wall_s,
        }
    }
}

/// The log of a run in its output folder.
pub struct RunLog<'a> {
    out: PathBuf,
    data: &'a Dataset,
    splits: Vec<(&'static str, Vec<Demo>)>,
    lines: Vec<MetricsLine>,
}

impl<'a> RunLog<'a> {
    /// The log of `trainer`'s run in `out`; on resume, the lines up to its step.
    pub fn open(
        out: &Path,
        data: &'a Dataset,
        trainer: &Trainer,
        eval_limit: usize,
        resume: bool,
    ) -> Result<Self> {
        let test = &data.test[..if eval_limit == 0 {
            data.test.len()
        } else {
            eval_limit.min(data.test.len())
        }];
        let splits = vec![
            ("val", trainer.validation_demos(data, eval_limit)),
            ("test", test.to_vec()),
            ("train", trainer.training_demos(data, eval_limit)),
        ];
        let metrics = out.join("metrics.jsonl");
        let lines = if resume {
            read_metrics(&metrics, trainer.step)?
        } else {
            Vec::new()
        };
        Ok(RunLog {
            out: out.to_path_buf(),
            data,
            splits,
            lines,
        })
    }

    /// Evaluates every split, appends and writes the log, saves the model and
    /// checkpoint, and the best model when the validation accuracy improved.
    pub fn evaluate(&mut self, t: &Trainer, wall_s: f64) -> Result<()> {
        let model = t.model()?;
        let before = self.best();
        for (split, demos) in &self.splits {
            if demos.is_empty() {
                continue;
            }
            let e = evaluate_float(&model, self.data, demos)?;
            self.lines.push(MetricsLine::new(t, split, &e, wall_s));
        }
        write_metrics(&self.out.join("metrics.jsonl"), &self.lines)?;
        save_float_model(&self.out.join("model.json"), &model)?;
        let best = self.best();
        if best != before && best.map(|b| b.0) == Some(t.step) {
            save_float_model(&self.out.join(BEST_MODEL_FILE), &model)?;
            let line = self.last("val").context("a validation line")?;
            let json = serde_json::to_string_pretty(line).context("encoding best.json")?;
            svin_worlds::fs::atomic_write_bytes(&self.out.join(BEST_LINE_FILE), json.as_bytes())?;
        }
        t.checkpoint(wall_s).save(&self.out.join("checkpoint"))
    }

    /// The best validation evaluation so far: (step, accuracy).
    pub fn best(&self) -> Option<(u64, f64)> {
        best_step(
            self.lines
                .iter()
                .filter(|l| l.split == "val")
                .map(|l| (l.step, l.accuracy)),
        )
    }

    /// The last line of `split`.
    pub fn last(&self, split: &str) -> Option<&MetricsLine> {
        self.lines.iter().rev().find(|l| l.split == split)
    }
}

fn read_metrics(path: &Path, upto: u64) -> Result<Vec<MetricsLine>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let mut out = Vec::new();
    for (i, l) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let m: MetricsLine = serde_json::from_str(l).with_context(|| {
            format!("{}: line {} is not a metrics record", path.display(), i + 1)
        })?;
        if m.step <= upto {
            out.push(m);
        }
    }
    Ok(out)
}

fn write_metrics(path: &Path, lines: &[MetricsLine]) -> Result<()> {
    let mut s = String::new();
    for l in lines {
        s.push_str(&serde_json::to_string(l).context("encoding metrics")?);
        s.push('\n');
    }
    svin_worlds::fs::atomic_write_bytes(path, s.as_bytes())
}
