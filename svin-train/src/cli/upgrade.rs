//! `svin-train upgrade`: rewrites a model file of an earlier format version in the current
//! one, with the same weights, so that a model need not be retrained or re-exported when the
//! file format grows. Format 1 had no input units; format 2 records them (the cell size and
//! the elevation unit), taken from `--cell-size-m` / `--elevation-unit-m` or, by default, the
//! generators' units for the model's layers (every format-1 model was trained on them).
//!
//! Beside the model it updates the card (`NAME.json` and `NAME.md`: file size, CRC, units,
//! the worst case of a plan, [`super::export::card_bound`])
//! and rebuilds the golden file (`svin-train golden`: the golden file names the model's
//! CRC), all checked before anything is written; existing files need `--force`.

use super::export::card::{file_line, units_line};
use super::export::card_bound;
use super::{golden, outputs};
use anyhow::{bail, Context, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use svin_core::model::{
    ActionModel, InputUnits, LayerSpec, MapChannel, Model, ModelConfig, ModelFile, UpdateRule,
    MAX_LAYERS, MAX_MAP_CHANNELS, MODEL_CRC, MODEL_FORMAT_VERSION, MODEL_MAGIC,
};
use svin_worlds::fs::{atomic_write_bytes, read_file};

/// Options of `svin-train upgrade`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The model file to upgrade (`weights/NAME.svin`), replaced in place with `--force`.
    #[arg(long)]
    pub model: PathBuf,
    /// Ground size of one grid cell, metres [default: the generators' units for the
    /// model's layers: 1 m for image or elevation layers, 0 (an abstract grid) otherwise].
    #[arg(long)]
    pub cell_size_m: Option<f32>,
    /// Metres per unit of the elevation layer [default: 10 with an elevation layer, else 0].
    #[arg(long)]
    pub elevation_unit_m: Option<f32>,
    /// Replace the model file, its card and its golden file.
    #[arg(long)]
    pub force: bool,
}

/// The format-1 configuration: today's without the input units.
#[derive(Deserialize)]
struct ConfigV1 {
    grid_height: u16,
    grid_width: u16,
    map_channels: heapless::Vec<MapChannel, MAX_MAP_CHANNELS>,
    gamma: f32,
    iterations: u16,
    beta: f32,
    step_weights: [f32; 9],
    update: UpdateRule,
    action_model: ActionModel,
}

/// The format-1 file: the layers are the same as today's.
#[derive(Deserialize)]
struct FileV1<'a> {
    magic: [u8; 4],
    version: u8,
    config: ConfigV1,
    #[serde(borrow)]
    layers: heapless::Vec<LayerSpec<'a>, MAX_LAYERS>,
}

