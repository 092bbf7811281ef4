//! `svin-train gen drives` end to end on a DTM, orthoimage and traverse files
//! the test writes itself: lon, lat and map-CRS traverses give the same
//! dataset, a MultiLineString is one drive, drives that leave the map, touch
//! nodata or span fewer than 3 cells are skipped and counted, and the dataset
//! works with `eval` (with its baselines), `render` and `train`. Bad traverse
//! files are refused with one line naming the file.

use std::path::{Path, PathBuf};
use std::process::Command;
use svin_geo::{equirectangular_wkt, write_geotiff, Body, Grid};
use svin_testkit::cli::run_err;
use svin_worlds::dataset_file::load_dataset;

const R: f64 = 3_396_190.0;
const X0: f64 = 8_142_406.0;
const Y0: f64 = -276_455.0;
const H: usize = 80;
const W: usize = 90;
/// The DTM's nodata cell.
const HOLE: (usize, usize) = (70, 80);

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_svin-train"))
}

fn grid() -> Grid {
    Grid {
        width: W,
        height: H,
        geotransform: [X0, 1.0, 0.0, Y0, 0.0, -1.0],
        wkt: equirectangular_wkt(&Body::mars()).unwrap(),
    }
}

/// Rolling terrain (one nodata cell at HOLE, NaN is the files' nodata) and an image.
fn rasters(dir: &Path) -> (PathBuf, PathBuf) {
    let elev: Vec<f32> = (0..H * W)
        .map(|i| {
            let (r, c) = ((i / W) as f32, (i % W) as f32);
            if (i / W, i % W) == HOLE {
                f32::NAN
            } else {
                -4450.0 + 1.5 * (r / 9.0).sin() + 1.2 * (c / 7.0).cos()
            }
        })
        .collect();
    let img: Vec<f32> = (0..H * W)
        .map(|i| 0.3 + 0.4 * ((i % W) as f32 / W as f32))
        .collect();
    let (dem, ortho) = (dir.join("dtm.tif"), dir.join("ortho.tif"));
    write_geotiff(&dem, &grid(), &elev).unwrap();
    write_geotiff(&ortho, &grid(), &img).unwrap();
    (dem, ortho)
}

/// Map (easting, northing) of fractional cell position (row, col).
fn map_xy((r, c): (f64, f64)) -> (f64, f64) {
    (X0 + c, Y0 - r)
}

/// Lon, lat degrees of fractional cell position (row, col) on the Mars sphere.
fn lonlat(p: (f64, f64)) -> (f64, f64) {
    let (x, y) = map_xy(p);
    ((x / R).to_degrees(), (y / R).to_degrees())
}

/// The drives of the fixture, as fractional cell positions: each a list of parts.
fn drives() -> Vec<Vec<Vec<(f64, f64)>>> {
    vec![
        // A diagonal, 10 cells.
        vec![vec![(10.5, 10.5), (19.5, 19.5)]],
        // A MultiLineString of two parts: east 6 cells, then south 5.
        vec![
            vec![(30.5, 20.5), (30.5, 25.5)],
            vec![(30.5, 25.5), (35.5, 25.5)],
        ],
        // Leaves the map (north edge).
        vec![vec![(2.5, 40.5), (-3.5, 40.5)]],
        // Sub-cell: every vertex inside one cell.
        vec![vec![(50.2, 50.2), (50.7, 50.4), (50.4, 50.8)]],
        // Crosses the nodata cell.
        vec![vec![(70.5, 75.5), (70.5, 85.5)]],
        // A long sub-cell-sampled wiggle eastward, 12 cells.
        vec![(0..=110)
            .map(|i| (45.5 + 0.3 * ((i as f64) / 5.0).sin(), 5.5 + 0.1 * i as f64))
            .collect()],
        // 64 cells wide, as wide as a tile: kept, the tile holding all of it.
        vec![vec![(60.5, 10.5), (60.5, 73.5)]],
        // 66 cells wide: larger than a tile.
        vec![vec![(65.5, 5.5), (65.5, 70.5)]],
    ]
}

