//! Build-script code shared by the Cortex-M4F firmware crates (`firmware/`, `rt/`): puts the
//! crate's linker scripts on the linker path and generates `embedded.rs`, which embeds with
//! `include_bytes!` golden files of the data folder and their models.
//!
//! Data folder: `$SVIN_FW_DATA` if set, else the repository's `weights/`. It must hold
//! `golden/<model>.golden` and `<model>.svin` for each model (the host runner
//! `firmware-sim qemu` points it at its fixture when `weights/` has no golden files yet).

use std::{env, fmt::Write as _, fs, path::PathBuf};

/// Copies `scripts` (file names in the crate folder) to `OUT_DIR`, puts `OUT_DIR` on the
/// linker path and writes `OUT_DIR/embedded.rs` with every golden file whose model name
/// `keep` accepts.
pub fn run(scripts: &[&str], keep: impl Fn(&str) -> bool) {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    for script in scripts {
        fs::copy(manifest.join(script), out.join(script)).expect("copy linker script");
        println!("cargo:rerun-if-changed={script}");
    }
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-env-changed=SVIN_FW_DATA");

    let data = match env::var_os("SVIN_FW_DATA") {
        Some(dir) => PathBuf::from(dir),
        None => manifest.join("../../weights"),
    };
    let golden_dir = data.join("golden");
    println!("cargo:rerun-if-changed={}", golden_dir.display());
    let mut goldens: Vec<PathBuf> = fs::read_dir(&golden_dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "golden"))
                .filter(|p| p.file_stem().and_then(|s| s.to_str()).is_some_and(&keep))
                .collect()
        })
        .unwrap_or_default();
    goldens.sort();
    if goldens.is_empty() {
        panic!(
            "no golden files for this firmware in {}: set SVIN_FW_DATA to a folder with \
             golden/<model>.golden and <model>.svin (`cargo run -p firmware-sim -- qemu` does \
             this with its fixture)",
            golden_dir.display()
        );
    }
    let mut src = String::from("/// Embedded (model name, model file, golden file).\n");
    src.push_str("pub static EMBEDDED: &[(&str, &[u8], &[u8])] = &[\n");
    for golden in &goldens {
        let stem = golden
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("utf-8 golden file name");
        let model = data.join(format!("{stem}.svin"));
        if !model.is_file() {
            panic!(
                "{}: no model file {} beside it",
                golden.display(),
                model.display()
            );
        }
        let golden = golden.canonicalize().expect("canonicalize golden");
        let model = model.canonicalize().expect("canonicalize model");
        println!("cargo:rerun-if-changed={}", golden.display());
        println!("cargo:rerun-if-changed={}", model.display());
        writeln!(
            src,
            "    ({stem:?}, include_bytes!({:?}), include_bytes!({:?})),",
            model.display().to_string(),
            golden.display().to_string()
        )
        .expect("write");
    }
    src.push_str("];\n");
    fs::write(out.join("embedded.rs"), src).expect("write embedded.rs");
}
