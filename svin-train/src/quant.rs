//! Symmetric int8 per-output-channel quantization of a [`FloatModel`] into the
//! model file of DESIGN.md section 6 (`weights/*.svin`).
//!
//! For every layer and output channel `co`: `scale = max_i |w[co][i]| / 127`
//! (computed in f64, stored as f32; [`ScaleRule::MaxAbs`], the default) or the
//! scale among 60-100% of that with the least squared weight error
//! ([`ScaleRule::Mse`], `export --scales mse`), and `q = round(w / scale)` (f64
//! division, round half away from zero), clamped to `[-127, 127]`. `-128` is never used,
//! so the range is symmetric. A channel whose weights are all zero gets scale
//! 1.0 (the file requires scales > 0; the weights are 0 either way). Biases are
//! stored as f32 unchanged. The file is written with svin-core's own serde types
//! ([`svin_core::model::ModelFile`]) by svin-core's own encoder
//! ([`svin_core::model::ModelFile::encode_to_slice`]), so there is one schema and one writer.

use anyhow::{ensure, Context, Result};
use svin_core::model::{
    ActionModel, LayerSpec, ModelConfig, ModelFile, MAX_CHANNELS, MAX_LAYERS, MAX_MAP_CHANNELS,
    MODEL_FORMAT_VERSION, MODEL_MAGIC,
};
use svin_nn::model::{FloatLayer, FloatModel};

/// One quantized layer, owning its weights (the file borrows them).
#[derive(Debug, Clone, PartialEq)]
pub struct QuantLayer {
    /// Input channels.
    pub in_channels: usize,
    /// Output channels.
    pub out_channels: usize,
    /// Kernel side.
    pub kernel: usize,
    /// Activation.
    pub activation: svin_core::model::Activation,
    /// int8 weights, layout `[out][in][ky][kx]`.
    pub weights: Vec<i8>,
    /// Per-output-channel scale (real weight = int8 * scale).
    pub scales: Vec<f32>,
    /// Per-output-channel bias.
    pub biases: Vec<f32>,
}

/// How each output channel's scale is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ScaleRule {
    /// `max |w| / 127`: no weight is clipped.
    #[default]
    MaxAbs,
    /// The scale among `max |w| / 127 * (1 - j / 200)`, j = 0..=80 (down to 60%), with the
    /// least squared weight error `sum (w - q * scale)^2` (the largest on ties): a step
    /// that fits the channel's weights better, clipping its largest ones where that pays
    /// (measured on the shipped terrain SVIN: deployed f32 accuracy 77.12% -> 77.15%,
    /// float 77.31%).
    Mse,
}

impl ScaleRule {
    /// Every rule by name, as [`ScaleRule::name`] writes and `FromStr` reads them.
    pub const NAMES: &'static [&'static str] = &["max-abs", "mse"];

    /// The rule's name (`max-abs`, `mse`), as the model card records it.
    pub fn name(self) -> &'static str {
        match self {
            ScaleRule::MaxAbs => "max-abs",
            ScaleRule::Mse => "mse",
        }
    }
}

impl std::str::FromStr for ScaleRule {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "max-abs" => Ok(ScaleRule::MaxAbs),
            "mse" => Ok(ScaleRule::Mse),
            _ => Err(format!(
                "unknown scale rule {s:?}; valid: {}",
                ScaleRule::NAMES.join(", ")
            )),
        }
    }
}

/// Clip ratios [`ScaleRule::Mse`] tries, in 0.5% steps.
const MSE_STEPS: u32 = 80;

/// `round(w / scale)` (f64, half away from zero) clamped to [-127, 127].
fn quantize_weight(w: f32, scale: f32) -> i8 {
    (f64::from(w) / f64::from(scale))
        .round()
        .clamp(-127.0, 127.0) as i8
}

