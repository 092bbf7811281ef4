//! The `train`, `eval` and `plan` subcommands end to end, and their
//! one-line errors on bad input.

mod train_support;

use std::path::Path;
use std::process::Command;
use train_support::{bin, run_err, tiny_gridworld};

fn run_ok(c: &mut Command) -> String {
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// `svin-train train --dataset ds --out out`, for the caller's flags.
fn train_cmd(ds: &Path, out: &Path) -> Command {
    let mut c = bin();
    c.args(["train", "--dataset"]).arg(ds).arg("--out").arg(out);
    c
}

fn write_npy_f64(path: &Path, h: usize, w: usize, v: &[f64]) {
    use ndarray_npy::WriteNpyExt;
    let a = ndarray::Array2::from_shape_vec((h, w), v.to_vec()).unwrap();
    a.write_npy(std::fs::File::create(path).unwrap()).unwrap();
}

#[test]
fn train_eval_plan_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("tiny.svds");
    svin_worlds::dataset_file::save_dataset(&tiny_gridworld(10, 6, 8, 8, 4), &ds).unwrap();
    let out = dir.path().join("run");
    let common = || {
        let mut c = train_cmd(&ds, &out);
        c.args(["--k", "10", "--batch", "5", "--eval-every", "4", "--quiet"]);
        c
    };
    run_ok(common().args(["--steps", "8"]));
    let metrics = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    // Evaluations at steps 0, 4, 8; validation (one of the 8 training maps),
    // test and trained-on splits each.
    let lines: Vec<serde_json::Value> = metrics
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 9);
    let splits: Vec<&str> = lines[..3]
        .iter()
        .map(|l| l["split"].as_str().unwrap())
        .collect();
    assert_eq!(splits, ["val", "test", "train"]);
    for l in &lines {
        for key in [
            "step",
            "epoch",
            "split",
            "loss",
            "accuracy",
            "tie_aware_accuracy",
            "rollout_success",
            "cost_ratio",
            "accuracy_on_ties",
            "lr",
            "wall_s",
        ] {
            assert!(l.get(key).is_some(), "missing {key} in {l}");
        }
    }
    assert_eq!(lines[8]["step"], 8);
    // The best model is the first evaluation with the highest validation accuracy.
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    let val: Vec<&serde_json::Value> = lines.iter().filter(|l| l["split"] == "val").collect();
    let top = val
        .iter()
        .map(|l| l["accuracy"].as_f64().unwrap())
        .fold(0.0, f64::max);
    let first_top = val
        .iter()
        .find(|l| l["accuracy"].as_f64() == Some(top))
        .unwrap();
    assert_eq!(best["step"], first_top["step"]);
    assert_eq!(best["split"], "val");
    assert!(out.join("best-model.json").exists());
    // `eval --split val` runs on the demos the trainer selected on: the best model
    // scores there what the run logged for it.
    let js = run_ok(
        bin()
            .args(["eval", "--json", "--split", "val", "--model"])
            .arg(out.join("best-model.json"))
            .arg("--dataset")
            .arg(&ds),
    );
    let v: serde_json::Value = serde_json::from_str(js.trim()).unwrap();
    assert_eq!(v["split"], "val");
    assert_eq!(v["accuracy"], first_top["accuracy"]);
    assert_eq!(v["loss"], first_top["loss"]);
    let mut c = bin();
    c.args(["eval", "--split", "val", "--val-fraction", "1", "--model"])
        .arg(out.join("best-model.json"))
        .arg("--dataset")
        .arg(&ds);
    run_err(&mut c, "--val-fraction");
    // Resume to 12 steps appends after step 8.
    let mut c = common();
    c.arg("--resume").arg(out.join("checkpoint"));
    run_ok(c.args(["--steps", "12"]));
    let n = std::fs::read_to_string(out.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(n, 12);

    // A warm start from that run: a VIN of the same net with the wall term, whose folder
    // records where its weights came from, and whose exported card says both.
    let warm = dir.path().join("warm");
    let mut c = train_cmd(&ds, &warm);
    c.args([
        "--k",
        "10",
        "--batch",
        "5",
        "--hard",
        "--steps",
        "2",
        "--quiet",
        "--wall-weight",
        "0.5",
    ]);
    run_ok(c.arg("--init").arg(out.join("best-model.json")));
    let init: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(warm.join("init.json")).unwrap()).unwrap();
    assert_eq!(init["model"], "best-model.json");
    assert_eq!(init["update"], "Soft");
    let best = std::fs::read(out.join("best-model.json")).unwrap();
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(&best);
    assert_eq!(init["crc32"].as_u64(), Some(u64::from(crc)));
    let shipped = dir.path().join("weights").join("warm.svin");
    run_ok(
        bin()
            .args(["export", "--no-metrics", "--model"])
            .arg(warm.join("model.json"))
            .arg("--dataset")
            .arg(&ds)
            .arg("--out")
            .arg(&shipped),
    );
    let card = std::fs::read_to_string(shipped.with_extension("md")).unwrap();
    assert!(
        card.contains(
            "- Warm start: the run began from the reward-net weights of `best-model.json`"
        ),
        "{card}"
    );
    assert!(
        card.contains("- Wall term: weight 0.5 (`train --wall-weight`)"),
        "{card}"
    );
    // A wall weight that is no weight is refused before anything is written.
    let mut c = train_cmd(&ds, &dir.path().join("bad"));
    run_err(
        c.args(["--steps", "1", "--quiet", "--wall-weight", "-1"]),
        "--wall-weight",
    );
    assert!(!dir.path().join("bad").exists());
    // So is a wall term on a set without impassable cells, naming the set.
    let mut open_data = tiny_gridworld(10, 6, 8, 8, 4);
    for m in &mut open_data.maps {
        m.cost
            .iter_mut()
            .filter(|c| c.is_infinite())
            .for_each(|c| *c = 5.0);
    }
    let open_ds = dir.path().join("open.svds");
    svin_worlds::dataset_file::save_dataset(&open_data, &open_ds).unwrap();
    let mut c = train_cmd(&open_ds, &dir.path().join("bad"));
    run_err(
        c.args(["--steps", "1", "--quiet", "--wall-weight", "1"]),
        "open.svds: no impassable cell in the set",
    );
    assert!(!dir.path().join("bad").exists());
    // A fresh run from random weights into the same folder (--force) leaves no warm-start
    // record.
    run_ok(train_cmd(&ds, &warm).args([
        "--k", "10", "--batch", "5", "--steps", "1", "--quiet", "--force",
    ]));
    assert!(!warm.join("init.json").exists());
    // Another net's weights are refused, naming the file, and no run folder is left.
    let mut c = train_cmd(&ds, &dir.path().join("bad"));
    c.args(["--net", "terrain", "--steps", "1", "--quiet", "--init"]);
    run_err(c.arg(out.join("best-model.json")), "best-model.json");
    assert!(!dir.path().join("bad").exists());

    let model = out.join("model.json");
    let js = run_ok(
        bin()
            .args(["eval", "--json", "--model"])
            .arg(&model)
            .arg("--dataset")
            .arg(&ds),
    );
    assert_eq!(js.trim().lines().count(), 1);
    let v: serde_json::Value = serde_json::from_str(js.trim()).unwrap();
    for key in [
        "accuracy",
        "tie_aware_accuracy",
        "rollout_success",
        "cost_ratio",
        "loss",
        "n",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    // The tie analysis: this expert takes the lowest-index optimal action,
    // which is exactly what the exact planner does.
    let ties = &v["ties"];
    assert_eq!(ties["exact_planner_accuracy"].as_f64(), Some(1.0));
    let share = ties["tie_share"].as_f64().unwrap();
    assert!(share > 0.0 && share < 1.0, "tie share {share}");
    for key in ["accuracy_on_ties", "accuracy_off_ties", "move_accuracy"] {
        assert!(ties[key].as_f64().is_some(), "missing ties.{key}");
    }

    // plan --reward: value and policy files of the right shape.
    let r = dir.path().join("r.npy");
    let mut rv = vec![-1.0f64; 6 * 7];
    rv[3 * 7 + 5] = 0.0;
    write_npy_f64(&r, 6, 7, &rv);
    let pdir = dir.path().join("plan");
    run_ok(
        bin()
            .args(["plan", "--reward"])
            .arg(&r)
            .args([
                "--goal", "3,5", "--k", "20", "--gamma", "1", "--hard", "--out",
            ])
            .arg(&pdir),
    );
    use ndarray_npy::ReadNpyExt;
    let v = ndarray::Array2::<f32>::read_npy(std::fs::File::open(pdir.join("value.npy")).unwrap())
        .unwrap();
    let p = ndarray::Array2::<u8>::read_npy(std::fs::File::open(pdir.join("policy.npy")).unwrap())
        .unwrap();
    assert_eq!(v.shape(), &[6, 7]);
    assert_eq!(p[[3, 5]], 0);
    assert_eq!(p[[3, 4]], 3);

    // plan --model on a map.
    let m = dir.path().join("m.npy");
    write_npy_f64(&m, 8, 8, &[0.0; 64]);
    let mdir = dir.path().join("mplan");
    run_ok(
        bin()
            .args(["plan", "--model"])
            .arg(&model)
            .arg("--map")
            .arg(&m)
            .args(["--goal", "2,2", "--out"])
            .arg(&mdir),
    );
    assert!(mdir.join("value.npy").exists() && mdir.join("reward.npy").exists());
    assert!(mdir.join("plan.png").exists());

    // Bad inputs: one line naming the file, non-zero exit.
    let missing = dir.path().join("nope.svds");
    run_err(
        bin()
            .args(["train", "--out"])
            .arg(&out)
            .arg("--dataset")
            .arg(&missing),
        "nope.svds",
    );
    let bad_ck = dir.path().join("bad.ckpt");
    let mut b = std::fs::read(out.join("checkpoint")).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 0x40;
    std::fs::write(&bad_ck, b).unwrap();
    run_err(common().arg("--resume").arg(&bad_ck), "bad.ckpt");
    run_err(
        bin()
            .args(["eval", "--model"])
            .arg(&ds)
            .arg("--dataset")
            .arg(&ds),
        "tiny.svds",
    );
    run_err(
        bin()
            .args(["plan", "--reward"])
            .arg(&r)
            .args(["--goal", "9,9", "--k", "5", "--gamma", "1", "--out"])
            .arg(&pdir),
        "outside",
    );
    let nan = dir.path().join("nan.npy");
    write_npy_f64(&nan, 2, 2, &[0.0, f64::NAN, 0.0, 0.0]);
    run_err(
        bin()
            .args(["plan", "--reward"])
            .arg(&nan)
            .args(["--goal", "0,0", "--k", "5", "--gamma", "1", "--out"])
            .arg(&pdir),
        "nan.npy",
    );
    let ro = dir.path().join("file-not-dir");
    std::fs::write(&ro, b"x").unwrap();
    run_err(
        bin()
            .args(["plan", "--reward"])
            .arg(&r)
            .args(["--goal", "0,0", "--k", "5", "--gamma", "1", "--out"])
            .arg(&ro),
        "file-not-dir",
    );
}

