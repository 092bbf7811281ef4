//! Model parser on arbitrary bytes: as given (exercises the header and CRC checks) and with a
//! correct CRC-32 appended (so the fuzzer reaches decoding and semantic validation).
#![no_main]
use libfuzzer_sys::fuzz_target;
use svin_core::model::{Model, MODEL_CRC};
use svin_core::{Workspace, I16F16};

/// The shipped terrain configuration (svin-ffi's `TerrainQ16`).
type TerrainQ16 = Workspace<I16F16, 64, 64, 119>;

fuzz_target!(|data: &[u8]| {
    let _ = Model::parse(data);
    let mut v = data.to_vec();
    v.extend_from_slice(&MODEL_CRC.checksum(data).to_le_bytes());
    let parsed = Model::parse(&v);
    if let Ok(m) = &parsed {
        let _ = m.check_capacity(TerrainQ16::CAPACITY);
        let _ = m.line_rows();
    }
    drop(parsed);
});
