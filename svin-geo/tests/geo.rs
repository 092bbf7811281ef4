//! svin-geo on its own fixtures: GeoTIFF and PDS3 reading, nodata, CRS round
//! trips on projected and geographic maps, the body check, resampling,
//! coverage, and the GeoJSON/CSV writers; each bad input's error names the file.

mod fixtures;

use fixtures::*;
use svin_geo::*;

#[test]
fn geotiff_round_trip_keeps_grid_values_and_nodata() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("dtm.tif");
    let g = mars_grid(7, 9, 1.0, 8_142_406.0, -276_455.0);
    geotiff(&p, &g, |r, c| {
        if (r, c) == (3, 4) {
            f32::NAN
        } else {
            -4450.0 + r as f32 + 0.5 * c as f32
        }
    });
    let r = read_raster(&p).unwrap();
    assert!(r.grid.same_cells(&g) && r.grid.width == 9 && r.grid.height == 7);
    assert_eq!(r.nodata_count(), 1);
    assert!(r.data[3 * 9 + 4].is_nan());
    assert_eq!(r.data[2 * 9 + 6], -4450.0 + 2.0 + 3.0);
    assert!(!d.path().read_dir().unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains("tmp")));
}

#[test]
fn projected_cell_lonlat_cell_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("dtm.tif");
    let g = mars_grid(20, 30, 1.0, 8_142_406.0, -276_455.0);
    geotiff(&p, &g, |_, _| 0.0);
    let r = read_raster(&p).unwrap();
    let f = MapFrame::new(&r.grid, &p).unwrap();
    f.check_body(&Body::mars()).unwrap();
    assert_eq!(f.cell_size_m(), (1.0, 1.0));
    for (row, col) in [(0, 0), (7, 11), (19, 29)] {
        let (lon, lat) = f.cell_to_lonlat(row, col).unwrap();
        let (x, y) = r.grid.cell_center(row, col);
        // Equidistant cylindrical, standard parallel 0: easting = R * lon (radians).
        assert!((lon.to_radians() * R - x).abs() < 1e-6 && (lat.to_radians() * R - y).abs() < 1e-6);
        assert_eq!(f.lonlat_to_cell(lon, lat).unwrap(), Some((row, col)));
    }
    assert_eq!(f.lonlat_to_cell(0.0, 0.0).unwrap(), None);
}

#[test]
fn geographic_cell_lonlat_cell_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("geo.tif");
    let step = 1.0 / (R * std::f64::consts::PI / 180.0); // 1 m of latitude, in degrees
    let g = Grid {
        width: 12,
        height: 10,
        geotransform: [137.36, step, 0.0, -4.66, 0.0, -step],
        wkt: mars_geographic_wkt(),
    };
    geotiff(&p, &g, |_, _| 1.0);
    let r = read_raster(&p).unwrap();
    let f = MapFrame::new(&r.grid, &p).unwrap();
    let (cx, cy) = f.cell_size_m();
    assert!(
        (cy - 1.0).abs() < 1e-9 && (cx - 4.66f64.to_radians().cos()).abs() < 1e-4,
        "{cx} {cy}"
    );
    let (lon, lat) = f.cell_to_lonlat(4, 5).unwrap();
    assert!(
        (lon - (137.36 + 5.5 * step)).abs() < 1e-12 && (lat - (-4.66 - 4.5 * step)).abs() < 1e-12
    );
    assert_eq!(f.lonlat_to_cell(lon, lat).unwrap(), Some((4, 5)));
}

#[test]
fn pds3_img_dtm_reads_with_its_projection_and_nodata() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("DTEEC_TEST.IMG");
    let (h, w) = (6, 8);
    let mut data: Vec<f32> = (0..h * w).map(|i| -4400.0 - i as f32).collect();
    data[10] = -32767.0;
    pds3_dtm(&p, h, w, 2.0, &data, -32767.0);
    let r = read_raster(&p).unwrap();
    assert_eq!((r.grid.height, r.grid.width), (h, w));
    assert_eq!(
        (r.grid.geotransform[1], r.grid.geotransform[5]),
        (2.0, -2.0)
    );
    assert!(r.data[10].is_nan() && r.nodata_count() == 1);
    assert_eq!(r.data[11], -4411.0);
    let f = MapFrame::new(&r.grid, &p).unwrap();
    assert!((f.radius_m() - R).abs() < 1.0);
    assert_eq!(f.cell_size_m(), (2.0, 2.0));
    let (lon, lat) = f.cell_to_lonlat(2, 3).unwrap();
    assert_eq!(f.lonlat_to_cell(lon, lat).unwrap(), Some((2, 3)));
}

