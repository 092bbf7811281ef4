//! Legend labels of figures drawn from several input files.

use anyhow::bail;
use std::path::{Path, PathBuf};

/// Each input file with its `--label` (default: the file stem); the labels must be
/// one per file (`flag` names the file option) or none.
pub fn labelled<'a>(
    files: &'a [PathBuf],
    labels: &[String],
    flag: &str,
) -> anyhow::Result<Vec<(&'a Path, String)>> {
    if !labels.is_empty() && labels.len() != files.len() {
        bail!(
            "{} --label for {} {flag}; give one per file or none",
            labels.len(),
            files.len()
        );
    }
    Ok(files
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let label = labels.get(i).cloned().unwrap_or_else(|| {
                f.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
            (f.as_path(), label)
        })
        .collect())
}
