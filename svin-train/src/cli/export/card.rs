//! The model card (`weights/NAME.json` and `NAME.md`): what it holds and its Markdown.

use crate::cli::train_log::WarmStart;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use svin_core::model::InputUnits;
use svin_metrics::EvalResult;
use svin_nn::model::FloatModel;

/// Training facts for the card, from the checkpoint.
#[derive(Serialize, Deserialize, Debug, Clone)]
pub struct TrainingFacts {
    /// Optimizer steps.
    pub steps: u64,
    /// Epochs (steps * batch / training demos).
    pub epochs: f64,
    /// Seed of initialization and batch order.
    pub seed: u64,
    /// Adam learning rate.
    pub lr: f32,
    /// Batch size.
    pub batch: usize,
    /// Wall-clock training seconds.
    pub wall_s: f64,
    /// The evaluation the exported model comes from, when it is the run's best by
    /// validation accuracy (`best-model.json`) rather than its last step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selected: Option<SelectedStep>,
    /// The float model the run's first weights came from (`train --init`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<WarmStart>,
    /// The run was quantization-aware (`train --qat`): it trained through the int8
    /// rounding export deploys.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub qat: bool,
    /// Weight of the wall term of the loss (`train --wall-weight`; 0 = none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub wall_weight: f32,
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

/// The training step an exported `best-model.json` was saved at, with its validation
/// accuracy (from `best.json` beside it).
#[derive(Serialize, Deserialize, Debug, Clone, Copy)]
pub struct SelectedStep {
    /// Optimizer step.
    pub step: u64,
    /// Validation accuracy at that step (on the run's `--eval-limit` validation demos).
    pub accuracy: f64,
}

/// Held-out metrics of one planner.
#[derive(Serialize, Debug, Clone)]
pub struct CardMetrics {
    /// Demonstrations.
    pub n: usize,
    /// Labelled states.
    pub states: usize,
    /// Mean cross-entropy (float model only; deployed backends report none).
    pub loss: Option<f64>,
    /// Paper accuracy.
    pub accuracy: f64,
    /// Tie-aware accuracy.
    pub tie_aware_accuracy: f64,
    /// Rollout success.
    pub rollout_success: f64,
    /// Cost ratio (None when no rollout succeeds).
    pub cost_ratio: Option<f64>,
    /// Share of cells whose greedy action equals the float model's (deployed backends).
    pub agreement_with_float: Option<f64>,
    /// Total Q16.16 saturations over all held-out plans (Q16.16 only).
    pub saturations: Option<u64>,
}

impl CardMetrics {
    /// The card's view of an evaluation (no loss for a policy-only planner).
    pub fn from_eval(e: &EvalResult) -> Self {
        CardMetrics {
            n: e.n,
            states: e.states,
            loss: (!e.loss.is_nan()).then_some(e.loss),
            accuracy: e.accuracy,
            tie_aware_accuracy: e.tie_aware_accuracy,
            rollout_success: e.rollout_success,
            cost_ratio: e.cost_ratio.is_finite().then_some(e.cost_ratio),
            agreement_with_float: None,
            saturations: None,
        }
    }
}

/// One golden case in the card.
#[derive(Serialize, Debug, Clone)]
pub struct CardCase {
    /// Label.
    pub name: String,
    /// Backend.
    pub backend: &'static str,
    /// Grid.
    pub grid: (u16, u16),
    /// Goal.
    /// `None`: beyond the grid (a border-value case).
    pub goal: Option<(u16, u16)>,
    /// Start.
    pub start: (u16, u16),
    /// Rollout outcome.
    pub outcome: String,
    /// Path length (cells).
    pub path_len: usize,
    /// Q16.16 saturations.
    pub saturations: u32,
    /// FNV-1a 64 digest of the outputs.
    pub digest: String,
}

/// The model card (`weights/NAME.json`).
#[derive(Serialize, Debug, Clone)]
pub struct Card {
    /// Model name (file stem).
    pub name: String,
    /// Model file.
    pub file: String,
    /// Model file size (bytes).
    pub file_bytes: usize,
    /// CRC-32 trailer of the model file.
    pub model_crc: String,
    /// Dataset file name.
    pub dataset: String,
    /// Dataset generator description.
    pub dataset_generator: String,
    /// Dataset seed.
    pub dataset_seed: u64,
    /// Maps in the dataset.
    pub dataset_maps: usize,
    /// Training / held-out demonstrations.
    pub dataset_demos: (usize, usize),
    /// Training facts (None when no checkpoint was found).
    pub training: Option<TrainingFacts>,
    /// Update rule.
    pub update: String,
    /// Value-iteration updates.
    pub k: usize,
    /// Discount.
    pub gamma: f32,
    /// Inverse temperature.
    pub beta: f32,
    /// l_a.
    pub step_weights: [f32; 9],
    /// Map input layers.
    pub inputs: Vec<String>,
    /// Physical scale of the map layers, as the model file states it.
    pub units: InputUnits,
    /// Layers as `convKxK(in->out)+act`.
    pub architecture: Vec<String>,
    /// int8 weights in the file.
    pub weights: usize,
    /// How the int8 scales were chosen (`export --scales`).
    #[serde(default)]
    pub scales: String,
    /// Training demos the biases were corrected on for int8 rounding (0: not corrected).
    #[serde(default)]
    pub bias_correction_demos: usize,
    /// svin-core's arithmetic contract version (`svin_core::CONTRACT_VERSION`) that made
    /// the golden vectors and the deployed-backend metrics.
    pub contract_version: u32,
    /// The worst case of a plan on the model's grid: trip counts and Cortex-M4F bounds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_case: Option<super::card_bound::WorstCase>,
    /// Held-out metrics: float model, f32 backend, Q16.16 backend.
    pub metrics: Option<BTreeMap<String, CardMetrics>>,
    /// Golden cases.
    pub golden: Vec<CardCase>,
}

/// The layers as `convKxK(in->out)+act`.
pub fn arch(m: &FloatModel) -> Vec<String> {
    m.layers
        .iter()
        .map(|l| {
            format!(
                "conv{k}x{k}({}->{}){}",
                l.in_channels,
                l.out_channels,
                match l.activation {
                    svin_core::model::Activation::Relu => "+ReLU",
                    svin_core::model::Activation::Identity => "",
                },
                k = l.kernel
            )
        })
        .collect()
}

/// The card's line on what a caller does to physical maps for this model.
pub fn units_line(u: &InputUnits, inputs: &[String]) -> String {
    let mut parts = Vec::new();
    if u.cell_size_m > 0.0 {
        parts.push(format!("cells of {} m", u.cell_size_m));
    } else {
        parts.push("an abstract grid (no ground scale)".to_string());
    }
    if inputs.iter().any(|i| i == "OrbitalImage") {
        parts.push("image 0 (black) ..= 1 (white)".to_string());
    }
    if u.elevation_unit_m > 0.0 {
        parts.push(format!(
            "elevation = (metres - tile mean) / {} m",
            u.elevation_unit_m
        ));
    }
    format!("- Input units: {}\n", parts.join("; "))
}

/// The card's line on the model file.
pub fn file_line(file: &str, bytes: usize, crc: &str, weights: usize) -> String {
    format!("- File: `{file}` ({bytes} bytes, CRC-32 {crc}), {weights} int8 weights\n")
}

/// A share as a percentage with two decimals.
pub fn pct(x: f64) -> String {
    format!("{:.2}%", 100.0 * x)
}

/// The card as Markdown.
pub fn card_markdown(c: &Card) -> String {
    let mut s = format!("# Model card: {}\n\n", c.name);
    s += &file_line(&c.file, c.file_bytes, &c.model_crc, c.weights);
    s += &format!(
        "- Architecture: {} ; inputs {:?} + goal layer\n",
        c.architecture.join(", "),
        c.inputs
    );
    s += &units_line(&c.units, &c.inputs);
    s += &format!(
        "- Planning: {} update, k = {}, gamma = {}, beta = {}\n",
        c.update, c.k, c.gamma, c.beta
    );
    s += &format!(
        "- Dataset: `{}` (seed {}, {} maps, {} train / {} held-out demos; {})\n",
        c.dataset,
        c.dataset_seed,
        c.dataset_maps,
        c.dataset_demos.0,
        c.dataset_demos.1,
        c.dataset_generator
    );
    if let Some(t) = &c.training {
        s += &format!(
            "- Training: {} steps ({:.2} epochs), batch {}, Adam lr {}, seed {}, {:.0} s wall\n",
            t.steps, t.epochs, t.batch, t.lr, t.seed, t.wall_s
        );
        if let Some(w) = &t.warm_start {
            s += &format!(
                "- Warm start: the run began from the reward-net weights of `{}` (CRC-32 0x{:08x}; {:?} update, k = {}), not from random ones; the steps and wall time above do not include that model's training\n",
                w.model, w.crc32, w.update, w.iterations
            );
        }
        if t.qat {
            s += "- Quantization-aware: every step trained through the int8 rounding of the weights that export deploys (`train --qat`; the float model's weights are that rounding)\n";
        }
        if t.wall_weight > 0.0 {
            s += &format!(
                "- Wall term: weight {} (`train --wall-weight`): besides reproducing the demonstrations, the policy was trained to keep off the training maps' impassable cells\n",
                t.wall_weight
            );
        }
        if let Some(b) = &t.selected {
            s += &format!(
                "- Shipped: the best validation accuracy of the run ({:.2}%), saved at step {}\n",
                100.0 * b.accuracy,
                b.step
            );
        }
    }
    s += &format!(
        "- Quantization: int8 weights per output channel, scales `{}`; {}\n",
        c.scales,
        match c.bias_correction_demos {
            0 => "biases as trained".to_string(),
            n => format!("biases corrected for the mean shift of int8 rounding on {n} training demos (`export --bias-correction {n}`)"),
        }
    );
    s += &format!(
        "- Arithmetic contract: v{} (svin-core crate docs): the golden vectors and deployed metrics are its bits\n",
        c.contract_version
    );
    s += &metrics_markdown(c);
    if let Some(w) = &c.worst_case {
        s += &super::card_bound::markdown(w);
    }
    s += &golden_markdown(c);
    s
}

/// The held-out metrics section (empty without metrics).
fn metrics_markdown(c: &Card) -> String {
    let mut s = String::new();
    if let Some(m) = &c.metrics {
        s += "\n## Held-out metrics\n\n| planner | accuracy | tie-aware acc. | rollout success | cost ratio | greedy = float | Q16 saturations |\n|---|---|---|---|---|---|---|\n";
        for k in ["float", "f32", "q16"] {
            if let Some(x) = m.get(k) {
                s += &format!(
                    "| {} | {} | {} | {} | {} | {} | {} |\n",
                    match k {
                        "float" => "float model (trainer)",
                        "f32" => "svin-core f32",
                        _ => "svin-core Q16.16",
                    },
                    pct(x.accuracy),
                    pct(x.tie_aware_accuracy),
                    pct(x.rollout_success),
                    x.cost_ratio.map_or("-".into(), |v| format!("{v:.4}")),
                    x.agreement_with_float.map_or("-".into(), pct),
                    x.saturations.map_or("-".into(), |v| v.to_string()),
                );
            }
        }
        if let Some(f) = m.get("float") {
            s += &format!(
                "\n{} held-out demonstrations, {} labelled states.\n",
                f.n, f.states
            );
        }
    }
    s
}

/// The golden-cases section.
fn golden_markdown(c: &Card) -> String {
    golden_table(&c.name, &c.golden)
}

/// The card's "Golden cases" section for model `name` (also rewritten by `svin-train golden`).
pub fn golden_table(name: &str, cases: &[CardCase]) -> String {
    let mut s = String::from("\n## Golden cases (`golden/");
    s += name;
    s += ".golden`)\n\n| case | backend | grid | goal | start | outcome | path | saturations | digest |\n|---|---|---|---|---|---|---|---|---|\n";
    for g in cases {
        s += &format!(
            "| {} | {} | {}x{} | {} | {:?} | {} | {} | {} | `{}` |\n",
            g.name,
            g.backend,
            g.grid.0,
            g.grid.1,
            g.goal.map_or("beyond".to_string(), |g| format!("{g:?}")),
            g.start,
            g.outcome,
            g.path_len,
            g.saturations,
            g.digest
        );
    }
    s
}
