//! The compared methods: each is a name, a description and a value-map source (or none, for
//! the straight-line baseline). The names are the JSON keys of the summary.

use super::backend::{self, Arith, ModelInfo, Source};
use anyhow::{bail, Result};
use std::collections::BTreeMap;
use svin_nn::model::FloatModel;

/// A method of the comparison.
pub struct MethodSpec {
    /// Short name (JSON key).
    pub name: String,
    /// What it is.
    pub description: String,
    /// Value-map source; `None` = straight-line heuristic.
    pub source: Option<Source>,
    /// The ground model of a long-range method: its reward mosaic of the whole world and the
    /// global value toward the goal ([`svin_host::global`]) give each tile its border values.
    pub ground: Option<Box<FloatModel>>,
    /// The model file the value maps come from (`None` for the straight-line baseline).
    pub model: Option<String>,
    /// The float model file of `ground`, if any.
    pub ground_model: Option<String>,
}

/// `svin_q16` and `svin_f32`: svin-core in both arithmetics on the terrain SVIN model file
/// `bytes` (`name` is its path).
pub fn svin_core(bytes: &[u8], name: &str) -> Result<Vec<MethodSpec>> {
    Ok(vec![
        MethodSpec {
            name: "svin_q16".into(),
            description: format!("SVIN loop, svin-core Q16.16 on {name}"),
            source: Some(Source::core(bytes.to_vec(), Arith::Q16, name)?),
            ground: None,
            model: Some(name.to_string()),
            ground_model: None,
        },
        MethodSpec {
            name: "svin_f32".into(),
            description: format!("SVIN loop, svin-core f32 on {name}"),
            source: Some(Source::core(bytes.to_vec(), Arith::F32, name)?),
            ground: None,
            model: Some(name.to_string()),
            ground_model: None,
        },
    ])
}

/// `svin_q16_global`: svin-core Q16.16 on the terrain SVIN model file `bytes`, each tile
/// planned toward the border values of a ground-computed global value map (the float
/// model `ground`, read from `ground_name`) whenever the goal lies beyond the tile.
pub fn svin_q16_global(
    bytes: &[u8],
    name: &str,
    ground: FloatModel,
    ground_name: &str,
) -> Result<MethodSpec> {
    Ok(MethodSpec {
        name: "svin_q16_global".into(),
        description: format!(
            "SVIN loop toward a global value map: svin-core Q16.16 on {name}, border values from the ground map of {ground_name}"
        ),
        source: Some(Source::core(bytes.to_vec(), Arith::Q16, name)?),
        ground: Some(Box::new(ground)),
        model: Some(name.to_string()),
        ground_model: Some(ground_name.to_string()),
    })
}

/// `svin_float`: svin-train's float forward pass of the float model read from `name`.
pub fn svin_float(model: FloatModel, name: &str) -> Result<MethodSpec> {
    Ok(MethodSpec {
        name: "svin_float".into(),
        description: format!("SVIN loop, svin-train float model {name}"),
        source: Some(Source::float(model, name)?),
        ground: None,
        model: Some(name.to_string()),
        ground_model: None,
    })
}

/// `vin_q16`: svin-core Q16.16 on a terrain VIN model file.
pub fn vin_q16(bytes: Vec<u8>, name: &str) -> Result<MethodSpec> {
    Ok(MethodSpec {
        name: "vin_q16".into(),
        description: format!("VIN loop (hard max), svin-core Q16.16 on {name}"),
        source: Some(Source::core(bytes, Arith::Q16, name)?),
        ground: None,
        model: Some(name.to_string()),
        ground_model: None,
    })
}

/// `hard_vi_q16`: the stand-in when no terrain VIN is shipped, the terrain SVIN's reward net
/// with the hard (VIN) update, svin-core Q16.16.
pub fn hard_vi_q16(svin_bytes: &[u8], name: &str) -> Result<MethodSpec> {
    let hard = backend::with_hard_update(svin_bytes, name)?;
    Ok(MethodSpec {
        name: "hard_vi_q16".into(),
        description: format!("ablation: reward net of {name} with the hard (VIN) update, Q16.16"),
        source: Some(Source::core(hard, Arith::Q16, name)?),
        ground: None,
        model: Some(name.to_string()),
        ground_model: None,
    })
}

/// `straight_line`: the local planner alone, no value map.
pub fn straight_line() -> MethodSpec {
    MethodSpec {
        name: "straight_line".into(),
        description:
            "local planner alone, octile straight-line distance to the goal at the horizon".into(),
        source: None,
        ground: None,
        model: None,
        ground_model: None,
    }
}

/// Keeps the methods named in `want` (in `methods`' order); a name that is neither available
/// nor `skipped` is an error that lists the valid ones.
pub fn select(
    mut methods: Vec<MethodSpec>,
    skipped: &BTreeMap<String, String>,
    want: &[String],
) -> Result<Vec<MethodSpec>> {
    for w in want {
        if !methods.iter().any(|m| &m.name == w) && !skipped.contains_key(w) {
            let valid: Vec<&str> = methods
                .iter()
                .map(|m| m.name.as_str())
                .chain(skipped.keys().map(String::as_str))
                .collect();
            bail!(
                "--methods: unknown method {w:?}; valid: {}",
                valid.join(", ")
            );
        }
    }
    methods.retain(|m| want.contains(&m.name));
    Ok(methods)
}

/// The model parameters of the first method with a value map: the tile and k the summary
/// reports and the world size is checked against.
pub fn first_model_info(methods: &[MethodSpec]) -> Option<ModelInfo> {
    methods
        .iter()
        .find_map(|m| m.source.as_ref().map(|s| s.info().clone()))
}
