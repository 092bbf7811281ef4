//! svin-golden: the golden-vector files of Rover SVIN (`docs/DESIGN.md` section 5): inputs
//! and expected outputs of svin-core, as raw bits, that every parity check reads (host,
//! big-endian PowerPC, Cortex-M4F firmware), with their digest, the bit-for-bit comparison
//! and a [`Runner`] that plans a case with svin-core on both backends. It owns the format in
//! both directions: [`GoldenFile::parse`] reads and validates a file, and
//! [`GoldenFile::encode_to_slice`] / [`GoldenFile::to_vec`] write one (the golden generator
//! of svin-reference and the fixture of svin-testkit write with them).
//!
//! `#![no_std]`, no heap: the firmware links it. Feature `std` adds [`host`], the host-side
//! check of whole folders of golden files, [`PlanRecord`] and [`GoldenFile::to_vec`].
//!
//! # Format
//!
//! A golden file (`weights/golden/*.golden`) is the postcard encoding of
//! [`GoldenFile`] followed by a little-endian CRC-32 (`CRC_32_ISO_HDLC`, the
//! same as the model file, [`svin_core::model::MODEL_CRC`]) of every byte before it,
//! the layout of `postcard::to_allocvec_crc32` / `postcard::to_slice_crc32`.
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
//! the `path` bytes, the outcome (1 byte, [`outcome_code`]), the saturation
//! count (u32). The firmware prints it for every case so the host can compare
//! its own run against the target's without shipping whole maps back.

#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

mod bits;
mod compare;
mod digest;
mod encode;
mod format;
#[cfg(feature = "std")]
pub mod host;
mod outputs;
#[cfg(feature = "std")]
mod record;
mod runner;

pub use bits::RawBits;
pub use compare::{compare, CaseMismatch, Mismatch, OutputName};
pub use digest::{digest, Fnv1a64};
pub use encode::EncodeError;
pub use format::{
    file_crc, GoldenCase, GoldenError, GoldenFile, GOLDEN_FORMAT_VERSION, GOLDEN_MAGIC,
    MAX_GOLDEN_CASES, MAX_GOLDEN_PATH,
};
pub use outputs::{outcome_code, Backend, PlanOutputs};
#[cfg(feature = "std")]
pub use record::PlanRecord;
pub use runner::{Drive, GoldenRunner, RunError, RunOutputs, Runner, Sliced, Timed, SHIPPED_LINES};
