//! `svin-train golden`: rebuilds a shipped model's golden vectors from the inputs of its
//! existing golden file (format 1 or 2), without the dataset it was exported from: the
//! outputs are recomputed by the independent reference, the border-value cases are made
//! afresh ([`golden_gen::border_cases`]), svin-core is checked against the result before anything is written, and
//! the golden tables of the model card beside the model are updated.
//!
//! Why: a golden-format or contract change must not need the training set of every shipped
//! model (the terrain cards were exported from an earlier generator's set).

use super::export::{card_cases, check_golden_with_core, golden_table};
use crate::golden_gen::{self, CaseInput};
use crate::io::{atomic_write_bytes, read_file};
use anyhow::{bail, Context, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use svin_core::model::MODEL_CRC;
use svin_golden::{Backend, GoldenFile};

/// Options of `svin-train golden`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The model file (`weights/NAME.svin`).
    #[arg(long)]
    pub model: PathBuf,
    /// The golden file whose inputs are kept [default: `golden/NAME.golden` beside the model].
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Where to write [default: the `--from` file, replaced atomically].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Format-1 case (before border values): only the inputs are read.
#[derive(Deserialize)]
struct CaseV1<'a> {
    name: &'a str,
    _backend: Backend,
    height: u16,
    width: u16,
    _map_channels: u8,
    maps: &'a [u8],
    goal: (u16, u16),
    start: (u16, u16),
    max_rollout: u16,
}

/// Format-1 file header and the cases' leading fields (postcard reads fields in order and
/// each case's outputs follow its inputs, so the v1 cases are decoded one by one below).
fn inputs_v1(bytes: &[u8]) -> Result<Vec<CaseInput>> {
    #[derive(Deserialize)]
    struct Full<'a> {
        #[serde(borrow)]
        head: CaseV1<'a>,
        _reward: &'a [u8],
        _value: &'a [u8],
        _policy: &'a [u8],
        _path: &'a [u8],
        _outcome: u8,
        _saturations: u32,
        _digest: u64,
    }
    #[derive(Deserialize)]
    struct FileV1<'a> {
        _magic: [u8; 4],
        _version: u8,
        _model: &'a str,
        _model_crc: u32,
        #[serde(borrow)]
        cases: Vec<Full<'a>>,
    }
    let f: FileV1 = postcard::from_bytes_crc32(bytes, MODEL_CRC.digest())
        .map_err(|e| anyhow::anyhow!("format-1 golden file does not decode: {e}"))?;
    Ok(f.cases.iter().map(|c| input_of(&c.head)).collect())
}

fn input_of(c: &CaseV1<'_>) -> CaseInput {
    let (h, w) = (usize::from(c.height), usize::from(c.width));
    let maps = c
        .maps
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    CaseInput {
        name: c.name.to_string(),
        height: h,
        width: w,
        maps,
        border: None,
        goal: Some((usize::from(c.goal.0), usize::from(c.goal.1))),
        start: (usize::from(c.start.0), usize::from(c.start.1)),
        max_rollout: usize::from(c.max_rollout),
    }
}

/// The distinct inputs of a golden file (each is stored once per backend), in file order.
fn case_inputs(bytes: &[u8]) -> Result<Vec<CaseInput>> {
    let all = match bytes.get(4) {
        Some(1) => inputs_v1(bytes)?,
        _ => {
            let f = GoldenFile::parse(bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
            f.cases.iter().map(CaseInput::of_case).collect()
        }
    };
    let mut out: Vec<CaseInput> = Vec::new();
    for c in all {
        if !out.iter().any(|o| o.name == c.name) {
            out.push(c);
        }
    }
    Ok(out)
}

/// Rebuilds the golden file, then the card's golden tables.
pub fn run(args: Args) -> Result<()> {
    let name = args
        .model
        .file_stem()
        .and_then(|s| s.to_str())
        .with_context(|| format!("{}: no file name", args.model.display()))?
        .to_string();
    let dir = args.model.parent().unwrap_or(Path::new("."));
    let from = args
        .from
        .clone()
        .unwrap_or_else(|| dir.join("golden").join(format!("{name}.golden")));
    let model_bytes = read_file(&args.model)?;
    let old = read_file(&from)?;
    let mut cases = case_inputs(&old).with_context(|| format!("{}", from.display()))?;
    if cases.is_empty() {
        bail!("{}: no golden cases", from.display());
    }
    // The border-value cases are always made afresh from the first case, by today's rule.
    cases.retain(|c| c.border.is_none());
    let base = cases[0].clone();
    cases.extend(golden_gen::border_cases(&base));
    let bytes = golden_gen::golden_file(&name, &model_bytes, &cases)?;
    check_golden_with_core(&model_bytes, &bytes)?;
    let out = args.out.unwrap_or(from);
    atomic_write_bytes(&out, &bytes)?;
    let n = GoldenFile::parse(&bytes)
        .map(|f| f.cases.len())
        .unwrap_or(0);
    eprintln!("{}: {n} cases, svin-core agrees bit for bit", out.display());
    update_card(dir, &name, &bytes)
}

/// Replaces the golden list of `NAME.json` and the golden table of `NAME.md` (when present).
fn update_card(dir: &Path, name: &str, golden: &[u8]) -> Result<()> {
    let cases = card_cases(golden)?;
    let json_path = dir.join(format!("{name}.json"));
    if json_path.exists() {
        let text = String::from_utf8(read_file(&json_path)?)
            .with_context(|| format!("{}: not UTF-8", json_path.display()))?;
        let mut card: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{}: not JSON", json_path.display()))?;
        card["golden"] = serde_json::to_value(&cases)?;
        let mut out = serde_json::to_string_pretty(&card)?;
        out.push('\n');
        atomic_write_bytes(&json_path, out.as_bytes())?;
    }
    let md_path = dir.join(format!("{name}.md"));
    if md_path.exists() {
        let text = String::from_utf8(read_file(&md_path)?)
            .with_context(|| format!("{}: not UTF-8", md_path.display()))?;
        let marker = "\n## Golden cases";
        let Some(start) = text.find(marker) else {
            bail!("{}: no golden-cases section", md_path.display());
        };
        let end = text[start + 1..]
            .find("\n## ")
            .map_or(text.len(), |e| start + 1 + e);
        let new = format!(
            "{}{}{}",
            &text[..start],
            golden_table(name, &cases),
            &text[end..]
        );
        atomic_write_bytes(&md_path, new.as_bytes())?;
    }
    Ok(())
}
