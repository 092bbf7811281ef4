//! The on-disk format: the file and case schema, its constants, parsing and validation (the
//! writer is `encode`).

use core::fmt;

use serde::{Deserialize, Serialize};
use svin_core::model::MODEL_CRC;
use svin_core::RolloutOutcome;

use crate::bits::le32;
use crate::digest::digest;
use crate::outputs::{Backend, PlanOutputs};

/// First four bytes of every golden file.
pub const GOLDEN_MAGIC: [u8; 4] = *b"SVGV";
/// Format version written in byte 4; bump on any schema change. 2 (2026-12-15): border
/// values and goals beyond the grid.
pub const GOLDEN_FORMAT_VERSION: u8 = 2;
/// Most cases one golden file may hold.
pub const MAX_GOLDEN_CASES: usize = 32;
/// Largest `max_rollout` a golden case may ask for (the [`Runner`](crate::Runner) path capacity).
pub const MAX_GOLDEN_PATH: usize = 512;
/// Most border values a golden case may hold (a 64x64 grid's ring, the [`Runner`](crate::Runner) buffer).
pub const MAX_GOLDEN_BORDER: usize = svin_core::border_len(64, 64);

/// Serde mirror of [`RolloutOutcome`] (svin-core has no serde derive on it): the same
/// variants in the same order, so postcard writes the [`outcome_code`](crate::outcome_code) byte.
#[derive(Serialize, Deserialize)]
#[serde(remote = "RolloutOutcome")]
enum OutcomeCode {
    Reached,
    Loop,
    Blocked,
    MaxLength,
    Exited,
}

/// One input and its expected outputs.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct GoldenCase<'a> {
    /// Short label, e.g. `corner-goal` or `q16-saturation`.
    pub name: &'a str,
    /// Backend the expected outputs belong to.
    pub backend: Backend,
    /// Grid height H.
    pub height: u16,
    /// Grid width W.
    pub width: u16,
    /// Number of map layers C (the goal layer is not stored).
    pub map_channels: u8,
    /// Map layers, `C*H*W` f32 little-endian.
    #[serde(borrow)]
    pub maps: &'a [u8],
    /// Border values ([`svin_core::MapInput::with_border`] order), f32 little-endian;
    /// empty for a plan without them.
    #[serde(borrow)]
    pub border: &'a [u8],
    /// Goal cell (row, col); `None`: beyond the grid (the case then has border values).
    pub goal: Option<(u16, u16)>,
    /// Rollout start cell (row, col).
    pub start: (u16, u16),
    /// Maximum rollout length (most cells in the path, start included) passed
    /// to the rollout; at most [`MAX_GOLDEN_PATH`].
    pub max_rollout: u16,
    /// Expected reward map, `H*W` 32-bit little-endian.
    #[serde(borrow)]
    pub reward: &'a [u8],
    /// Expected value map V_k, `H*W` 32-bit little-endian.
    #[serde(borrow)]
    pub value: &'a [u8],
    /// Expected greedy policy, one action per cell.
    #[serde(borrow)]
    pub policy: &'a [u8],
    /// Expected rollout path, `row: u16, col: u16` little-endian per cell.
    #[serde(borrow)]
    pub path: &'a [u8],
    /// Expected rollout outcome (encoded as its [`outcome_code`](crate::outcome_code)).
    #[serde(with = "OutcomeCode")]
    pub outcome: RolloutOutcome,
    /// Expected count of saturated operations (0 for f32).
    pub saturations: u32,
    /// [`digest`] of the expected outputs; checked when the file is parsed.
    pub digest: u64,
}

/// A whole golden file (before its CRC-32 trailer).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct GoldenFile<'a> {
    /// [`GOLDEN_MAGIC`].
    pub magic: [u8; 4],
    /// [`GOLDEN_FORMAT_VERSION`].
    pub version: u8,
    /// File stem of the model these cases belong to (`weights/<model>.svin`).
    pub model: &'a str,
    /// CRC-32 trailer of that model file.
    pub model_crc: u32,
    /// The cases.
    #[serde(borrow)]
    pub cases: heapless::Vec<GoldenCase<'a>, MAX_GOLDEN_CASES>,
}

/// Why a golden file was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum GoldenError {
    /// Shorter than magic + version + CRC.
    TooShort,
    /// Bytes 0..4 are not [`GOLDEN_MAGIC`].
    BadMagic,
    /// Byte 4 is not [`GOLDEN_FORMAT_VERSION`] (the value found).
    UnsupportedVersion(u8),
    /// CRC mismatch or undecodable postcard.
    Corrupt,
    /// A case's slice has the wrong length for its H, W, C (case index).
    BadLength(usize),
    /// A case's goal or start lies outside its grid, or its goal is beyond the grid without
    /// border values (case index).
    OutOfGrid(usize),
    /// A case's policy holds an action above 8 (case index).
    BadAction(usize),
    /// A case's stored digest does not match its stored outputs (case index).
    BadDigest(usize),
}

