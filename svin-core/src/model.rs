//! The model file schema (DESIGN.md section 6).
//!
//! These serde types are the one schema of `weights/*.svin`: svin-core parses
//! them in place and svin-train writes them. A file is the postcard encoding of
//! [`ModelFile`] followed by a little-endian CRC-32 (`CRC_32_ISO_HDLC`) of every
//! byte before it, as produced by `postcard::to_slice_crc32` /
//! `postcard::to_allocvec_crc32` with [`MODEL_CRC`].
//!
//! Postcard writes `[u8; 4]` and `u8` raw, so bytes 0..4 of every file are
//! [`MODEL_MAGIC`] and byte 4 is the format version: a reader can tell "not a
//! model" and "newer format" apart from corruption before checking the CRC.
//! Multi-byte numbers are little-endian (f32) or varints, never native order.

use serde::{Deserialize, Serialize};

/// First four bytes of every model file.
pub const MODEL_MAGIC: [u8; 4] = *b"SVIN";
/// Format version written in byte 4; bump on any schema change.
pub const MODEL_FORMAT_VERSION: u8 = 1;
/// Most convolution layers a model may have.
pub const MAX_LAYERS: usize = 8;
/// Most channels any layer may take or produce (the goal layer included).
pub const MAX_CHANNELS: usize = 32;
/// Most map layers (inputs other than the goal layer).
pub const MAX_MAP_CHANNELS: usize = 8;
/// Largest odd convolution kernel side.
pub const MAX_KERNEL: u8 = 7;
/// CRC-32 used for the model file trailer.
pub static MODEL_CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Value-iteration update rule.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum UpdateRule {
    /// SVIN: expectation of Q under softmax(beta * Q).
    Soft,
    /// VIN: max over actions.
    Hard,
}

/// Action model of the grid MDP.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ActionModel {
    /// The 9 deterministic actions of DESIGN.md section 3 (stay + 8 neighbours).
    KingWithStay,
}

/// Activation applied after a convolution.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Activation {
    /// No activation.
    Identity,
    /// max(0, x).
    Relu,
}

/// Meaning of one map input layer, in the order the network reads them.
/// The one-hot goal layer always follows the map layers.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MapChannel {
    /// Grid world: 1.0 where a cell is an obstacle, 0.0 where free.
    Obstacle,
    /// Grayscale orbital image, 0.0 (black) ..= 1.0 (white).
    OrbitalImage,
    /// Elevation relative to the tile mean, in units of 10 m.
    Elevation,
}

/// Everything about a model except its weights.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ModelConfig {
    /// Grid height the model was trained for (cells).
    pub grid_height: u16,
    /// Grid width the model was trained for (cells).
    pub grid_width: u16,
    /// Map layers, in input order; the goal layer comes after them.
    pub map_channels: heapless::Vec<MapChannel, MAX_MAP_CHANNELS>,
    /// Discount, in (0, 1].
    pub gamma: f32,
    /// Value-iteration updates k, 1..=[`crate::MAX_ITERATIONS`].
    pub iterations: u16,
    /// Softmax inverse temperature, > 0 (used by the soft update only).
    pub beta: f32,
    /// Per-action reward weights l_a, finite and >= 0, in action order.
    pub step_weights: [f32; 9],
    /// Soft (SVIN) or hard (VIN) update.
    pub update: UpdateRule,
    /// Transition model.
    pub action_model: ActionModel,
}

/// One quantized convolution layer.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct LayerSpec<'a> {
    /// Input channels (the previous layer's output; map layers + 1 for the first).
    pub in_channels: u8,
    /// Output channels (1 for the last layer).
    pub out_channels: u8,
    /// Odd square kernel side, 1..=[`MAX_KERNEL`]; stride 1, zero "same" padding.
    pub kernel: u8,
    /// Activation after the bias.
    pub activation: Activation,
    /// int8 weights as two's-complement bytes, layout `[out][in][ky][kx]`,
    /// borrowed from the file (which may live in flash).
    #[serde(borrow)]
    pub weights: &'a [u8],
    /// Per-output-channel scale: real weight = int8 * scale.
    pub scales: heapless::Vec<f32, MAX_CHANNELS>,
    /// Per-output-channel bias (real units).
    pub biases: heapless::Vec<f32, MAX_CHANNELS>,
}

