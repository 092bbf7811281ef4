//! Shared pieces of the fuzz targets: a valid built-in model and the input decoder.
use svin_core::model::*;

/// A small valid model (conv3x3(2->4)+ReLU, conv1x1(4->1)) encoded into `buf` by svin-core's
/// encoder; `None` when `buf` is too small.
pub fn builtin_model(
    buf: &mut [u8],
    gamma: f32,
    iterations: u16,
    beta: f32,
    rule: UpdateRule,
) -> Option<&[u8]> {
    const W0: [u8; 72] = {
        let mut w = [0u8; 72];
        let mut i = 0;
        while i < 72 {
            w[i] = ((i * 37 + 11) % 255) as u8;
            i += 1;
        }
        w
    };
    let file = ModelFile {
        magic: MODEL_MAGIC,
        version: MODEL_FORMAT_VERSION,
        config: ModelConfig {
            grid_height: 16,
            grid_width: 16,
            map_channels: heapless::Vec::from_slice(&[MapChannel::Obstacle]).ok()?,
            gamma,
            iterations,
            beta,
            step_weights: [
                1.0, 1.0, 1.4142135, 1.0, 1.4142135, 1.0, 1.4142135, 1.0, 1.4142135,
            ],
            update: rule,
            action_model: ActionModel::KingWithStay,
            units: InputUnits::ABSTRACT,
        },
        layers: heapless::Vec::from_slice(&[
            LayerSpec {
                in_channels: 2,
                out_channels: 4,
                kernel: 3,
                activation: Activation::Relu,
                weights: &W0,
                scales: heapless::Vec::from_slice(&[0.01, 0.02, 0.005, 0.01]).ok()?,
                biases: heapless::Vec::from_slice(&[0.1, -0.1, 0.0, 0.2]).ok()?,
            },
            LayerSpec {
                in_channels: 4,
                out_channels: 1,
                kernel: 1,
                activation: Activation::Identity,
                weights: &[200, 30, 100, 77],
                scales: heapless::Vec::from_slice(&[0.01]).ok()?,
                biases: heapless::Vec::from_slice(&[-0.5]).ok()?,
            },
        ])
        .ok()?,
    };
    let n = file.encode_to_slice(buf).ok()?;
    buf.get(..n)
}
