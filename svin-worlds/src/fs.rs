//! Files: atomic writes (no partial file is ever left behind) and reads whose errors name
//! the file.

use anyhow::Context;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `path` atomically: `write` fills a buffered temporary file in the
/// same folder (made if missing), which is flushed, synced and then renamed over `path`. An
/// interrupted or failed run leaves no partial file at `path` (the temporary
/// file is removed on error). Errors name `path` and the cause, in one line.
///
/// ```
/// # let dir = std::env::temp_dir();
/// let p = dir.join(format!("svin-atomic-doc-{}.txt", std::process::id()));
/// svin_worlds::fs::atomic_write(&p, |w| {
///     use std::io::Write;
///     w.write_all(b"hello")?;
///     Ok(())
/// })
/// .unwrap();
/// assert_eq!(std::fs::read(&p).unwrap(), b"hello");
/// # std::fs::remove_file(&p).unwrap();
/// ```
pub fn atomic_write<F>(path: &Path, write: F) -> anyhow::Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> anyhow::Result<()>,
{
    let tmp = temp_path(path);
    let result = (|| -> anyhow::Result<()> {
        // A missing output folder is made (`--out data/x.svds` in a fresh clone).
        let dir = parent_of(path);
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create the folder {}", dir.display()))?;
        let file = File::create(&tmp).with_context(|| {
            format!(
                "cannot create a temporary file in {}",
                parent_of(path).display()
            )
        })?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        w.flush()?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot rename {} over it", tmp.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

/// Like [`atomic_write`] for a byte buffer already in memory.
pub fn atomic_write_bytes(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    atomic_write(path, |w| {
        w.write_all(bytes)?;
        Ok(())
    })
}

fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    // Process id + a counter: concurrent writers never share a temporary file.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    parent_of(path).join(format!(".{name}.tmp{}-{k}", std::process::id()))
}

/// Reads a whole file, with an error naming it.
pub fn read_file(path: &Path) -> anyhow::Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("reading {}", path.display()))
}
