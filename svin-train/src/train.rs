//! Training: the Eq. 7 loss, per-sample forward/backward through the reward
//! net and the fused VI, Adam, and the run state (its checkpoint files, and
//! [`Trainer::resume`] and [`Trainer::checkpoint`], are in the `checkpoint` module,
//! which builds on this one).
//!
//! Loss (paper Eq. 7): at every demonstrated state s with label a*,
//! `-log softmax(Q_k(s, .))[a*]`, the softmax over the valid actions of s
//! only and *without* beta (beta only shapes the soft VI update; with the
//! paper's beta = 1 the two readings agree). The batch loss is the mean over
//! all labelled states of the batch. With [`TrainConfig::wall_weight`] > 0 it
//! adds that weight times the wall term of [`crate::wall_loss`], averaged over
//! the batch's maps.
//!
//! Determinism: every sample of a batch is processed by one thread into its
//! own gradient vector; the vectors are summed in sample order, so the
//! result does not depend on the thread count. Batch composition is a
//! function of (seed, step) only ([`EpochOrder`] over the training demos;
//! stream 0 of ChaCha8(seed) initializes the weights).
//!
//! Model selection: the run's [`ValidationSplit`] holds some training maps
//! out ([`Trainer::validation_demos`]); the learning rate of each update
//! follows the run's [`LrSchedule`].

use crate::adam::Adam;
use crate::batch_order::EpochOrder;
use crate::quant::{self, ScaleRule};
use crate::schedule::LrSchedule;
use crate::selection::ValidationSplit;
use crate::wall_loss;
use anyhow::{bail, ensure, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::cell::RefCell;
use svin_core::model::UpdateRule;
use svin_nn::float_plan::{float_reward, FloatScratch, Setup};
use svin_nn::loss::cross_entropy;
use svin_nn::model::FloatModel;
use svin_nn::net::presets::{new_model, NetPreset, PlanSettings};
use svin_nn::net::Net;
use svin_nn::vi::ViTape;
use svin_worlds::{Dataset, Demo, Label};

/// One training sample: map layers, goal and labelled states.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Map input layers (`ch * H * W`), goal layer not included.
    pub layers: &'a [f32],
    /// Goal cell.
    pub goal: (usize, usize),
    /// Labelled states.
    pub labels: &'a [Label],
    /// The map's true cost (`+inf` impassable), read by the wall term only; `None`
    /// where it is unknown (the benchmark's synthetic batches).
    pub cost: Option<&'a [f32]>,
}

#[derive(Default)]
struct Workspace {
    float: FloatScratch,
    tape: ViTape,
    gr: Vec<f32>,
    gq: Vec<(usize, [f32; 9])>,
}

thread_local! {
    static WS: RefCell<Workspace> = RefCell::new(Workspace::default());
}

/// Loss sum over the sample's labels and the gradient of `scale * loss sum`
/// with respect to the flat parameters; plus, with `wall_scale > 0` and the
/// sample's cost, `wall_scale` times the mean [`wall_loss`] over the map's cells
/// next to impassable ground (in the loss and the gradient).
pub fn sample_loss_grad(
    setup: &Setup,
    params: &[f32],
    s: &Sample,
    scale: f32,
    wall_scale: f32,
) -> (f64, Vec<f32>) {
    WS.with(|ws| {
        let ws = &mut *ws.borrow_mut();
        let p = &setup.vi;
        let r = float_reward(setup, params, s.layers, s.goal, &mut ws.float);
        ws.tape.forward(p, &r);
        ws.gq.clear();
        let mut loss = 0.0;
        for &(cell, a) in s.labels {
            let (row, col) = (cell as usize / p.w, cell as usize % p.w);
            let q = ws.tape.q_at(p, &r, row, col);
            let (l, mut g) = cross_entropy(&q, a as usize);
            loss += l;
            g.iter_mut().for_each(|v| *v *= scale);
            ws.gq.push((cell as usize, g));
        }
        if let (Some(cost), true) = (s.cost, wall_scale > 0.0) {
            let wall = wall_loss::push_wall_grads(p, &r, &ws.tape, cost, wall_scale, &mut ws.gq);
            // On the scale of the label loss sum, so that the batch mean adds it once.
            loss += wall / scale as f64;
        }
        ws.gr.resize(p.h * p.w, 0.0);
        ws.tape.backward(p, &r, &ws.gq, &mut ws.gr);
        let mut grad = vec![0.0f32; setup.net.n_params];
        setup
            .net
            .backward(params, p.h, p.w, &mut ws.float.net, &ws.gr, &mut grad);
        (loss, grad)
    })
}