/// A traverse file of `drives()` with each point mapped by `f`.
fn traverse(path: &Path, f: fn((f64, f64)) -> (f64, f64)) -> PathBuf {
    let features: Vec<serde_json::Value> = drives()
        .iter()
        .map(|parts| {
            let coords: Vec<Vec<[f64; 3]>> = parts
                .iter()
                .map(|p| {
                    p.iter()
                        .map(|&q| {
                            let (a, b) = f(q);
                            [a, b, -4450.0]
                        })
                        .collect()
                })
                .collect();
            let geometry = if coords.len() == 1 {
                serde_json::json!({"type": "LineString", "coordinates": coords[0]})
            } else {
                serde_json::json!({"type": "MultiLineString", "coordinates": coords})
            };
            serde_json::json!({"type": "Feature", "properties": {"Length": 1.0}, "geometry": geometry})
        })
        .collect();
    let fc = serde_json::json!({"type": "FeatureCollection", "features": features});
    std::fs::write(path, fc.to_string()).unwrap();
    path.to_path_buf()
}

fn gen(dem: &Path, ortho: &Path, trav: &Path, out: &Path) -> Command {
    let mut c = bin();
    c.args(["gen", "drives", "--dem"])
        .arg(dem)
        .arg("--image")
        .arg(ortho)
        .arg("--traverse")
        .arg(trav)
        .arg("--out")
        .arg(out);
    c
}

fn run(c: &mut Command) -> (String, String) {
    let o = c.output().unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    assert!(o.status.success(), "{c:?}: {err}");
    (out, err)
}