#[test]
fn bad_files_are_refused_naming_them() {
    let d = tempfile::tempdir().unwrap();
    let no_crs = d.path().join("nocrs.tif");
    geotiff_without_crs(&no_crs, 4, 4);
    let e = read_raster(&no_crs).unwrap_err();
    assert!(
        matches!(e, GeoError::NoCrs { .. }) && e.to_string().contains("nocrs.tif"),
        "{e}"
    );

    let good = d.path().join("good.tif");
    geotiff(&good, &mars_grid(64, 64, 1.0, 0.0, 0.0), |r, c| {
        (r * c) as f32
    });
    let bytes = std::fs::read(&good).unwrap();
    let cut = d.path().join("cut.tif");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = read_raster(&cut).unwrap_err();
    assert!(
        matches!(e, GeoError::Unreadable { .. }) && e.to_string().contains("cut.tif"),
        "{e}"
    );
    let junk = d.path().join("junk.tif");
    std::fs::write(&junk, b"II*\0 not really a tiff").unwrap();
    assert!(read_raster(&junk)
        .unwrap_err()
        .to_string()
        .contains("junk.tif"));
    let e = read_raster(&d.path().join("missing.tif")).unwrap_err();
    assert!(e.to_string().contains("missing.tif") && !e.to_string().contains('\n'));

    let earth = d.path().join("earth.tif");
    let wgs84 = gdal::spatial_ref::SpatialRef::from_epsg(4326)
        .unwrap()
        .to_wkt()
        .unwrap();
    geotiff(
        &earth,
        &Grid {
            width: 4,
            height: 4,
            geotransform: [10.0, 1e-4, 0.0, 45.0, 0.0, -1e-4],
            wkt: wgs84,
        },
        |_, _| 0.0,
    );
    let r = read_raster(&earth).unwrap();
    let e = MapFrame::new(&r.grid, &earth)
        .unwrap()
        .check_body(&Body::mars())
        .unwrap_err();
    assert!(
        matches!(e, GeoError::WrongBody { .. })
            && e.to_string().contains("earth.tif")
            && e.to_string().contains("Mars"),
        "{e}"
    );
}

#[test]
fn resampling_halves_cells_and_keeps_a_plane() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("coarse.tif");
    let g = mars_grid(10, 12, 2.0, 1000.0, -500.0);
    geotiff(&p, &g, |r, c| 3.0 * c as f32 - 2.0 * r as f32);
    let src = read_raster(&p).unwrap();
    let fine = resample(&src, (1.0, 1.0)).unwrap();
    assert_eq!((fine.grid.height, fine.grid.width), (20, 24));
    assert_eq!(fine.grid.geotransform[0], 1000.0);
    // Bilinear on a plane is exact inside: value at a fine cell centre, in coarse cells.
    for (r, c) in [(5, 7), (10, 11), (14, 18)] {
        let (x, y) = fine.grid.cell_center(r, c);
        let (cc, rr) = ((x - 1000.0) / 2.0 - 0.5, (-500.0 - y) / 2.0 - 0.5);
        let want = 3.0 * cc - 2.0 * rr;
        assert!(
            (fine.data[r * 24 + c] as f64 - want).abs() < 1e-3,
            "{r},{c}: {} vs {want}",
            fine.data[r * 24 + c]
        );
    }
    assert!(covers(&src, &fine.grid).unwrap());
    let shifted = mars_grid(20, 24, 1.0, 1010.0, -500.0);
    assert!(!covers(&src, &shifted).unwrap());
    let onto = warp_onto(&src, &shifted).unwrap();
    assert!(onto.data[23].is_nan(), "cells off the source are nodata");
}

#[test]
fn route_geojson_and_csv() {
    let d = tempfile::tempdir().unwrap();
    let pts: Vec<Waypoint> = (0..3)
        .map(|i| Waypoint {
            lon: 137.0 + i as f64 * 1e-5,
            lat: -4.6,
            easting: 8e6 + i as f64,
            northing: -2.7e5,
            elevation_m: -4450.0 + i as f64,
            distance_m: i as f64,
        })
        .collect();
    let mut props = serde_json::Map::new();
    props.insert("length_m".into(), 2.0.into());
    let gj = d.path().join("route.geojson");
    write_geojson(&gj, &pts, props).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&gj).unwrap()).unwrap();
    assert_eq!(v["type"], "FeatureCollection");
    let f = &v["features"][0];
    assert_eq!(f["geometry"]["type"], "LineString");
    assert_eq!(f["geometry"]["coordinates"][2][0], 137.00002);
    assert_eq!(f["geometry"]["coordinates"][1][2], -4449.0);
    assert_eq!(f["properties"]["length_m"], 2.0);
    let csv = d.path().join("route.csv");
    write_csv(&csv, &pts).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], CSV_HEADER);
    assert_eq!(lines.len(), 4);
    assert!(
        lines[3].starts_with("137.000020000,-4.600000000,8000002.000,-270000.000,-4448.000,2.000")
    );
}
