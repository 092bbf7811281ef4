//! Terrain generator: determinism, sane statistics, valid expert paths.

use svin_core::model::MapChannel;
use svin_worlds::gridworld::item_rng;
use svin_worlds::planner::CostGrid;
use svin_worlds::terrain::*;

fn params() -> TerrainDatasetParams {
    TerrainDatasetParams {
        tiles: 24,
        demos_per_tile: 3,
        ..Default::default()
    }
}

#[test]
fn tiles_are_deterministic_per_index() {
    let p = params();
    let (a, da, _) = generate_tile(&p, 11, 3);
    let (b, db, _) = generate_tile(&p, 11, 3);
    let (c, _, _) = generate_tile(&p, 11, 4);
    assert_eq!(a, b);
    assert_eq!(da, db);
    assert_ne!(a.layers, c.layers);
}

#[test]
fn batch_statistics_are_sane() {
    let p = params();
    let mut counts = [0usize; 4];
    let (mut impassable, mut cells) = (0usize, 0usize);
    for i in 0..p.tiles as u64 {
        let (map, demos, world) = generate_tile(&p, 5, i);
        let n = p.size * p.size;
        assert_eq!(map.layers.len(), 2 * n);
        let (img, elev) = map.layers.split_at(n);
        assert!(
            img.iter().all(|v| (0.0..=1.0).contains(v)),
            "image outside [0, 1]"
        );
        let spread =
            img.iter().cloned().fold(0f32, f32::max) - img.iter().cloned().fold(1f32, f32::min);
        assert!(spread > 0.3, "tile {i}: flat image");
        let mean = elev.iter().sum::<f32>() / n as f32;
        assert!(
            mean.abs() < 0.01,
            "elevation not relative to the tile mean: {mean}"
        );
        assert!(elev.iter().all(|v| v.is_finite() && v.abs() < 10.0));
        for c in &world.class {
            counts[*c as usize] += 1;
        }
        impassable += map.cost.iter().filter(|c| c.is_infinite()).count();
        cells += n;
        assert!(
            map.cost.iter().all(|&c| c >= 1.0),
            "costs are >= 1 (firm flat ground)"
        );
        assert_eq!(demos.len(), p.demos_per_tile);
        for d in &demos {
            let (s, g) = (d.path[0], d.goal);
            let far = (s.0.abs_diff(g.0)).max(s.1.abs_diff(g.1)) as f64;
            assert!(
                far >= p.size as f64 * p.min_dist_fraction - 0.5,
                "start and goal too close"
            );
            let grid = CostGrid::new(&map.cost, p.size, p.size, &p.step_weights);
            let ctg = grid.cost_to_go((g.0 as usize, g.1 as usize));
            let want = ctg[s.0 as usize * p.size + s.1 as usize];
            let got = grid.path_cost(&d.path_usize());
            assert!(
                (got - want).abs() <= 1e-9 * want,
                "not minimum-time: {got} vs {want}"
            );
        }
    }
    let share = impassable as f64 / cells as f64;
    assert!((0.01..=0.35).contains(&share), "impassable share {share}");
    for (k, &c) in counts.iter().enumerate() {
        assert!(
            c as f64 / cells as f64 > 0.02,
            "class {k} nearly absent: {counts:?}"
        );
    }
}

#[test]
fn large_world_and_tile_cut() {
    let mut rng = item_rng(3, 0);
    let w = generate_world(256, 256, &TerrainParams::default(), &mut rng);
    assert_eq!(w.image.len(), 256 * 256);
    assert!(w.cost.iter().any(|c| c.is_infinite()));
    let chans = [MapChannel::OrbitalImage, MapChannel::Elevation];
    let m = tile_map(&w, 100, 37, 64, &chans);
    assert_eq!(m.layers.len(), 2 * 64 * 64);
    assert_eq!(m.layers[5 * 64 + 9], w.image[(105) * 256 + 46]);
    assert_eq!(m.cost[63 * 64 + 63], w.cost[163 * 256 + 100]);
    let only_img = tile_layers(&w, 0, 0, 10, 20, &[MapChannel::OrbitalImage]);
    assert_eq!(only_img.len(), 200);
}

