//! Cortex-M4F firmware under QEMU: build it with a data folder embedded, run
//! it on `mps2-an386` with `-icount shift=0`, parse its semihosting output and
//! compare each case's digest with this host's own svin-core run. Shared (by
//! `#[path]`) between `tests/parity_qemu.rs` and `firmware-sim qemu`.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::host;

macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($out, $($arg)*);
    }};
}

/// The firmware crate folder under the repository root.
pub fn firmware_dir(repo_root: &Path) -> PathBuf {
    repo_root.join("firmware-sim").join("firmware")
}

/// True when `qemu-system-arm` can be started.
pub fn qemu_available() -> bool {
    Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Builds the firmware (release, thumbv7em-none-eabihf, its own target
/// folder) with `data_dir` embedded; returns the ELF path.
pub fn build(repo_root: &Path, data_dir: &Path) -> Result<PathBuf, String> {
    let dir = firmware_dir(repo_root);
    let target_dir = dir.join("target");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(&dir)
        .args(["build", "--release", "--target", "thumbv7em-none-eabihf"])
        .stdout(Stdio::null());
    // The outer cargo's settings (host RUSTFLAGS, target folder, build target,
    // profile overrides, package variables) must not leak into the thumb build.
    for (key, _) in std::env::vars_os() {
        let Some(key) = key.to_str() else { continue };
        let keep =
            matches!(key, "CARGO_HOME" | "CARGO_NET_OFFLINE") || key.starts_with("CARGO_TERM_");
        if (key.starts_with("CARGO_") && !keep)
            || matches!(
                key,
                "RUSTFLAGS" | "RUSTDOCFLAGS" | "RUSTC_WORKSPACE_WRAPPER"
            )
        {
            cmd.env_remove(key);
        }
    }
    cmd.env("CARGO_TARGET_DIR", &target_dir)
        .env("SVIN_FW_DATA", data_dir);
    let t = Instant::now();
    let status = cmd
        .status()
        .map_err(|e| format!("running cargo for {}: {e}", dir.display()))?;
    if !status.success() {
        return Err(format!(
            "firmware build in {} failed ({status})",
            dir.display()
        ));
    }
    eprintln!("firmware built in {:.1} s", t.elapsed().as_secs_f64());
    Ok(target_dir.join("thumbv7em-none-eabihf/release/svin-firmware"))
}

/// Runs QEMU on `elf`; returns (exit code, stdout). Killed after `timeout`.
pub fn run_qemu(elf: &Path, timeout: Duration) -> Result<(Option<i32>, String), String> {
    let mut child = Command::new("qemu-system-arm")
        .args([
            "-cpu",
            "cortex-m4",
            "-machine",
            "mps2-an386",
            "-nographic",
            "-monitor",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
            "-icount",
            "shift=0",
            "-kernel",
        ])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("starting qemu-system-arm: {e} (apt-get install qemu-system-arm)"))?;
    let mut stdout = child.stdout.take().ok_or("no qemu stdout")?;
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break Some(status),
            Ok(None) => {}
            Err(e) => return Err(format!("waiting for qemu: {e}")),
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = reader.join().unwrap_or_default();
    eprintln!("QEMU ran {:.1} s", start.elapsed().as_secs_f64());
    match status {
        Some(s) => Ok((s.code(), out)),
        None => Err(format!(
            "QEMU timed out after {} s; output so far:\n{out}",
            timeout.as_secs()
        )),
    }
}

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
    pub matched: usize,
    pub total: usize,
    /// Every case matched on the target, every digest equals the host's, the
    /// firmware exited 0 and printed nothing unexpected.
    pub ok: bool,
}

