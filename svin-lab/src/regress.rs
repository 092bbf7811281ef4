//! Supervised cost regression (ceiling (b) of `svin-lab ceiling`): the terrain reward-net
//! architecture trained to predict the hidden expert cost from the visible
//! layers, cell by cell, with the cost known on every training map. It bounds
//! what IRL can reach with that net: IRL only sees demonstrated paths.
//!
//! - *Input*: the net input of training ([`make_input`]) with the goal layer
//!   all zero, and the first layer's goal weights zero from the start (they
//!   then get zero gradients and stay zero): the cost is a property of the
//!   map, not of the goal, so the net is goal-independent by construction.
//! - *Target*: `ln(min(cost, cap))`, impassable cells (infinite cost) at
//!   `ln(cap)`. The log makes the squared error relative (a 10% error counts
//!   the same on cheap and dear ground, as it does for path choice) and keeps
//!   the finite costs (1 to ~28) from being drowned by the cap.
//! - *Output*: `exp` of the net output clamped to the targets' range
//!   `[0, ln(cap)]` (every generator cost is >= 1), so the planner gets a
//!   positive, finite cost; a cell the net calls impassable costs `cap`.
//! - *Loss*: mean squared error in log space over every cell of the batch.
//!
//! Determinism: as in [`svin_train::train`]: each map's gradient is computed by
//! one thread into its own vector and the vectors are summed in batch order;
//! the batch at step t is a function of (seed, t) ([`EpochOrder`] over the
//! training maps); the weights are [`init_params`] of the seed.

use anyhow::{ensure, Result};
use rayon::prelude::*;
use std::cell::RefCell;
use svin_nn::net::presets::{init_params, NetPreset};
use svin_nn::net::{make_input, Net, NetWorkspace};
use svin_train::adam::Adam;
use svin_train::batch_order::EpochOrder;
use svin_train::schedule::LrSchedule;
use svin_worlds::Dataset;

/// Settings of one regression run.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressConfig {
    /// Optimizer steps.
    pub steps: u64,
    /// Maps per step.
    pub batch: usize,
    /// Base Adam learning rate (cosine decay to 1% over `steps`).
    pub lr: f32,
    /// Cost that impassable cells are regressed to, and the largest cost predicted.
    pub cap: f32,
    /// Seed of initialization and batch order.
    pub seed: u64,
    /// The reward-net architecture regressed (the terrain presets).
    pub net: NetPreset,
}

impl RegressConfig {
    /// Checks the settings; the message names the bad one.
    pub fn validate(&self) -> Result<()> {
        ensure!(self.batch >= 1, "regression batch must be >= 1");
        ensure!(
            self.lr.is_finite() && self.lr > 0.0,
            "regression learning rate must be positive, got {}",
            self.lr
        );
        ensure!(
            self.cap.is_finite() && self.cap > 1.0,
            "regression cap must be a finite cost > 1, got {}",
            self.cap
        );
        Ok(())
    }
}

/// The regression target of one cell's cost: `ln(min(cost, cap))` (+inf -> `ln(cap)`).
pub fn target_of(cost: f32, cap: f32) -> f32 {
    cost.min(cap).ln()
}

/// The planner's cost for one net output: `exp` of it clamped to `[0, ln(cap)]`.
pub fn cost_of_output(y: f32, cap: f32) -> f32 {
    y.clamp(0.0, cap.ln()).exp()
}

#[derive(Default)]
struct Scratch {
    input: Vec<f32>,
    net: NetWorkspace,
    grad_out: Vec<f32>,
}

