//! `svin_version()` as C sees it: the library's versions equal the header's constants, which
//! equal Cargo's and svin-core's, and the text is the NUL-terminated crate version.

use core::ffi::CStr;

use svin_ffi::*;

#[test]
fn version_call_gives_the_header_constants() {
    let v = svin_version();
    assert_eq!(
        (v.major, v.minor, v.patch),
        (SVIN_VERSION_MAJOR, SVIN_VERSION_MINOR, SVIN_VERSION_PATCH)
    );
    assert_eq!(v.model_format, SVIN_MODEL_FORMAT_VERSION);
    assert_eq!(v.contract, SVIN_CONTRACT_VERSION);
}

#[test]
fn versions_are_cargo_and_svin_core() {
    let v = svin_version();
    let cargo: Vec<u32> = env!("CARGO_PKG_VERSION")
        .split(['.', '-', '+'])
        .take(3)
        .map(|p| p.parse().unwrap())
        .collect();
    assert_eq!(cargo, [v.major, v.minor, v.patch]);
    assert_eq!(
        v.model_format,
        u32::from(svin_core::model::MODEL_FORMAT_VERSION)
    );
    assert_eq!(v.contract, svin_core::CONTRACT_VERSION);
}

#[test]
fn version_text_is_static_and_nul_terminated() {
    let v = svin_version();
    assert!(!v.text.is_null());
    // SAFETY: svin_version's contract: a static NUL-terminated string.
    let text = unsafe { CStr::from_ptr(v.text) }.to_str().unwrap();
    assert_eq!(text, env!("CARGO_PKG_VERSION"));
    assert_eq!(
        text,
        format!("{}.{}.{}", v.major, v.minor, v.patch),
        "the text is major.minor.patch"
    );
    // The same pointer every call: static storage, nothing to free.
    assert_eq!(svin_version().text, v.text);
}

#[test]
fn the_shipped_models_are_of_the_format_this_library_reads() {
    let weights = concat!(env!("CARGO_MANIFEST_DIR"), "/../weights");
    for name in ["gridworld-svin", "terrain-svin"] {
        let bytes = std::fs::read(format!("{weights}/{name}.svin")).unwrap();
        assert_eq!(&bytes[..4], b"SVIN");
        assert_eq!(u32::from(bytes[4]), svin_version().model_format, "{name}");
    }
}