/// Mean loss over all labelled states of the batch, plus `wall_weight` times
/// the wall term averaged over the samples (each sample's mean over its wall
/// cells), and its gradient; parallel across samples, reduced in sample order.
pub fn batch_loss_grad(
    setup: &Setup,
    params: &[f32],
    samples: &[Sample],
    wall_weight: f32,
) -> (f64, Vec<f32>) {
    let n_states: usize = samples.iter().map(|s| s.labels.len()).sum();
    let scale = 1.0 / n_states.max(1) as f32;
    let wall_scale = wall_weight / samples.len().max(1) as f32;
    let parts: Vec<(f64, Vec<f32>)> = samples
        .par_iter()
        .map(|s| sample_loss_grad(setup, params, s, scale, wall_scale))
        .collect();
    let mut grad = vec![0.0f32; setup.net.n_params];
    let mut loss = 0.0;
    for (l, g) in parts {
        loss += l;
        grad.iter_mut().zip(&g).for_each(|(a, b)| *a += b);
    }
    (loss / n_states.max(1) as f64, grad)
}

/// Hyper-parameters of a run (stored in its checkpoint).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct TrainConfig {
    /// Architecture.
    pub net: NetPreset,
    /// Adam learning rate.
    pub lr: f32,
    /// Demonstrations per step.
    pub batch: usize,
    /// VI updates k.
    pub k: usize,
    /// Discount.
    pub gamma: f32,
    /// Soft-update inverse temperature.
    pub beta: f32,
    /// Hard-max VIN instead of SVIN.
    pub hard: bool,
    /// Seed of initialization and batch order.
    pub seed: u64,
    /// Learning rate per step (the base rate is `lr`).
    pub schedule: LrSchedule,
    /// Training maps held out for model selection.
    pub validation: ValidationSplit,
    /// Quantization-aware training: every step runs forward and backward on the weights
    /// as `export --scales max-abs` deploys them (per-channel int8 rounding,
    /// [`quant::dequantized`]) and applies the gradient to the float weights
    /// (straight-through: rounding passes the gradient unchanged; max-abs clips nothing).
    /// The run's evaluations and saved models are then the deployed weights.
    pub qat: bool,
    /// Weight of the wall term ([`crate::wall_loss`]) against the demonstration loss;
    /// 0 = the paper's loss alone (and the checkpoints of version 2 and 3, before it).
    pub wall_weight: f32,
}

/// What identifies the dataset a run trains on (kept in its checkpoint: resuming refuses
/// another dataset).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct DatasetId {
    /// Grid height.
    pub height: usize,
    /// Grid width.
    pub width: usize,
    /// Generator seed.
    pub seed: u64,
    /// Number of maps.
    pub maps: usize,
    /// Training demonstrations.
    pub train: usize,
    /// Held-out demonstrations.
    pub test: usize,
}

impl DatasetId {
    /// The identity of `data`.
    pub fn of(data: &Dataset) -> Self {
        DatasetId {
            height: data.meta.height,
            width: data.meta.width,
            seed: data.meta.seed,
            maps: data.maps.len(),
            train: data.train.len(),
            test: data.test.len(),
        }
    }
}

/// The training state of a run.
pub struct Trainer {
    /// Hyper-parameters.
    pub config: TrainConfig,
    model: FloatModel,
    setup: Setup,
    params: Vec<f32>,
    pub(crate) adam: Adam,
    /// Steps taken.
    pub step: u64,
    labels: Vec<Vec<Label>>,
    /// Indices into the dataset's training demos: trained on, and held out.
    train_idx: Vec<usize>,
    val_idx: Vec<usize>,
    pub(crate) dataset: DatasetId,
    order: EpochOrder,
}

impl Trainer {
    /// A new run on `data` (which it validates).
    pub fn new(config: TrainConfig, data: &Dataset) -> Result<Self> {
        ensure!(config.batch >= 1, "batch must be >= 1");
        ensure!(
            config.lr.is_finite() && config.lr > 0.0,
            "learning rate must be positive"
        );
        wall_loss::check_weight(config.wall_weight, data)?;
        let plan = PlanSettings {
            gamma: config.gamma,
            k: config.k,
            beta: config.beta,
            step_weights: data.meta.step_weights,
            update: if config.hard {
                UpdateRule::Hard
            } else {
                UpdateRule::Soft
            },
        };
        let (h, w) = (data.meta.height, data.meta.width);
        let model = new_model(
            config.net,
            h,
            w,
            &data.meta.map_channels,
            &plan,
            config.seed,
        )?;
        let adam = Adam::new(Net::from_model(&model)?.n_params, config.lr);
        Self::assemble(config, model, adam, 0, data)
    }

    pub(crate) fn assemble(
        config: TrainConfig,
        model: FloatModel,
        adam: Adam,
        step: u64,
        data: &Dataset,
    ) -> Result<Self> {
        ensure!(
            !data.train.is_empty(),
            "dataset has no training demonstrations"
        );
        let (h, w) = (data.meta.height, data.meta.width);
        let setup = Setup::from_model(&model, h, w)?;
        ensure!(
            model.map_channels == data.meta.map_channels,
            "model inputs {:?} do not match the dataset's {:?}",
            model.map_channels,
            data.meta.map_channels
        );
        let params = setup.net.params_of(&model);
        if adam.m.len() != params.len() || adam.v.len() != params.len() {
            bail!("optimizer state does not match the model");
        }
        config.validation.check()?;
        let (train_idx, val_idx) = config.validation.carve(&data.train);
        let train: Vec<Demo> = train_idx.iter().map(|&i| data.train[i].clone()).collect();
        let labels = data.labels_of(&train)?;
        let order = EpochOrder::new(config.seed, labels.len());
        Ok(Trainer {
            config,
            model,
            setup,
            params,
            adam,
            step,
            labels,
            train_idx,
            val_idx,
            dataset: DatasetId::of(data),
            order,
        })
    }

