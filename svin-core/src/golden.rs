//! Golden-vector files (DESIGN.md section 5): inputs and expected outputs, as
//! raw bits, that every parity check reads.
//!
//! # Format
//!
//! A golden file (`weights/golden/*.golden`) is the postcard encoding of
//! [`GoldenFile`] followed by a little-endian CRC-32 (`CRC_32_ISO_HDLC`, the
//! same as the model file, [`crate::model::MODEL_CRC`]) of every byte before it,
//! as written by `postcard::to_allocvec_crc32` / `postcard::to_slice_crc32`.
//! Bytes 0..4 are [`GOLDEN_MAGIC`], byte 4 is [`GOLDEN_FORMAT_VERSION`].
//!
//! One file holds the cases of one model: [`GoldenFile::model`] is the file
//! stem of the model beside the golden folder (`weights/<model>.svin`) and
//! [`GoldenFile::model_crc`] its CRC-32 trailer (the file's last 4 bytes read
//! little-endian), so a golden file is never checked against another model.
//!
//! Every multi-byte number inside the byte slices is **little-endian**,
//! whatever the host: postcard itself writes integers as varints and slices as
//! a varint length plus raw bytes, so the whole file decodes identically on
//! x86-64, Cortex-M and big-endian PowerPC. Slices are borrowed from the file,
//! which may live in flash; nothing is copied or allocated.
//!
//! | field | bytes | meaning |
//! |---|---|---|
//! | `maps` | `C*H*W*4` | f32 bits, index `(ch*H + row)*W + col` |
//! | `reward`, `value` | `H*W*4` | f32 bits (backend f32) or Q16.16 raw `i32` (backend q16), index `row*W + col` |
//! | `policy` | `H*W` | greedy action 0..=8 per cell |
//! | `path` | `4*n` | rollout cells in visiting order, each `row: u16, col: u16` |
//!
//! # Digest
//!
//! [`digest`] is FNV-1a 64 over this byte string, all little-endian:
//! `backend` (1 byte: 0 f32, 1 q16), `H` (u16), `W` (u16), the `reward`
//! bytes, the `value` bytes, the `policy` bytes, the path length (u32) and
//! the `path` bytes, the outcome (1 byte, [`Outcome::code`]), the saturation
//! count (u32). The firmware prints it for every case so the host can compare
//! its own run against the target's without shipping whole maps back.

use core::fmt;

use serde::{Deserialize, Serialize};

/// First four bytes of every golden file.
pub const GOLDEN_MAGIC: [u8; 4] = *b"SVGV";
/// Format version written in byte 4; bump on any schema change.
pub const GOLDEN_FORMAT_VERSION: u8 = 1;
/// Most cases one golden file may hold.
pub const MAX_GOLDEN_CASES: usize = 32;
/// Largest `max_rollout` a golden case may ask for (the [`Runner`] path capacity).
pub const MAX_GOLDEN_PATH: usize = 512;

/// Arithmetic backend a case was computed with.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Backend {
    /// f32 backend; maps hold f32 bits.
    F32,
    /// Q16.16 backend; maps hold raw `i32` Q16.16 values.
    Q16,
}

impl Backend {
    /// Byte used for this backend in the digest.
    pub const fn code(self) -> u8 {
        match self {
            Backend::F32 => 0,
            Backend::Q16 => 1,
        }
    }

    /// Short lower-case name (`f32`, `q16`), as the firmware prints it.
    pub const fn name(self) -> &'static str {
        match self {
            Backend::F32 => "f32",
            Backend::Q16 => "q16",
        }
    }
}

/// How a rollout ended.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Outcome {
    /// The path ends at the goal.
    Reached,
    /// The greedy policy revisited a cell: the path would cycle.
    Loop,
    /// The greedy action at the last cell is "stay" away from the goal.
    Blocked,
    /// The path reached its maximum length before the goal.
    MaxLength,
}

