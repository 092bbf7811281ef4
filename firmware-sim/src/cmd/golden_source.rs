//! Which golden files a check uses: the given folders, else the shipped `weights/`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use svin_golden::host::{discover, Entry};

/// Repository root (this crate's parent folder).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Folders of golden files.
#[derive(clap::Args, Clone, Debug)]
pub struct GoldenSource {
    /// Folders holding `<model>.svin` and `golden/<model>.golden` (repeatable).
    /// Default: the shipped `weights/`. A self-made fixture folder is written by
    /// `cargo run --release -p svin-testkit --bin write-fixture -- --out DIR`.
    #[arg(long = "data", value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
}

impl GoldenSource {
    /// The chosen folders: the explicit ones, else `weights/`.
    pub fn folders(&self) -> Vec<PathBuf> {
        if self.dirs.is_empty() {
            vec![repo_root().join("weights")]
        } else {
            self.dirs.clone()
        }
    }

    /// Loads the entries of every folder, saying which on stderr; a folder without golden
    /// files is an error.
    pub fn entries(&self) -> Result<Vec<Entry>> {
        let mut all = Vec::new();
        for d in self.folders() {
            let e = discover(&d).map_err(anyhow::Error::msg)?;
            if e.is_empty() {
                anyhow::bail!(
                    "{}: no golden/*.golden files (pass --data DIR; write a self-made fixture \
                     with `cargo run --release -p svin-testkit --bin write-fixture -- --out DIR`)",
                    d.display()
                );
            }
            eprintln!("golden files: {} ({} models)", d.display(), e.len());
            all.extend(e);
        }
        Ok(all)
    }
}
