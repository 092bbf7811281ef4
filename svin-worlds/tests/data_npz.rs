//! VIN `.npz` import: a small file in VIN's layout, written with
//! ndarray-npy's NpzWriter, imports into the expected maps and paths.

use ndarray::{Array2, Array4};
use ndarray_npy::NpzWriter;
use svin_worlds::planner::CostGrid;
use svin_worlds::vin::{import_npz, ours_to_vin, VIN_TO_OURS};
use svin_worlds::DEFAULT_STEP_WEIGHTS;

const N: usize = 8;

/// An 8x8 domain (1 = obstacle) with a border and a wall.
fn obstacles(variant: usize) -> Vec<f32> {
    let mut o = vec![0f32; N * N];
    for k in 0..N {
        o[k] = 1.0;
        o[(N - 1) * N + k] = 1.0;
        o[k * N] = 1.0;
        o[k * N + N - 1] = 1.0;
    }
    for r in 2..5 {
        o[r * N + 3 + variant] = 1.0;
    }
    o
}

struct Traj {
    obs: Vec<f32>,
    goal: (usize, usize),
    path: Vec<(usize, usize)>,
}

fn trajs() -> Vec<Traj> {
    let mut out = Vec::new();
    for (variant, goal, starts) in [
        (0, (1, 6), vec![(6, 1), (5, 2)]),
        (0, (6, 6), vec![(1, 1)]),
        (1, (3, 2), vec![(2, 6), (6, 6)]),
    ] {
        let obs = obstacles(variant);
        let cost: Vec<f32> = obs
            .iter()
            .map(|&o| if o > 0.5 { f32::INFINITY } else { 1.0 })
            .collect();
        let grid = CostGrid::new(&cost, N, N, &DEFAULT_STEP_WEIGHTS);
        let ctg = grid.cost_to_go(goal);
        for s in starts {
            let path = grid.expert_path(&ctg, s).unwrap();
            out.push(Traj {
                obs: obs.clone(),
                goal,
                path,
            });
        }
    }
    out
}

/// VIN arrays (X, S1, S2, labels) for some trajectories.
fn vin_arrays(ts: &[Traj]) -> (Array4<f32>, Array2<i64>, Array2<i64>, Array2<i64>) {
    let mut x = Vec::new();
    let (mut s1, mut s2, mut lab) = (Vec::new(), Vec::new(), Vec::new());
    for t in ts {
        for w in t.path.windows(2) {
            x.extend_from_slice(&t.obs);
            let mut g = vec![0f32; N * N];
            g[t.goal.0 * N + t.goal.1] = 10.0;
            x.extend_from_slice(&g);
            s1.push(w[0].0 as i64);
            s2.push(w[0].1 as i64);
            let ours = svin_worlds::action_between(
                (w[0].0 as u16, w[0].1 as u16),
                (w[1].0 as u16, w[1].1 as u16),
            )
            .unwrap();
            lab.push(ours_to_vin(ours).unwrap() as i64);
        }
    }
    let m = s1.len();
    (
        Array4::from_shape_vec((m, 2, N, N), x).unwrap(),
        Array2::from_shape_vec((m, 1), s1).unwrap(),
        Array2::from_shape_vec((m, 1), s2).unwrap(),
        Array2::from_shape_vec((m, 1), lab).unwrap(),
    )
}

fn write_npz(path: &std::path::Path, train: &[Traj], test: &[Traj], compressed: bool) {
    write_arrays(path, vin_arrays(train), vin_arrays(test), compressed);
}

type Arrays = (Array4<f32>, Array2<i64>, Array2<i64>, Array2<i64>);

fn write_arrays(path: &std::path::Path, train: Arrays, test: Arrays, compressed: bool) {
    let f = std::fs::File::create(path).unwrap();
    let mut npz = if compressed {
        NpzWriter::new_compressed(f)
    } else {
        NpzWriter::new(f)
    };
    let (a, b, c, d) = train;
    let (e, f2, g, h) = test;
    npz.add_array("arr_0", &a).unwrap();
    npz.add_array("arr_1", &b).unwrap();
    npz.add_array("arr_2", &c).unwrap();
    npz.add_array("arr_3", &d).unwrap();
    npz.add_array("arr_4", &e).unwrap();
    npz.add_array("arr_5", &f2).unwrap();
    npz.add_array("arr_6", &g).unwrap();
    npz.add_array("arr_7", &h).unwrap();
    npz.finish().unwrap();
}

#[test]
fn action_mapping_is_a_bijection_onto_moves() {
    // VIN order N, S, E, W, NE, NW, SE, SW.
    let vin_moves = [
        (-1, 0),
        (1, 0),
        (0, 1),
        (0, -1),
        (-1, 1),
        (-1, -1),
        (1, 1),
        (1, -1),
    ];
    for (v, &(dr, dc)) in vin_moves.iter().enumerate() {
        let ours = VIN_TO_OURS[v];
        assert_eq!(svin_core::ACTIONS[ours], (dr, dc), "VIN action {v}");
        assert_eq!(ours_to_vin(ours), Some(v));
    }
    assert_eq!(ours_to_vin(0), None);
}

