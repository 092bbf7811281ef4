//! The float (training-time) model.

use serde::{Deserialize, Serialize};
use svin_core::model::{Activation, InputUnits, MapChannel, UpdateRule};

/// One float convolution layer: stride 1, zero "same" padding.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct FloatLayer {
    /// Input channels.
    pub in_channels: usize,
    /// Output channels.
    pub out_channels: usize,
    /// Odd square kernel side.
    pub kernel: usize,
    /// Activation after the bias.
    pub activation: Activation,
    /// Weights, layout `[out][in][ky][kx]`.
    pub weights: Vec<f32>,
    /// Biases, one per output channel.
    pub biases: Vec<f32>,
}

/// A reward network plus the value-iteration settings it was trained with.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct FloatModel {
    /// Grid height the model was trained for.
    pub grid_height: usize,
    /// Grid width the model was trained for.
    pub grid_width: usize,
    /// Map input layers, in order; the goal layer follows them.
    pub map_channels: Vec<MapChannel>,
    /// Discount.
    pub gamma: f32,
    /// Value-iteration updates k.
    pub iterations: usize,
    /// Softmax inverse temperature.
    pub beta: f32,
    /// Per-action reward weights l_a.
    pub step_weights: [f32; 9],
    /// Soft (SVIN) or hard (VIN).
    pub update: UpdateRule,
    /// Physical scale of the map layers; `None` in files written before models recorded
    /// it, which were all trained on the generators' maps ([`FloatModel::units`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<InputUnits>,
    /// Convolution layers, first to last (last has one output channel).
    pub layers: Vec<FloatLayer>,
}

impl FloatModel {
    /// Physical scale of the map layers: as recorded, else the generators' units for these
    /// layers (every model that does not record them was trained on the generators' maps).
    pub fn units(&self) -> InputUnits {
        self.units
            .unwrap_or_else(|| svin_worlds::units::input_units(&self.map_channels))
    }
}
