//! `svin-train ceiling` end to end on a tiny terrain set: the three ceilings in
//! the JSON output, ceiling (b) the same whatever the thread count, and
//! one-line errors on bad input.

mod train_support;

use std::process::Command;
use svin_train::data::terrain::{generate_dataset, TerrainDatasetParams};
use train_support::{bin, run_err, tiny_gridworld};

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
    svin_train::io::save_dataset(&generate_dataset(&p, 4, &|| {}), &ds).unwrap();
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
    svin_train::io::save_dataset(&tiny_gridworld(5, 2, 8, 8, 1), &grid).unwrap();
    let mut c = bin();
    c.args(["ceiling", "--dataset"]).arg(&grid);
    run_err(&mut c, "g.svds: not a terrain dataset");
    let mut c = bin();
    c.args(["ceiling", "--dataset"])
        .arg(dir.path().join("missing.svds"));
    run_err(&mut c, "missing.svds");
}