/// The files of a run folder, by name.
fn run_files(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

#[test]
fn a_second_run_into_the_same_folder_needs_force() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("tiny.svds");
    svin_worlds::dataset_file::save_dataset(&tiny_gridworld(10, 6, 8, 8, 4), &ds).unwrap();
    let out = dir.path().join("run");
    let small = ["--k", "10", "--batch", "5", "--steps", "2", "--quiet"];
    run_ok(train_cmd(&ds, &out).args(small));
    let first = run_files(&out);
    assert!(first.contains_key("best-model.json"), "{:?}", first.keys());
    // Refused with one line naming the folder and --force; the first run is intact.
    run_err(
        train_cmd(&ds, &out).args(small).args(["--seed", "3"]),
        "--out",
    );
    let o = train_cmd(&ds, &out)
        .args(small)
        .args(["--seed", "3"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&out.display().to_string()) && err.contains("--force"),
        "{err}"
    );
    assert_eq!(run_files(&out), first, "the refused run touched the folder");
    // --force replaces the run: no file of the first is left over (this one holds out
    // no validation maps, so it writes no best model).
    run_ok(train_cmd(&ds, &out).args(small).args([
        "--seed",
        "3",
        "--val-fraction",
        "0",
        "--force",
    ]));
    let second = run_files(&out);
    assert!(
        !second.contains_key("best-model.json"),
        "{:?}",
        second.keys()
    );
    assert!(!second.contains_key("best.json"));
    assert_ne!(second["model.json"], first["model.json"]);
    // Resuming the folder's own run needs no --force.
    let mut c = train_cmd(&ds, &out);
    c.args([
        "--k", "10", "--batch", "5", "--steps", "4", "--quiet", "--resume",
    ])
    .arg(out.join("checkpoint"));
    run_ok(&mut c);
    // An empty folder is no earlier run.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    run_ok(train_cmd(&ds, &empty).args(small));
    assert!(empty.join("model.json").exists());
}