/// The channel scale of `ws` by `rule`, from `max_abs = max |w| > 0`.
fn channel_scale(ws: &[f32], max_abs: f64, rule: ScaleRule) -> f32 {
    let full = (max_abs / 127.0) as f32;
    if rule == ScaleRule::MaxAbs {
        return full;
    }
    let err = |scale: f32| -> f64 {
        ws.iter()
            .map(|&w| {
                let d = f64::from(w) - f64::from(quantize_weight(w, scale)) * f64::from(scale);
                d * d
            })
            .sum()
    };
    let mut best = (err(full), full);
    for j in 1..=MSE_STEPS {
        let scale = (max_abs / 127.0 * (1.0 - f64::from(j) / 200.0)) as f32;
        let e = err(scale);
        if e < best.0 {
            best = (e, scale);
        }
    }
    best.1
}

/// Quantizes one float layer, its channel scales chosen by `rule` (see the module docs).
pub fn quantize_layer(l: &FloatLayer, rule: ScaleRule) -> Result<QuantLayer> {
    let per_out = l.in_channels * l.kernel * l.kernel;
    ensure!(
        l.weights.len() == l.out_channels * per_out && l.biases.len() == l.out_channels,
        "layer {}->{} k{}: {} weights / {} biases do not match its shape",
        l.in_channels,
        l.out_channels,
        l.kernel,
        l.weights.len(),
        l.biases.len()
    );
    ensure!(
        l.weights.iter().chain(&l.biases).all(|v| v.is_finite()),
        "layer {}->{} k{} has a non-finite weight or bias",
        l.in_channels,
        l.out_channels,
        l.kernel
    );
    let mut weights = Vec::with_capacity(l.weights.len());
    let mut scales = Vec::with_capacity(l.out_channels);
    for co in 0..l.out_channels {
        let ws = &l.weights[co * per_out..(co + 1) * per_out];
        let max_abs = ws.iter().fold(0.0f64, |m, &w| m.max(f64::from(w).abs()));
        let scale = if max_abs > 0.0 {
            channel_scale(ws, max_abs, rule)
        } else {
            1.0
        };
        ensure!(
            scale > 0.0 && scale.is_finite(),
            "layer {}->{} channel {co}: weights too small to quantize (max |w| = {max_abs:e})",
            l.in_channels,
            l.out_channels
        );
        weights.extend(ws.iter().map(|&w| quantize_weight(w, scale)));
        scales.push(scale);
    }
    Ok(QuantLayer {
        in_channels: l.in_channels,
        out_channels: l.out_channels,
        kernel: l.kernel,
        activation: l.activation,
        weights,
        scales,
        biases: l.biases.clone(),
    })
}

/// Quantizes every layer of `m` by `rule`.
pub fn quantize_layers(m: &FloatModel, rule: ScaleRule) -> Result<Vec<QuantLayer>> {
    m.layers
        .iter()
        .enumerate()
        .map(|(i, l)| quantize_layer(l, rule).with_context(|| format!("layer {i}")))
        .collect()
}

/// The model configuration of `m` in the file schema.
pub fn model_config(m: &FloatModel) -> Result<ModelConfig> {
    let small = |v: usize, what: &str| -> Result<u16> {
        u16::try_from(v).with_context(|| format!("{what} {v} does not fit the model file"))
    };
    let map_channels = heapless::Vec::from_slice(&m.map_channels).map_err(|_| {
        anyhow::anyhow!(
            "{} map channels, the model file holds at most {MAX_MAP_CHANNELS}",
            m.map_channels.len()
        )
    })?;
    Ok(ModelConfig {
        grid_height: small(m.grid_height, "grid height")?,
        grid_width: small(m.grid_width, "grid width")?,
        map_channels,
        gamma: m.gamma,
        iterations: small(m.iterations, "iterations")?,
        beta: m.beta,
        step_weights: m.step_weights,
        update: m.update,
        action_model: ActionModel::KingWithStay,
        units: m.units(),
    })
}

