//! The global value map file (`.svgl`): what the ground sends up so the rover
//! can read, at the border of each onboard tile, the values toward a far goal.
//!
//! Like the model files: the postcard encoding of [`GlobalMap`] followed by a
//! little-endian CRC-32 (`CRC_32_ISO_HDLC`, [`MODEL_CRC`]) of every byte
//! before it. Postcard writes `[u8; 4]` and `u8` raw, so bytes 0..4 are
//! [`GLOBAL_MAGIC`] and byte 4 is the version.

use super::ring::border_ring;
use serde::{Deserialize, Serialize};
use std::path::Path;
use svin_core::model::MODEL_CRC;

/// First four bytes of every global value map file.
pub const GLOBAL_MAGIC: [u8; 4] = *b"SVGL";
/// Current format version.
pub const GLOBAL_FORMAT_VERSION: u8 = 1;

/// A converged global value map of a world toward one goal.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct GlobalMap {
    /// [`GLOBAL_MAGIC`].
    pub magic: [u8; 4],
    /// [`GLOBAL_FORMAT_VERSION`].
    pub version: u8,
    /// World rows.
    pub height: u32,
    /// World columns.
    pub width: u32,
    /// Goal cell (row, col), where V = 0.
    pub goal: (u32, u32),
    /// Block side of the reward mosaic it was made with.
    pub block: u32,
    /// CRC-32 ([`MODEL_CRC`], ISO-HDLC) of the whole float model file
    /// (`*.float.json`, as read) whose reward made it: ties the map to the
    /// exact model, and is not the `.svin` trailer.
    pub model_crc: u32,
    /// V, `row * width + col`, in reward units (<= 0, 0 at the goal).
    pub values: Vec<f32>,
}

/// Why bytes are not a valid global value map file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GlobalMapError {
    /// Fewer bytes than a header and a CRC.
    #[error("too short to be a global value map file")]
    TooShort,
    /// Not starting with `SVGL`.
    #[error("not a global value map file (bad magic)")]
    BadMagic,
    /// A format version this build cannot read.
    #[error("unsupported global value map version {0} (this build reads {GLOBAL_FORMAT_VERSION})")]
    UnsupportedVersion(u8),
    /// CRC mismatch or undecodable body.
    #[error("corrupt global value map (CRC or encoding)")]
    Corrupt,
    /// Empty world, or not `height * width` values.
    #[error("{values} values for a {height}x{width} world")]
    BadSize {
        /// Rows.
        height: u32,
        /// Columns.
        width: u32,
        /// Values found.
        values: usize,
    },
    /// A value is NaN or infinite.
    #[error("value {index} is not finite")]
    NonFinite {
        /// Flat index of the first such value.
        index: usize,
    },
    /// The goal is not a cell of the world.
    #[error("goal is outside the world")]
    GoalOutOfBounds,
}

impl GlobalMap {
    /// A map of the current version, checked like a read one.
    pub fn new(
        (height, width): (usize, usize),
        goal: (usize, usize),
        block: usize,
        model_crc: u32,
        values: Vec<f32>,
    ) -> Result<Self, GlobalMapError> {
        let u = |v: usize| u32::try_from(v).map_err(|_| GlobalMapError::GoalOutOfBounds);
        let dims = |v: usize| {
            u32::try_from(v).map_err(|_| GlobalMapError::BadSize {
                height: u32::MAX,
                width: u32::MAX,
                values: 0,
            })
        };
        let m = GlobalMap {
            magic: GLOBAL_MAGIC,
            version: GLOBAL_FORMAT_VERSION,
            height: dims(height)?,
            width: dims(width)?,
            goal: (u(goal.0)?, u(goal.1)?),
            block: block.try_into().unwrap_or(u32::MAX),
            model_crc,
            values,
        };
        m.validate()?;
        Ok(m)
    }

