//! Parsing and validation of a model file, and the parsed [`Model`] the planner reads.

use super::*;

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

impl<'a> ModelFile<'a> {
    /// Decodes a model file without copying the weights and without the semantic checks: the
    /// length, magic, version, CRC-32 and postcard decoding of [`Model::parse`] (the first six
    /// [`ModelError`] variants, in that order). [`Model::parse`] is this, then validation:
    /// plan with a parsed [`Model`]; decode a file to read or rewrite its fields (the encoder
    /// is [`ModelFile::encode_to_slice`]).
    pub fn decode(bytes: &'a [u8]) -> Result<Self, ModelError> {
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
        match postcard::take_from_bytes_crc32(bytes, MODEL_CRC.digest()) {
            Ok((file, [])) => Ok(file),
            Ok(_) | Err(postcard::Error::DeserializeBadCrc) => Err(ModelError::TrailingBytes),
            Err(_) => Err(ModelError::Decode),
        }
    }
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
        let file = ModelFile::decode(bytes)?;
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

    /// Multiply-adds of the reward net per grid cell (sum over layers of in * out * k * k,
    /// border taps included): the nominal count that instructions per MAC are reported on.
    pub fn macs_per_cell(&self) -> u64 {
        let layer = |l: &LayerSpec<'_>| {
            let k = u64::from(l.kernel);
            u64::from(l.in_channels) * u64::from(l.out_channels) * k * k
        };
        self.layers().iter().map(layer).sum()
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

/// The semantic checks, in [`ModelError`] order: configuration, then each layer in turn.
fn validate(file: &ModelFile<'_>) -> Result<(), ModelError> {
    let c = &file.config;
    validate_config(c)?;
    if file.layers.is_empty() {
        return Err(ModelError::NoLayers);
    }
    // map_channels.len() <= MAX_MAP_CHANNELS (8), so + 1 fits in u8.
    let mut expected_in = (c.map_channels.len() + 1) as u8;
    let last = file.layers.len() - 1;
    for (i, l) in file.layers.iter().enumerate() {
        validate_layer_shape(l, i, i == last, expected_in)?;
        validate_layer_params(l, i as u8)?;
        expected_in = l.out_channels;
    }
    Ok(())
}

/// Grid, gamma, k, beta and step weights of the configuration.
fn validate_config(c: &ModelConfig) -> Result<(), ModelError> {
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
    validate_units(c)
}

/// The units are finite and >= 0, and > 0 where a layer needs them: a cell size for image
/// and elevation layers, an elevation unit for elevation layers.
fn validate_units(c: &ModelConfig) -> Result<(), ModelError> {
    let has = |ch: MapChannel| c.map_channels.contains(&ch);
    let physical = has(MapChannel::OrbitalImage) || has(MapChannel::Elevation);
    let cell = c.units.cell_size_m;
    if !(cell.is_finite() && cell >= 0.0) || (physical && cell <= 0.0) {
        return Err(ModelError::BadCellSize { value: cell });
    }
    let unit = c.units.elevation_unit_m;
    if !(unit.is_finite() && unit >= 0.0) || (has(MapChannel::Elevation) && unit <= 0.0) {
        return Err(ModelError::BadElevationUnit { value: unit });
    }
    Ok(())
}

/// Layer `i`'s channel counts, its place in the chain (`expected_in` inputs), kernel, the
/// last layer's single output and the weight count.
fn validate_layer_shape(
    l: &LayerSpec<'_>,
    i: usize,
    is_last: bool,
    expected_in: u8,
) -> Result<(), ModelError> {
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
    if is_last && l.out_channels != 1 {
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
    Ok(())
}

/// One scale and one bias per output channel; scales finite and > 0, biases finite.
fn validate_layer_params(l: &LayerSpec<'_>, layer: u8) -> Result<(), ModelError> {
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
    Ok(())
}