impl fmt::Display for GoldenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GoldenError::TooShort => f.write_str("golden file too short"),
            GoldenError::BadMagic => f.write_str("not a golden file (bad magic)"),
            GoldenError::UnsupportedVersion(v) => write!(
                f,
                "unsupported golden format version {v} (expected {GOLDEN_FORMAT_VERSION})"
            ),
            GoldenError::Corrupt => f.write_str("golden file corrupt (CRC or encoding)"),
            GoldenError::BadLength(i) => write!(f, "case {i}: slice length does not match H, W, C"),
            GoldenError::OutOfGrid(i) => write!(f, "case {i}: goal or start outside the grid"),
            GoldenError::BadAction(i) => write!(f, "case {i}: policy action out of range"),
            GoldenError::BadDigest(i) => {
                write!(f, "case {i}: stored digest does not match stored outputs")
            }
        }
    }
}

impl<'a> GoldenFile<'a> {
    /// Parses and validates a golden file borrowed from `bytes`.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, GoldenError> {
        if bytes.len() < 9 {
            return Err(GoldenError::TooShort);
        }
        if bytes.get(0..4) != Some(&GOLDEN_MAGIC[..]) {
            return Err(GoldenError::BadMagic);
        }
        let version = bytes.get(4).copied().unwrap_or(0);
        if version != GOLDEN_FORMAT_VERSION {
            return Err(GoldenError::UnsupportedVersion(version));
        }
        let file: GoldenFile<'a> = postcard::from_bytes_crc32(bytes, MODEL_CRC.digest())
            .map_err(|_| GoldenError::Corrupt)?;
        for (i, case) in file.cases.iter().enumerate() {
            case.validate(i)?;
        }
        Ok(file)
    }
}

/// CRC-32 trailer of a model or golden file: its last 4 bytes, little-endian
/// (0 when shorter than 4 bytes).
pub fn file_crc(bytes: &[u8]) -> u32 {
    match bytes.len().checked_sub(4) {
        Some(at) => le32(bytes.get(at..).unwrap_or(&[]), 0),
        None => 0,
    }
}

impl GoldenCase<'_> {
    /// Cells of the grid, `H*W`.
    pub fn cells(&self) -> usize {
        usize::from(self.height) * usize::from(self.width)
    }

    /// Map layer value at flat index `(ch*H + row)*W + col`.
    pub fn map_value(&self, index: usize) -> f32 {
        f32::from_bits(le32(self.maps, index))
    }

    /// Border value `index` (in [`svin_core::MapInput::with_border`] order).
    pub fn border_value(&self, index: usize) -> f32 {
        f32::from_bits(le32(self.border, index))
    }

    /// Border values the case holds (0 or `2 * (H + W) + 4`).
    pub fn border_len(&self) -> usize {
        self.border.len() / 4
    }

    /// The plan's goal.
    pub fn plan_goal(&self) -> svin_core::Goal {
        match self.goal {
            Some((r, c)) => svin_core::Goal::Cell(svin_core::Cell::new(r, c)),
            None => svin_core::Goal::Beyond,
        }
    }

    /// Number of cells in the expected path.
    pub fn path_len(&self) -> usize {
        self.path.len() / 4
    }

    fn validate(&self, i: usize) -> Result<(), GoldenError> {
        let cells = self.cells();
        let ring = svin_core::border_len(usize::from(self.height), usize::from(self.width));
        let ok = self.maps.len() == usize::from(self.map_channels) * cells * 4
            && (self.border.is_empty() || self.border.len() == ring * 4)
            && self.border_len() <= MAX_GOLDEN_BORDER
            && self.reward.len() == cells * 4
            && self.value.len() == cells * 4
            && self.policy.len() == cells
            && self.path.len() % 4 == 0
            && usize::from(self.max_rollout) <= MAX_GOLDEN_PATH
            && self.path_len() <= usize::from(self.max_rollout);
        if !ok {
            return Err(GoldenError::BadLength(i));
        }
        let inside = |(r, c): (u16, u16)| r < self.height && c < self.width;
        let goal_ok = match self.goal {
            Some(g) => inside(g),
            None => !self.border.is_empty(),
        };
        if !goal_ok || !inside(self.start) {
            return Err(GoldenError::OutOfGrid(i));
        }
        if self.policy.iter().any(|&a| a > 8) {
            return Err(GoldenError::BadAction(i));
        }
        if (0..self.path_len()).any(|k| !inside(self.path_cell(k))) {
            return Err(GoldenError::OutOfGrid(i));
        }
        if digest(self) != self.digest {
            return Err(GoldenError::BadDigest(i));
        }
        Ok(())
    }
}

impl PlanOutputs for GoldenCase<'_> {
    fn backend(&self) -> Backend {
        self.backend
    }
    fn dims(&self) -> (u16, u16) {
        (self.height, self.width)
    }
    fn reward_bits(&self, cell: usize) -> u32 {
        le32(self.reward, cell)
    }
    fn value_bits(&self, cell: usize) -> u32 {
        le32(self.value, cell)
    }
    fn action(&self, cell: usize) -> u8 {
        self.policy.get(cell).copied().unwrap_or(u8::MAX)
    }
    fn path_len(&self) -> usize {
        self.path.len() / 4
    }
    fn path_cell(&self, i: usize) -> (u16, u16) {
        let w = le32(self.path, i);
        ((w & 0xFFFF) as u16, (w >> 16) as u16)
    }
    fn outcome(&self) -> RolloutOutcome {
        self.outcome
    }
    fn saturations(&self) -> u32 {
        self.saturations
    }
}