    /// Checks sizes, finiteness and the goal.
    pub fn validate(&self) -> Result<(), GlobalMapError> {
        let n = self.height as u64 * self.width as u64;
        if n == 0 || self.values.len() as u64 != n {
            return Err(GlobalMapError::BadSize {
                height: self.height,
                width: self.width,
                values: self.values.len(),
            });
        }
        if let Some(index) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(GlobalMapError::NonFinite { index });
        }
        if self.goal.0 >= self.height || self.goal.1 >= self.width {
            return Err(GlobalMapError::GoalOutOfBounds);
        }
        Ok(())
    }

    /// The file bytes: postcard body and CRC-32 trailer.
    pub fn to_bytes(&self) -> Vec<u8> {
        postcard::to_allocvec_crc32(self, MODEL_CRC.digest())
            .unwrap_or_else(|e| unreachable!("postcard encodes a GlobalMap to a Vec: {e}"))
    }

    /// Parses and validates file bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, GlobalMapError> {
        if bytes.len() < 9 {
            return Err(GlobalMapError::TooShort);
        }
        if bytes[0..4] != GLOBAL_MAGIC {
            return Err(GlobalMapError::BadMagic);
        }
        if bytes[4] != GLOBAL_FORMAT_VERSION {
            return Err(GlobalMapError::UnsupportedVersion(bytes[4]));
        }
        let m: GlobalMap = postcard::from_bytes_crc32(bytes, MODEL_CRC.digest())
            .map_err(|_| GlobalMapError::Corrupt)?;
        m.validate()?;
        Ok(m)
    }

    /// Writes the file atomically.
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        svin_worlds::fs::atomic_write_bytes(path, &self.to_bytes())
    }

    /// Reads a file; errors name it.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let b = svin_worlds::fs::read_file(path)?;
        Self::from_bytes(&b).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
    }

    /// The border input of the `h` x `w` tile at (`row0`, `col0`): see
    /// [`border_ring`] for the order, the out-of-world rule and the shift.
    pub fn border_values(&self, row0: usize, col0: usize, h: usize, w: usize) -> Option<Vec<f32>> {
        border_ring(
            &self.values,
            self.height as usize,
            self.width as usize,
            row0,
            col0,
            h,
            w,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> GlobalMap {
        let values = (0..12).map(|i| -(i as f32) * 0.5).collect();
        GlobalMap::new((3, 4), (0, 0), 32, 0xDEAD_BEEF, values).unwrap()
    }

    #[test]
    fn global_file_round_trip() {
        let m = map();
        let b = m.to_bytes();
        assert_eq!(&b[0..5], b"SVGL\x01");
        assert_eq!(GlobalMap::from_bytes(&b).unwrap(), m);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("g.svgl");
        m.save(&p).unwrap();
        assert_eq!(GlobalMap::load(&p).unwrap(), m);
        assert_eq!(m.border_values(1, 1, 1, 2).unwrap().len(), 10);
    }

    #[test]
    fn global_file_errors() {
        let b = map().to_bytes();
        assert_eq!(
            GlobalMap::from_bytes(&b[..8]),
            Err(GlobalMapError::TooShort)
        );
        let mut bad = b.clone();
        bad[0] = b'X';
        assert_eq!(GlobalMap::from_bytes(&bad), Err(GlobalMapError::BadMagic));
        let mut bad = b.clone();
        bad[4] = 2;
        assert_eq!(
            GlobalMap::from_bytes(&bad),
            Err(GlobalMapError::UnsupportedVersion(2))
        );
        for i in 5..b.len() {
            let mut bad = b.clone();
            bad[i] ^= 0x10;
            assert_eq!(
                GlobalMap::from_bytes(&bad),
                Err(GlobalMapError::Corrupt),
                "byte {i}"
            );
        }
        assert_eq!(
            GlobalMap::from_bytes(&b[..b.len() - 1]),
            Err(GlobalMapError::Corrupt)
        );
        assert!(GlobalMapError::Corrupt.to_string().contains("corrupt"));
    }

    #[test]
    fn global_file_validation_errors() {
        // Encoded with a valid CRC but inconsistent contents.
        let enc = |m: &GlobalMap| m.to_bytes();
        let mut m = map();
        m.values.pop();
        let e = GlobalMap::from_bytes(&enc(&m)).unwrap_err();
        assert_eq!(
            e,
            GlobalMapError::BadSize {
                height: 3,
                width: 4,
                values: 11
            }
        );
        assert_eq!(e.to_string(), "11 values for a 3x4 world");
        let mut m = map();
        m.values[5] = f32::NAN;
        assert_eq!(
            GlobalMap::from_bytes(&enc(&m)),
            Err(GlobalMapError::NonFinite { index: 5 })
        );
        let mut m = map();
        m.goal = (3, 0);
        assert_eq!(
            GlobalMap::from_bytes(&enc(&m)),
            Err(GlobalMapError::GoalOutOfBounds)
        );
    }
}
