//! `svin-lab ceiling` end to end on a tiny terrain set: the three ceilings in
//! the JSON output, ceiling (b) the same whatever the thread count, ceiling (d)
//! (`--mix-model`), and one-line errors on bad input.

mod lab_support;

use lab_support::{bin, run_err, tiny_gridworld};
use std::process::Command;
use svin_core::model::UpdateRule;
use svin_nn::net::presets::{new_model, NetPreset, PlanSettings};
use svin_worlds::terrain::{generate_dataset, TerrainDatasetParams};
use svin_worlds::DEFAULT_STEP_WEIGHTS;

fn run_json(c: &mut Command) -> serde_json::Value {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn ceilings_with_regression_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("t.svds");
    let p = TerrainDatasetParams {
        tiles: 5,
        size: 24,
        demos_per_tile: 2,
        test_fraction: 0.4,
        ..Default::default()
    };
    svin_worlds::dataset_file::save_dataset(&generate_dataset(&p, 4, &|| {}), &ds).unwrap();
    let ceiling = |threads: &str| {
        let mut c = bin();
        c.args(["ceiling", "--json", "--quiet", "--regress-steps", "6"])
            .args([
                "--regress-batch",
                "2",
                "--regress-log-every",
                "3",
                "--seed",
                "3",
            ])
            .args(["--threads", threads, "--dataset"])
            .arg(&ds);
        run_json(&mut c)
    };
    let one = ceiling("1");
    assert_eq!(one["demos"], 4);
    assert!(one["true_cost"]["accuracy"].as_f64().unwrap() > 0.9);
    assert!(one["visible_formula"]["accuracy"].is_number());
    let b = &one["regressed_cost"];
    assert_eq!(b["n"], 4);
    assert!(b["rollout_success"].as_f64().unwrap() >= 0.0);
    let reg = &one["regression"];
    assert_eq!(reg["steps"], 6);
    assert_eq!(reg["train_maps"], 3);
    assert_eq!(reg["curve"].as_array().unwrap().len(), 2);
    assert!(reg["split_mse"].as_f64().unwrap() > 0.0);
    let two = ceiling("2");
    assert_eq!(one["regressed_cost"], two["regressed_cost"]);
    assert_eq!(reg["curve"], two["regression"]["curve"]);

    let mut c = bin();
    c.args(["ceiling", "--json", "--regress-steps", "0", "--dataset"])
        .arg(&ds);
    assert!(run_json(&mut c)["regressed_cost"].is_null());

    let mut c = bin();
    c.args(["ceiling", "--regress-cap", "0.5", "--dataset"])
        .arg(&ds);
    run_err(&mut c, "--regress-cap");
    let mut c = bin();
    c.args(["ceiling", "--regress-lr", "0", "--dataset"])
        .arg(&ds);
    run_err(&mut c, "--regress-lr");
    let grid = dir.path().join("g.svds");
    svin_worlds::dataset_file::save_dataset(&tiny_gridworld(5, 2, 8, 8, 1), &grid).unwrap();
    let mut c = bin();
    c.args(["ceiling", "--dataset"]).arg(&grid);
    run_err(&mut c, "g.svds: not a terrain dataset");
    let mut c = bin();
    c.args(["ceiling", "--dataset"])
        .arg(dir.path().join("missing.svds"));
    run_err(&mut c, "missing.svds");
}

