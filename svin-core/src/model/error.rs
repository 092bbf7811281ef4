//! Why a model file was refused: one variant per check.

use super::{MAX_CHANNELS, MAX_KERNEL, MIN_FILE_LEN, MODEL_FORMAT_VERSION};

/// Why a model file was refused. Checked in this order, so each corruption gets the first
/// matching variant: length, magic, version, CRC, decode, then the semantic checks in field
/// order (config first, then each layer from first to last).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ModelError {
    /// Fewer than [`MIN_FILE_LEN`] bytes.
    TooShort {
        /// Bytes given.
        len: usize,
    },
    /// Bytes 0..4 are not [`super::MODEL_MAGIC`]: not a model file.
    BadMagic {
        /// The first four bytes.
        found: [u8; 4],
    },
    /// Byte 4 is not [`MODEL_FORMAT_VERSION`].
    UnsupportedVersion {
        /// Version byte found.
        found: u8,
    },
    /// The CRC-32 trailer (last 4 bytes, little-endian) does not match the bytes before it.
    BadCrc {
        /// CRC stored in the trailer.
        stored: u32,
        /// CRC computed over the body.
        computed: u32,
    },
    /// The CRC matched but the body is not a valid postcard [`super::ModelFile`] (this includes more
    /// than [`super::MAX_LAYERS`] layers, [`super::MAX_MAP_CHANNELS`] map channels or [`MAX_CHANNELS`] scales).
    Decode,
    /// The body decoded but bytes are left between it and the CRC trailer.
    TrailingBytes,
    /// `grid_height` or `grid_width` is 0.
    EmptyGrid,
    /// gamma is not in (0, 1].
    BadGamma {
        /// Value found.
        gamma: f32,
    },
    /// iterations is not in 1..=[`crate::MAX_ITERATIONS`].
    BadIterations {
        /// Value found.
        iterations: u16,
    },
    /// beta is not finite and > 0.
    BadBeta {
        /// Value found.
        beta: f32,
    },
    /// A step weight l_a is not finite and >= 0.
    BadStepWeight {
        /// Action index.
        action: u8,
        /// Value found.
        value: f32,
    },
    /// The cell size is not finite and >= 0, or is 0 for a model that reads an image or an
    /// elevation layer.
    BadCellSize {
        /// Value found (metres).
        value: f32,
    },
    /// The elevation unit is not finite and >= 0, or is 0 for a model that reads elevation.
    BadElevationUnit {
        /// Value found (metres).
        value: f32,
    },
    /// The model has no layers.
    NoLayers,
    /// A layer has 0 input or output channels, or more than [`MAX_CHANNELS`].
    BadChannelCount {
        /// Layer index.
        layer: u8,
        /// Input channels found.
        in_channels: u8,
        /// Output channels found.
        out_channels: u8,
    },
    /// The first layer's input channels are not map channels + 1 (the goal layer).
    FirstLayerInputs {
        /// map channels + 1.
        expected: u8,
        /// Input channels found.
        found: u8,
    },
    /// A layer's input channels differ from the previous layer's output channels.
    LayerChain {
        /// Layer index.
        layer: u8,
        /// Previous layer's output channels.
        expected: u8,
        /// This layer's input channels.
        found: u8,
    },
    /// A kernel is even, 0, or larger than [`MAX_KERNEL`].
    BadKernel {
        /// Layer index.
        layer: u8,
        /// Kernel side found.
        kernel: u8,
    },
    /// The last layer does not have exactly one output channel.
    LastLayerOutputs {
        /// Output channels found.
        found: u8,
    },
    /// `weights.len() != out * in * kernel * kernel`.
    WeightCount {
        /// Layer index.
        layer: u8,
        /// Expected count.
        expected: usize,
        /// Count found.
        found: usize,
    },
    /// `scales.len() != out_channels`.
    ScaleCount {
        /// Layer index.
        layer: u8,
        /// Expected count.
        expected: usize,
        /// Count found.
        found: usize,
    },
    /// `biases.len() != out_channels`.
    BiasCount {
        /// Layer index.
        layer: u8,
        /// Expected count.
        expected: usize,
        /// Count found.
        found: usize,
    },
    /// A scale is NaN or infinite.
    NonFiniteScale {
        /// Layer index.
        layer: u8,
        /// Output channel.
        channel: u8,
    },
    /// A scale is <= 0.
    NonPositiveScale {
        /// Layer index.
        layer: u8,
        /// Output channel.
        channel: u8,
    },
    /// A bias is NaN or infinite.
    NonFiniteBias {
        /// Layer index.
        layer: u8,
        /// Output channel.
        channel: u8,
    },
    /// The model's grid is larger than the workspace grid capacity.
    GridTooLarge {
        /// Model grid height.
        height: u16,
        /// Model grid width.
        width: u16,
        /// Workspace height capacity.
        cap_height: usize,
        /// Workspace width capacity.
        cap_width: usize,
    },
    /// The model's line buffers (sum over layers of kernel * in_channels rows) exceed the
    /// workspace's line capacity.
    LineBuffersTooSmall {
        /// Rows the model needs.
        needed: usize,
        /// Rows the workspace has.
        capacity: usize,
    },
}