/// Encodes a model file from a configuration and quantized layers.
pub fn encode_model(config: ModelConfig, layers: &[QuantLayer]) -> Result<Vec<u8>> {
    ensure!(
        layers.len() <= MAX_LAYERS,
        "{} layers, the model file holds at most {MAX_LAYERS}",
        layers.len()
    );
    let bytes: Vec<Vec<u8>> = layers
        .iter()
        .map(|l| l.weights.iter().map(|&q| q as u8).collect())
        .collect();
    let mut specs = heapless::Vec::<LayerSpec<'_>, MAX_LAYERS>::new();
    for (i, (l, w)) in layers.iter().zip(&bytes).enumerate() {
        let ch = |v: usize, what: &str| -> Result<u8> {
            ensure!(
                v <= MAX_CHANNELS,
                "layer {i}: {v} {what} channels, at most {MAX_CHANNELS}"
            );
            Ok(v as u8)
        };
        let list = |v: &[f32], what: &str| {
            heapless::Vec::from_slice(v)
                .map_err(|_| anyhow::anyhow!("layer {i}: too many {what} ({})", v.len()))
        };
        let spec = LayerSpec {
            in_channels: ch(l.in_channels, "input")?,
            out_channels: ch(l.out_channels, "output")?,
            kernel: u8::try_from(l.kernel).context("kernel too large")?,
            activation: l.activation,
            weights: w,
            scales: list(&l.scales, "scales")?,
            biases: list(&l.biases, "biases")?,
        };
        specs
            .push(spec)
            .map_err(|_| anyhow::anyhow!("too many layers"))?;
    }
    let file = ModelFile {
        magic: MODEL_MAGIC,
        version: MODEL_FORMAT_VERSION,
        config,
        layers: specs,
    };
    let mut out = vec![0u8; file.encoded_len()];
    let n = file
        .encode_to_slice(&mut out)
        .map_err(|e| anyhow::anyhow!("encoding the model: {e}"))?;
    out.truncate(n);
    // Every file we write must be one svin-core accepts.
    svin_core::Model::parse(&out).map_err(|e| anyhow::anyhow!("exported model is invalid: {e}"))?;
    Ok(out)
}

/// Quantizes `m` by `rule` and encodes it as `.svin` bytes (validated by svin-core's parser).
pub fn quantize(m: &FloatModel, rule: ScaleRule) -> Result<Vec<u8>> {
    encode_model(model_config(m)?, &quantize_layers(m, rule)?)
}

