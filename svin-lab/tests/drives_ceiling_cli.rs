//! `svin-lab drives-ceiling` end to end on tiny terrain sets it writes itself: the exact
//! planner's grid, the uniform cost with bearing ties equal to the straight line, a
//! model's own argmax as `evaluate_float` scores it, the eps choice by its rule, a model
//! given only the layers it reads, the table, and one-line errors.

mod lab_support;

use lab_support::{bin, run_err, tiny_gridworld};
use std::process::Command;
use svin_core::model::{MapChannel, UpdateRule};
use svin_nn::net::presets::{new_model, NetPreset, PlanSettings};
use svin_worlds::dataset_file::save_dataset;
use svin_worlds::terrain::{generate_dataset, TerrainDatasetParams};
use svin_worlds::DEFAULT_STEP_WEIGHTS;

fn run_json(c: &mut Command) -> serde_json::Value {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn drives_ceiling_figures_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = TerrainDatasetParams {
        tiles: 5,
        size: 16,
        demos_per_tile: 2,
        test_fraction: 0.4,
        ..Default::default()
    };
    let data = generate_dataset(&p, 3, &|| {});
    let ds = dir.path().join("t.svds");
    save_dataset(&data, &ds).unwrap();
    let plan = PlanSettings {
        gamma: 1.0,
        k: 20,
        beta: 1.0,
        step_weights: DEFAULT_STEP_WEIGHTS,
        update: UpdateRule::Hard,
    };
    let save_model = |name: &str, channels: &[MapChannel]| {
        let m = new_model(NetPreset::TerrainSmall, 16, 16, channels, &plan, 2).unwrap();
        let path = dir.path().join(name);
        svin_nn::float_model::save_float_model(&path, &m).unwrap();
        (path, m)
    };
    let (both, both_model) = save_model("both.json", &data.meta.map_channels);
    let (elev, _) = save_model("elev.json", &[MapChannel::Elevation]);

    let mut c = bin();
    c.args([
        "drives-ceiling",
        "--json",
        "--quiet",
        "--slope-scales",
        "10,20",
    ])
    .args([
        "--slope-exponents",
        "2",
        "--exact-eps",
        "0,1",
        "--eps",
        "0,0.5,5",
    ])
    .arg("--drives")
    .arg(&ds)
    .arg("--synthetic")
    .arg(&ds)
    .arg("--model")
    .arg(&both)
    .arg("--model")
    .arg(&elev);
    let out = run_json(&mut c);
    assert_eq!(out["demos"], 4);
    // (uniform + 2 slope costs) x (lowest + 2 bearing tolerances).
    let exact = out["exact"].as_array().unwrap();
    assert_eq!(exact.len(), 9);
    let line = &out["straight_line"];
    let uniform_bearing = exact
        .iter()
        .find(|r| r["label"] == "exact, uniform, bearing, eps 0")
        .unwrap();
    assert_eq!(uniform_bearing["accuracy"], line["accuracy"]);
    assert_eq!(
        uniform_bearing["mean_deviation_m"],
        line["mean_deviation_m"]
    );
    let slope = &out["slope_cost"];
    let fitted_15 = run_json(
        bin()
            .args(["drives-ceiling", "--json", "--slope-scales", "15"])
            .args(["--slope-exponents", "2", "--drives"])
            .arg(&ds),
    );
    let same = fitted_15["exact"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["label"] == "exact, 1 + (slope / 15 deg)^2, lowest index")
        .unwrap();
    assert_eq!(
        same["accuracy"], slope["accuracy"],
        "the family holds the baseline"
    );
    let t = &out["ties_uniform"];
    assert!(f(&t["label_optimal"]) > 0.0 && f(&t["label_optimal"]) <= 1.0);
    assert!(f(&t["mean_optimal_moves"]) >= 1.0);
    // The most accurate row of each tie-rule family is at least as accurate as the rest.
    let bearing = |r: &serde_json::Value| r["tie_rule"].as_str().unwrap().starts_with("bearing");
    let best = out["best_fitted_accuracy"].as_array().unwrap();
    assert_eq!(best.len(), 2);
    for b in best {
        let family = exact.iter().filter(|r| bearing(r) == bearing(b));
        assert!(family
            .map(|r| f(&r["accuracy"]))
            .all(|a| a <= f(&b["accuracy"])));
    }

    let models = out["models"].as_array().unwrap();
    assert_eq!(models.len(), 2);
    let own = svin_metrics::evaluate_float(&both_model, &data, &data.test).unwrap();
    assert_eq!(f(&models[0]["own"]["accuracy"]), own.accuracy);
    assert_eq!(
        f(&models[0]["own"]["mean_deviation_m"]),
        own.mean_deviation_m
    );
    for m in models {
        let s = &m["synthetic"];
        let floor = f(&s["own_accuracy"]) - f(&s["max_drop"]);
        let chosen = s["eps_accuracy"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| f(&p[1]) >= floor)
            .map(|p| f(&p[0]))
            .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))));
        assert_eq!(s["chosen_eps"].as_f64(), chosen);
        assert_eq!(m["drives_every_eps"].as_array().unwrap().len(), 3);
        if chosen.is_some() {
            assert!(m["bearing"]["minus_straight_line_ci95"]["accuracy"].is_array());
        }
    }

    let o = bin()
        .args(["drives-ceiling", "--drives"])
        .arg(&ds)
        .output()
        .unwrap();
    assert!(o.status.success());
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(table.contains("straight line") && table.contains("exact, uniform, bearing, eps 0"));

    let mut c = bin();
    c.args(["drives-ceiling", "--drives"])
        .arg(&ds)
        .arg("--model")
        .arg(&both);
    run_err(&mut c, "--model needs --synthetic");
    let mut c = bin();
    c.args(["drives-ceiling", "--eps", "0,-1", "--drives"])
        .arg(&ds);
    run_err(&mut c, "--eps values must be finite and >= 0");
    let grid = dir.path().join("g.svds");
    save_dataset(&tiny_gridworld(5, 2, 8, 8, 1), &grid).unwrap();
    let mut c = bin();
    c.args(["drives-ceiling", "--drives"]).arg(&grid);
    run_err(&mut c, "g.svds: the drives have no elevation layer");
    let mut c = bin();
    c.args(["drives-ceiling", "--drives"])
        .arg(dir.path().join("none.svds"));
    run_err(&mut c, "none.svds");
    let elev_only = TerrainDatasetParams {
        image_layer: false,
        ..p
    };
    let ed = dir.path().join("e.svds");
    save_dataset(&generate_dataset(&elev_only, 3, &|| {}), &ed).unwrap();
    let mut c = bin();
    c.args(["drives-ceiling", "--drives"])
        .arg(&ds)
        .arg("--synthetic")
        .arg(&ed)
        .arg("--model")
        .arg(&both);
    run_err(&mut c, "e.svds: no OrbitalImage layer for the model");
}
