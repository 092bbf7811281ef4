//! `svin-train golden`: rebuilds a shipped model's golden vectors from the inputs of its
//! existing golden file (the current format), without the dataset it was exported from: the
//! outputs are recomputed by the independent reference, the border-value cases are made
//! afresh ([`golden_gen::border_cases`]), svin-core is checked against the result before anything is written, and
//! the golden tables of the model card beside the model are updated.
//!
//! Why: a golden-format or contract change must not need the training set of every shipped
//! model (the terrain cards were exported from an earlier generator's set).
//!
//! It replaces files in place (the golden file, the card's golden tables), so it needs
//! `--force` when they exist; everything is checked before that.

use super::export::{card_cases, check_golden_with_core, golden_table};
use super::outputs;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use svin_golden::GoldenFile;
use svin_reference::golden_gen::{self, CaseInput};
use svin_worlds::fs::atomic_write_bytes;
use svin_worlds::fs::read_file;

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
    /// Replace the existing golden file (and the golden tables of the model's card,
    /// `NAME.json` and `NAME.md` beside it): without it, any of them that exists is
    /// refused.
    #[arg(long)]
    pub force: bool,
}

/// The distinct inputs of a golden file (each is stored once per backend), in file order.
fn case_inputs(bytes: &[u8]) -> Result<Vec<CaseInput>> {
    let f = GoldenFile::parse(bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut out: Vec<CaseInput> = Vec::new();
    for c in f.cases.iter().map(CaseInput::of_case) {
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
    outputs::check_new_file(&out, "--out", args.force)?;
    for ext in ["json", "md"] {
        let card = dir.join(format!("{name}.{ext}"));
        outputs::check_new_file(&card, "the model's card", args.force)?;
    }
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