#[test]
fn imports_vin_layout() {
    let dir = tempfile::tempdir().unwrap();
    let ts = trajs();
    let (train, test) = ts.split_at(3);
    for compressed in [false, true] {
        let path = dir.path().join(format!("vin{compressed}.npz"));
        write_npz(&path, train, test, compressed);
        let ds = import_npz(&path).unwrap();
        assert_eq!((ds.meta.height, ds.meta.width), (N, N));
        // Train: two domains with the same obstacles share one map; test: one map.
        assert_eq!(ds.maps.len(), 2);
        assert_eq!(ds.train.len(), 3);
        assert_eq!(ds.test.len(), 2);
        for (d, t) in ds.train.iter().chain(&ds.test).zip(ts.iter()) {
            let want: Vec<(u16, u16)> = t.path.iter().map(|&(r, c)| (r as u16, c as u16)).collect();
            assert_eq!(d.path, want);
            assert_eq!(d.goal, (t.goal.0 as u16, t.goal.1 as u16));
            let m = &ds.maps[d.map];
            assert_eq!(m.layers, t.obs);
            for (l, c) in m.layers.iter().zip(&m.cost) {
                assert_eq!(*c, if *l > 0.5 { f32::INFINITY } else { 1.0 });
            }
        }
        assert!(ds.train.iter().all(|d| d.map == 0));
        assert!(ds.test.iter().all(|d| d.map == 1));
        // The same file loads through the generic dataset loader.
        assert_eq!(svin_worlds::dataset_file::load_dataset(&path).unwrap(), ds);
    }
}

#[test]
fn shuffled_or_broken_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ts = trajs();
    // Entries shuffled out of trajectory order: states no longer chain.
    let (x, mut s1, mut s2, mut lab) = vin_arrays(&ts[..1]);
    for a in [&mut s1, &mut s2, &mut lab] {
        let (p, q) = (a[[0, 0]], a[[1, 0]]);
        a[[0, 0]] = q;
        a[[1, 0]] = p;
    }
    let path = dir.path().join("bad.npz");
    write_arrays(&path, (x, s1, s2, lab), vin_arrays(&ts[3..]), false);
    let msg = format!("{:#}", import_npz(&path).unwrap_err());
    assert!(msg.contains("bad.npz") && msg.contains("entry"), "{msg}");

    // A label outside VIN's 8 actions.
    let (x, s1, s2, mut lab) = vin_arrays(&ts[..1]);
    lab[[0, 0]] = 8;
    write_arrays(&path, (x, s1, s2, lab), vin_arrays(&ts[3..]), false);
    let msg = format!("{:#}", import_npz(&path).unwrap_err());
    assert!(msg.contains("label 8"), "{msg}");

    let path = dir.path().join("notnpz.npz");
    std::fs::write(&path, b"hello").unwrap();
    let msg = format!("{:#}", import_npz(&path).unwrap_err());
    assert!(msg.contains("notnpz.npz"), "{msg}");
}

#[test]
fn npy_maps_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.npy");
    let v: Vec<f32> = (0..12).map(|i| i as f32 * 0.5).collect();
    svin_worlds::npy::write_map_f32(&p, 3, 4, &v).unwrap();
    assert_eq!(svin_worlds::npy::read_map(&p).unwrap(), (3, 4, v.clone()));
    // float64 input is read too.
    let a = Array2::from_shape_vec((2, 2), vec![1.0f64, 2.0, 3.0, f64::NAN]).unwrap();
    let p64 = dir.path().join("d.npy");
    ndarray_npy::write_npy(&p64, &a).unwrap();
    let msg = svin_worlds::npy::read_map(&p64).unwrap_err().to_string();
    assert!(
        msg.contains("d.npy") && msg.contains("row 1, col 1"),
        "{msg}"
    );
    let pol = dir.path().join("p.npy");
    svin_worlds::npy::write_map_u8(&pol, 1, 3, &[0, 4, 8]).unwrap();
    assert_eq!(
        svin_worlds::npy::read_map(&pol).unwrap().2,
        vec![0.0, 4.0, 8.0]
    );
}

#[test]
fn export_then_import_gives_the_same_paths() {
    let p = svin_worlds::gridworld::GridParams {
        maps: 5,
        demos_per_map: 8,
        size: 16,
        ..Default::default()
    };
    let ds = svin_worlds::gridworld::generate(&p, 4, &|| {});
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ours.npz");
    svin_worlds::vin::export_npz(&ds, &path).unwrap();
    let back = import_npz(&path).unwrap();
    let paths = |d: &[svin_worlds::Demo]| {
        d.iter()
            .map(|d| (d.goal, d.path.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(paths(&back.train), paths(&ds.train));
    assert_eq!(paths(&back.test), paths(&ds.test));
    for (a, b) in back.train.iter().zip(&ds.train) {
        assert_eq!(back.maps[a.map], ds.maps[b.map]);
    }
}
