//! `svin-train route` end to end on terrain models the test writes itself
//! (GeoTIFFs through GDAL): a one-tile map (svin-core), a larger map (the
//! global value map), the outputs' georeferencing, the slope limit, and each
//! bad input refused with one line naming the file.

use std::path::{Path, PathBuf};
use std::process::Command;
use svin_geo::{equirectangular_wkt, read_raster, write_geotiff, Body, Grid};
use svin_testkit::cli::run_err;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_svin-train"))
}

/// A Mars equirectangular grid of 1 m cells near Gale crater.
fn grid(h: usize, w: usize) -> Grid {
    Grid {
        width: w,
        height: h,
        geotransform: [8_142_406.0, 1.0, 0.0, -276_455.0, 0.0, -1.0],
        wkt: equirectangular_wkt(&Body::mars()).unwrap(),
    }
}

/// Rolling terrain with a steep wall across column `wall` (rows `gap..` open
/// when `gap` < h: the wall has a gap there).
fn dtm(dir: &Path, name: &str, h: usize, w: usize, wall: usize, gap: usize) -> PathBuf {
    let p = dir.join(name);
    let data: Vec<f32> = (0..h * w)
        .map(|i| {
            let (r, c) = ((i / w) as f32, (i % w) as f32);
            let base = -4450.0 + 0.8 * (r / 7.0).sin() + 0.6 * (c / 5.0).cos();
            if i % w == wall && i / w < gap {
                base + 8.0
            } else {
                base
            }
        })
        .collect();
    write_geotiff(&p, &grid(h, w), &data).unwrap();
    p
}

fn route(dem: &Path, out: &Path, start: &str, goal: &str) -> Command {
    let mut c = bin();
    c.arg("route")
        .arg("--dem")
        .arg(dem)
        .args([
            "--coords", "cell", "--start", start, "--goal", goal, "--quiet", "--json", "--out",
        ])
        .arg(out);
    c
}

fn json_of(c: &mut Command) -> serde_json::Value {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Route cells back from the CSV's easting, northing.
fn route_cells(out: &Path, g: &Grid) -> Vec<(usize, usize)> {
    let text = std::fs::read_to_string(out.join("route.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            g.cell_at(f[2], f[3]).unwrap()
        })
        .collect()
}

#[test]
fn route_on_one_tile_and_on_a_larger_map() {
    let d = tempfile::tempdir().unwrap();
    for (name, h, w, planner) in [
        ("tile.tif", 40, 48, "svin-core-tile"),
        ("big.tif", 90, 150, "global-value-map"),
    ] {
        // The wall at column w/2 is open only in the bottom rows.
        let dem = dtm(d.path(), name, h, w, w / 2, h - 6);
        let out = d.path().join(format!("out-{name}"));
        let j = json_of(&mut route(&dem, &out, "5,3", &format!("6,{}", w - 4)));
        assert_eq!(j["reached"], true);
        assert!(j["planner"].as_str().unwrap().starts_with(planner), "{j}");
        assert!(j["max_slope_deg"].as_f64().unwrap() <= 25.0);
        for f in [
            "route.geojson",
            "route.csv",
            "value.tif",
            "cost.tif",
            "route.png",
        ] {
            assert!(out.join(f).is_file(), "{f}");
        }
        let cells = route_cells(&out, &grid(h, w));
        assert_eq!((cells[0], *cells.last().unwrap()), ((5, 3), (6, w - 4)));
        // It goes round the wall through the gap, never over it.
        assert!(
            cells.iter().all(|&(r, c)| c != w / 2 || r >= h - 6),
            "{cells:?}"
        );
        assert!(cells.iter().any(|&(r, _)| r >= h - 8));
        assert_eq!(j["cells"].as_u64().unwrap() as usize, cells.len());
        for f in ["value.tif", "cost.tif"] {
            let r = read_raster(&out.join(f)).unwrap();
            assert!(
                r.grid.same_cells(&grid(h, w)),
                "{f} is not on the DTM's grid"
            );
        }
        let gj: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("route.geojson")).unwrap()).unwrap();
        let coords = gj["features"][0]["geometry"]["coordinates"]
            .as_array()
            .unwrap();
        assert_eq!(coords.len(), cells.len());
        let len = gj["features"][0]["properties"]["length_m"]
            .as_f64()
            .unwrap();
        assert!((len - j["length_m"].as_f64().unwrap()).abs() < 1e-6);
        // An existing output folder needs --force.
        run_err(
            &mut route(&dem, &out, "5,3", &format!("6,{}", w - 4)),
            "--force",
        );
        json_of(route(&dem, &out, "5,3", &format!("6,{}", w - 4)).arg("--force"));
    }
}

