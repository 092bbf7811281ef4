//! The one rule of every command's outputs: nothing that already exists is replaced
//! unless the command was given `--force`.
//!
//! Commands check their outputs only after every input has been read and checked, so
//! that a refused call writes nothing, and before the long work starts, so that a run is
//! not lost at its end. `svin-lab` uses the same helpers.

use anyhow::{bail, Context, Result};
use std::path::Path;

/// The flag that lets a command replace existing outputs.
pub const FORCE: &str = "--force";

/// Refuses a path under which no file can be made: one whose nearest existing ancestor
/// is a file, not a folder (checked before the work, not found at its end).
fn check_parent(path: &Path, flag: &str) -> Result<()> {
    let existing = path
        .ancestors()
        .skip(1)
        .filter(|a| !a.as_os_str().is_empty())
        .find(|a| std::fs::symlink_metadata(a).is_ok());
    match existing {
        Some(a) if !a.is_dir() => bail!(
            "{flag} {}: cannot be made, {} is a file, not a folder",
            path.display(),
            a.display()
        ),
        _ => Ok(()),
    }
}

/// Refuses to replace the file `path` (named by `flag`) unless `force`: an error when
/// something exists there. A folder there is refused even with `force` (a file cannot
/// replace it), and so is a path under a file.
pub fn check_new_file(path: &Path, flag: &str, force: bool) -> Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(_) => check_parent(path, flag),
        Ok(m) if m.is_dir() => bail!(
            "{flag} {}: is a folder, not a file; give a file path",
            path.display()
        ),
        Ok(_) if force => Ok(()),
        Ok(_) => bail!(
            "{flag} {}: already exists; pass {FORCE} to replace it",
            path.display()
        ),
    }
}

/// Refuses each of `paths` as [`check_new_file`] does; the error names the first that
/// exists.
pub fn check_new_files(paths: &[&Path], flag: &str, force: bool) -> Result<()> {
    paths
        .iter()
        .try_for_each(|p| check_new_file(p, flag, force))
}

/// Whether folder `dir` holds anything (`false` when it does not exist).
fn has_entries(dir: &Path) -> Result<bool> {
    match std::fs::read_dir(dir) {
        Ok(mut it) => Ok(it.next().is_some()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e).with_context(|| format!("reading folder {}", dir.display())),
    }
}

/// Refuses to write into the output folder `dir` (named by `flag`) unless `force` when it
/// already holds files: `what` says what they would be (e.g. "an earlier run"). A missing
/// or empty folder is fine; a file in its place is an error even with `force`.
pub fn check_new_dir(dir: &Path, flag: &str, what: &str, force: bool) -> Result<()> {
    match std::fs::metadata(dir) {
        Err(_) => check_parent(dir, flag),
        Ok(m) if !m.is_dir() => bail!(
            "{flag} {}: is a file, not a folder; give a folder path",
            dir.display()
        ),
        Ok(_) if force || !has_entries(dir)? => Ok(()),
        Ok(_) => bail!(
            "{flag} {}: folder already exists and holds {what}; pass {FORCE} to replace it",
            dir.display()
        ),
    }
}

/// Refuses to write the files `names` into folder `dir` (named by `flag`) unless `force`
/// when one of them exists there: for folders that other outputs share (figures, the
/// weights folder). A file in the folder's place is an error.
pub fn check_new_in_dir(dir: &Path, names: &[&str], flag: &str, force: bool) -> Result<()> {
    match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => bail!(
            "{flag} {}: is a file, not a folder; give a folder path",
            dir.display()
        ),
        Ok(_) => {}
        Err(_) => check_parent(dir, flag)?,
    }
    for n in names {
        let p = dir.join(n);
        if !force && std::fs::symlink_metadata(&p).is_ok() {
            bail!(
                "{flag} {}: {} already exists; pass {FORCE} to replace it",
                dir.display(),
                p.display()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn existing_outputs_need_force() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("a.bin");
        check_new_file(&f, "--out", false).unwrap();
        std::fs::write(&f, b"x").unwrap();
        let e = check_new_file(&f, "--out", false).unwrap_err().to_string();
        assert!(e.contains("a.bin") && e.contains("--force"), "{e}");
        check_new_file(&f, "--out", true).unwrap();
        let run = d.path().join("run");
        check_new_dir(&run, "--out", "an earlier run", false).unwrap();
        std::fs::create_dir(&run).unwrap();
        check_new_dir(&run, "--out", "an earlier run", false).unwrap();
        std::fs::write(run.join("model.json"), b"{}").unwrap();
        let e = check_new_dir(&run, "--out", "an earlier run", false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("run") && e.contains("pass --force to replace it"),
            "{e}"
        );
        check_new_dir(&run, "--out", "an earlier run", true).unwrap();
        assert!(check_new_dir(&f, "--out", "x", true).is_err());
        assert!(check_new_file(&run, "--out", true).is_err());
        let e = check_new_file(&f.join("x").join("y"), "--out", true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("a.bin is a file, not a folder"), "{e}");
        let e = check_new_in_dir(d.path(), &["b", "a.bin"], "--figures", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("a.bin"), "{e}");
        check_new_in_dir(d.path(), &["b", "a.bin"], "--figures", true).unwrap();
    }
}