#[test]
fn cost_thresholds() {
    let p = TerrainParams::default();
    assert!(traversal_cost(TerrainClass::SmoothRegolith, 0.0, 30.0, &p).is_infinite());
    assert!(traversal_cost(TerrainClass::SandRipples, 0.0, 16.0, &p).is_infinite());
    assert!(traversal_cost(TerrainClass::Bedrock, 0.3, 0.0, &p).is_infinite());
    let flat = traversal_cost(TerrainClass::SmoothRegolith, 0.0, 0.0, &p);
    assert_eq!(flat, 1.0);
    assert!(traversal_cost(TerrainClass::SandRipples, 0.0, 0.0, &p) > flat);
    assert!(traversal_cost(TerrainClass::SmoothRegolith, 0.0, 10.0, &p) > flat);
    assert!(
        traversal_cost(TerrainClass::RockyGround, 0.2, 0.0, &p)
            > traversal_cost(TerrainClass::RockyGround, 0.1, 0.0, &p)
    );
}

/// A noisy expert's demonstrations: same tiles as the exact expert's (the
/// noise is drawn after the world), deterministic, connected paths that never
/// cross impassable ground, and mostly dearer than the true optimum.
#[test]
fn noisy_expert_demos_are_near_optimal_paths() {
    let exact = params();
    let noisy = TerrainDatasetParams {
        expert_noise: ExpertNoise {
            sigma: 0.5,
            scale: 8.0,
        },
        ..params()
    };
    let (mut not_optimal, mut demos_seen) = (0usize, 0usize);
    for i in 0..8u64 {
        let (m0, d0, _) = generate_tile(&exact, 5, i);
        let (m1, d1, _) = generate_tile(&noisy, 5, i);
        assert_eq!(m0, m1, "the noise must not change the tile");
        assert_eq!(d1, generate_tile(&noisy, 5, i).1, "deterministic");
        let grid = CostGrid::new(&m1.cost, noisy.size, noisy.size, &noisy.step_weights);
        for d in &d1 {
            demos_seen += 1;
            let path = d.path_usize();
            assert!(
                path.windows(2)
                    .all(|p| { p[0].0.abs_diff(p[1].0) <= 1 && p[0].1.abs_diff(p[1].1) <= 1 }),
                "path not connected"
            );
            assert_eq!(
                *path.last().unwrap(),
                (d.goal.0 as usize, d.goal.1 as usize)
            );
            let got = grid.path_cost(&path);
            assert!(got.is_finite(), "noisy expert crossed impassable ground");
            let ctg = grid.cost_to_go((d.goal.0 as usize, d.goal.1 as usize));
            let best = ctg[path[0].0 * noisy.size + path[0].1];
            assert!(got >= best * (1.0 - 1e-9));
            not_optimal += (got > best * (1.0 + 1e-6)) as usize;
        }
        // The first demo's goal is drawn before any noise seed, so it is the exact
        // expert's.
        assert_eq!(d0[0].goal, d1[0].goal);
    }
    assert!(
        not_optimal * 2 > demos_seen,
        "sigma 0.5 should make most demonstrations costlier than the optimum: {not_optimal} of {demos_seen}"
    );
    // The perceived cost keeps walls and stays within exp(+-sigma) of the
    // true one (the noise field is about -1..1).
    let seen = noisy
        .expert_noise
        .perceived(&[1.0, f32::INFINITY, 2.0], 3, 9);
    assert!(seen[1].is_infinite() && seen[0] > 0.0 && seen[2] > 0.0);
    let flat = noisy.expert_noise.perceived(&[1.0; 256], 16, 9);
    assert!(flat.iter().all(|&c| (0.55..1.82).contains(&c)), "{flat:?}");
    assert!(flat.iter().any(|&c| c < 0.9) && flat.iter().any(|&c| c > 1.1));
}
