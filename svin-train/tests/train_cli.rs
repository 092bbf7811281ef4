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
    // A fresh run from random weights into the same folder leaves no warm-start record.
    run_ok(train_cmd(&ds, &warm).args(["--k", "10", "--batch", "5", "--steps", "1", "--quiet"]));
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

#[test]
fn augment_adds_expert_demos_off_the_validation_maps() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("tiny.svds");
    let data = tiny_gridworld(10, 6, 8, 8, 4);
    svin_worlds::dataset_file::save_dataset(&data, &ds).unwrap();
    let run = dir.path().join("run");
    run_ok(train_cmd(&ds, &run).args(["--k", "10", "--batch", "5", "--steps", "2", "--quiet"]));
    let model = run.join("model.json");
    let out = dir.path().join("dagger.svds");
    let augment = |model: &Path, out: &Path| {
        let mut c = bin();
        c.args(["augment", "--dataset"])
            .arg(&ds)
            .arg("--model")
            .arg(model)
            .arg("--out")
            .arg(out)
            .arg("--quiet");
        c
    };
    run_ok(&mut augment(&model, &out));
    let new = svin_worlds::dataset_file::load_dataset(&out).unwrap();
    // A barely trained model deviates: expert demos were added after the old ones.
    assert!(new.train.len() > data.train.len());
    assert_eq!(new.train[..data.train.len()], data.train[..]);
    assert_eq!(new.test, data.test);
    assert_eq!(new.maps, data.maps);
    // None on the maps train's validation split holds out, which stays the same.
    let split = svin_train::selection::ValidationSplit::DEFAULT;
    let (_, val_old) = split.carve(&data.train);
    let (_, val_new) = split.carve(&new.train);
    assert_eq!(val_old, val_new);
    // Every added demo is an expert path: it passes the dataset's validation on load
    // and ends at its goal.
    for d in &new.train[data.train.len()..] {
        assert_eq!(*d.path.last().unwrap(), d.goal);
    }
    // Same inputs, same bytes.
    let again = dir.path().join("again.svds");
    run_ok(&mut augment(&model, &again));
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    // A bad model file: one line naming it, nothing written.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{").unwrap();
    let lost = dir.path().join("lost.svds");
    run_err(&mut augment(&bad, &lost), "bad.json");
    assert!(!lost.exists());
}
