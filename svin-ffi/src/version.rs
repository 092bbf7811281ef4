//! Versions: the library's own (semantic versioning of svin-ffi), the model file format it
//! reads and the arithmetic contract its outputs follow. The header has them as constants
//! for compile-time checks; `svin_version()` returns the linked library's, so a program can
//! refuse to run on a library that does not match the header it was compiled with.

use core::ffi::c_char;

/// Major version of svin-ffi (semantic versioning: the C API changes incompatibly only with
/// it). `svin_version().major` is the linked library's.
pub const SVIN_VERSION_MAJOR: u32 = 0;
/// Minor version of svin-ffi (additions that keep the C API compatible).
pub const SVIN_VERSION_MINOR: u32 = 1;
/// Patch version of svin-ffi (fixes only).
pub const SVIN_VERSION_PATCH: u32 = 0;
/// The model file format version this library reads (byte 4 of a `.svin` file); another
/// one is `SVIN_STATUS_MODEL_UNSUPPORTED_VERSION`.
pub const SVIN_MODEL_FORMAT_VERSION: u32 = 2;
/// The arithmetic contract version (svin-core crate docs): outputs are bit for bit those of
/// golden vectors and model cards made under the same contract version.
pub const SVIN_CONTRACT_VERSION: u32 = 4;

/// The versions of the linked library, from `svin_version()`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SvinVersionInfo {
    /// `SVIN_VERSION_MAJOR` of the library.
    pub major: u32,
    /// `SVIN_VERSION_MINOR` of the library.
    pub minor: u32,
    /// `SVIN_VERSION_PATCH` of the library.
    pub patch: u32,
    /// `SVIN_MODEL_FORMAT_VERSION` of the library.
    pub model_format: u32,
    /// `SVIN_CONTRACT_VERSION` of the library.
    pub contract: u32,
    /// "major.minor.patch", a static NUL-terminated string (never NULL, not to be freed).
    pub text: *const c_char,
}

/// Parses a decimal version component at compile time (Cargo's `CARGO_PKG_VERSION_*`).
const fn parse_u32(s: &str) -> u32 {
    let b = s.as_bytes();
    let mut n = 0u32;
    let mut i = 0;
    while i < b.len() {
        assert!(b[i].is_ascii_digit(), "version component is not decimal");
        n = n * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    n
}

// The header's constants are literals (cbindgen copies literals only): the build fails when
// they drift from Cargo.toml or svin-core.
const _: () = assert!(SVIN_VERSION_MAJOR == parse_u32(env!("CARGO_PKG_VERSION_MAJOR")));
const _: () = assert!(SVIN_VERSION_MINOR == parse_u32(env!("CARGO_PKG_VERSION_MINOR")));
const _: () = assert!(SVIN_VERSION_PATCH == parse_u32(env!("CARGO_PKG_VERSION_PATCH")));
const _: () = assert!(SVIN_MODEL_FORMAT_VERSION == svin_core::model::MODEL_FORMAT_VERSION as u32);
const _: () = assert!(SVIN_CONTRACT_VERSION == svin_core::CONTRACT_VERSION);

/// The crate version as a C string.
const TEXT: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");

/// The versions of the linked library: compare `major` with `SVIN_VERSION_MAJOR` (and
/// `contract` with the one your golden vectors were made under) at start-up. Never fails.
#[no_mangle]
pub extern "C" fn svin_version() -> SvinVersionInfo {
    SvinVersionInfo {
        major: SVIN_VERSION_MAJOR,
        minor: SVIN_VERSION_MINOR,
        patch: SVIN_VERSION_PATCH,
        model_format: SVIN_MODEL_FORMAT_VERSION,
        contract: SVIN_CONTRACT_VERSION,
        text: TEXT.as_ptr().cast(),
    }
}
