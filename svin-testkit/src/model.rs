//! Model building for tests: owned layers, configurations, model-file encoding (svin-core's
//! encoder) and
//! the small hand-set models the tests plan with.
#![allow(clippy::too_many_arguments)]

use svin_core::model::*;

use crate::Rng;

/// A model configuration with the king-move action model (the only one).
pub fn config(
    h: u16,
    w: u16,
    map_channels: &[MapChannel],
    gamma: f32,
    k: u16,
    beta: f32,
    step: [f32; 9],
    rule: UpdateRule,
) -> ModelConfig {
    ModelConfig {
        grid_height: h,
        grid_width: w,
        map_channels: heapless::Vec::from_slice(map_channels).unwrap(),
        gamma,
        iterations: k,
        beta,
        step_weights: step,
        update: rule,
        action_model: ActionModel::KingWithStay,
        units: units_for(map_channels),
    }
}

/// The units of a test model: the synthetic terrain's (1 m cells, elevation in units of
/// 10 m) when a layer is an image or an elevation, else an abstract grid.
pub fn units_for(map_channels: &[MapChannel]) -> InputUnits {
    let has = |c: MapChannel| map_channels.contains(&c);
    InputUnits {
        cell_size_m: if has(MapChannel::OrbitalImage) || has(MapChannel::Elevation) {
            1.0
        } else {
            0.0
        },
        elevation_unit_m: if has(MapChannel::Elevation) {
            10.0
        } else {
            0.0
        },
    }
}

/// sqrt(2), the diagonal step weight.
pub const SQRT2: f32 = core::f32::consts::SQRT_2;
/// Default step weights: 1 for stay and straight moves, sqrt(2) for diagonals.
pub const DEFAULT_STEP: [f32; 9] = [1.0, 1.0, SQRT2, 1.0, SQRT2, 1.0, SQRT2, 1.0, SQRT2];

/// Owned layer description, turned into a borrowed [`LayerSpec`] for encoding.
#[derive(Clone, Debug)]
pub struct OwnedLayer {
    /// Input channels.
    pub in_channels: u8,
    /// Output channels.
    pub out_channels: u8,
    /// Kernel size (odd).
    pub kernel: u8,
    /// Activation after scale and bias.
    pub activation: Activation,
    /// int8 weights as bytes, `[co][ci][ky][kx]`.
    pub weights: Vec<u8>,
    /// One scale per output channel.
    pub scales: Vec<f32>,
    /// One bias per output channel.
    pub biases: Vec<f32>,
}

impl OwnedLayer {
    /// The borrowed layer of a model file.
    pub fn spec(&self) -> LayerSpec<'_> {
        LayerSpec {
            in_channels: self.in_channels,
            out_channels: self.out_channels,
            kernel: self.kernel,
            activation: self.activation,
            weights: &self.weights,
            scales: heapless::Vec::from_slice(&self.scales).unwrap(),
            biases: heapless::Vec::from_slice(&self.biases).unwrap(),
        }
    }
}

/// Encodes a model file (postcard + CRC-32 trailer) with svin-core's encoder,
/// [`ModelFile::encode_to_slice`], into a buffer of [`ModelFile::encoded_len`] bytes.
pub fn encode(file: &ModelFile<'_>) -> Vec<u8> {
    let mut out = vec![0u8; file.encoded_len()];
    let n = file
        .encode_to_slice(&mut out)
        .expect("a buffer of encoded_len bytes holds the file");
    out.truncate(n);
    out
}

/// Encodes a model file of `cfg` and `layers`.
pub fn encode_layers(cfg: ModelConfig, layers: &[OwnedLayer]) -> Vec<u8> {
    let specs: Vec<LayerSpec<'_>> = layers.iter().map(|l| l.spec()).collect();
    let file = ModelFile {
        magic: MODEL_MAGIC,
        version: MODEL_FORMAT_VERSION,
        config: cfg,
        layers: heapless::Vec::from_slice(&specs).unwrap(),
    };
    encode(&file)
}

/// A model whose reward is exactly map channel 0 (1x1 conv, weight 1 on the map layer and 0 on
/// the goal layer, scale 1, bias 0): lets tests feed reward maps directly.
pub fn direct_reward_model(
    h: u16,
    w: u16,
    gamma: f32,
    k: u16,
    beta: f32,
    step: [f32; 9],
    rule: UpdateRule,
) -> Vec<u8> {
    let layer = OwnedLayer {
        in_channels: 2,
        out_channels: 1,
        kernel: 1,
        activation: Activation::Identity,
        weights: vec![1, 0],
        scales: vec![1.0],
        biases: vec![0.0],
    };
    encode_layers(
        config(h, w, &[MapChannel::Elevation], gamma, k, beta, step, rule),
        &[layer],
    )
}

/// Random int8 conv layer.
pub fn random_layer(
    rng: &mut Rng,
    cin: u8,
    cout: u8,
    k: u8,
    act: Activation,
    wscale: f64,
) -> OwnedLayer {
    let n = cout as usize * cin as usize * k as usize * k as usize;
    OwnedLayer {
        in_channels: cin,
        out_channels: cout,
        kernel: k,
        activation: act,
        weights: (0..n)
            .map(|_| (rng.below(255) as i32 - 127) as i8 as u8)
            .collect(),
        scales: (0..cout)
            .map(|_| (rng.range(0.3, 1.0) * wscale) as f32)
            .collect(),
        biases: (0..cout).map(|_| rng.range(-0.2, 0.2) as f32).collect(),
    }
}

/// The largest shipped terrain net shape: conv5x5(3->16)+ReLU, conv3x3(16->16)+ReLU,
/// conv3x3(16->8)+ReLU, conv1x1(8->1), random weights with realistic magnitudes.
pub fn terrain_layers(rng: &mut Rng) -> Vec<OwnedLayer> {
    vec![
        random_layer(rng, 3, 16, 5, Activation::Relu, 1.0 / (127.0 * 8.0)),
        random_layer(rng, 16, 16, 3, Activation::Relu, 1.0 / (127.0 * 8.0)),
        random_layer(rng, 16, 8, 3, Activation::Relu, 1.0 / (127.0 * 8.0)),
        random_layer(rng, 8, 1, 1, Activation::Identity, 1.0 / (127.0 * 2.0)),
    ]
}

/// A tiny hand-set terrain model (1x1 net on the orbital image and the goal layer:
/// `R = 0.47 * image + 10 * goal - 1.5`, soft update, gamma 0.98) on a `grid x grid` grid
/// with k = `k`, for simulator tests and smoke runs that must not depend on shipped weights.
pub fn synthetic_model(grid: u16, k: u16) -> Vec<u8> {
    let layer = OwnedLayer {
        in_channels: 2,
        out_channels: 1,
        kernel: 1,
        activation: Activation::Identity,
        weights: vec![6i8 as u8, 127i8 as u8],
        scales: vec![10.0f32 / 127.0],
        biases: vec![-1.5],
    };
    encode_layers(
        config(
            grid,
            grid,
            &[MapChannel::OrbitalImage],
            0.98,
            k,
            1.0,
            DEFAULT_STEP,
            UpdateRule::Soft,
        ),
        &[layer],
    )
}
