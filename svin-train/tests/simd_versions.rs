//! The AVX-512, AVX2 and baseline builds of the hot loops (`svin_nn::simd`)
//! give the same bits: a short soft and hard training run on a grid whose
//! width exercises both the 16-lane chunks and the one-cell tail, with the
//! convolutional terrain net, must write byte-identical checkpoints at every
//! `SVIN_SIMD` level.

mod train_support;

use std::process::Command;
use train_support::tiny_gridworld;

#[test]
fn every_vector_level_trains_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("tiny.svds");
    svin_worlds::dataset_file::save_dataset(&tiny_gridworld(6, 4, 12, 21, 7), &ds).unwrap();
    for hard in [false, true] {
        let mut models = Vec::new();
        for level in ["avx512", "avx2", "baseline"] {
            let out = dir.path().join(format!("run-{level}-{hard}"));
            let mut c = Command::new(env!("CARGO_BIN_EXE_svin-train"));
            c.env("SVIN_SIMD", level)
                .args(["train", "--net", "terrain", "--dataset"])
                .arg(&ds)
                .arg("--out")
                .arg(&out)
                .args(["--k", "12", "--batch", "4", "--steps", "3", "--quiet"]);
            if hard {
                c.arg("--hard");
            }
            let o = c.output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            models.push(std::fs::read(out.join("model.json")).unwrap());
        }
        assert!(
            models.windows(2).all(|m| m[0] == m[1]),
            "hard = {hard}: the vector levels trained different weights"
        );
    }
}