impl Outcome {
    /// Byte used for this outcome in the digest.
    pub const fn code(self) -> u8 {
        match self {
            Outcome::Reached => 0,
            Outcome::Loop => 1,
            Outcome::Blocked => 2,
            Outcome::MaxLength => 3,
        }
    }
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
    /// Goal cell (row, col).
    pub goal: (u16, u16),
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
    /// Expected rollout outcome.
    pub outcome: Outcome,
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
    /// A case's goal or start lies outside its grid (case index).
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
        let file: GoldenFile<'a> =
            postcard::from_bytes_crc32(bytes, crate::model::MODEL_CRC.digest())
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

fn le32(bytes: &[u8], index: usize) -> u32 {
    let word = index
        .checked_mul(4)
        .and_then(|at| bytes.get(at..)?.get(..4));
    match word {
        Some(&[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]),
        _ => 0,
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

    /// Number of cells in the expected path.
    pub fn path_len(&self) -> usize {
        self.path.len() / 4
    }

    fn validate(&self, i: usize) -> Result<(), GoldenError> {
        let cells = self.cells();
        let ok = self.maps.len() == usize::from(self.map_channels) * cells * 4
            && self.reward.len() == cells * 4
            && self.value.len() == cells * 4
            && self.policy.len() == cells
            && self.path.len().is_multiple_of(4)
            && usize::from(self.max_rollout) <= MAX_GOLDEN_PATH
            && self.path_len() <= usize::from(self.max_rollout);
        if !ok {
            return Err(GoldenError::BadLength(i));
        }
        let inside = |(r, c): (u16, u16)| r < self.height && c < self.width;
        if !inside(self.goal) || !inside(self.start) {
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

/// Read access to one plan's outputs, implemented by a golden case (the
/// expected side) and by [`crate`]'s run of a case (the actual side), so one
/// comparison and one digest serve both.
pub trait PlanOutputs {
    /// Backend that produced the outputs.
    fn backend(&self) -> Backend;
    /// Grid (H, W).
    fn dims(&self) -> (u16, u16);
    /// Reward map entry as raw 32 bits (f32 bits or Q16.16 raw).
    fn reward_bits(&self, cell: usize) -> u32;
    /// Value map entry as raw 32 bits.
    fn value_bits(&self, cell: usize) -> u32;
    /// Greedy action of a cell.
    fn action(&self, cell: usize) -> u8;
    /// Cells in the rollout path.
    fn path_len(&self) -> usize;
    /// Rollout path cell `i` (row, col).
    fn path_cell(&self, i: usize) -> (u16, u16);
    /// Rollout outcome.
    fn outcome(&self) -> Outcome;
    /// Saturated operations counted during the plan.
    fn saturations(&self) -> u32;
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
    fn outcome(&self) -> Outcome {
        self.outcome
    }
    fn saturations(&self) -> u32 {
        self.saturations
    }
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a 64, fed byte by byte.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a64(u64);

impl Default for Fnv1a64 {
    fn default() -> Self {
        Self(FNV_OFFSET)
    }
}

impl Fnv1a64 {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(FNV_PRIME);
        }
    }
    /// Current hash.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// Digest of a plan's outputs over the byte string documented in the module
/// docs; identical on every target.
pub fn digest(out: &impl PlanOutputs) -> u64 {
    let mut h = Fnv1a64::default();
    let (height, width) = out.dims();
    let cells = usize::from(height) * usize::from(width);
    h.write(&[out.backend().code()]);
    h.write(&height.to_le_bytes());
    h.write(&width.to_le_bytes());
    for c in 0..cells {
        h.write(&out.reward_bits(c).to_le_bytes());
    }
    for c in 0..cells {
        h.write(&out.value_bits(c).to_le_bytes());
    }
    for c in 0..cells {
        h.write(&[out.action(c)]);
    }
    let n = out.path_len();
    h.write(&(n as u32).to_le_bytes());
    for i in 0..n {
        let (r, c) = out.path_cell(i);
        h.write(&r.to_le_bytes());
        h.write(&c.to_le_bytes());
    }
    h.write(&[out.outcome().code()]);
    h.write(&out.saturations().to_le_bytes());
    h.finish()
}

/// Which output differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum OutputName {
    /// Backend or grid dimensions.
    Shape,
    /// Reward map.
    Reward,
    /// Value map.
    Value,
    /// Policy map.
    Policy,
    /// Rollout path length.
    PathLength,
    /// A rollout path cell.
    Path,
    /// Rollout outcome.
    Outcome,
    /// Saturation count.
    Saturations,
}

impl OutputName {
    /// Lower-case name as printed.
    pub const fn name(self) -> &'static str {
        match self {
            OutputName::Shape => "shape",
            OutputName::Reward => "reward",
            OutputName::Value => "value",
            OutputName::Policy => "policy",
            OutputName::PathLength => "path-length",
            OutputName::Path => "path",
            OutputName::Outcome => "outcome",
            OutputName::Saturations => "saturations",
        }
    }
}

/// First difference between expected and actual outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Mismatch {
    /// Backend of the case (decides how values print).
    pub backend: Backend,
    /// Output that differs.
    pub output: OutputName,
    /// Flat cell index (maps), path index (path), else 0.
    pub index: usize,
    /// (row, col) of the cell for map outputs.
    pub cell: Option<(u16, u16)>,
    /// Expected raw value (bits, action, cell packed `row << 16 | col`, code).
    pub expected: u32,
    /// Actual raw value, same encoding.
    pub actual: u32,
}

struct Raw(Backend, OutputName, u32);

impl fmt::Display for Raw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Raw(backend, output, v) = *self;
        match output {
            OutputName::Reward | OutputName::Value => match backend {
                Backend::F32 => write!(f, "0x{v:08x} ({:e})", f32::from_bits(v)),
                Backend::Q16 => write!(f, "0x{v:08x} ({})", f64::from(v as i32) / 65536.0),
            },
            OutputName::Path => write!(f, "({}, {})", v >> 16, v & 0xFFFF),
            _ => write!(f, "{v}"),
        }
    }
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.backend.name(), self.output.name())?;
        match self.output {
            OutputName::Reward | OutputName::Value | OutputName::Policy => {
                write!(f, " first differs at cell {}", self.index)?;
                if let Some((r, c)) = self.cell {
                    write!(f, " (row {r}, col {c})")?;
                }
            }
            OutputName::Path => write!(f, " first differs at step {}", self.index)?,
            _ => {}
        }
        write!(
            f,
            ": expected {}, got {}",
            Raw(self.backend, self.output, self.expected),
            Raw(self.backend, self.output, self.actual)
        )
    }
}