thread_local! {
    static WS: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// A regression run: the net, its weights and optimizer, and the training maps.
pub struct CostRegressor {
    config: RegressConfig,
    net: Net,
    params: Vec<f32>,
    adam: Adam,
    schedule: LrSchedule,
    h: usize,
    w: usize,
    /// Indices of the maps trained on (those of the training demos), ascending.
    maps: Vec<usize>,
    order: EpochOrder,
    /// Steps taken.
    pub step: u64,
}

impl CostRegressor {
    /// A fresh run on the maps of `data`'s training demos.
    pub fn new(config: RegressConfig, data: &Dataset) -> Result<Self> {
        config.validate()?;
        let mut maps: Vec<usize> = data.train.iter().map(|d| d.map).collect();
        maps.sort_unstable();
        maps.dedup();
        ensure!(!maps.is_empty(), "no training maps to regress the cost on");
        ensure!(
            maps.iter().all(|&m| m < data.maps.len()),
            "a training demo refers to a missing map"
        );
        let c = data.channels();
        let net = Net::new(&config.net.specs(c + 1))?;
        let mut params = init_params(&net, config.seed);
        zero_goal_weights(&net, c, &mut params);
        let adam = Adam::new(net.n_params, config.lr);
        let schedule = LrSchedule::Cosine {
            steps: config.steps,
        };
        let order = EpochOrder::new(config.seed, maps.len());
        Ok(CostRegressor {
            config,
            net,
            params,
            adam,
            schedule,
            h: data.meta.height,
            w: data.meta.width,
            maps,
            order,
            step: 0,
        })
    }

    /// The settings.
    pub fn config(&self) -> &RegressConfig {
        &self.config
    }

    /// Maps trained on.
    pub fn train_maps(&self) -> usize {
        self.maps.len()
    }

    /// The architecture.
    pub fn net(&self) -> &Net {
        &self.net
    }

    /// Current flat parameters.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// One Adam step on the next batch; returns the batch's mean squared error
    /// (log space) before the update.
    pub fn train_step(&mut self, data: &Dataset) -> f64 {
        let order = self.order.batch(self.step, self.config.batch);
        let idx: Vec<usize> = order.iter().map(|&i| self.maps[i]).collect();
        let cells = (idx.len() * self.h * self.w) as f64;
        let scale = (2.0 / cells) as f32;
        let parts: Vec<(f64, Vec<f32>)> = idx
            .par_iter()
            .map(|&m| self.map_loss_grad(data, m, Some(scale)))
            .collect();
        let mut grad = vec![0.0f32; self.net.n_params];
        let mut sse = 0.0;
        for (l, g) in parts {
            sse += l;
            grad.iter_mut().zip(&g).for_each(|(a, b)| *a += b);
        }
        self.adam.lr = self.schedule.lr_at(self.config.lr, self.step);
        self.adam.update(&mut self.params, &grad);
        self.step += 1;
        sse / cells
    }

    /// Squared-error sum of map `m` and, with `scale`, the gradient of
    /// `scale / 2 * sum` (empty without).
    fn map_loss_grad(&self, data: &Dataset, m: usize, scale: Option<f32>) -> (f64, Vec<f32>) {
        let (h, w, cap) = (self.h, self.w, self.config.cap);
        let map = &data.maps[m];
        WS.with(|ws| {
            let ws = &mut *ws.borrow_mut();
            make_input(&map.layers, h, w, None, &mut ws.input);
            let y = self.net.forward(&self.params, &ws.input, h, w, &mut ws.net);
            ws.grad_out.clear();
            let mut sse = 0.0f64;
            for (&yv, &c) in y.iter().zip(&map.cost) {
                let e = yv - target_of(c, cap);
                sse += (e as f64) * (e as f64);
                ws.grad_out.push(e * scale.unwrap_or(0.0));
            }
            if scale.is_none() {
                return (sse, Vec::new());
            }
            let mut grad = vec![0.0f32; self.net.n_params];
            let (net_ws, g_out) = (&mut ws.net, &ws.grad_out);
            self.net
                .backward(&self.params, h, w, net_ws, g_out, &mut grad);
            (sse, grad)
        })
    }

    /// Mean squared error (log space) over every cell of `maps`, parallel, summed in order.
    pub fn mse(&self, data: &Dataset, maps: &[usize]) -> f64 {
        let sse: Vec<f64> = maps
            .par_iter()
            .map(|&m| self.map_loss_grad(data, m, None).0)
            .collect();
        self.mean_error(&sse)
    }

    /// The mean squared error per cell of maps whose squared-error sums are `sse`
    /// (summed in order).
    pub fn mean_error(&self, sse: &[f64]) -> f64 {
        sse.iter().sum::<f64>() / (sse.len().max(1) * self.h * self.w) as f64
    }

    /// The regressed cost of map `m` for the planner (`row * W + col`, positive, <= cap),
    /// and the map's squared-error sum (log space) as [`Self::mse`] counts it.
    pub fn predict(&self, data: &Dataset, m: usize) -> (Vec<f32>, f64) {
        let (h, w, cap) = (self.h, self.w, self.config.cap);
        let map = &data.maps[m];
        WS.with(|ws| {
            let ws = &mut *ws.borrow_mut();
            make_input(&map.layers, h, w, None, &mut ws.input);
            let y = self.net.forward(&self.params, &ws.input, h, w, &mut ws.net);
            let mut sse = 0.0f64;
            for (&yv, &c) in y.iter().zip(&map.cost) {
                let e = yv - target_of(c, cap);
                sse += (e as f64) * (e as f64);
            }
            (y.iter().map(|&v| cost_of_output(v, cap)).collect(), sse)
        })
    }
}

/// Zeroes the first layer's weights on the goal channel (input channel `goal_ch`).
fn zero_goal_weights(net: &Net, goal_ch: usize, params: &mut [f32]) {
    let l = &net.layers[0];
    let kk = l.kernel * l.kernel;
    for o in 0..l.cout {
        let at = l.w_off + (o * l.cin + goal_ch) * kk;
        params[at..at + kk].iter_mut().for_each(|v| *v = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_worlds::terrain::{generate_dataset, TerrainDatasetParams};

    fn tiny() -> Dataset {
        let p = TerrainDatasetParams {
            tiles: 6,
            size: 24,
            demos_per_tile: 2,
            test_fraction: 0.34,
            ..Default::default()
        };
        generate_dataset(&p, 5, &|| {})
    }

    fn config(steps: u64) -> RegressConfig {
        RegressConfig {
            steps,
            batch: 2,
            lr: 3e-3,
            cap: 100.0,
            seed: 9,
            net: NetPreset::Terrain,
        }
    }

    fn bytes(p: &[f32]) -> Vec<u8> {
        p.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    #[test]
    fn target_and_output_transforms() {
        assert_eq!(target_of(1.0, 100.0), 0.0);
        assert_eq!(target_of(f32::INFINITY, 100.0), 100f32.ln());
        assert_eq!(cost_of_output(-3.0, 100.0), 1.0);
        assert!((cost_of_output(1e9, 100.0) - 100.0).abs() < 1e-3);
        assert!((cost_of_output(2f32.ln(), 100.0) - 2.0).abs() < 1e-6);
    }

    #[test]
    fn regression_fits_and_is_deterministic() {
        let data = tiny();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut r = CostRegressor::new(config(150), &data).unwrap();
                let maps = r.maps.clone();
                let before = r.mse(&data, &maps);
                for _ in 0..150 {
                    assert!(r.train_step(&data).is_finite());
                }
                (before, r.mse(&data, &maps), bytes(r.params()), r)
            })
        };
        let (before, after, p1, r) = run(1);
        assert!(after < 0.5 * before, "MSE {before} -> {after}");
        let (_, _, p2, _) = run(2);
        assert_eq!(p1, p2, "same seed, different bytes across thread counts");
        // The goal weights stay zero, so the net ignores the goal.
        let mut z = vec![1.0f32; r.net().n_params];
        zero_goal_weights(r.net(), data.channels(), &mut z);
        for (i, (&p, &m)) in r.params().iter().zip(&z).enumerate() {
            assert!(m != 0.0 || p == 0.0, "goal weight {i} moved to {p}");
        }
        let (cost, sse) = r.predict(&data, data.test[0].map);
        assert_eq!(sse, r.map_loss_grad(&data, data.test[0].map, None).0);
        assert!(cost
            .iter()
            .all(|&c| (1.0..=100.0 * (1.0 + 1e-6)).contains(&c)));
    }
}