/// The whole model file (before its CRC-32 trailer).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ModelFile<'a> {
    /// [`MODEL_MAGIC`].
    pub magic: [u8; 4],
    /// [`MODEL_FORMAT_VERSION`].
    pub version: u8,
    /// Planning and input configuration.
    pub config: ModelConfig,
    /// Convolution layers, first to last.
    #[serde(borrow)]
    pub layers: heapless::Vec<LayerSpec<'a>, MAX_LAYERS>,
}

/// Shortest byte string that can hold magic, version and the CRC trailer.
pub const MIN_FILE_LEN: usize = 4 + 1 + 4;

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
    /// Bytes 0..4 are not [`MODEL_MAGIC`]: not a model file.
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
    /// The CRC matched but the body is not a valid postcard [`ModelFile`] (this includes more
    /// than [`MAX_LAYERS`] layers, [`MAX_MAP_CHANNELS`] map channels or [`MAX_CHANNELS`] scales).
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

/// Grid and line-buffer capacity of a workspace, for [`Model::parse_for`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Capacity {
    /// Most grid rows.
    pub height: usize,
    /// Most grid columns.
    pub width: usize,
    /// Line-buffer rows (see [`Model::line_rows`]).
    pub lines: usize,
}

/// A parsed and fully validated model, borrowing its weights from the file bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Model<'a> {
    file: ModelFile<'a>,
}

impl<'a> Model<'a> {
    /// Parses and validates a model file without copying the weights (see [`ModelError`] for
    /// the order of the checks). Does not know the workspace: [`Model::parse_for`] or
    /// [`crate::Workspace::plan`] also check capacity.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, ModelError> {
        let len = bytes.len();
        if len < MIN_FILE_LEN {
            return Err(ModelError::TooShort { len });
        }
        let (body, trailer) = bytes
            .split_at_checked(len - 4)
            .ok_or(ModelError::TooShort { len })?;
        let magic = match body.get(0..4) {
            Some(&[a, b, c, d]) => [a, b, c, d],
            _ => return Err(ModelError::TooShort { len }),
        };
        if magic != MODEL_MAGIC {
            return Err(ModelError::BadMagic { found: magic });
        }
        let version = body.get(4).copied().ok_or(ModelError::TooShort { len })?;
        if version != MODEL_FORMAT_VERSION {
            return Err(ModelError::UnsupportedVersion { found: version });
        }
        let stored = match *trailer {
            [a, b, c, d] => u32::from_le_bytes([a, b, c, d]),
            _ => return Err(ModelError::TooShort { len }),
        };
        let computed = MODEL_CRC.checksum(body);
        if stored != computed {
            return Err(ModelError::BadCrc { stored, computed });
        }
        // postcard checks the CRC again after decoding; with the whole-buffer CRC already
        // correct, a CRC failure there (or left-over bytes) means the body ended early.
        let file: ModelFile<'a> = match postcard::take_from_bytes_crc32(bytes, MODEL_CRC.digest()) {
            Ok((file, [])) => file,
            Ok(_) | Err(postcard::Error::DeserializeBadCrc) => {
                return Err(ModelError::TrailingBytes)
            }
            Err(_) => return Err(ModelError::Decode),
        };
        validate(&file)?;
        Ok(Model { file })
    }

    /// [`Model::parse`], then checks that the model fits a workspace of capacity `cap`.
    pub fn parse_for(bytes: &'a [u8], cap: Capacity) -> Result<Self, ModelError> {
        let m = Self::parse(bytes)?;
        m.check_capacity(cap)?;
        Ok(m)
    }

    /// Checks the model's grid and line buffers against a workspace capacity.
    pub fn check_capacity(&self, cap: Capacity) -> Result<(), ModelError> {
        let c = &self.file.config;
        if usize::from(c.grid_height) > cap.height || usize::from(c.grid_width) > cap.width {
            return Err(ModelError::GridTooLarge {
                height: c.grid_height,
                width: c.grid_width,
                cap_height: cap.height,
                cap_width: cap.width,
            });
        }
        let needed = self.line_rows();
        if needed > cap.lines {
            return Err(ModelError::LineBuffersTooSmall {
                needed,
                capacity: cap.lines,
            });
        }
        Ok(())
    }

    /// Line-buffer rows this model needs: sum over layers of `kernel * in_channels` (each
    /// layer keeps its last `kernel` input rows of every input channel).
    pub fn line_rows(&self) -> usize {
        self.file
            .layers
            .iter()
            .map(|l| usize::from(l.kernel) * usize::from(l.in_channels))
            .sum()
    }

    /// Planning and input configuration.
    pub fn config(&self) -> &ModelConfig {
        &self.file.config
    }

    /// Convolution layers, first to last (validated).
    pub fn layers(&self) -> &[LayerSpec<'a>] {
        &self.file.layers
    }

    /// Number of map input layers (the goal layer excluded).
    pub fn map_channels(&self) -> usize {
        self.file.config.map_channels.len()
    }

    /// The decoded file.
    pub fn file(&self) -> &ModelFile<'a> {
        &self.file
    }
}