/// A [`Mismatch`] with the model and case it belongs to, for reports.
#[derive(Debug, Clone, Copy)]
pub struct CaseMismatch<'a> {
    /// Model name.
    pub model: &'a str,
    /// Case index in its file.
    pub case: usize,
    /// Case label.
    pub case_name: &'a str,
    /// The difference.
    pub mismatch: Mismatch,
}

impl fmt::Display for CaseMismatch<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "model {} case {} ({}): {}",
            self.model, self.case, self.case_name, self.mismatch
        )
    }
}

/// Compares every output bit for bit; returns the first difference in the
/// order shape, reward, value, policy, path length, path, outcome,
/// saturations.
pub fn compare(expected: &impl PlanOutputs, actual: &impl PlanOutputs) -> Result<(), Mismatch> {
    let backend = expected.backend();
    let fail = |output, index, cell, e, a| {
        Err(Mismatch {
            backend,
            output,
            index,
            cell,
            expected: e,
            actual: a,
        })
    };
    let (h, w) = expected.dims();
    let (ah, aw) = actual.dims();
    if backend != actual.backend() {
        let (e, a) = (backend.code(), actual.backend().code());
        return fail(OutputName::Shape, 0, None, e.into(), a.into());
    }
    if (h, w) != (ah, aw) {
        let pack = |h: u16, w: u16| u32::from(h) << 16 | u32::from(w);
        return fail(OutputName::Shape, 0, None, pack(h, w), pack(ah, aw));
    }
    let cells = usize::from(h) * usize::from(w);
    // w >= 1 whenever there is a cell to report; max(1) keeps this total.
    let wd = usize::from(w).max(1);
    let rc = |i: usize| Some(((i / wd) as u16, (i % wd) as u16));
    for i in 0..cells {
        let (e, a) = (expected.reward_bits(i), actual.reward_bits(i));
        if e != a {
            return fail(OutputName::Reward, i, rc(i), e, a);
        }
    }
    for i in 0..cells {
        let (e, a) = (expected.value_bits(i), actual.value_bits(i));
        if e != a {
            return fail(OutputName::Value, i, rc(i), e, a);
        }
    }
    for i in 0..cells {
        let (e, a) = (expected.action(i), actual.action(i));
        if e != a {
            return fail(OutputName::Policy, i, rc(i), e.into(), a.into());
        }
    }
    let (en, an) = (expected.path_len(), actual.path_len());
    for i in 0..en.min(an) {
        let pack = |(r, c): (u16, u16)| u32::from(r) << 16 | u32::from(c);
        let (e, a) = (pack(expected.path_cell(i)), pack(actual.path_cell(i)));
        if e != a {
            return fail(OutputName::Path, i, None, e, a);
        }
    }
    if en != an {
        return fail(OutputName::PathLength, 0, None, en as u32, an as u32);
    }
    let (e, a) = (expected.outcome().code(), actual.outcome().code());
    if e != a {
        return fail(OutputName::Outcome, 0, None, e.into(), a.into());
    }
    let (e, a) = (expected.saturations(), actual.saturations());
    if e != a {
        return fail(OutputName::Saturations, 0, None, e, a);
    }
    Ok(())
}

