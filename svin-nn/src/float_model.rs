//! The float model file: JSON of [`FloatModel`], what `train` writes and `eval`,
//! `plan`, `export` and the simulator read.

use crate::float_plan::vi_params;
use crate::model::FloatModel;
use crate::net::Net;
use anyhow::{ensure, Context, Result};
use std::path::Path;
use svin_core::model::{MODEL_CRC, MODEL_MAGIC};

/// Reads a float model file (JSON of [`FloatModel`]).
pub fn load_float_model(path: &Path) -> Result<FloatModel> {
    let b = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    parse_float_model(&b, path)
}

/// Reads a float model file and the CRC-32 ([`MODEL_CRC`], ISO-HDLC) of its bytes, which
/// names the exact file a global value map or a warm start came from. A quantized `.svin`
/// is refused with a pointer to the float model.
pub fn load_float_model_with_crc(path: &Path) -> Result<(FloatModel, u32)> {
    let bytes = svin_worlds::fs::read_file(path)?;
    ensure!(
        !bytes.starts_with(&MODEL_MAGIC),
        "{}: is a quantized .svin model; this needs the float model (*.float.json)",
        path.display()
    );
    let m = parse_float_model(&bytes, path)?;
    Ok((m, MODEL_CRC.checksum(&bytes)))
}

/// Parses and checks float model file bytes already read from `path` (named
/// in errors), e.g. when the caller also needs the bytes' CRC.
pub fn parse_float_model(b: &[u8], path: &Path) -> Result<FloatModel> {
    let m: FloatModel = serde_json::from_slice(b)
        .with_context(|| format!("{}: not a float model JSON file", path.display()))?;
    Net::from_model(&m).with_context(|| format!("{}: invalid model", path.display()))?;
    vi_params(&m, m.grid_height, m.grid_width)
        .validate()
        .with_context(|| format!("{}: invalid planning settings", path.display()))?;
    Ok(m)
}

/// Writes a float model file (pretty JSON, atomically).
pub fn save_float_model(path: &Path, m: &FloatModel) -> Result<()> {
    let s = serde_json::to_vec_pretty(m).context("encoding model")?;
    svin_worlds::fs::atomic_write_bytes(path, &s)
}
