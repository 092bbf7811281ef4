//! Named architectures and their initialization.

use super::Net;
use crate::model::FloatModel;
use anyhow::Result;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use svin_core::model::{Activation, MapChannel, UpdateRule};
use Activation::{Identity, Relu};

/// A named reward-net architecture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NetPreset {
    /// The paper's grid-world net: conv1x1(c->16)+ReLU, conv1x1(16->1).
    Gridworld,
    /// A wider and deeper 1x1 grid-world net: conv1x1(c->64)+ReLU,
    /// conv1x1(64->32)+ReLU, conv1x1(32->1) (a capacity try on the grid world).
    GridworldWide,
    /// Our terrain net, small enough for a microcontroller (4.7k weights for
    /// 3 inputs): conv5x5(c->16)+ReLU, conv3x3(16->16)+ReLU,
    /// conv3x3(16->8)+ReLU, conv1x1(8->1).
    Terrain,
    /// A smaller terrain net for the net-size comparison (1.2k weights for 3
    /// inputs, about a quarter of `terrain`'s MACs): conv5x5(c->8)+ReLU,
    /// conv3x3(8->8)+ReLU, conv1x1(8->1).
    TerrainSmall,
    /// The benchmark net of DESIGN.md section 8: conv5x5(c->32)+ReLU,
    /// conv3x3(32->32)+ReLU, conv3x3(32->16)+ReLU, conv1x1(16->1).
    Bench,
}

/// Every preset, in [`NetPreset::NAMES`] order.
const ALL: [NetPreset; 5] = [
    NetPreset::Gridworld,
    NetPreset::GridworldWide,
    NetPreset::Terrain,
    NetPreset::TerrainSmall,
    NetPreset::Bench,
];

impl std::str::FromStr for NetPreset {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        ALL.into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown net {s:?}; valid: {}", NetPreset::NAMES.join(", ")))
    }
}

impl std::fmt::Display for NetPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl NetPreset {
    /// Every preset by name (the command line's), as `FromStr` reads them.
    pub const NAMES: &'static [&'static str] = &[
        "gridworld",
        "gridworld-wide",
        "terrain",
        "terrain-small",
        "bench",
    ];

    /// The preset's name on the command line (`terrain-small`).
    pub fn name(self) -> &'static str {
        match self {
            NetPreset::Gridworld => "gridworld",
            NetPreset::GridworldWide => "gridworld-wide",
            NetPreset::Terrain => "terrain",
            NetPreset::TerrainSmall => "terrain-small",
            NetPreset::Bench => "bench",
        }
    }

    /// Layers `(in, out, kernel, activation)` for `cin` input channels (goal included).
    pub fn specs(self, cin: usize) -> Vec<(usize, usize, usize, Activation)> {
        match self {
            NetPreset::Gridworld => vec![(cin, 16, 1, Relu), (16, 1, 1, Identity)],
            NetPreset::GridworldWide => {
                vec![(cin, 64, 1, Relu), (64, 32, 1, Relu), (32, 1, 1, Identity)]
            }
            NetPreset::Terrain => vec![
                (cin, 16, 5, Relu),
                (16, 16, 3, Relu),
                (16, 8, 3, Relu),
                (8, 1, 1, Identity),
            ],
            NetPreset::TerrainSmall => {
                vec![(cin, 8, 5, Relu), (8, 8, 3, Relu), (8, 1, 1, Identity)]
            }
            NetPreset::Bench => vec![
                (cin, 32, 5, Relu),
                (32, 32, 3, Relu),
                (32, 16, 3, Relu),
                (16, 1, 1, Identity),
            ],
        }
    }
}

/// PyTorch's default convolution init: weights and biases uniform in
/// `+-1/sqrt(fan_in)`, drawn in parameter order from ChaCha8(seed).
pub fn init_params(net: &Net, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p = vec![0.0f32; net.n_params];
    for l in &net.layers {
        let bound = 1.0 / ((l.cin * l.kernel * l.kernel) as f32).sqrt();
        for v in &mut p[l.w_off..l.b_off + l.cout] {
            *v = rng.random_range(-bound..bound);
        }
    }
    p
}

/// Value-iteration settings stored in a model.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSettings {
    /// Discount.
    pub gamma: f32,
    /// Updates k.
    pub k: usize,
    /// Softmax inverse temperature.
    pub beta: f32,
    /// Per-action weights l_a.
    pub step_weights: [f32; 9],
    /// Soft or hard.
    pub update: UpdateRule,
}

/// A freshly initialized float model.
pub fn new_model(
    preset: NetPreset,
    h: usize,
    w: usize,
    map_channels: &[MapChannel],
    plan: &PlanSettings,
    seed: u64,
) -> Result<FloatModel> {
    let net = Net::new(&preset.specs(map_channels.len() + 1))?;
    let params = init_params(&net, seed);
    Ok(FloatModel {
        grid_height: h,
        grid_width: w,
        map_channels: map_channels.to_vec(),
        gamma: plan.gamma,
        iterations: plan.k,
        beta: plan.beta,
        step_weights: plan.step_weights,
        update: plan.update,
        units: Some(svin_worlds::units::input_units(map_channels)),
        layers: net.float_layers(&params),
    })
}

/// A `terrain-small` model (image and elevation, soft, k 4, unit step weights, seed 3) on an
/// `h x w` grid: the small real net that the reward-net tests of every crate run.
pub fn small_terrain_test_model(h: usize, w: usize) -> FloatModel {
    let plan = PlanSettings {
        gamma: 1.0,
        k: 4,
        beta: 1.0,
        step_weights: [1.0; 9],
        update: UpdateRule::Soft,
    };
    let ch = [MapChannel::OrbitalImage, MapChannel::Elevation];
    new_model(NetPreset::TerrainSmall, h, w, &ch, &plan, 3).expect("a valid preset")
}