fn validate(file: &ModelFile<'_>) -> Result<(), ModelError> {
    let c = &file.config;
    if c.grid_height == 0 || c.grid_width == 0 {
        return Err(ModelError::EmptyGrid);
    }
    if !(c.gamma > 0.0 && c.gamma <= 1.0) {
        return Err(ModelError::BadGamma { gamma: c.gamma });
    }
    if c.iterations == 0 || c.iterations > crate::MAX_ITERATIONS {
        return Err(ModelError::BadIterations {
            iterations: c.iterations,
        });
    }
    if !(c.beta.is_finite() && c.beta > 0.0) {
        return Err(ModelError::BadBeta { beta: c.beta });
    }
    for (a, &value) in (0u8..).zip(c.step_weights.iter()) {
        if !(value.is_finite() && value >= 0.0) {
            return Err(ModelError::BadStepWeight { action: a, value });
        }
    }
    if file.layers.is_empty() {
        return Err(ModelError::NoLayers);
    }
    // map_channels.len() <= MAX_MAP_CHANNELS (8), so + 1 fits in u8.
    let mut expected_in = (c.map_channels.len() + 1) as u8;
    let last = file.layers.len() - 1;
    for (i, l) in file.layers.iter().enumerate() {
        let layer = i as u8; // i < MAX_LAYERS
        if l.in_channels == 0
            || l.out_channels == 0
            || usize::from(l.in_channels) > MAX_CHANNELS
            || usize::from(l.out_channels) > MAX_CHANNELS
        {
            return Err(ModelError::BadChannelCount {
                layer,
                in_channels: l.in_channels,
                out_channels: l.out_channels,
            });
        }
        if l.in_channels != expected_in {
            return Err(if i == 0 {
                ModelError::FirstLayerInputs {
                    expected: expected_in,
                    found: l.in_channels,
                }
            } else {
                ModelError::LayerChain {
                    layer,
                    expected: expected_in,
                    found: l.in_channels,
                }
            });
        }
        if l.kernel == 0 || l.kernel % 2 == 0 || l.kernel > MAX_KERNEL {
            return Err(ModelError::BadKernel {
                layer,
                kernel: l.kernel,
            });
        }
        if i == last && l.out_channels != 1 {
            return Err(ModelError::LastLayerOutputs {
                found: l.out_channels,
            });
        }
        let k = usize::from(l.kernel);
        let expected = usize::from(l.out_channels) * usize::from(l.in_channels) * k * k;
        if l.weights.len() != expected {
            return Err(ModelError::WeightCount {
                layer,
                expected,
                found: l.weights.len(),
            });
        }
        let out = usize::from(l.out_channels);
        if l.scales.len() != out {
            return Err(ModelError::ScaleCount {
                layer,
                expected: out,
                found: l.scales.len(),
            });
        }
        if l.biases.len() != out {
            return Err(ModelError::BiasCount {
                layer,
                expected: out,
                found: l.biases.len(),
            });
        }
        for (ch, &s) in (0u8..).zip(l.scales.iter()) {
            if !s.is_finite() {
                return Err(ModelError::NonFiniteScale { layer, channel: ch });
            }
            if s <= 0.0 {
                return Err(ModelError::NonPositiveScale { layer, channel: ch });
            }
        }
        for (ch, &b) in (0u8..).zip(l.biases.iter()) {
            if !b.is_finite() {
                return Err(ModelError::NonFiniteBias { layer, channel: ch });
            }
        }
        expected_in = l.out_channels;
    }
    Ok(())
}