impl core::fmt::Display for ModelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use ModelError::*;
        match *self {
            TooShort { len } => write!(f, "model file too short: {len} bytes, need at least {MIN_FILE_LEN}"),
            BadMagic { found } => write!(f, "not a model file: magic {found:02x?}, expected \"SVIN\""),
            UnsupportedVersion { found } => write!(f, "unsupported model format version {found}, this build reads {MODEL_FORMAT_VERSION}"),
            BadCrc { stored, computed } => write!(f, "model file corrupted: CRC-32 trailer {stored:#010x}, computed {computed:#010x}"),
            Decode => write!(f, "model file body does not decode (CRC is correct: written by an incompatible writer, or limits exceeded)"),
            TrailingBytes => write!(f, "model file has bytes between its body and the CRC trailer"),
            EmptyGrid => write!(f, "model grid size is zero"),
            BadGamma { gamma } => write!(f, "gamma {gamma} not in (0, 1]"),
            BadIterations { iterations } => write!(f, "iterations {iterations} not in 1..={}", crate::MAX_ITERATIONS),
            BadBeta { beta } => write!(f, "beta {beta} not finite and > 0"),
            BadStepWeight { action, value } => write!(f, "step weight l_{action} = {value} not finite and >= 0"),
            BadCellSize { value } => write!(f, "cell size {value} m not finite and >= 0 (> 0 for image or elevation layers)"),
            BadElevationUnit { value } => write!(f, "elevation unit {value} m not finite and >= 0 (> 0 for an elevation layer)"),
            NoLayers => write!(f, "model has no layers"),
            BadChannelCount { layer, in_channels, out_channels } => write!(f, "layer {layer}: channels {in_channels}->{out_channels} not in 1..={MAX_CHANNELS}"),
            FirstLayerInputs { expected, found } => write!(f, "layer 0 takes {found} input channels, expected map channels + goal = {expected}"),
            LayerChain { layer, expected, found } => write!(f, "layer {layer} takes {found} input channels, previous layer gives {expected}"),
            BadKernel { layer, kernel } => write!(f, "layer {layer}: kernel {kernel} not odd in 1..={MAX_KERNEL}"),
            LastLayerOutputs { found } => write!(f, "last layer has {found} output channels, expected 1"),
            WeightCount { layer, expected, found } => write!(f, "layer {layer}: {found} weights, expected {expected}"),
            ScaleCount { layer, expected, found } => write!(f, "layer {layer}: {found} scales, expected {expected}"),
            BiasCount { layer, expected, found } => write!(f, "layer {layer}: {found} biases, expected {expected}"),
            NonFiniteScale { layer, channel } => write!(f, "layer {layer}: scale of channel {channel} is not finite"),
            NonPositiveScale { layer, channel } => write!(f, "layer {layer}: scale of channel {channel} is <= 0"),
            NonFiniteBias { layer, channel } => write!(f, "layer {layer}: bias of channel {channel} is not finite"),
            GridTooLarge { height, width, cap_height, cap_width } => write!(f, "model grid {height}x{width} exceeds workspace capacity {cap_height}x{cap_width}"),
            LineBuffersTooSmall { needed, capacity } => write!(f, "model needs {needed} line-buffer rows, workspace has {capacity}"),
        }
    }
}