#[test]
fn progress_is_plain_lines_off_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("tiny.svds");
    svin_worlds::dataset_file::save_dataset(&tiny_gridworld(10, 6, 8, 8, 4), &ds).unwrap();
    // The test's stderr is a pipe, not a terminal.
    let o = train_cmd(&ds, &dir.path().join("run"))
        .args([
            "--k",
            "10",
            "--batch",
            "5",
            "--steps",
            "6",
            "--eval-every",
            "3",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with("train: step 6/6 (100%), ")
                && l.contains(" elapsed, ETA ")
                && l.contains("loss ")),
        "{err}"
    );
    for step in [0, 3, 6] {
        assert!(
            err.contains(&format!("evaluating at step {step} ")),
            "no evaluating line at step {step}: {err}"
        );
        assert!(
            err.contains(&format!("step {step} epoch ")),
            "no metrics line at step {step}: {err}"
        );
    }
    // --quiet hides it all.
    let o = train_cmd(&ds, &dir.path().join("quiet"))
        .args(["--k", "10", "--batch", "5", "--steps", "6", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !err.contains("train: step") && !err.contains("evaluating"),
        "{err}"
    );
    // gen prints its own lines.
    let o = bin()
        .args([
            "gen",
            "gridworld",
            "--maps",
            "3",
            "--demos-per-map",
            "2",
            "--out",
        ])
        .arg(dir.path().join("g.svds"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("gen: grid-world map 3/3 (100%)"), "{err}");
}

#[test]
fn export_and_plan_outputs_need_force() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("tiny.svds");
    svin_worlds::dataset_file::save_dataset(&tiny_gridworld(10, 6, 8, 8, 4), &ds).unwrap();
    let run = dir.path().join("run");
    run_ok(train_cmd(&ds, &run).args(["--k", "10", "--batch", "5", "--steps", "1", "--quiet"]));
    let svin = dir.path().join("w").join("m.svin");
    let export = || {
        let mut c = bin();
        c.args(["export", "--no-metrics", "--model"])
            .arg(run.join("model.json"))
            .arg("--dataset")
            .arg(&ds)
            .arg("--out")
            .arg(&svin);
        c
    };
    run_ok(&mut export());
    let card = svin.with_extension("json");
    let before = std::fs::read(&card).unwrap();
    run_err(&mut export(), "m.svin: already exists; pass --force");
    // Only the card left: still refused, naming it.
    std::fs::remove_file(&svin).unwrap();
    run_err(&mut export(), "m.json already exists");
    assert_eq!(std::fs::read(&card).unwrap(), before);
    run_ok(export().arg("--force"));
    assert!(svin.exists());
    // golden rewrites its golden file in place: --force.
    let golden = || {
        let mut c = bin();
        c.args(["golden", "--model"]).arg(&svin);
        c
    };
    run_err(&mut golden(), "m.golden: already exists; pass --force");
    run_ok(golden().arg("--force"));

    // plan: a second plan into the same folder needs --force; bad input writes nothing.
    let r = dir.path().join("r.npy");
    write_npy_f64(&r, 4, 4, &[-1.0; 16]);
    let p = dir.path().join("plan");
    let plan = |goal: &str| {
        let mut c = bin();
        c.args(["plan", "--reward"])
            .arg(&r)
            .args(["--goal", goal, "--k", "5", "--gamma", "0.9", "--out"])
            .arg(&p);
        c
    };
    run_err(&mut plan("9,9"), "outside");
    assert!(!p.exists(), "a refused plan made its folder");
    run_ok(&mut plan("1,1"));
    run_err(&mut plan("1,1"), "value.npy already exists; pass --force");
    run_ok(plan("2,2").arg("--force"));
}

#[test]
fn unknown_names_list_the_valid_ones() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("m.jsonl");
    std::fs::write(
        &log,
        "{\"step\":0,\"epoch\":0,\"split\":\"val\",\"accuracy\":0.5,\"loss\":1}\n",
    )
    .unwrap();
    let curves = |metric: &str, split: &str| {
        let mut c = bin();
        c.args([
            "render", "curves", "--metric", metric, "--split", split, "--log",
        ])
        .arg(&log)
        .arg("--out")
        .arg(dir.path().join("c.png"));
        c
    };
    run_err(
        &mut curves("acc", "val"),
        "unknown metric \"acc\"; valid: accuracy, loss",
    );
    run_err(
        &mut curves("accuracy", "test"),
        "unknown split \"test\"; valid: val",
    );
    assert!(!dir.path().join("c.png").exists());
    // Library enums are read by name; clap lists the names.
    let o = bin()
        .args(["train", "--net", "big", "--dataset", "x", "--out", "y"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("gridworld, gridworld-wide, terrain, terrain-small, bench"),
        "{err}"
    );
    let help = bin().args(["eval", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("[possible values: f32, q16]"), "{help}");
}
