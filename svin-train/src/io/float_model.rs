//! The float model file: JSON of [`FloatModel`], what `train` writes and `eval`,
//! `plan`, `export` and the simulator read.

use crate::float_plan::vi_params;
use crate::model::FloatModel;
use crate::nn::Net;
use anyhow::{Context, Result};
use std::path::Path;

/// Reads a float model file (JSON of [`FloatModel`]).
pub fn load_float_model(path: &Path) -> Result<FloatModel> {
    let b = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    parse_float_model(&b, path)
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
    crate::io::atomic_write_bytes(path, &s)
}