/// Compares the firmware report with the host's run of `entries`.
pub fn compare(entries: &[host::Entry], fw: &FirmwareReport, exit_code: Option<i32>) -> Comparison {
    let (host_results, errors) = host::check_all(entries);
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

/// Section sizes of the ELF that matter for flash and RAM.
#[derive(Default, Debug)]
pub struct Sizes {
    pub vector_table: u64,
    pub text: u64,
    pub rodata: u64,
    pub data: u64,
    pub bss: u64,
    pub uninit: u64,
}

impl Sizes {
    /// Bytes in flash: vectors, code, constants, and the .data load image.
    pub fn flash(&self) -> u64 {
        self.vector_table + self.text + self.rodata + self.data
    }
    /// Statically allocated RAM.
    pub fn static_ram(&self) -> u64 {
        self.data + self.bss + self.uninit
    }
}

/// Reads section sizes from a 32-bit little-endian ELF file (the firmware).
pub fn elf_sizes(elf: &Path) -> Result<Sizes, String> {
    let b = std::fs::read(elf).map_err(|e| format!("{}: {e}", elf.display()))?;
    let bad = || format!("{}: not a 32-bit little-endian ELF", elf.display());
    let u16_at = |o: usize| {
        b.get(o..o + 2)
            .map(|x| u16::from_le_bytes([x[0], x[1]]) as usize)
    };
    let u32_at = |o: usize| {
        b.get(o..o + 4)
            .map(|x| u32::from_le_bytes([x[0], x[1], x[2], x[3]]) as usize)
    };
    if b.get(0..6) != Some(&[0x7f, b'E', b'L', b'F', 1, 1][..]) {
        return Err(bad());
    }
    let shoff = u32_at(0x20).ok_or_else(bad)?;
    let shentsize = u16_at(0x2e).ok_or_else(bad)?;
    let shnum = u16_at(0x30).ok_or_else(bad)?;
    let shstrndx = u16_at(0x32).ok_or_else(bad)?;
    let sh = |i: usize, field: usize| u32_at(shoff + i * shentsize + field).ok_or_else(bad);
    let strtab = sh(shstrndx, 16)?;
    let mut s = Sizes::default();
    for i in 0..shnum {
        let name_at = strtab + sh(i, 0)?;
        let name = b
            .get(name_at..)
            .and_then(|n| n.split(|&c| c == 0).next())
            .ok_or_else(bad)?;
        let size = sh(i, 20)? as u64;
        match name {
            b".vector_table" => s.vector_table += size,
            b".text" => s.text += size,
            b".rodata" => s.rodata += size,
            b".data" => s.data += size,
            b".bss" => s.bss += size,
            b".uninit" => s.uninit += size,
            _ => {}
        }
    }
    Ok(s)
}

/// The measurement report: flash, static RAM, stack, workspace sizes, cost.
pub fn measurements(fw: &FirmwareReport, s: &Sizes) -> String {
    let mut out = String::new();
    let weights: u64 = fw.models.values().map(|m| m.0).sum();
    let golden: u64 = fw.models.values().map(|m| m.1).sum();
    outln!(out, 
        "flash: {} B = .text {} + .vector_table {} + .rodata {} (model files {}, golden files {}, other {}) + .data {}",
        s.flash(),
        s.text,
        s.vector_table,
        s.rodata,
        weights,
        golden,
        s.rodata.saturating_sub(weights + golden),
        s.data
    );
    outln!(
        out,
        "static RAM: {} B (.data {} + .bss {} + .uninit {})",
        s.static_ram(),
        s.data,
        s.bss,
        s.uninit
    );
    let plan_stack = fw.measures.values().map(|m| m.1).max().unwrap_or(0);
    let whole = fw.stack_high_water.unwrap_or(0);
    outln!(
        out,
        "stack: plan+rollout {plan_stack} B (largest case), whole run {whole} B"
    );
    outln!(
        out,
        "peak RAM: {} B (static RAM + whole-run stack)",
        s.static_ram() + whole
    );
    if let Some((f32_ws, q16_ws, runner)) = fw.sizes {
        let q16_stack = fw
            .measures
            .iter()
            .filter(|(k, _)| k.2 == "q16")
            .map(|(_, v)| v.1)
            .max()
            .unwrap_or(0);
        outln!(
            out,
            "workspaces (size_of on target): TerrainF32 {f32_ws} B, TerrainQ16 {q16_ws} B; \
             this test firmware's GoldenRunner (both + maps + path) {runner} B"
        );
        outln!(
            out,
            "flight Q16.16 RAM: TerrainQ16 workspace {q16_ws} B + plan stack {q16_stack} B = {} B \
             (budget 131072 B; plus 4 B per rollout path cell and the caller's map buffer)",
            q16_ws + q16_stack
        );
    }
    let Some(f) = fw.instructions_per_tick else {
        return out;
    };
    outln!(
        out,
        "calibration: {f:.4} instructions per SysTick tick (-icount shift=0)"
    );
    for model in fw.models.keys() {
        for backend in ["f32", "q16"] {
            let ticks: Vec<u64> = fw
                .measures
                .iter()
                .filter(|(k, _)| &k.0 == model && k.2 == backend)
                .map(|(_, v)| v.0)
                .collect();
            if let (Some(min), Some(max)) = (ticks.iter().min(), ticks.iter().max()) {
                outln!(out, 
                    "cost {model} {backend}: {:.3e}..{:.3e} instructions per plan+rollout ({} cases)",
                    *min as f64 * f,
                    *max as f64 * f,
                    ticks.len()
                );
            }
        }
    }
    out
}
