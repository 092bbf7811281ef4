//! How a reward net uses its ReLUs on real inputs: per layer and channel, the share of
//! cells where the unit is active (pre-activation > 0), and the spread of the reward map.
//!
//! A net whose units are active on every cell is a linear filter of its inputs, whose
//! reward barely varies; a channel active nowhere is dead. The small terrain SVIN
//! trained at lr 1e-3 sat on a plateau of the first kind (`svin-lab inspect` shows it).

use anyhow::{ensure, Result};
use serde::Serialize;
use svin_nn::model::FloatModel;
use svin_nn::net::{make_input, Net, NetWorkspace};
use svin_worlds::{Dataset, Demo};

/// Activity of one ReLU layer.
#[derive(Debug, Clone, Serialize)]
pub struct LayerActivity {
    /// Layer index (0 = first).
    pub layer: usize,
    /// Per output channel, the share of cells (over every inspected input) where it is
    /// active.
    pub active_share: Vec<f64>,
}

/// Mean, standard deviation and range of the reward over every inspected cell.
#[derive(Debug, Clone, Serialize)]
pub struct RewardSpread {
    /// Mean.
    pub mean: f64,
    /// Population standard deviation.
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// What [`net_activity`] measured.
#[derive(Debug, Clone, Serialize)]
pub struct NetActivity {
    /// Inputs (map and goal) inspected.
    pub inputs: usize,
    /// Cells per input.
    pub cells: usize,
    /// Every ReLU layer, in order (identity layers have no activity to report).
    pub relu_layers: Vec<LayerActivity>,
    /// The reward map (the last layer's output).
    pub reward: RewardSpread,
}

/// Runs `m`'s reward net on the map and goal of each of `demos` (of `data`) and counts,
/// per ReLU channel, the cells where it is active.
pub fn net_activity(m: &FloatModel, data: &Dataset, demos: &[Demo]) -> Result<NetActivity> {
    ensure!(!demos.is_empty(), "no demonstrations to inspect");
    let net = Net::from_model(m)?;
    let params = net.params_of(m);
    let (h, w) = (m.grid_height, m.grid_width);
    let hw = h * w;
    let mut ws = NetWorkspace::default();
    let mut x = Vec::new();
    let mut active: Vec<Vec<u64>> = net.layers.iter().map(|l| vec![0; l.cout]).collect();
    let (mut sum, mut sum_sq) = (0.0f64, 0.0f64);
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for d in demos {
        let layers = &data.maps[d.map].layers;
        ensure!(
            layers.len() == (net.in_channels() - 1) * hw,
            "map {} has {} values, the model takes {} map layers of {h}x{w}",
            d.map,
            layers.len(),
            net.in_channels() - 1
        );
        let goal = (usize::from(d.goal.0), usize::from(d.goal.1));
        make_input(layers, h, w, Some(goal), &mut x);
        let reward = net.forward(&params, &x, h, w, &mut ws);
        for &r in reward {
            let r = f64::from(r);
            sum += r;
            sum_sq += r * r;
            min = min.min(r);
            max = max.max(r);
        }
        for (i, counts) in active.iter_mut().enumerate() {
            if !net.layers[i].relu {
                continue;
            }
            for (c, ch) in counts.iter_mut().zip(ws.layer_output(i).chunks_exact(hw)) {
                *c += ch.iter().filter(|&&v| v > 0.0).count() as u64;
            }
        }
    }
    let n = (demos.len() * hw) as f64;
    let mean = sum / n;
    Ok(NetActivity {
        inputs: demos.len(),
        cells: hw,
        relu_layers: active
            .into_iter()
            .enumerate()
            .filter(|(i, _)| net.layers[*i].relu)
            .map(|(layer, counts)| LayerActivity {
                layer,
                active_share: counts.into_iter().map(|c| c as f64 / n).collect(),
            })
            .collect(),
        reward: RewardSpread {
            mean,
            std: (sum_sq / n - mean * mean).max(0.0).sqrt(),
            min,
            max,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_nn::net::presets::small_terrain_test_model;

    fn one_map_dataset(h: usize, w: usize) -> (Dataset, Vec<Demo>) {
        let layers: Vec<f32> = (0..2 * h * w).map(|i| (i % 7) as f32 / 7.0).collect();
        let data = Dataset::one_terrain_map(h, w, layers, vec![]);
        let demo = Demo {
            map: 0,
            goal: (1, 2),
            path: vec![(1, 2)],
        };
        (data, vec![demo])
    }

    /// A bias far above every pre-activation makes its channel active everywhere, one far
    /// below makes it dead; the reward of an all-zero last layer is its bias exactly.
    #[test]
    fn counts_active_and_dead_channels() {
        let (h, w) = (6, 5);
        let (data, demos) = one_map_dataset(h, w);
        let mut m = small_terrain_test_model(h, w);
        m.layers[0].biases[0] = 1e6;
        m.layers[0].biases[1] = -1e6;
        let last = m.layers.len() - 1;
        m.layers[last].weights.iter_mut().for_each(|v| *v = 0.0);
        m.layers[last].biases[0] = -2.5;
        let a = net_activity(&m, &data, &demos).unwrap();
        assert_eq!(a.relu_layers.len(), 2);
        assert_eq!(a.relu_layers[0].active_share[0], 1.0);
        assert_eq!(a.relu_layers[0].active_share[1], 0.0);
        let r = &a.reward;
        assert_eq!((r.mean, r.std, r.min, r.max), (-2.5, 0.0, -2.5, -2.5));
        assert_eq!(a.cells, h * w);
    }
}
