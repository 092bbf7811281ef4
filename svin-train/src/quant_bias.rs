//! Empirical bias correction of a quantized reward net (after Nagel et al., "Data-free
//! quantization through weight equalization and bias correction", ICCV 2019, here with
//! calibration data): rounding the weights to int8 shifts each output channel's mean, and
//! through the ReLUs the shifts add up layer by layer. For every layer in order, each
//! channel's bias gains the mean over calibration inputs of (float pre-activation) -
//! (pre-activation of the quantized net, the earlier layers' biases already corrected), so
//! the quantized net's channel means follow the float net's. Only biases move (stored as
//! f32 in the model file); the int8 weights and scales are those of [`crate::quant`].

use crate::quant::QuantLayer;
use anyhow::{ensure, Result};
use svin_core::model::Activation;
use svin_nn::model::FloatModel;
use svin_nn::net::{Net, NetWorkspace};

/// Adds the mean pre-activation error of each channel of each layer of `layers` (the
/// quantized `m`) to its bias, measured on `inputs` (network inputs of `h x w` maps, goal
/// layer included). Returns the largest |bias change| of each layer.
pub fn correct_biases(
    m: &FloatModel,
    layers: &mut [QuantLayer],
    inputs: &[Vec<f32>],
    (h, w): (usize, usize),
) -> Result<Vec<f32>> {
    ensure!(
        m.layers.len() == layers.len(),
        "quantized net has another layer count"
    );
    ensure!(
        !inputs.is_empty(),
        "bias correction needs calibration inputs"
    );
    let hw = h * w;
    let float_params: Vec<f32> = m
        .layers
        .iter()
        .flat_map(|l| l.weights.iter().chain(&l.biases).copied())
        .collect();
    let mut ws = NetWorkspace::default();
    let mut shifts = Vec::with_capacity(layers.len());
    for i in 0..layers.len() {
        // The whole net with layer i's activation dropped: its output is then layer i's
        // pre-activation.
        let specs: Vec<_> = m
            .layers
            .iter()
            .enumerate()
            .map(|(j, l)| {
                let act = if j == i {
                    Activation::Identity
                } else {
                    l.activation
                };
                (l.in_channels, l.out_channels, l.kernel, act)
            })
            .collect();
        let net = Net::new(&specs)?;
        let quant_params = dequantized_params(layers);
        let mut sum = vec![0.0f64; m.layers[i].out_channels];
        for x in inputs {
            net.forward(&float_params, x, h, w, &mut ws);
            let yf = ws.layer_output(i).to_vec();
            net.forward(&quant_params, x, h, w, &mut ws);
            let yq = ws.layer_output(i);
            for (s, (cf, cq)) in sum
                .iter_mut()
                .zip(yf.chunks_exact(hw).zip(yq.chunks_exact(hw)))
            {
                *s += cf
                    .iter()
                    .zip(cq)
                    .map(|(&a, &b)| f64::from(a) - f64::from(b))
                    .sum::<f64>();
            }
        }
        let n = (inputs.len() * hw) as f64;
        let mut largest = 0.0f32;
        for (b, s) in layers[i].biases.iter_mut().zip(&sum) {
            let d = (s / n) as f32;
            *b += d;
            largest = largest.max(d.abs());
        }
        shifts.push(largest);
    }
    Ok(shifts)
}

/// The flat parameters (per layer weights, then biases) of the quantized layers, weights
/// dequantized (`q * scale`).
fn dequantized_params(layers: &[QuantLayer]) -> Vec<f32> {
    let mut p = Vec::new();
    for l in layers {
        let per_out = l.in_channels * l.kernel * l.kernel;
        p.extend(
            l.weights
                .iter()
                .enumerate()
                .map(|(i, &q)| f32::from(q) * l.scales[i / per_out]),
        );
        p.extend_from_slice(&l.biases);
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quant::{quantize_layers, ScaleRule};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use svin_nn::net::presets::small_terrain_test_model;

    /// After the correction the quantized net's channel means match the float net's: a
    /// second correction on the same inputs finds almost nothing left to move in any
    /// layer, while the first moved every layer's biases.
    #[test]
    fn corrected_means_follow_the_float_net() {
        let m = small_terrain_test_model(8, 8);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let x: Vec<Vec<f32>> = (0..6)
            .map(|_| {
                (0..3 * 64)
                    .map(|_| rng.random_range(-1.0f32..2.0))
                    .collect()
            })
            .collect();
        let mut layers = quantize_layers(&m, ScaleRule::MaxAbs).unwrap();
        let first = correct_biases(&m, &mut layers, &x, (8, 8)).unwrap();
        let again = correct_biases(&m, &mut layers.clone(), &x, (8, 8)).unwrap();
        assert_eq!(first.len(), 3);
        for (i, (&a, &b)) in first.iter().zip(&again).enumerate() {
            assert!(a > 1e-6, "int8 rounding shifts layer {i}: {first:?}");
            assert!(b < 1e-3 * a, "layer {i}: {b:e} left after correcting {a:e}");
        }
    }
}