/// The float model whose weights are the dequantized int8 weights (`q * scale`, f32):
/// what the deployed backends compute, in float arithmetic (used to separate
/// quantization error from backend arithmetic error).
pub fn dequantized(m: &FloatModel, rule: ScaleRule) -> Result<FloatModel> {
    let layers = quantize_layers(m, rule)?;
    let mut out = m.clone();
    for (fl, ql) in out.layers.iter_mut().zip(&layers) {
        let per_out = ql.in_channels * ql.kernel * ql.kernel;
        for (i, w) in fl.weights.iter_mut().enumerate() {
            *w = f32::from(ql.weights[i]) * ql.scales[i / per_out];
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_core::model::{Activation, MapChannel, UpdateRule, MODEL_CRC};

    fn layer(w: Vec<f32>, cout: usize) -> FloatLayer {
        FloatLayer {
            in_channels: w.len() / cout,
            out_channels: cout,
            kernel: 1,
            activation: Activation::Identity,
            weights: w,
            biases: vec![0.25; cout],
        }
    }

    #[test]
    fn per_channel_scale_and_rounding() {
        let q = quantize_layer(
            &layer(vec![127.0, -63.5, 2.5, 0.5, 0.0, -0.25], 2),
            ScaleRule::MaxAbs,
        )
        .unwrap();
        assert_eq!(q.scales, vec![1.0, 0.5 / 127.0]);
        assert_eq!(&q.weights[..3], &[127, -64, 3]); // halves round away from zero
        assert_eq!(&q.weights[3..], &[127, 0, -64]);
        assert_eq!(q.biases, vec![0.25, 0.25]);
        // All-zero channel: scale 1, weights 0.
        let z = quantize_layer(&layer(vec![0.0, 0.0], 1), ScaleRule::MaxAbs).unwrap();
        assert_eq!((z.scales[0], z.weights.clone()), (1.0, vec![0, 0]));
        assert!(quantize_layer(&layer(vec![f32::NAN, 1.0], 1), ScaleRule::MaxAbs).is_err());
    }

    /// The MSE rule never has more squared weight error than max-abs, picks a finer step
    /// where one pays, and keeps max-abs for weights on its grid.
    #[test]
    fn mse_scale_never_loses_to_max_abs() {
        let err = |l: &FloatLayer, q: &QuantLayer| -> f64 {
            let s = f64::from(q.scales[0]);
            let w = l.weights.iter().zip(&q.weights);
            w.map(|(&w, &q)| (f64::from(w) - f64::from(q) * s).powi(2))
                .sum()
        };
        for peak in [0.12f32, 0.15, 0.2, 0.3] {
            let mut w: Vec<f32> = (0..200).map(|i| 0.1 * (i as f32 * 1.7).sin()).collect();
            w.push(peak);
            let l = layer(w, 1);
            let max_abs = quantize_layer(&l, ScaleRule::MaxAbs).unwrap();
            let mse = quantize_layer(&l, ScaleRule::Mse).unwrap();
            assert!(err(&l, &mse) <= err(&l, &max_abs), "peak {peak}");
            if peak == 0.15 {
                assert!(mse.scales[0] < max_abs.scales[0]);
                assert!(err(&l, &mse) < 0.95 * err(&l, &max_abs));
            }
        }
        let grid = layer((-127..=127).map(|i| i as f32 / 127.0).collect(), 1);
        let q = quantize_layer(&grid, ScaleRule::Mse).unwrap();
        assert_eq!(q, quantize_layer(&grid, ScaleRule::MaxAbs).unwrap());
    }

    #[test]
    fn quantized_file_parses_and_round_trips() {
        let m = FloatModel {
            grid_height: 8,
            grid_width: 8,
            map_channels: vec![MapChannel::Obstacle],
            gamma: 1.0,
            iterations: 10,
            beta: 1.0,
            step_weights: [1.0; 9],
            update: UpdateRule::Soft,
            units: None,
            layers: vec![
                FloatLayer {
                    in_channels: 2,
                    out_channels: 3,
                    kernel: 3,
                    activation: Activation::Relu,
                    weights: (0..54).map(|i| (i as f32 - 27.0) / 13.0).collect(),
                    biases: vec![0.1, -0.2, 0.3],
                },
                layer(vec![0.5, -1.0, 2.0], 1),
            ],
        };
        let bytes = quantize(&m, ScaleRule::MaxAbs).unwrap();
        let parsed = svin_core::Model::parse(&bytes).unwrap();
        drop(parsed);
        let file = ModelFile::decode(&bytes).unwrap();
        // svin-core's encoder writes what the exporter wrote before it (postcard + CRC-32).
        assert_eq!(
            postcard::to_allocvec_crc32(&file, MODEL_CRC.digest()).unwrap(),
            bytes
        );
        assert_eq!(file.layers.len(), 2);
        assert_eq!(file.layers[1].weights, &[32u8, (-64i8) as u8, 127]);
        // Dequantized weights are within half a step of the float ones.
        let dq = dequantized(&m, ScaleRule::MaxAbs).unwrap();
        for (a, b) in dq.layers[0].weights.iter().zip(&m.layers[0].weights) {
            assert!((a - b).abs() <= 27.0 / 13.0 / 127.0 / 2.0 + 1e-6);
        }
        // Same model, same bytes.
        assert_eq!(quantize(&m, ScaleRule::MaxAbs).unwrap(), bytes);
    }
}
