//! Flash, RAM, stack and cost of the firmware run: ELF section sizes and the measurement
//! report.

use std::path::Path;

use super::report::FirmwareReport;

macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($out, $($arg)*);
    }};
}

/// Section sizes of the ELF that matter for flash and RAM.
#[derive(Default, Debug)]
pub struct Sizes {
    /// `.vector_table` bytes.
    pub vector_table: u64,
    /// `.text` bytes (code).
    pub text: u64,
    /// `.rodata` bytes (constants, the embedded model and golden files).
    pub rodata: u64,
    /// `.data` bytes (initialised statics; in flash and in RAM).
    pub data: u64,
    /// `.bss` bytes (zeroed statics).
    pub bss: u64,
    /// `.uninit` bytes (uninitialised statics).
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
    cost(&mut out, fw);
    if let Some(f) = fw.instructions_per_tick {
        stage_lines(&mut out, fw, f);
    }
    out
}

/// The cost lines: instructions per plan + rollout, per model and backend, from the
/// calibrated SysTick ticks (nothing without a calibration line).
fn cost(out: &mut String, fw: &FirmwareReport) {
    let Some(f) = fw.instructions_per_tick else {
        return;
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
}

/// One `stages <model> <backend>: ...` line per model and backend, from its largest case (most
/// cells, then most instructions); `f` is instructions per tick.
fn stage_lines(out: &mut String, fw: &FirmwareReport, f: f64) {
    for model in fw.models.keys() {
        for backend in ["f32", "q16"] {
            let largest = fw
                .stages
                .iter()
                .filter(|(k, _)| &k.0 == model && k.2 == backend)
                .map(|(_, c)| c)
                .max_by_key(|c| (c.cells, c.net + c.vi + c.rest));
            let Some(c) = largest else { continue };
            let (net, vi, rest) = (c.net as f64 * f, c.vi as f64 * f, c.rest as f64 * f);
            outln!(
                out,
                "stages {model} {backend}: net {net:.0} instr ({:.2} per MAC), vi {vi:.0} instr ({:.1} per cell-iteration), rest {rest:.0} instr",
                net / c.macs.max(1) as f64,
                vi / c.cell_iterations.max(1) as f64
            );
        }
    }
}
