//! `svin-lab augment` end to end: expert demos added off the validation maps, same
//! bytes for the same inputs, an existing output refused without `--force`, and a
//! one-line error naming a bad model file.

mod lab_support;

use lab_support::{bin, run_err, tiny_gridworld};
use std::path::Path;
use std::process::Command;
use svin_core::model::UpdateRule;
use svin_nn::float_model::save_float_model;
use svin_nn::net::presets::{new_model, NetPreset, PlanSettings};
use svin_nn::vi::DEFAULT_STEP_WEIGHTS;

fn run_ok(c: &mut Command) -> String {
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn augment_adds_expert_demos_off_the_validation_maps() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("tiny.svds");
    let data = tiny_gridworld(10, 6, 8, 8, 4);
    svin_worlds::dataset_file::save_dataset(&data, &ds).unwrap();
    // An untrained grid-world net: its greedy rollouts deviate.
    let plan = PlanSettings {
        gamma: 1.0,
        k: 10,
        beta: 1.0,
        step_weights: DEFAULT_STEP_WEIGHTS,
        update: UpdateRule::Soft,
    };
    let m = new_model(
        NetPreset::Gridworld,
        8,
        8,
        &data.meta.map_channels,
        &plan,
        1,
    )
    .unwrap();
    let model = dir.path().join("model.json");
    save_float_model(&model, &m).unwrap();
    let out = dir.path().join("dagger.svds");
    let augment = |model: &Path, out: &Path| {
        let mut c = bin();
        c.args(["augment", "--dataset"])
            .arg(&ds)
            .arg("--model")
            .arg(model)
            .arg("--out")
            .arg(out);
        c
    };
    // Off a terminal, progress is plain lines.
    let err = run_ok(&mut augment(&model, &out));
    assert!(err.contains("augment: rollout "), "{err}");
    let new = svin_worlds::dataset_file::load_dataset(&out).unwrap();
    assert!(new.train.len() > data.train.len());
    assert_eq!(new.train[..data.train.len()], data.train[..]);
    assert_eq!(new.test, data.test);
    assert_eq!(new.maps, data.maps);
    assert!(new.meta.generator.contains("(svin-lab augment, model"));
    // None on the maps train's validation split holds out, which stays the same.
    let split = svin_train::selection::ValidationSplit::DEFAULT;
    let (_, val_old) = split.carve(&data.train);
    let (_, val_new) = split.carve(&new.train);
    assert_eq!(val_old, val_new);
    for d in &new.train[data.train.len()..] {
        assert_eq!(*d.path.last().unwrap(), d.goal);
    }
    // Same inputs, same bytes.
    let again = dir.path().join("again.svds");
    run_ok(augment(&model, &again).arg("--quiet"));
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    // The output exists: refused, untouched; --force replaces it.
    let before = std::fs::read(&again).unwrap();
    run_err(
        &mut augment(&model, &again),
        "again.svds: already exists; pass --force to replace it",
    );
    assert_eq!(std::fs::read(&again).unwrap(), before);
    run_ok(augment(&model, &again).args(["--force", "--quiet"]));
    // A bad model file: one line naming it, nothing written.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{").unwrap();
    let lost = dir.path().join("lost.svds");
    run_err(&mut augment(&bad, &lost), "bad.json");
    assert!(!lost.exists());
    // A backend that is none is refused by clap with the valid ones.
    let o = augment(&model, &lost)
        .args(["--backend", "f64"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("f32, q16"));
}
