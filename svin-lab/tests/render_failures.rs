//! `failures`: which failed rollouts it picks and the figure it writes, on a
//! tiny generated terrain dataset with a freshly initialised model (whose greedy
//! rollouts fail).

use std::path::Path;
use std::process::Command;
use svin_core::model::UpdateRule;
use svin_host::deployed::Arithmetic;
use svin_lab::cli::failures::select::{parse_kind, select_failures, KindFilter, Order};
use svin_metrics::{DemoRollout, RolloutFailure};
use svin_nn::float_model::save_float_model;
use svin_nn::net::presets::{new_model, NetPreset, PlanSettings};
use svin_nn::vi::DEFAULT_STEP_WEIGHTS;
use svin_train::cli::eval_model::EvalModel;
use svin_worlds::dataset_file::save_dataset;
use svin_worlds::terrain::{generate_dataset, TerrainDatasetParams};
use svin_worlds::Dataset;

const KINDS: [RolloutFailure; 3] = [
    RolloutFailure::Impassable,
    RolloutFailure::Blocked,
    RolloutFailure::Loop,
];

/// Six 16x16 tiles, half of them held out, and an untrained terrain model on them
/// (written into `dir`).
fn setup(dir: &Path) -> (Dataset, std::path::PathBuf, std::path::PathBuf) {
    let p = TerrainDatasetParams {
        tiles: 6,
        size: 16,
        demos_per_tile: 4,
        test_fraction: 0.5,
        ..Default::default()
    };
    let data = generate_dataset(&p, 3, &|| {});
    let plan = PlanSettings {
        gamma: 0.98,
        k: 24,
        beta: 1.0,
        step_weights: DEFAULT_STEP_WEIGHTS,
        update: UpdateRule::Soft,
    };
    let m = new_model(
        NetPreset::Terrain,
        16,
        16,
        &data.meta.map_channels,
        &plan,
        5,
    )
    .unwrap();
    let (ds, mp) = (dir.join("tiny.svds"), dir.join("fresh.json"));
    save_dataset(&data, &ds).unwrap();
    save_float_model(&mp, &m).unwrap();
    (data, ds, mp)
}

fn kind_of(r: &DemoRollout) -> Option<RolloutFailure> {
    r.trace.failure.map(|f| f.kind)
}

/// The selection takes failures of the kind asked for only, the first ones in demo
/// order (or a seeded sample, the same for the same seed), each demo once.
fn check_selection(rollouts: &[DemoRollout]) {
    for k in KINDS {
        let all: Vec<usize> = (0..rollouts.len())
            .filter(|&i| kind_of(&rollouts[i]) == Some(k))
            .collect();
        let got = select_failures(rollouts, &[(KindFilter::Only(k), 3)], Order::First);
        assert_eq!(got, vec![all.iter().take(3).copied().collect::<Vec<_>>()]);
        let s1 = select_failures(rollouts, &[(KindFilter::Only(k), 2)], Order::Seeded(9));
        let s2 = select_failures(rollouts, &[(KindFilter::Only(k), 2)], Order::Seeded(9));
        assert_eq!(s1, s2, "a seeded selection is deterministic");
        assert_eq!(s1[0].len(), all.len().min(2));
        assert!(s1[0].iter().all(|i| all.contains(i)) && s1[0].is_sorted());
    }
    let failed: Vec<usize> = (0..rollouts.len())
        .filter(|&i| rollouts[i].trace.failure.is_some())
        .collect();
    let wanted = [
        (KindFilter::Only(RolloutFailure::Blocked), 1),
        (KindFilter::Any, failed.len()),
    ];
    let got = select_failures(rollouts, &wanted, Order::First);
    let mut flat: Vec<usize> = got.concat();
    flat.sort_unstable();
    flat.dedup();
    assert_eq!(flat.len(), got.concat().len(), "a demo is picked once");
    assert_eq!(flat, failed, "`any` takes the rest of the failures");
}

