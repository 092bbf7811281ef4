//! Training-step benchmark configurations (`svin-train bench`, `benches/`).
//!
//! Synthetic random inputs, as DESIGN.md section 8 measured PyTorch on:
//! (a) grid world 32x32, k = 64, batch 20, the paper's 1x1 net, 2 input
//! channels (obstacles + goal); (b) "terrain" 64x64, k = 150, batch 20, the
//! bench CNN, 2 input channels (image + goal). Each sample has 40 labelled
//! states at random cells with random valid actions. A step is the full
//! forward, backward and Adam update.

use crate::adam::Adam;
use crate::train::{batch_loss_grad, Sample};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;
use svin_nn::float_plan::Setup;
use svin_nn::net::presets::{init_params, NetPreset};
use svin_nn::net::Net;
use svin_nn::vi::{ViParams, DEFAULT_STEP_WEIGHTS};
use svin_worlds::Label;

/// One benchmark configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchConfig {
    /// (a) grid world.
    Gridworld,
    /// (b) terrain.
    Terrain,
}

impl std::str::FromStr for BenchConfig {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "gridworld" => Ok(BenchConfig::Gridworld),
            "terrain" => Ok(BenchConfig::Terrain),
            _ => Err(format!(
                "unknown configuration {s:?}; valid: {}",
                BenchConfig::NAMES.join(", ")
            )),
        }
    }
}

impl BenchConfig {
    /// Every configuration by name, as `FromStr` reads them.
    pub const NAMES: &'static [&'static str] = &["gridworld", "terrain"];

    /// Name used in the JSON output.
    pub fn name(self) -> &'static str {
        match self {
            BenchConfig::Gridworld => "gridworld",
            BenchConfig::Terrain => "terrain",
        }
    }
}

/// A ready-to-run benchmark: model, optimizer and a fixed batch.
pub struct BenchCase {
    setup: Setup,
    params: Vec<f32>,
    adam: Adam,
    layers: Vec<Vec<f32>>,
    goals: Vec<(usize, usize)>,
    labels: Vec<Vec<Label>>,
}

impl BenchCase {
    /// Builds a configuration with seeded random inputs.
    pub fn new(cfg: BenchConfig) -> Self {
        let (h, k, preset) = match cfg {
            BenchConfig::Gridworld => (32, 64, NetPreset::Gridworld),
            BenchConfig::Terrain => (64, 150, NetPreset::Bench),
        };
        let w = h;
        let net = Net::new(&preset.specs(2)).expect("preset is valid");
        let params = init_params(&net, 1);
        let adam = Adam::new(net.n_params, 1e-3);
        let vi = ViParams {
            h,
            w,
            k,
            gamma: 0.98,
            beta: 1.0,
            l: DEFAULT_STEP_WEIGHTS,
            hard: false,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let (mut layers, mut goals, mut labels) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..20 {
            layers.push(match cfg {
                BenchConfig::Gridworld => (0..h * w)
                    .map(|_| rng.random_bool(0.2) as u8 as f32)
                    .collect(),
                BenchConfig::Terrain => (0..h * w).map(|_| rng.random::<f32>()).collect(),
            });
            goals.push((rng.random_range(0..h), rng.random_range(0..w)));
            labels.push(
                (0..40)
                    .map(|_| {
                        let (r, c) = (rng.random_range(0..h), rng.random_range(0..w));
                        let a = loop {
                            let a = rng.random_range(0..9usize);
                            if vi.valid(r, c, a) {
                                break a;
                            }
                        };
                        ((r * w + c) as u32, a as u8)
                    })
                    .collect(),
            );
        }
        BenchCase {
            setup: Setup { net, vi },
            params,
            adam,
            layers,
            goals,
            labels,
        }
    }

    /// One full training step; returns the loss.
    pub fn step(&mut self) -> f64 {
        let samples: Vec<Sample> = (0..self.layers.len())
            .map(|i| Sample {
                layers: &self.layers[i],
                goal: self.goals[i],
                labels: &self.labels[i],
                cost: None,
            })
            .collect();
        let (loss, grad) = batch_loss_grad(&self.setup, &self.params, &samples, 0.0);
        self.adam.update(&mut self.params, &grad);
        loss
    }

    /// Mean wall-clock and process-CPU milliseconds per step over `steps`
    /// steps after `warmup` steps. CPU time (all threads, from
    /// `/proc/self/stat`, 10 ms ticks; NaN where unavailable) shows what a
    /// step costs when other processes compete for the cores.
    pub fn measure(&mut self, warmup: usize, steps: usize) -> (f64, f64) {
        for _ in 0..warmup {
            self.step();
        }
        let steps = steps.max(1);
        let c0 = process_cpu_s();
        let t = Instant::now();
        for _ in 0..steps {
            self.step();
        }
        let wall = t.elapsed().as_secs_f64() * 1e3 / steps as f64;
        let cpu = (process_cpu_s() - c0) * 1e3 / steps as f64;
        (wall, cpu)
    }
}

/// User + system CPU seconds of this process (Linux; NaN elsewhere).
pub fn process_cpu_s() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesized command name; utime and stime are the
    // 14th and 15th fields overall, in clock ticks (100 per second on Linux).
    let Some(rest) = s.rfind(')').map(|i| &s[i + 1..]) else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    match (
        f.get(11).and_then(|v| v.parse::<f64>().ok()),
        f.get(12).and_then(|v| v.parse::<f64>().ok()),
    ) {
        (Some(u), Some(st)) => (u + st) / 100.0,
        _ => f64::NAN,
    }
}