#[test]
fn drives_become_demonstrations_and_are_scored() {
    let d = tempfile::tempdir().unwrap();
    let (dem, ortho) = rasters(d.path());
    std::fs::create_dir(d.path().join("map")).unwrap();
    let ll = traverse(&d.path().join("t.geojson"), lonlat);
    let mp = traverse(&d.path().join("map/t.geojson"), map_xy);
    let (a, b) = (d.path().join("ll.svds"), d.path().join("map.svds"));
    let (_, err) = run(&mut gen(&dem, &ortho, &ll, &a));
    assert!(
        err.contains("4 of 8 drives kept; skipped: 1 leave the DTM, 1 touch nodata, 1 shorter than 3 cells, 1 larger than a tile"),
        "{err}"
    );
    run(gen(&dem, &ortho, &mp, &b).args(["--coords", "map"]));
    let (ds, dm) = (load_dataset(&a).unwrap(), load_dataset(&b).unwrap());
    assert_eq!((ds.maps.clone(), ds.test.clone()), (dm.maps, dm.test));
    assert!(ds.train.is_empty() && ds.test.len() == 4 && ds.maps.len() == 4);
    assert_eq!((ds.meta.height, ds.meta.width), (64, 64));
    // The diagonal: ten diagonal moves' worth of cells, start and goal its ends.
    let diag = &ds.test[0].path;
    assert_eq!(diag.len(), 10);
    assert!(diag
        .windows(2)
        .all(|p| p[1].0 == p[0].0 + 1 && p[1].1 == p[0].1 + 1));
    // The MultiLineString is one drive, its corner cut diagonally: 5 + 5 cells.
    let multi = &ds.test[1].path;
    assert_eq!(multi.len(), 10, "{multi:?}");
    let wiggle = &ds.test[2].path;
    assert_eq!(wiggle.len(), 12, "{wiggle:?}");
    let wide = &ds.test[3].path;
    assert_eq!((wide.len(), wide[0].1, wide[63].1), (64, 0, 63));
    // Layers: the image as is, the elevation relative to the tile mean in 10 m.
    let n = 64 * 64;
    let elev = &ds.maps[0].layers[n..];
    let mean: f64 = elev.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
    assert!(mean.abs() < 1e-3, "{mean}");
    assert!(ds.maps[0].layers[..n]
        .iter()
        .all(|&v| (0.3..=0.7).contains(&v)));

    // eval: the model's figures, the baselines, the demo count.
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../weights/terrain-svin.svin");
    let (out, _) = run(bin()
        .args(["eval", "--json", "--model"])
        .arg(&model)
        .arg("--dataset")
        .arg(&a));
    let j: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(j["demos"], 4);
    for o in [
        &j,
        &j["baselines"]["straight_line"],
        &j["baselines"]["slope_cost"],
    ] {
        for k in ["accuracy", "rollout_success", "mean_deviation_m"] {
            assert!(o[k].as_f64().is_some_and(|v| v >= 0.0), "{k} in {o}");
        }
    }
    // The diagonal and the MultiLineString's legs are straight: the straight-line
    // planner follows them but for the corner.
    assert!(
        j["baselines"]["straight_line"]["accuracy"]
            .as_f64()
            .unwrap()
            > 0.7
    );

    // render and train read it like any dataset.
    run(bin()
        .args(["render", "dataset", "--index", "1", "--dataset"])
        .arg(&a)
        .arg("--out")
        .arg(d.path().join("fig")));
    let split = d.path().join("split.svds");
    run(gen(&dem, &ortho, &ll, &split).args(["--test-fraction", "0.34"]));
    let s = load_dataset(&split).unwrap();
    assert_eq!((s.train.len(), s.test.len()), (3, 1));
    // Folds: every drive in exactly one fold's test split.
    let mut tested = vec![];
    for k in 0..3 {
        let f = d.path().join(format!("fold{k}.svds"));
        run(gen(&dem, &ortho, &ll, &f).args(["--fold", &format!("{k}/3")]));
        let f = load_dataset(&f).unwrap();
        assert_eq!(f.test.len() + f.train.len(), 4);
        tested.extend(f.test.iter().map(|d| d.path.clone()));
    }
    tested.sort();
    let mut all: Vec<_> = ds.test.iter().map(|d| d.path.clone()).collect();
    all.sort();
    assert_eq!(tested, all);
    let run_dir = d.path().join("run");
    run(bin()
        .args([
            "train",
            "--steps",
            "2",
            "--k",
            "10",
            "--batch",
            "2",
            "--eval-every",
            "2",
        ])
        .args(["--val-fraction", "0", "--quiet", "--dataset"])
        .arg(&split)
        .arg("--out")
        .arg(&run_dir));
    assert!(run_dir.join("model.json").is_file());
}

#[test]
fn bad_traverse_files_are_one_line_errors() {
    let d = tempfile::tempdir().unwrap();
    let (dem, ortho) = rasters(d.path());
    let out = d.path().join("x.svds");
    let csv = d.path().join("drives.csv");
    std::fs::write(&csv, "lon,lat\n137.1,-4.6\n").unwrap();
    run_err(
        &mut gen(&dem, &ortho, &csv, &out),
        "drives.csv: is not GeoJSON",
    );
    let points = d.path().join("points.geojson");
    std::fs::write(
        &points,
        r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":{"type":"Point","coordinates":[137.4,-4.6]}}]}"#,
    )
    .unwrap();
    run_err(
        &mut gen(&dem, &ortho, &points, &out),
        "points.geojson: holds no LineString",
    );
    // Every drive well away from the map (a degree east).
    let far = traverse(&d.path().join("far.geojson"), |p| {
        let (lon, lat) = lonlat(p);
        (lon + 1.0, lat)
    });
    run_err(
        &mut gen(&dem, &ortho, &far, &out),
        "far.geojson: no drive lies on the DTM",
    );
    // Map coordinates read as lon, lat are off the map too.
    let mp = traverse(&d.path().join("m.geojson"), map_xy);
    run_err(
        &mut gen(&dem, &ortho, &mp, &out),
        "m.geojson: no drive lies on the DTM",
    );
    assert!(!out.exists(), "no partial dataset");
}