#[test]
fn failures_of_a_fresh_model_are_selected_and_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let (data, ds, mp) = setup(dir.path());
    let model = EvalModel::load(&mp, Arithmetic::F32).unwrap();
    let rollouts = model.rollouts(&data, &data.test).unwrap();
    assert_eq!(rollouts.len(), data.test.len());
    // The rollouts are the ones `eval` counts.
    let counts = model.evaluate(&data, &data.test).unwrap().rollout_failures;
    let n = |k| rollouts.iter().filter(|r| kind_of(r) == Some(k)).count();
    assert_eq!(
        (counts.impassable, counts.blocked, counts.looped),
        (
            n(RolloutFailure::Impassable),
            n(RolloutFailure::Blocked),
            n(RolloutFailure::Loop)
        )
    );
    let failed = rollouts
        .iter()
        .filter(|r| r.trace.failure.is_some())
        .count();
    assert!(
        failed >= 3,
        "an untrained model fails: {failed} of {}",
        rollouts.len()
    );
    check_selection(&rollouts);
    assert_eq!(
        parse_kind("blocked:2").unwrap().kind,
        KindFilter::Only(RolloutFailure::Blocked)
    );
    assert!(parse_kind("stuck").is_err() && parse_kind("loop:0").is_err());
    assert_eq!(
        parse_kind("stuck:2").unwrap_err(),
        "unknown failure kind \"stuck\"; valid: impassable, blocked, loop, any"
    );
    check_command(dir.path(), &ds, &mp, &rollouts);
}

fn render(ds: &Path, mp: &Path, out: &Path, kind: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_svin-lab"))
        .args(["failures", "--threads", "1", "--kind", kind])
        .arg("--dataset")
        .arg(ds)
        .arg("--model")
        .arg(mp)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The command writes one column of three panels per failure, says when there
/// are fewer than asked, writes nothing when there are none, and names an
/// unreadable model file.
fn check_command(dir: &Path, ds: &Path, mp: &Path, rollouts: &[DemoRollout]) {
    let out = dir.join("f.png");
    let o = render(ds, mp, &out, "any:3");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = svin_figures::read_png(&out).unwrap();
    // Panels are 424 px wide; rows 30 + 320 + 24 px, a 36 px title, a 30 px legend.
    assert_eq!((img.width, img.height), (3 * 424, 36 + 3 * 374 + 30));
    let leftovers = std::fs::read_dir(dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains(".tmp")
        })
        .count();
    assert_eq!(leftovers, 0, "no temporary file is left");
    for k in ["impassable", "blocked", "loop"] {
        let have = rollouts
            .iter()
            .filter(|r| kind_of(r).is_some_and(|f| format!("{f:?}").eq_ignore_ascii_case(k)))
            .count();
        let out = dir.join(format!("{k}.png"));
        let o = render(ds, mp, &out, &format!("{k}:{}", have + 1));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert_eq!(out.exists(), have > 0, "{k}: {err}");
        if have > 0 {
            assert!(err.contains(&format!("{have} of {}", have + 1)), "{err}");
            let w = svin_figures::read_png(&out).unwrap().width;
            assert_eq!(w, have as u32 * 424);
        } else {
            assert!(err.contains("nothing written"), "{err}");
        }
    }
    // The figure is there: another run onto it is refused, naming it and --force.
    let before = std::fs::read(&out).unwrap();
    let o = render(ds, mp, &out, "any:1");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("f.png: already exists; pass --force to replace it"),
        "{err}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), before);
    let mut c = Command::new(env!("CARGO_BIN_EXE_svin-lab"));
    c.args(["failures", "--threads", "1", "--kind", "any:1", "--force"])
        .arg("--dataset")
        .arg(ds)
        .arg("--model")
        .arg(mp)
        .arg("--out")
        .arg(&out);
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(svin_figures::read_png(&out).unwrap().width, 424);
    let missing = dir.join("nope.json");
    let o = render(ds, &missing, &out, "any");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("nope.json"), "{err}");
}
