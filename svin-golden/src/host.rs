//! Host side of the golden-vector checks (feature `std`): find golden files, run svin-core
//! on every case, compare bit for bit and report. Used by the root `tests/parity_golden.rs`
//! (also on big-endian PowerPC) and by `firmware-sim check|qemu`; depends only on svin-core
//! and std.

use std::boxed::Box;
use std::fmt::Write as _;
use std::format;
use std::fs;
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::vec::Vec;

use std::sync::atomic::{AtomicUsize, Ordering};

use svin_core::RolloutOutcome;

use crate::{
    digest, file_crc, Backend, CaseMismatch, GoldenCase, GoldenFile, GoldenRunner, PlanOutputs as _,
};

/// One model and its golden file, loaded.
#[derive(Clone)]
pub struct Entry {
    /// Model name (file stem).
    pub name: String,
    /// Where the golden file came from (for messages).
    pub origin: String,
    /// Model file bytes.
    pub model: Vec<u8>,
    /// Golden file bytes.
    pub golden: Vec<u8>,
}

/// Outcome of one case on the host.
pub struct CaseResult {
    /// Model name.
    pub model: String,
    /// Case index in its file.
    pub index: usize,
    /// Case label.
    pub name: String,
    /// Backend of the case.
    pub backend: Backend,
    /// Digest of the host's outputs (None when the run itself failed).
    pub digest: Option<u64>,
    /// Host rollout: (outcome, path cells, saturations).
    pub rollout: Option<(RolloutOutcome, usize, u32)>,
    /// Ok, or a one-line description of the first difference or error.
    pub result: Result<(), String>,
}

/// Loads every `golden/<model>.golden` of `dir` with its `<model>.svin`.
/// An absent `golden/` folder gives an empty list.
pub fn discover(dir: &Path) -> Result<Vec<Entry>, String> {
    let golden_dir = dir.join("golden");
    let Ok(rd) = fs::read_dir(&golden_dir) else {
        return Ok(Vec::new());
    };
    let mut paths: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "golden"))
        .collect();
    paths.sort();
    let mut out = Vec::new();
    for path in paths {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or_else(|| format!("{}: file name is not UTF-8", path.display()))?
            .to_string();
        let model_path = dir.join(format!("{name}.svin"));
        let golden = fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let model = fs::read(&model_path).map_err(|e| format!("{}: {e}", model_path.display()))?;
        out.push(Entry {
            name,
            origin: path.display().to_string(),
            model,
            golden,
        });
    }
    Ok(out)
}

/// Runs every case of `entry` on the host and compares it with the file.
/// Errors that stop the whole file (unparsable model or golden file, wrong
/// model) come back as `Err` with a one-line message.
pub fn check_entry(entry: &Entry) -> Result<Vec<CaseResult>, String> {
    let file = GoldenFile::parse(&entry.golden).map_err(|e| format!("{}: {e}", entry.origin))?;
    if file.model != entry.name {
        return Err(format!(
            "{}: golden file is for model {:?}, not {:?}",
            entry.origin, file.model, entry.name
        ));
    }
    if file.model_crc != file_crc(&entry.model) {
        return Err(format!(
            "{}: model CRC 0x{:08x} differs from the golden file's 0x{:08x} (golden file is stale)",
            entry.origin,
            file_crc(&entry.model),
            file.model_crc
        ));
    }
    let model =
        svin_core::Model::parse(&entry.model).map_err(|e| format!("{}.svin: {e}", entry.name))?;
    // The cases are independent: one lane per core, each with its own runner, takes the
    // next case off a shared counter (a 64x64 soft-VI case costs a hundred 8x8 ones), so
    // that the emulated targets, tens of times slower, use every core of the machine.
    let next = AtomicUsize::new(0);
    let lane_count = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, file.cases.len().max(1));
    let mut results: Vec<CaseResult> = std::thread::scope(|scope| {
        let lanes: Vec<_> = (0..lane_count)
            .map(|_| {
                scope.spawn(|| {
                    let mut runner = Box::new(GoldenRunner::new());
                    let mut done = Vec::new();
                    loop {
                        let index = next.fetch_add(1, Ordering::Relaxed);
                        let Some(case) = file.cases.get(index) else {
                            return done;
                        };
                        done.push(check_case(&mut runner, &model, entry, index, case));
                    }
                })
            })
            .collect();
        lanes
            .into_iter()
            .flat_map(|lane| lane.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    results.sort_by_key(|r| r.index);
    Ok(results)
}

/// Runs one case and compares its outputs with the file's.
fn check_case(
    runner: &mut GoldenRunner,
    model: &svin_core::Model<'_>,
    entry: &Entry,
    index: usize,
    case: &GoldenCase<'_>,
) -> CaseResult {
    let mut res = CaseResult {
        model: entry.name.clone(),
        index,
        name: case.name.to_string(),
        backend: case.backend,
        digest: None,
        rollout: None,
        result: Ok(()),
    };
    match runner.run(model, case) {
        Ok(out) => {
            res.digest = Some(digest(&out));
            res.rollout = Some((out.outcome(), out.path_len(), out.saturations()));
            if let Err(mismatch) = crate::compare(case, &out) {
                res.result = Err(CaseMismatch {
                    model: &entry.name,
                    case: index,
                    case_name: case.name,
                    mismatch,
                }
                .to_string());
            }
        }
        Err(e) => {
            res.result = Err(format!(
                "model {} case {index} ({}): run failed: {e}",
                entry.name, case.name
            ))
        }
    }
    res
}

/// A golden file that could not be checked at all.
pub struct FileError {
    /// One-line message naming the file.
    pub message: String,
    /// Its cases (1 when the file does not even parse), all counted as failed.
    pub cases: usize,
}

impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Checks a list of entries; returns (results, file-level errors).
pub fn check_all(entries: &[Entry]) -> (Vec<CaseResult>, Vec<FileError>) {
    let mut results = Vec::new();
    let mut errors = Vec::new();
    for entry in entries {
        match check_entry(entry) {
            Ok(r) => results.extend(r),
            Err(message) => errors.push(FileError {
                message,
                cases: GoldenFile::parse(&entry.golden).map_or(1, |f| f.cases.len().max(1)),
            }),
        }
    }
    (results, errors)
}

/// `N/M golden cases match` (cases of unreadable files count as failed) plus
/// one line per failure.
pub fn report(results: &[CaseResult], errors: &[FileError]) -> (bool, String) {
    let mut s = String::new();
    let matched = results.iter().filter(|r| r.result.is_ok()).count();
    let total = results.len() + errors.iter().map(|e| e.cases).sum::<usize>();
    for r in results {
        if let Err(e) = &r.result {
            let _ = writeln!(s, "MISMATCH {e}");
        }
    }
    for e in errors {
        let _ = writeln!(s, "ERROR {e}");
    }
    let _ = writeln!(s, "{matched}/{total} golden cases match");
    (total > 0 && matched == total, s)
}
