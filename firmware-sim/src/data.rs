//! Which golden files a check uses: the given folders, else the shipped
//! `weights/`, else the self-made fixture.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::common::{fixture, host::Entry};

/// Repository root (this crate's parent folder).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Golden-file sources, in the order they are tried.
#[derive(clap::Args, Clone, Debug)]
pub struct Source {
    /// Folders holding `<model>.svin` and `golden/<model>.golden` (repeatable).
    /// Default: `weights/` when it has golden files, else the fixture.
    #[arg(long = "data", value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Use the self-made fixture even when shipped golden files exist.
    #[arg(long)]
    pub fixture: bool,
}

/// The chosen folders: explicit ones, `weights/`, or `None` for the fixture.
pub fn folders(src: &Source) -> Result<Option<Vec<PathBuf>>> {
    if src.fixture {
        return Ok(None);
    }
    if !src.dirs.is_empty() {
        return Ok(Some(src.dirs.clone()));
    }
    let weights = repo_root().join("weights");
    let shipped = crate::common::host::discover(&weights).map_err(anyhow::Error::msg)?;
    Ok(if shipped.is_empty() {
        None
    } else {
        Some(vec![weights])
    })
}

/// Loads the entries of the chosen source, saying which on stderr.
pub fn entries(src: &Source) -> Result<Vec<Entry>> {
    match folders(src)? {
        Some(dirs) => {
            let mut all = Vec::new();
            for d in dirs {
                let e = crate::common::host::discover(&d).map_err(anyhow::Error::msg)?;
                if e.is_empty() {
                    anyhow::bail!("{}: no golden/*.golden files", d.display());
                }
                eprintln!("golden files: {} ({} models)", d.display(), e.len());
                all.extend(e);
            }
            Ok(all)
        }
        None => {
            eprintln!(
                "golden files: self-made fixture (host-computed expectations: checks \
                 cross-target agreement only; no shipped weights/golden/* yet)"
            );
            Ok(fixture::build_entries(fixture::all_models()))
        }
    }
}

/// Arguments of `firmware-sim fixture`.
#[derive(clap::Args, Debug)]
pub struct FixtureArgs {
    /// Output folder (gets `<model>.svin` and `golden/<model>.golden`).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `firmware-sim fixture`.
pub fn write_fixture(args: FixtureArgs) -> Result<bool> {
    fixture::write_dir(&args.out).with_context(|| format!("{}", args.out.display()))?;
    eprintln!("fixture written to {}", args.out.display());
    Ok(true)
}