/// Ceiling (d): one row per lambda, in order; lambda 0 is the model's reward alone,
/// whatever (b)'s regression or partner; bad options and a missing model are one-line
/// errors.
#[test]
fn mixed_ceiling_rows_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("t.svds");
    let p = TerrainDatasetParams {
        tiles: 5,
        size: 16,
        demos_per_tile: 2,
        test_fraction: 0.4,
        ..Default::default()
    };
    let data = generate_dataset(&p, 5, &|| {});
    svin_worlds::dataset_file::save_dataset(&data, &ds).unwrap();
    let plan = PlanSettings {
        gamma: 1.0,
        k: 20,
        beta: 1.0,
        step_weights: DEFAULT_STEP_WEIGHTS,
        update: UpdateRule::Hard,
    };
    let m = new_model(
        NetPreset::TerrainSmall,
        16,
        16,
        &data.meta.map_channels,
        &plan,
        2,
    )
    .unwrap();
    let mp = dir.path().join("m.json");
    svin_nn::float_model::save_float_model(&mp, &m).unwrap();
    let mixed = |seed: &str| {
        let mut c = bin();
        c.args(["ceiling", "--json", "--quiet", "--regress-steps", "4"])
            .args([
                "--regress-batch",
                "2",
                "--seed",
                seed,
                "--mix-lambda",
                "0,2.5",
            ])
            .arg("--mix-model")
            .arg(&mp)
            .arg("--dataset")
            .arg(&ds);
        run_json(&mut c)
    };
    let a = mixed("1");
    let rows = a["mixed"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["lambda"], 0.0);
    assert_eq!(rows[1]["lambda"], 2.5);
    assert_eq!(rows[1]["result"]["n"], a["demos"]);
    let b = mixed("7");
    assert_ne!(a["regression"]["curve"], b["regression"]["curve"]);
    assert_eq!(rows[0]["result"], b["mixed"][0]["result"]);

    // Against a partner model instead of (b), which then need not run: the model
    // mixed with itself at lambda 1 plans on exactly twice its cost, so as itself.
    let mut c = bin();
    c.args([
        "ceiling",
        "--json",
        "--regress-steps",
        "0",
        "--mix-lambda",
        "0,1",
    ])
    .arg("--mix-model")
    .arg(&mp)
    .arg("--mix-partner")
    .arg(&mp)
    .arg("--dataset")
    .arg(&ds);
    let own = run_json(&mut c);
    assert!(own["regressed_cost"].is_null());
    assert_eq!(own["mix_partner"], mp.display().to_string());
    assert_eq!(own["mixed"][0]["result"], own["mixed"][1]["result"]);
    assert_eq!(own["mixed"][0]["result"], rows[0]["result"]);
    assert_eq!(a["mix_partner"], "(b)");

    // The frontier figure of two outputs; an output without (d) rows is named.
    let (fa, fb) = (dir.path().join("a.json"), dir.path().join("b.json"));
    std::fs::write(&fa, a.to_string()).unwrap();
    std::fs::write(&fb, b.to_string()).unwrap();
    let png = dir.path().join("frontier.png");
    let mut c = bin();
    c.args(["frontier", "--ceiling"])
        .arg(&fa)
        .arg("--ceiling")
        .arg(&fb);
    let o = c
        .args(["--label", "A", "--label", "B", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = svin_figures::read_png(&png).unwrap();
    assert_eq!((img.width, img.height), (900, 600));
    let mut c = bin();
    c.args(["frontier", "--label", "A", "--label", "B", "--ceiling"])
        .arg(&fa);
    run_err(c.arg("--out").arg(&png), "2 --label for 1 --ceiling");

    let mut c = bin();
    c.args(["ceiling", "--json", "--dataset"]).arg(&ds);
    let plain = run_json(&mut c);
    assert!(plain["mixed"].is_null());
    std::fs::write(&fa, plain.to_string()).unwrap();
    let mut c = bin();
    c.args(["frontier", "--ceiling"]).arg(&fa);
    run_err(c.arg("--out").arg(&png), "a.json: no ceiling (d) rows");
    for (args, needle) in [
        (vec!["--regress-steps", "0"], "--regress-steps must be > 0"),
        (
            vec!["--mix-lambda", "1,-1"],
            "--mix-lambda values must be finite and >= 0",
        ),
    ] {
        let mut c = bin();
        c.args(["ceiling", "--mix-model"])
            .arg(&mp)
            .args(args)
            .arg("--dataset")
            .arg(&ds);
        run_err(&mut c, needle);
    }
    let one_layer = [svin_core::model::MapChannel::OrbitalImage];
    let wrong = new_model(NetPreset::TerrainSmall, 16, 16, &one_layer, &plan, 2).unwrap();
    let wp = dir.path().join("wrong.json");
    svin_nn::float_model::save_float_model(&wp, &wrong).unwrap();
    for (model, needle) in [
        ("none.json", "none.json"),
        ("wrong.json", "wrong.json: model inputs"),
    ] {
        let mut c = bin();
        c.args(["ceiling", "--quiet", "--regress-steps", "2", "--mix-model"])
            .arg(dir.path().join(model))
            .arg("--dataset")
            .arg(&ds);
        run_err(&mut c, needle);
    }
}
