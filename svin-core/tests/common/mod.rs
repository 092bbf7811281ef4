//! Shared helpers for svin-core's integration tests: model builders and a seeded RNG.
#![allow(dead_code, clippy::too_many_arguments)]

use svin_core::model::*;

/// SplitMix64: tiny deterministic RNG so tests need no extra crates.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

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
    }
}

pub const SQRT2: f32 = core::f32::consts::SQRT_2;
/// Default step weights: 1 for stay and straight moves, sqrt(2) for diagonals.
pub const DEFAULT_STEP: [f32; 9] = [1.0, 1.0, SQRT2, 1.0, SQRT2, 1.0, SQRT2, 1.0, SQRT2];

/// Owned layer description, turned into a borrowed [`LayerSpec`] for encoding.
#[derive(Clone, Debug)]
pub struct OwnedLayer {
    pub in_channels: u8,
    pub out_channels: u8,
    pub kernel: u8,
    pub activation: Activation,
    pub weights: Vec<u8>,
    pub scales: Vec<f32>,
    pub biases: Vec<f32>,
}

impl OwnedLayer {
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

pub fn encode(file: &ModelFile<'_>) -> Vec<u8> {
    let mut buf = vec![0u8; 1 << 20];
    let n = postcard::to_slice_crc32(file, &mut buf, MODEL_CRC.digest())
        .unwrap()
        .len();
    buf.truncate(n);
    buf
}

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

/// Smooth periodic wave in [-1, 1] with period 1 (piecewise parabola, no libm: glibc's
/// PowerPC sin/cos trap under qemu-ppc, and tests must run on the big-endian target too).
pub fn wave(x: f64) -> f64 {
    let t = x - (x as i64) as f64; // x >= 0 here
    if t < 0.5 {
        16.0 * t * (0.5 - t)
    } else {
        -16.0 * (t - 0.5) * (1.0 - t)
    }
}

/// Terrain-like inputs: smooth image in [0, 1] and elevation in about [-2, 2] (units of 10 m).
pub fn terrain_map(rng: &mut Rng, h: usize, w: usize) -> Vec<f32> {
    let (a, b, c, d) = (
        rng.range(0.01, 0.05),
        rng.range(0.01, 0.05),
        rng.range(0.0, 1.0),
        rng.range(0.0, 1.0),
    );
    let mut m = vec![0.0f32; 2 * h * w];
    for r in 0..h {
        for col in 0..w {
            let img =
                0.5 + 0.3 * (wave(a * r as f64 + c) * wave(b * col as f64 + d)) + 0.1 * rng.f64();
            let elev =
                1.5 * (wave(b * r as f64 + d) + wave(a * col as f64)) * 0.5 + 0.2 * rng.f64();
            m[r * w + col] = img as f32;
            m[h * w + r * w + col] = elev as f32;
        }
    }
    m
}
