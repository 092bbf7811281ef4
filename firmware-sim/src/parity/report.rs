//! The firmware's semihosting output, parsed, and its comparison with this host's own
//! svin-core run of the same golden files.

use std::collections::BTreeMap;

use svin_golden::host::{check_all, Entry};

/// Key of a case: (model, index in its file, backend name).
pub type CaseKey = (String, usize, String);

/// What the firmware printed, parsed.
#[derive(Default, Debug)]
pub struct FirmwareReport {
    /// Case -> (digest, matched on target).
    pub cases: BTreeMap<CaseKey, (u64, bool)>,
    /// Case -> (SysTick ticks of plan + policy + rollout, stack bytes used).
    pub measures: BTreeMap<CaseKey, (u64, u64)>,
    /// Model -> (model file bytes, golden file bytes).
    pub models: BTreeMap<String, (u64, u64)>,
    /// Instructions per SysTick tick, from the calibration loop.
    pub instructions_per_tick: Option<f64>,
    /// Stack used over the whole run (painted at reset).
    pub stack_high_water: Option<u64>,
    /// `mismatch ...` lines.
    pub mismatches: Vec<String>,
    /// size_of on the target: (TerrainF32, TerrainQ16, GoldenRunner).
    pub sizes: Option<(u64, u64, u64)>,
    /// `matched/total` as the firmware counted.
    pub summary: Option<String>,
    /// Case -> per-stage ticks and the case's work counts (`stages` lines).
    pub stages: BTreeMap<CaseKey, StageCost>,
}

/// One `stages` record: SysTick ticks per stage and what each stage did.
#[derive(Debug, Clone, Copy)]
pub struct StageCost {
    /// Ticks of the reward net.
    pub net: u64,
    /// Ticks of value iteration.
    pub vi: u64,
    /// Ticks of the rest of the run (checks, map decoding, policy map, rollout).
    pub rest: u64,
    /// Nominal reward-net MACs: sum over layers of h*w*cin*cout*k*k.
    pub macs: u64,
    /// h*w*iterations.
    pub cell_iterations: u64,
    /// h*w.
    pub cells: u64,
}

fn kv<'a>(words: &[&'a str], key: &str) -> Option<&'a str> {
    words.windows(2).find(|w| w[0] == key).map(|w| w[1])
}

/// Parses the firmware's output (format in the firmware crate docs).
pub fn parse_output(text: &str) -> Result<FirmwareReport, String> {
    let mut r = FirmwareReport::default();
    let mut model = String::new();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let num = |key: &str| -> Result<u64, String> {
            kv(&w, key)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("firmware line without {key}: {line}"))
        };
        match w.first().copied() {
            Some("calibration") => {
                let (small, large, instr) = (
                    num("ticks_small")?,
                    num("ticks_large")?,
                    num("instructions")?,
                );
                if large > small {
                    r.instructions_per_tick = Some(instr as f64 / (large - small) as f64);
                }
            }
            Some("model") => {
                model = w.get(1).ok_or("model line without name")?.to_string();
                r.models
                    .insert(model.clone(), (num("model_bytes")?, num("golden_bytes")?));
            }
            Some("case") if w.len() == 6 && w[3] == "digest" => {
                let index = w[1].parse().map_err(|_| format!("bad case line: {line}"))?;
                let digest =
                    u64::from_str_radix(w[4], 16).map_err(|_| format!("bad digest: {line}"))?;
                r.cases.insert(
                    (model.clone(), index, w[2].to_string()),
                    (digest, w[5] == "ok"),
                );
            }
            Some("measure") if w.len() >= 4 => {
                let index = w[2]
                    .parse()
                    .map_err(|_| format!("bad measure line: {line}"))?;
                r.measures.insert(
                    (w[1].to_string(), index, w[3].to_string()),
                    (num("ticks")?, num("stack_bytes")?),
                );
            }
            Some("stages") if w.len() >= 4 => {
                let index = w[2]
                    .parse()
                    .map_err(|_| format!("bad stages line: {line}"))?;
                let cost = StageCost {
                    net: num("net")?,
                    vi: num("vi")?,
                    rest: num("rest")?,
                    macs: num("macs")?,
                    cell_iterations: num("cell_iterations")?,
                    cells: num("cells")?,
                };
                r.stages
                    .insert((w[1].to_string(), index, w[3].to_string()), cost);
            }
            Some("sizes") => {
                r.sizes = Some((num("workspace_f32")?, num("workspace_q16")?, num("runner")?))
            }
            Some("mismatch") | Some("error") => r.mismatches.push(line.to_string()),
            Some("stack_high_water") => r.stack_high_water = w.get(1).and_then(|v| v.parse().ok()),
            Some("summary") => r.summary = w.get(1).map(|s| s.to_string()),
            _ => {}
        }
    }
    Ok(r)
}

/// Result of comparing the firmware's run with the host's.
pub struct Comparison {
    /// One line per case.
    pub lines: Vec<String>,
    /// Cases that matched on the target and whose digest equals the host's.
    pub matched: usize,
    /// Cases in all (those of unreadable files count as failed).
    pub total: usize,
    /// Every case matched on the target, every digest equals the host's, the
    /// firmware exited 0 and printed nothing unexpected.
    pub ok: bool,
}

/// Compares the firmware report with the host's run of `entries`.
pub fn compare(entries: &[Entry], fw: &FirmwareReport, exit_code: Option<i32>) -> Comparison {
    let (host_results, errors) = check_all(entries);
    let mut matched = 0usize;
    let mut lines = Vec::new();
    for h in &host_results {
        let key = (h.model.clone(), h.index, h.backend.name().to_string());
        let verdict = match (fw.cases.get(&key), h.digest) {
            (None, _) => "MISSING on target".to_string(),
            (Some((_, false)), _) => "MISMATCH on target (vs golden)".to_string(),
            (Some((d, true)), Some(hd)) if *d == hd && h.result.is_ok() => {
                matched += 1;
                format!("ok digest {d:016x}")
            }
            (Some((d, true)), Some(hd)) if *d != hd => {
                format!("MISMATCH target digest {d:016x} != host {hd:016x}")
            }
            (Some(_), _) => format!(
                "MISMATCH on host: {}",
                h.result.as_ref().err().map_or("run failed", |s| s.as_str())
            ),
        };
        let (ticks, stack) = fw.measures.get(&key).copied().unwrap_or((0, 0));
        lines.push(format!(
            "{:<14} {:>2} {:<3} {:<16} ticks {:>10} stack {:>6} B  {}",
            h.model, h.index, key.2, h.name, ticks, stack, verdict
        ));
    }
    for m in &fw.mismatches {
        lines.push(format!("target: {m}"));
    }
    for e in &errors {
        lines.push(format!("ERROR {e}"));
    }
    if exit_code != Some(0) {
        lines.push(format!("firmware exit status {exit_code:?} (expected 0)"));
    }
    let total = host_results.len() + errors.iter().map(|e| e.cases).sum::<usize>();
    let ok = errors.is_empty()
        && total > 0
        && matched == total
        && fw.cases.len() == total
        && exit_code == Some(0);
    Comparison {
        lines,
        matched,
        total,
        ok,
    }
}
