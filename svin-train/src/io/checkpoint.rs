//! Resumable training checkpoints: the file format and the dataset identity a
//! checkpoint is tied to.

use crate::data::Dataset;
use crate::model::FloatModel;
use crate::train::{Adam, TrainConfig};
use anyhow::{ensure, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What identifies the dataset a checkpoint was trained on.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct DatasetId {
    /// Grid height.
    pub height: usize,
    /// Grid width.
    pub width: usize,
    /// Generator seed.
    pub seed: u64,
    /// Number of maps.
    pub maps: usize,
    /// Training demonstrations.
    pub train: usize,
    /// Held-out demonstrations.
    pub test: usize,
}

impl DatasetId {
    /// The identity of `data`.
    pub fn of(data: &Dataset) -> Self {
        DatasetId {
            height: data.meta.height,
            width: data.meta.width,
            seed: data.meta.seed,
            maps: data.maps.len(),
            train: data.train.len(),
            test: data.test.len(),
        }
    }
}

/// Magic at the start of a checkpoint file (version 3: whether the run is
/// quantization-aware is part of its configuration).
pub const CHECKPOINT_MAGIC: [u8; 8] = *b"SVINCKP3";

/// Magic of version 2 (learning-rate schedule and validation split, no QAT flag),
/// still read: such a run resumes without QAT.
const CHECKPOINT_MAGIC_V2: [u8; 8] = *b"SVINCKP2";

/// A resumable training state. File: [`CHECKPOINT_MAGIC`], then the postcard
/// encoding of this struct, then a little-endian CRC-32 (ISO-HDLC) of all
/// bytes before it. Batch order is a function of (seed, step), so this is
/// the whole RNG state.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// Hyper-parameters.
    pub config: TrainConfig,
    /// Dataset identity (resume refuses another dataset).
    pub dataset: DatasetId,
    /// The model with the current weights.
    pub model: FloatModel,
    /// Optimizer state.
    pub adam: Adam,
    /// Steps taken.
    pub step: u64,
    /// Wall-clock seconds spent so far (for the metrics log).
    pub wall_s: f64,
}

static CKPT_CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

impl Checkpoint {
    /// Encodes the checkpoint file bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut out = CHECKPOINT_MAGIC.to_vec();
        out.extend(postcard::to_allocvec(self).context("encoding checkpoint")?);
        let crc = CKPT_CRC.checksum(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        Ok(out)
    }

    /// Decodes checkpoint file bytes (version 3, or version 2 without the QAT flag),
    /// checking magic and CRC.
    pub fn from_bytes(b: &[u8]) -> Result<Self> {
        ensure!(
            b.len() >= 12 && (b[..8] == CHECKPOINT_MAGIC || b[..8] == CHECKPOINT_MAGIC_V2),
            "not a svin-train checkpoint (bad magic)"
        );
        let (body, tail) = b.split_at(b.len() - 4);
        let crc = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
        ensure!(
            CKPT_CRC.checksum(body) == crc,
            "checkpoint is corrupted (CRC mismatch)"
        );
        if body[..8] == CHECKPOINT_MAGIC_V2 {
            let v2: v2::Checkpoint =
                postcard::from_bytes(&body[8..]).context("checkpoint body does not decode")?;
            return Ok(v2.into());
        }
        postcard::from_bytes(&body[8..]).context("checkpoint body does not decode")
    }

    /// Writes a checkpoint file atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::io::atomic_write_bytes(path, &self.to_bytes()?)
    }

    /// Reads a checkpoint file.
    pub fn load(path: &Path) -> Result<Self> {
        let b = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        Self::from_bytes(&b).with_context(|| format!("reading {}", path.display()))
    }
}

/// Version 2 of the file: [`TrainConfig`] without its last field, `qat`.
mod v2 {
    use super::DatasetId;
    use crate::model::FloatModel;
    use crate::nn::presets::NetPreset;
    use crate::schedule::LrSchedule;
    use crate::selection::ValidationSplit;
    use crate::train::{Adam, TrainConfig};
    use serde::Deserialize;

    #[derive(Deserialize)]
    pub(super) struct Config {
        net: NetPreset,
        lr: f32,
        batch: usize,
        k: usize,
        gamma: f32,
        beta: f32,
        hard: bool,
        seed: u64,
        schedule: LrSchedule,
        validation: ValidationSplit,
    }

    #[derive(Deserialize)]
    pub(super) struct Checkpoint {
        config: Config,
        dataset: DatasetId,
        model: FloatModel,
        adam: Adam,
        step: u64,
        wall_s: f64,
    }

    impl From<Checkpoint> for super::Checkpoint {
        fn from(c: Checkpoint) -> Self {
            let v2 = c.config;
            super::Checkpoint {
                config: TrainConfig {
                    net: v2.net,
                    lr: v2.lr,
                    batch: v2.batch,
                    k: v2.k,
                    gamma: v2.gamma,
                    beta: v2.beta,
                    hard: v2.hard,
                    seed: v2.seed,
                    schedule: v2.schedule,
                    validation: v2.validation,
                    qat: false,
                },
                dataset: c.dataset,
                model: c.model,
                adam: c.adam,
                step: c.step,
                wall_s: c.wall_s,
            }
        }
    }
}