impl From<crate::RolloutOutcome> for Outcome {
    fn from(o: crate::RolloutOutcome) -> Self {
        match o {
            crate::RolloutOutcome::Reached => Outcome::Reached,
            crate::RolloutOutcome::Loop => Outcome::Loop,
            crate::RolloutOutcome::Blocked => Outcome::Blocked,
            crate::RolloutOutcome::MaxLength => Outcome::MaxLength,
        }
    }
}

#[cfg(feature = "fixed")]
pub use runner::{GoldenRunner, RunError, RunOutputs, Runner};

#[cfg(feature = "fixed")]
mod runner {
    use core::fmt;

    use super::{Backend, GoldenCase, Outcome, PlanOutputs, MAX_GOLDEN_PATH};
    use crate::{Cell, MapInput, Model, PlanError, PlanOptions, Scalar, Workspace, I16F16};

    /// Raw 32 bits of a backend number, as golden files store them.
    trait Bits: Scalar {
        fn bits(self) -> u32;
    }
    impl Bits for f32 {
        fn bits(self) -> u32 {
            self.to_bits()
        }
    }
    impl Bits for I16F16 {
        fn bits(self) -> u32 {
            self.to_bits() as u32
        }
    }

    /// Why a golden case could not be run.
    #[derive(Debug, Clone, Copy, PartialEq)]
    #[cfg_attr(feature = "defmt", derive(defmt::Format))]
    pub enum RunError {
        /// The case has a different number of map layers than the model.
        MapChannels {
            /// Model's map layers.
            model: usize,
            /// Case's map layers.
            case: usize,
        },
        /// The case's maps do not fit the runner's map buffer (values needed).
        MapsTooLarge(usize),
        /// `max_rollout` above [`MAX_GOLDEN_PATH`].
        PathTooLong(u16),
        /// The planner refused the input.
        Plan(PlanError),
    }

