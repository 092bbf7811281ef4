//! Converts the golden files of a weights folder into the flat case file the C test
//! (`tests/c/golden_cases.c`) reads: the model files and every case's inputs and expected
//! outputs as little-endian 32-bit words, no parsing needed on the C side.
//!
//! `cargo run --release -p svin-ffi --example c_cases -- WEIGHTS_DIR OUT_FILE`
//!
//! Layout (all little-endian `u32` words unless said otherwise, every part 4-byte aligned):
//! `"SVCC"`, version 2, model count, case count; per model: name (32 bytes, NUL-padded),
//! byte length, the `.svin` bytes (zero-padded to 4); per case: model index, backend (0 f32,
//! 1 Q16.16), height, width, map channels, goal row, goal col, start row, start col, max
//! rollout, outcome (0 reached, 1 loop, 2 blocked, 3 max length, 4 exited), saturations, path
//! length, goal beyond the grid (0 / 1), border values B (0 or `2(H+W)+4`), maps-from (the
//! index of an earlier case whose maps and border this case shares, `0xFFFFFFFF` if they
//! follow inline), name (32 bytes), then (inline only) maps (`C*H*W` f32) and border (B f32),
//! then reward and value (`H*W` raw 32-bit each), policy (`H*W` bytes, zero-padded to 4) and
//! path (one word per cell: `row | col << 16`).
//!
//! The only user of the golden-file reader in svin-ffi.

use std::{env, fs, path::Path, process::ExitCode};

use svin_core::RolloutOutcome as Outcome;
use svin_golden::{file_crc, GoldenCase, GoldenFile, PlanOutputs};

fn name32(out: &mut Vec<u8>, name: &str) {
    let mut field = [0u8; 32];
    for (d, s) in field.iter_mut().zip(name.bytes().take(31)) {
        *d = s;
    }
    out.extend_from_slice(&field);
}

fn word(out: &mut Vec<u8>, w: u32) {
    out.extend_from_slice(&w.to_le_bytes());
}

fn padded(out: &mut Vec<u8>, bytes: &[u8]) {
    out.extend_from_slice(bytes);
    out.resize(out.len().next_multiple_of(4), 0);
}

fn outcome_code(o: Outcome) -> u32 {
    match o {
        Outcome::Reached => 0,
        Outcome::Loop => 1,
        Outcome::Blocked => 2,
        Outcome::MaxLength => 3,
        Outcome::Exited => 4,
    }
}

/// One case record; `maps_from`: the index of an earlier case with the same maps and border
/// (they are then not repeated), `u32::MAX` when they follow inline.
fn case_record(out: &mut Vec<u8>, model: usize, case: &GoldenCase<'_>, maps_from: u32) {
    let goal = case.goal.unwrap_or_default();
    let header = [
        model as u32,
        u32::from(case.backend.code()),
        u32::from(case.height),
        u32::from(case.width),
        u32::from(case.map_channels),
        u32::from(goal.0),
        u32::from(goal.1),
        u32::from(case.start.0),
        u32::from(case.start.1),
        u32::from(case.max_rollout),
        outcome_code(case.outcome),
        case.saturations,
        case.path_len() as u32,
        u32::from(case.goal.is_none()),
        case.border_len() as u32,
        maps_from,
    ];
    for w in header {
        word(out, w);
    }
    name32(out, case.name);
    // Golden slices are little-endian already, like the case file.
    if maps_from == u32::MAX {
        out.extend_from_slice(case.maps);
        out.extend_from_slice(case.border);
    }
    out.extend_from_slice(case.reward);
    out.extend_from_slice(case.value);
    padded(out, case.policy);
    for i in 0..case.path_len() {
        let (r, c) = case.path_cell(i);
        word(out, u32::from(r) | u32::from(c) << 16);
    }
}

fn convert(weights: &Path) -> Result<Vec<u8>, String> {
    let mut goldens: Vec<_> = fs::read_dir(weights.join("golden"))
        .map_err(|e| format!("{}/golden: {e}", weights.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "golden"))
        .collect();
    goldens.sort();
    let files: Vec<Vec<u8>> = goldens
        .iter()
        .map(|p| fs::read(p).map_err(|e| format!("{}: {e}", p.display())))
        .collect::<Result<_, _>>()?;
    let (mut models, mut cases) = (Vec::new(), Vec::new());
    let mut n_cases = 0u32;
    // Every input is stored once per backend: later cases point at the first copy, which
    // keeps the Cortex-M4F image well inside its 4 MiB of flash.
    let mut inline: Vec<(usize, &[u8], &[u8], u32)> = Vec::new();
    for (i, bytes) in files.iter().enumerate() {
        let g = GoldenFile::parse(bytes).map_err(|e| format!("{}: {e}", goldens[i].display()))?;
        let path = weights.join(format!("{}.svin", g.model));
        let model = fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        if file_crc(&model) != g.model_crc {
            return Err(format!(
                "{}: not the model of its golden file",
                path.display()
            ));
        }
        name32(&mut models, g.model);
        word(&mut models, model.len() as u32);
        padded(&mut models, &model);
        for case in &g.cases {
            let earlier = inline
                .iter()
                .find(|(m, maps, border, _)| {
                    *m == i && *maps == case.maps && *border == case.border
                })
                .map(|e| e.3);
            if earlier.is_none() {
                inline.push((i, case.maps, case.border, n_cases));
            }
            case_record(&mut cases, i, case, earlier.unwrap_or(u32::MAX));
            n_cases += 1;
        }
    }
    let mut out = b"SVCC".to_vec();
    for w in [2, files.len() as u32, n_cases] {
        word(&mut out, w);
    }
    out.extend_from_slice(&models);
    out.extend_from_slice(&cases);
    Ok(out)
}

fn main() -> ExitCode {
    let args: Vec<String> = env::args().skip(1).collect();
    let [weights, out] = args.as_slice() else {
        eprintln!("usage: c_cases WEIGHTS_DIR OUT_FILE");
        return ExitCode::FAILURE;
    };
    match convert(Path::new(weights)).and_then(|b| fs::write(out, b).map_err(|e| e.to_string())) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("c_cases: {e}");
            ExitCode::FAILURE
        }
    }
}
