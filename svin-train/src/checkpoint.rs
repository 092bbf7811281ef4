//! Resumable training checkpoints: the file format, and a [`Trainer`]'s
//! checkpoint and resume (the dataset identity a checkpoint is tied to,
//! [`DatasetId`], is the trainer's and re-exported here).

use crate::adam::Adam;
pub use crate::train::DatasetId;
use crate::train::{TrainConfig, Trainer};
use anyhow::{ensure, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;
use svin_nn::model::FloatModel;
use svin_worlds::Dataset;

/// Magic at the start of a checkpoint file (version 4: the wall-term weight is
/// part of the configuration).
pub const CHECKPOINT_MAGIC: [u8; 8] = *b"SVINCKP4";

/// Magic of version 3 (with the QAT flag, before the wall term), still read: such a
/// run resumes without the wall term.
const CHECKPOINT_MAGIC_V3: [u8; 8] = *b"SVINCKP3";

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

    /// Decodes checkpoint file bytes (version 4, or an earlier version without the
    /// later fields), checking magic and CRC.
    pub fn from_bytes(b: &[u8]) -> Result<Self> {
        ensure!(
            b.len() >= 12
                && [CHECKPOINT_MAGIC, CHECKPOINT_MAGIC_V3, CHECKPOINT_MAGIC_V2]
                    .iter()
                    .any(|m| b[..8] == *m),
            "not a svin-train checkpoint (bad magic)"
        );
        let (body, tail) = b.split_at(b.len() - 4);
        let crc = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
        ensure!(
            CKPT_CRC.checksum(body) == crc,
            "checkpoint is corrupted (CRC mismatch)"
        );
        let bad = "checkpoint body does not decode";
        let (magic, rest) = body.split_at(8);
        Ok(if magic == CHECKPOINT_MAGIC_V2 {
            postcard::from_bytes::<legacy::Checkpoint<legacy::ConfigV2>>(rest)
                .context(bad)?
                .into()
        } else if magic == CHECKPOINT_MAGIC_V3 {
            postcard::from_bytes::<legacy::Checkpoint<legacy::ConfigV3>>(rest)
                .context(bad)?
                .into()
        } else {
            postcard::from_bytes(rest).context(bad)?
        })
    }

    /// Writes a checkpoint file atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        svin_worlds::fs::atomic_write_bytes(path, &self.to_bytes()?)
    }

    /// Reads a checkpoint file.
    pub fn load(path: &Path) -> Result<Self> {
        let b = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        Self::from_bytes(&b).with_context(|| format!("reading {}", path.display()))
    }
}

/// A run's checkpoint and its resume (here rather than in `train`, so that the
/// training state does not depend on its file format).
impl Trainer {
    /// Resumes a run from a checkpoint on the same dataset.
    pub fn resume(ck: Checkpoint, data: &Dataset) -> Result<Self> {
        ensure!(
            ck.dataset == DatasetId::of(data),
            "checkpoint was trained on another dataset ({:?})",
            ck.dataset
        );
        Self::assemble(ck.config, ck.model, ck.adam, ck.step, data)
    }

    /// A checkpoint of the current state.
    pub fn checkpoint(&self, wall_s: f64) -> Checkpoint {
        Checkpoint {
            config: self.config.clone(),
            dataset: self.dataset.clone(),
            model: self.float_model(),
            adam: self.adam.clone(),
            step: self.step,
            wall_s,
        }
    }
}

/// Earlier versions of the file: [`TrainConfig`] without its later fields. Postcard
/// writes a struct as its fields in order, so a version's configuration is the
/// previous one's followed by the field it added.
mod legacy {
    use super::DatasetId;
    use crate::adam::Adam;
    use crate::schedule::LrSchedule;
    use crate::selection::ValidationSplit;
    use crate::train::TrainConfig;
    use serde::Deserialize;
    use svin_nn::model::FloatModel;
    use svin_nn::net::presets::NetPreset;

    /// Version 2: no QAT flag, no wall term.
    #[derive(Deserialize)]
    pub(super) struct ConfigV2 {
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

    /// Version 3: version 2 and the QAT flag, no wall term.
    #[derive(Deserialize)]
    pub(super) struct ConfigV3 {
        v2: ConfigV2,
        qat: bool,
    }

    impl From<ConfigV2> for TrainConfig {
        fn from(c: ConfigV2) -> Self {
            TrainConfig {
                net: c.net,
                lr: c.lr,
                batch: c.batch,
                k: c.k,
                gamma: c.gamma,
                beta: c.beta,
                hard: c.hard,
                seed: c.seed,
                schedule: c.schedule,
                validation: c.validation,
                qat: false,
                wall_weight: 0.0,
            }
        }
    }

    impl From<ConfigV3> for TrainConfig {
        fn from(c: ConfigV3) -> Self {
            TrainConfig {
                qat: c.qat,
                ..c.v2.into()
            }
        }
    }

    #[derive(Deserialize)]
    pub(super) struct Checkpoint<C> {
        config: C,
        dataset: DatasetId,
        model: FloatModel,
        adam: Adam,
        step: u64,
        wall_s: f64,
    }

    impl<C: Into<TrainConfig>> From<Checkpoint<C>> for super::Checkpoint {
        fn from(c: Checkpoint<C>) -> Self {
            super::Checkpoint {
                config: c.config.into(),
                dataset: c.dataset,
                model: c.model,
                adam: c.adam,
                step: c.step,
                wall_s: c.wall_s,
            }
        }
    }
}