    impl fmt::Display for RunError {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            match self {
                RunError::MapChannels { model, case } => {
                    write!(f, "case has {case} map layers, the model {model}")
                }
                RunError::MapsTooLarge(n) => {
                    write!(f, "case maps hold {n} values, more than the runner buffer")
                }
                RunError::PathTooLong(n) => {
                    write!(f, "max_rollout {n} above {MAX_GOLDEN_PATH}")
                }
                RunError::Plan(e) => write!(f, "plan failed: {e}"),
            }
        }
    }

    impl From<PlanError> for RunError {
        fn from(e: PlanError) -> Self {
            RunError::Plan(e)
        }
    }

    /// Everything needed to run golden cases on both backends: one workspace
    /// per backend, a decoded-map buffer of `M` values and the rollout path.
    /// `const fn new()`, so the firmware keeps it in a `static`.
    pub struct Runner<const H: usize, const W: usize, const L: usize, const M: usize> {
        f32_ws: Workspace<f32, H, W, L>,
        q16_ws: Workspace<I16F16, H, W, L>,
        maps: [f32; M],
        path: heapless::Vec<Cell, MAX_GOLDEN_PATH>,
    }

    /// Runner for every shipped model: 64x64 grids, the terrain net's line
    /// buffers, up to 4 map layers.
    pub type GoldenRunner = Runner<64, 64, { crate::TERRAIN_LINES }, { 4 * 64 * 64 }>;

    impl<const H: usize, const W: usize, const L: usize, const M: usize> Default
        for Runner<H, W, L, M>
    {
        fn default() -> Self {
            Self::new()
        }
    }

    enum Ws<'r, const H: usize, const W: usize, const L: usize> {
        F32(&'r Workspace<f32, H, W, L>),
        Q16(&'r Workspace<I16F16, H, W, L>),
    }

    /// Outputs of one golden case run, read from the runner's workspace.
    pub struct RunOutputs<'r, const H: usize, const W: usize, const L: usize> {
        ws: Ws<'r, H, W, L>,
        dims: (u16, u16),
        path: &'r [Cell],
        outcome: Outcome,
        saturations: u32,
    }

    fn plan_and_roll<S: Scalar, const H: usize, const W: usize, const L: usize>(
        ws: &mut Workspace<S, H, W, L>,
        model: &Model<'_>,
        map: &MapInput<'_>,
        case: &GoldenCase<'_>,
        path: &mut heapless::Vec<Cell, MAX_GOLDEN_PATH>,
    ) -> Result<(u32, Outcome), RunError> {
        let goal = Cell::new(case.goal.0, case.goal.1);
        let report = ws.plan(model, map, goal, &PlanOptions::default())?;
        let start = Cell::new(case.start.0, case.start.1);
        let outcome = ws.rollout(start, usize::from(case.max_rollout), path)?;
        Ok((report.saturations, outcome.into()))
    }

    impl<const H: usize, const W: usize, const L: usize, const M: usize> Runner<H, W, L, M> {
        /// Zeroed workspaces and buffers.
        pub const fn new() -> Self {
            Self {
                f32_ws: Workspace::new(),
                q16_ws: Workspace::new(),
                maps: [0.0; M],
                path: heapless::Vec::new(),
            }
        }

        /// Plans the case on its backend (reward net, k updates, policy map)
        /// and rolls out from its start, exactly as the golden file's
        /// producer did: default [`PlanOptions`] (no early stop).
        pub fn run<'r>(
            &'r mut self,
            model: &Model<'_>,
            case: &GoldenCase<'_>,
        ) -> Result<RunOutputs<'r, H, W, L>, RunError> {
            if usize::from(case.map_channels) != model.map_channels() {
                return Err(RunError::MapChannels {
                    model: model.map_channels(),
                    case: usize::from(case.map_channels),
                });
            }
            if usize::from(case.max_rollout) > MAX_GOLDEN_PATH {
                return Err(RunError::PathTooLong(case.max_rollout));
            }
            let n = case.maps.len() / 4;
            let maps = self.maps.get_mut(..n).ok_or(RunError::MapsTooLarge(n))?;
            for (dst, src) in maps.iter_mut().zip(case.maps.chunks_exact(4)) {
                if let [a, b, c, d] = *src {
                    *dst = f32::from_le_bytes([a, b, c, d]);
                }
            }
            let map = MapInput::new(usize::from(case.height), usize::from(case.width), maps);
            let (saturations, outcome, ws) = match case.backend {
                Backend::F32 => {
                    let (s, o) =
                        plan_and_roll(&mut self.f32_ws, model, &map, case, &mut self.path)?;
                    (s, o, Ws::F32(&self.f32_ws))
                }
                Backend::Q16 => {
                    let (s, o) =
                        plan_and_roll(&mut self.q16_ws, model, &map, case, &mut self.path)?;
                    (s, o, Ws::Q16(&self.q16_ws))
                }
            };
            Ok(RunOutputs {
                ws,
                dims: (case.height, case.width),
                path: &self.path,
                outcome,
                saturations,
            })
        }
    }

    impl<const H: usize, const W: usize, const L: usize> RunOutputs<'_, H, W, L> {
        fn cell(&self, index: usize) -> Cell {
            let w = usize::from(self.dims.1).max(1);
            Cell::new((index / w) as u16, (index % w) as u16)
        }
    }

    impl<const H: usize, const W: usize, const L: usize> PlanOutputs for RunOutputs<'_, H, W, L> {
        fn backend(&self) -> Backend {
            match self.ws {
                Ws::F32(_) => Backend::F32,
                Ws::Q16(_) => Backend::Q16,
            }
        }
        fn dims(&self) -> (u16, u16) {
            self.dims
        }
        fn reward_bits(&self, cell: usize) -> u32 {
            let c = self.cell(cell);
            match self.ws {
                Ws::F32(ws) => ws.reward(c).map_or(0, Bits::bits),
                Ws::Q16(ws) => ws.reward(c).map_or(0, Bits::bits),
            }
        }
        fn value_bits(&self, cell: usize) -> u32 {
            let c = self.cell(cell);
            match self.ws {
                Ws::F32(ws) => ws.value(c).map_or(0, Bits::bits),
                Ws::Q16(ws) => ws.value(c).map_or(0, Bits::bits),
            }
        }
        fn action(&self, cell: usize) -> u8 {
            let c = self.cell(cell);
            match self.ws {
                Ws::F32(ws) => ws.greedy_action(c).unwrap_or(u8::MAX),
                Ws::Q16(ws) => ws.greedy_action(c).unwrap_or(u8::MAX),
            }
        }
        fn path_len(&self) -> usize {
            self.path.len()
        }
        fn path_cell(&self, i: usize) -> (u16, u16) {
            self.path
                .get(i)
                .map_or((u16::MAX, u16::MAX), |c| (c.row, c.col))
        }
        fn outcome(&self) -> Outcome {
            self.outcome
        }
        fn saturations(&self) -> u32 {
            self.saturations
        }
    }
}