#[test]
fn route_resamples_a_coarser_dtm_to_the_model_cells() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("coarse.tif");
    let mut g = grid(20, 24);
    g.geotransform[1] = 2.0;
    g.geotransform[5] = -2.0;
    let data: Vec<f32> = (0..20 * 24)
        .map(|i| -4450.0 + 0.1 * (i % 24) as f32)
        .collect();
    write_geotiff(&p, &g, &data).unwrap();
    let out = d.path().join("o");
    let j = json_of(&mut route(&p, &out, "2,2", "17,21"));
    assert_eq!(j["resampled"], true);
    assert_eq!(j["map_cells"], serde_json::json!([40, 48]));
    assert!(read_raster(&out.join("value.tif"))
        .unwrap()
        .grid
        .same_cells(&g));
}

#[test]
fn route_refuses_bad_input_in_one_line() {
    let d = tempfile::tempdir().unwrap();
    let dp = d.path();
    let out = dp.join("o");
    let closed = dtm(dp, "closed.tif", 30, 40, 20, 30);
    run_err(
        &mut route(&closed, &out, "5,3", "6,36"),
        "cannot be reached",
    );
    assert!(!out.exists(), "a refused route wrote {out:?}");
    let open = dtm(dp, "open.tif", 30, 40, 20, 0);
    run_err(&mut route(&open, &out, "5,3", "6,60"), "outside");
    run_err(&mut route(&open, &out, "5,3", "60,6"), "open.tif");
    run_err(
        bin()
            .args(["route", "--dem"])
            .arg(&open)
            .args(["--start", "0,0", "--goal", "137.37,-4.66", "--out"])
            .arg(&out),
        "outside the map",
    );
    // A start on the wall (steep) with no snapping.
    run_err(
        route(&closed, &out, "5,19", "6,36").args(["--snap", "0"]),
        "steeper than the limit",
    );
    // Nodata start.
    let hole = dp.join("hole.tif");
    let mut data = vec![-4450.0f32; 30 * 40];
    for r in 0..6 {
        for c in 0..6 {
            data[r * 40 + c] = f32::NAN;
        }
    }
    write_geotiff(&hole, &grid(30, 40), &data).unwrap();
    run_err(&mut route(&hole, &out, "2,2", "20,30"), "nodata");
    // No CRS; another body.
    let nocrs = dp.join("nocrs.tif");
    let drv = gdal::DriverManager::get_driver_by_name("GTiff").unwrap();
    let mut ds = drv
        .create_with_band_type::<f32, _>(&nocrs, 8, 8, 1)
        .unwrap();
    ds.set_geo_transform(&[0.0, 1.0, 0.0, 0.0, 0.0, -1.0])
        .unwrap();
    drop(ds);
    run_err(
        &mut route(&nocrs, &out, "1,1", "5,5"),
        "nocrs.tif: has no coordinate reference system",
    );
    let earth = dp.join("earth.tif");
    let mut g = grid(20, 20);
    g.wkt = gdal::spatial_ref::SpatialRef::from_epsg(32633)
        .unwrap()
        .to_wkt()
        .unwrap();
    write_geotiff(&earth, &g, &[0.0; 400]).unwrap();
    run_err(&mut route(&earth, &out, "1,1", "5,5"), "not Mars");
    // Truncated GeoTIFF.
    let b = std::fs::read(&open).unwrap();
    let cut = dp.join("cut.tif");
    std::fs::write(&cut, &b[..b.len() / 3]).unwrap();
    run_err(&mut route(&cut, &out, "1,1", "5,5"), "cut.tif");
    // An image that does not cover the DTM.
    let img = dp.join("small_image.tif");
    write_geotiff(&img, &grid(10, 10), &[0.5; 100]).unwrap();
    run_err(
        route(&open, &out, "5,3", "6,36").arg("--image").arg(&img),
        "small_image.tif: the image's grid does not cover",
    );
    assert!(!out.exists());
}
