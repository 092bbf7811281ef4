//! The model file schema (`docs/DESIGN.md` section 6), its decoder and its encoder.
//!
//! These serde types are the one schema of `weights/*.svin`, and this module is the one
//! place that reads and writes it: [`Model::parse`] (decode and validate, the flight entry
//! point), [`ModelFile::decode`] (decode only) and [`ModelFile::encode_to_slice`] (no heap),
//! which the exporter, the simulator, the test kit
//! and the fuzz seeds write with. A format change is made here and nowhere else.
//!
//! # Format
//!
//! A file is the postcard encoding of [`ModelFile`] followed by a little-endian CRC-32
//! ([`MODEL_CRC`], `CRC_32_ISO_HDLC`) of every byte before it, the layout of
//! `postcard::to_slice_crc32` / `postcard::to_allocvec_crc32` with [`MODEL_CRC`].
//!
//! Postcard writes `[u8; 4]` and `u8` raw, so bytes 0..4 of every file are
//! [`MODEL_MAGIC`] and byte 4 is the format version ([`MODEL_FORMAT_VERSION`]): a reader can
//! tell "not a model" and "newer format" apart from corruption before checking the CRC.
//! Multi-byte numbers are little-endian (f32) or varints, never native order.

use serde::{Deserialize, Serialize};

mod encode;
mod error;
mod parse;

pub use encode::{encode_framed, framed_len, EncodeError};
pub use error::ModelError;
pub use parse::{Capacity, Model};

/// First four bytes of every model file.
pub const MODEL_MAGIC: [u8; 4] = *b"SVIN";
/// Format version written in byte 4; bump on any schema change.
pub const MODEL_FORMAT_VERSION: u8 = 2;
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
    /// The 9 deterministic actions of `docs/DESIGN.md` section 3 (stay + 8 neighbours).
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
    /// Grayscale orbital image, 0.0 (black) ..= 1.0 (white), one value per cell of
    /// [`InputUnits::cell_size_m`].
    OrbitalImage,
    /// Elevation relative to the mean of the planned tile, in units of
    /// [`InputUnits::elevation_unit_m`]: `(metres - tile mean) / elevation_unit_m`.
    Elevation,
}

/// The physical scale of the map layers: what a caller does to metres and images before a
/// plan (resample to `cell_size_m`, normalise each layer as its [`MapChannel`] says). The
/// planner itself never reads these; they make a model file self-describing, so that ground
/// tools and flight software apply the conventions the model was trained with.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct InputUnits {
    /// Ground size of one grid cell, metres (finite, > 0 when a layer is an image or an
    /// elevation; 0 for an abstract grid such as the grid world).
    pub cell_size_m: f32,
    /// Metres per unit of an [`MapChannel::Elevation`] layer (finite, > 0 when the model
    /// reads elevation; 0 otherwise).
    pub elevation_unit_m: f32,
}

impl InputUnits {
    /// An abstract grid with no ground scale (the grid world: obstacle layers only).
    pub const ABSTRACT: Self = Self {
        cell_size_m: 0.0,
        elevation_unit_m: 0.0,
    };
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
    /// Physical scale of the map layers.
    pub units: InputUnits,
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