    /// Starts from the reward-net weights of `init` (a warm start, for example an SVIN
    /// fine-tuned from a trained VIN), keeping this run's own VI settings and a fresh
    /// optimizer. The two nets must have the same layers and inputs.
    pub fn init_weights_from(&mut self, init: &FloatModel) -> Result<()> {
        ensure!(
            self.step == 0,
            "weights can only be initialized before step 1"
        );
        ensure!(
            init.map_channels == self.model.map_channels,
            "model inputs {:?} do not match the dataset's {:?}",
            init.map_channels,
            self.model.map_channels
        );
        let (theirs, ours) = (Net::specs_of(init), Net::specs_of(&self.model));
        ensure!(
            theirs == ours,
            "its layers (in, out, kernel, activation) {theirs:?} are not those of this run's net {ours:?}"
        );
        Net::from_model(init)?;
        self.model.layers = init.layers.clone();
        self.params = self.setup.net.params_of(&self.model);
        Ok(())
    }

    /// Epochs done (fractional).
    pub fn epoch(&self) -> f64 {
        (self.step as f64 * self.config.batch as f64) / self.labels.len() as f64
    }

    /// Training demos per epoch.
    pub fn train_len(&self) -> usize {
        self.labels.len()
    }

    /// The demos trained on (the first `limit`; 0 = all), in dataset order.
    pub fn training_demos(&self, data: &Dataset, limit: usize) -> Vec<Demo> {
        pick(&data.train, &self.train_idx, limit)
    }

    /// The held-out validation demos (the first `limit`; 0 = all), in dataset order.
    pub fn validation_demos(&self, data: &Dataset, limit: usize) -> Vec<Demo> {
        pick(&data.train, &self.val_idx, limit)
    }

    /// Demo indices of the next batch.
    pub fn next_batch(&mut self) -> Vec<usize> {
        self.order.batch(self.step, self.config.batch)
    }

    /// The flat parameters the forward pass uses: the float weights, or under
    /// [`TrainConfig::qat`] their int8 rounding.
    fn forward_params(&self) -> Result<Cow<'_, [f32]>> {
        Ok(if self.config.qat {
            Cow::Owned(self.setup.net.params_of(&self.model()?))
        } else {
            Cow::Borrowed(&self.params)
        })
    }

    /// One optimizer step; returns the batch's mean loss before the update (an error only
    /// under QAT, when the weights can no longer be rounded to int8: non-finite ones).
    pub fn train_step(&mut self, data: &Dataset) -> Result<f64> {
        let idx = self.next_batch();
        let samples: Vec<Sample> = idx
            .iter()
            .map(|&i| {
                let d = &data.train[self.train_idx[i]];
                Sample {
                    layers: &data.maps[d.map].layers,
                    goal: (d.goal.0 as usize, d.goal.1 as usize),
                    labels: &self.labels[i],
                    cost: Some(&data.maps[d.map].cost),
                }
            })
            .collect();
        let (loss, grad) = batch_loss_grad(
            &self.setup,
            &self.forward_params()?,
            &samples,
            self.config.wall_weight,
        );
        self.adam.lr = self.config.schedule.lr_at(self.config.lr, self.step);
        self.adam.update(&mut self.params, &grad);
        self.step += 1;
        Ok(loss)
    }

    /// The model the run evaluates and saves: its current weights, or under
    /// [`TrainConfig::qat`] their int8 rounding (what export deploys; an error when the
    /// weights cannot be rounded: non-finite ones).
    pub fn model(&self) -> Result<FloatModel> {
        let m = self.float_model();
        if self.config.qat {
            quant::dequantized(&m, ScaleRule::MaxAbs)
                .with_context(|| format!("rounding the weights to int8 at step {}", self.step))
        } else {
            Ok(m)
        }
    }

    /// The model with the current float weights (under QAT, the ones the optimizer moves).
    pub fn float_model(&self) -> FloatModel {
        let mut m = self.model.clone();
        self.setup.net.store(&self.params, &mut m);
        m
    }

    /// Current flat parameters.
    pub fn params(&self) -> &[f32] {
        &self.params
    }
}

/// Clones of `demos[idx[..limit]]` (0 = all).
fn pick(demos: &[Demo], idx: &[usize], limit: usize) -> Vec<Demo> {
    let n = if limit == 0 {
        idx.len()
    } else {
        limit.min(idx.len())
    };
    idx[..n].iter().map(|&i| demos[i].clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adam_moves_against_gradient() {
        let mut a = Adam::new(2, 0.1);
        let mut p = [1.0f32, -1.0];
        a.update(&mut p, &[1.0, -1.0]);
        assert!((p[0] - 0.9).abs() < 1e-6 && (p[1] + 0.9).abs() < 1e-6);
    }
}