/// The file in the current format, with `units` (an error if it does not decode as format 1
/// or the current one).
fn upgraded(bytes: &[u8], units: impl Fn(&[MapChannel]) -> InputUnits) -> Result<Vec<u8>> {
    let file = match bytes.get(4) {
        Some(1) => {
            let (v1, rest): (FileV1<'_>, _) =
                postcard::take_from_bytes_crc32(bytes, MODEL_CRC.digest())
                    .map_err(|e| anyhow::anyhow!("not a valid format-1 model file ({e})"))?;
            if v1.magic != MODEL_MAGIC || v1.version != 1 || !rest.is_empty() {
                bail!("not a valid format-1 model file");
            }
            let c = v1.config;
            ModelFile {
                magic: MODEL_MAGIC,
                version: MODEL_FORMAT_VERSION,
                config: ModelConfig {
                    grid_height: c.grid_height,
                    grid_width: c.grid_width,
                    units: units(&c.map_channels),
                    map_channels: c.map_channels,
                    gamma: c.gamma,
                    iterations: c.iterations,
                    beta: c.beta,
                    step_weights: c.step_weights,
                    update: c.update,
                    action_model: c.action_model,
                },
                layers: v1.layers,
            }
        }
        Some(&v) if v == MODEL_FORMAT_VERSION => {
            let mut f = ModelFile::decode(bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
            f.config.units = units(&f.config.map_channels);
            f
        }
        Some(v) => {
            bail!("model format version {v}: this build upgrades 1 to {MODEL_FORMAT_VERSION}")
        }
        None => bail!("too short for a model file"),
    };
    let mut out = vec![0u8; file.encoded_len()];
    file.encode_to_slice(&mut out)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Model::parse(&out).map_err(|e| anyhow::anyhow!("the upgraded file does not parse: {e}"))?;
    Ok(out)
}

/// Upgrades the model, then its card, then its golden file.
pub fn run(args: Args) -> Result<()> {
    let path = &args.model;
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .with_context(|| format!("{}: no file name", path.display()))?
        .to_string();
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let old = read_file(path)?;
    let units = |channels: &[MapChannel]| {
        let default = svin_worlds::units::input_units(channels);
        InputUnits {
            cell_size_m: args.cell_size_m.unwrap_or(default.cell_size_m),
            elevation_unit_m: args.elevation_unit_m.unwrap_or(default.elevation_unit_m),
        }
    };
    let bytes = upgraded(&old, units).with_context(|| format!("{}", path.display()))?;
    let card = upgraded_card(&dir, &name, &bytes)?;
    outputs::check_new_file(path, "--model", args.force)?;
    atomic_write_bytes(path, &bytes)?;
    for (card_path, text) in card {
        atomic_write_bytes(&card_path, text.as_bytes())?;
    }
    println!(
        "{}: format {} -> {MODEL_FORMAT_VERSION}, {} bytes",
        path.display(),
        old.get(4).copied().unwrap_or(0),
        bytes.len()
    );
    if dir.join("golden").join(format!("{name}.golden")).exists() {
        golden::run(golden::Args {
            model: path.clone(),
            from: None,
            out: None,
            force: true,
        })?;
    }
    Ok(())
}

/// The card beside the model (`NAME.json`, `NAME.md`, each when present) with the upgraded
/// file's size, CRC, units and worst case; everything else in it is kept as it is.
fn upgraded_card(dir: &Path, name: &str, bytes: &[u8]) -> Result<Vec<(PathBuf, String)>> {
    let file = ModelFile::decode(bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
    let units = file.config.units;
    let crc = format!("{:#010x}", svin_golden::file_crc(bytes));
    let mut out = Vec::new();
    let json_path = dir.join(format!("{name}.json"));
    if !json_path.exists() {
        return Ok(out);
    }
    let mut card: serde_json::Value = serde_json::from_slice(&read_file(&json_path)?)
        .with_context(|| format!("{}: not JSON", json_path.display()))?;
    card["file_bytes"] = bytes.len().into();
    card["model_crc"] = crc.clone().into();
    card["units"] = serde_json::to_value(units)?;
    let worst = card_bound::worst_case(bytes)?;
    card = with_worst_case(card, serde_json::to_value(&worst)?);
    let mut json = serde_json::to_string_pretty(&card)?;
    json.push('\n');
    out.push((json_path.clone(), json));
    let md_path = dir.join(format!("{name}.md"));
    if md_path.exists() {
        let text = String::from_utf8(read_file(&md_path)?)
            .with_context(|| format!("{}: not UTF-8", md_path.display()))?;
        let inputs: Vec<String> = file
            .config
            .map_channels
            .iter()
            .map(|c| format!("{c:?}"))
            .collect();
        let weights = card["weights"].as_u64().unwrap_or(0) as usize;
        let mut md = String::new();
        let mut found = false;
        for line in text.split_inclusive('\n') {
            if line.starts_with("- File: ") {
                found = true;
                md += &file_line(&format!("{name}.svin"), bytes.len(), &crc, weights);
            } else if line.starts_with("- Input units: ") {
                continue;
            } else {
                md += line;
                if line.starts_with("- Architecture: ") {
                    md += &units_line(&units, &inputs);
                }
            }
        }
        if !found {
            bail!("{}: no '- File:' line", md_path.display());
        }
        let md = card_bound::replace_section(&md, &card_bound::markdown(&worst));
        out.push((md_path, md));
    }
    Ok(out)
}

/// `card` with its `worst_case` set to `w`, where export puts it: before the metrics.
fn with_worst_case(card: serde_json::Value, w: serde_json::Value) -> serde_json::Value {
    let serde_json::Value::Object(fields) = card else {
        return card;
    };
    let mut out = serde_json::Map::new();
    let mut w = Some(w);
    for (key, value) in fields {
        if key == "worst_case" {
            continue;
        }
        if key == "metrics" {
            if let Some(w) = w.take() {
                out.insert("worst_case".into(), w);
            }
        }
        out.insert(key, value);
    }
    if let Some(w) = w {
        out.insert("worst_case".into(), w);
    }
    serde_json::Value::Object(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_core::model::{encode_framed, Activation};

    /// A format-1 file written with format 1's schema (the config without units).
    fn v1_file(channels: &[MapChannel]) -> Vec<u8> {
        #[derive(serde::Serialize)]
        struct Cfg<'a> {
            h: u16,
            w: u16,
            ch: &'a [MapChannel],
            gamma: f32,
            k: u16,
            beta: f32,
            step: [f32; 9],
            update: UpdateRule,
            action: ActionModel,
        }
        #[derive(serde::Serialize)]
        struct File<'a> {
            magic: [u8; 4],
            version: u8,
            config: Cfg<'a>,
            layers: &'a [LayerSpec<'a>],
        }
        let weights = vec![1u8; channels.len() + 1];
        let layer = LayerSpec {
            in_channels: channels.len() as u8 + 1,
            out_channels: 1,
            kernel: 1,
            activation: Activation::Identity,
            weights: &weights,
            scales: heapless::Vec::from_slice(&[0.5]).unwrap(),
            biases: heapless::Vec::from_slice(&[0.0]).unwrap(),
        };
        let file = File {
            magic: MODEL_MAGIC,
            version: 1,
            config: Cfg {
                h: 8,
                w: 8,
                ch: channels,
                gamma: 1.0,
                k: 4,
                beta: 1.0,
                step: [1.0; 9],
                update: UpdateRule::Soft,
                action: ActionModel::KingWithStay,
            },
            layers: std::slice::from_ref(&layer),
        };
        let mut out = vec![0u8; 256];
        let n = encode_framed(&file, &mut out).unwrap();
        out.truncate(n);
        out
    }

    #[test]
    fn format_1_terrain_and_grid_world_files_upgrade_with_their_units() {
        let terrain = v1_file(&[MapChannel::OrbitalImage, MapChannel::Elevation]);
        assert!(
            Model::parse(&terrain).is_err(),
            "format 1 is no longer read"
        );
        let new = upgraded(&terrain, svin_worlds::units::input_units).unwrap();
        let m = Model::parse(&new).unwrap();
        assert_eq!(m.config().units.cell_size_m, 1.0);
        assert_eq!(m.config().units.elevation_unit_m, 10.0);
        assert_eq!(m.layers()[0].weights, &[1, 1, 1]);
        let grid = upgraded(
            &v1_file(&[MapChannel::Obstacle]),
            svin_worlds::units::input_units,
        )
        .unwrap();
        assert_eq!(
            Model::parse(&grid).unwrap().config().units,
            InputUnits::ABSTRACT
        );
        // Upgrading the current format only sets the units.
        let again = upgraded(&new, svin_worlds::units::input_units).unwrap();
        assert_eq!(again, new);
    }

    #[test]
    fn bad_files_and_bad_units_are_refused() {
        let mut bad = v1_file(&[MapChannel::Obstacle]);
        let last = bad.len() - 1;
        bad[last] ^= 1;
        assert!(upgraded(&bad, svin_worlds::units::input_units).is_err());
        assert!(upgraded(
            &[b'S', b'V', b'I', b'N', 9, 0, 0, 0, 0],
            svin_worlds::units::input_units
        )
        .is_err());
        let terrain = v1_file(&[MapChannel::Elevation]);
        let e = upgraded(&terrain, |_| InputUnits::ABSTRACT).unwrap_err();
        assert!(format!("{e}").contains("does not parse"), "{e}");
    }
}
