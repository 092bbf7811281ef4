//! Grid-world generator: borders, valid and optimal demonstrations, split.

use svin_worlds::gridworld::{generate, GridParams};
use svin_worlds::planner::TieRule;
use svin_worlds::Dataset;

const RULES: [TieRule; 3] = [TieRule::Lowest, TieRule::Random, TieRule::Dijkstra];

fn small_with(ties: TieRule) -> (GridParams, Dataset) {
    let p = GridParams {
        maps: 10,
        demos_per_map: 20,
        ties,
        ..Default::default()
    };
    let ds = generate(&p, 7, &|| {});
    (p, ds)
}

fn small() -> (GridParams, Dataset) {
    small_with(svin_worlds::gridworld::DEFAULT_TIE_RULE)
}

#[test]
fn maps_have_borders_and_consistent_layers() {
    let (p, ds) = small();
    let n = p.size;
    assert_eq!(ds.maps.len(), 10);
    for (i, m) in ds.maps.iter().enumerate() {
        for k in 0..n {
            for &cell in &[k, (n - 1) * n + k, k * n, k * n + n - 1] {
                assert_eq!(m.layers[cell], 1.0, "map {i}: border cell {cell} is free");
                assert!(
                    m.cost[cell].is_infinite(),
                    "map {i}: border cell {cell} passable"
                );
            }
        }
        for (l, c) in m.layers.iter().zip(&m.cost) {
            assert_eq!(*l == 1.0, c.is_infinite());
            assert!(*l == 0.0 || *l == 1.0);
        }
        let obstacles = m.layers.iter().filter(|&&v| v == 1.0).count();
        assert!(obstacles > 4 * (n - 1), "map {i} has no interior obstacles");
    }
    ds.validate().unwrap();
}

#[test]
fn demos_are_free_connected_distinct_and_optimal() {
    for rule in RULES {
        demos_are_optimal_under(rule);
    }
}

fn demos_are_optimal_under(rule: TieRule) {
    let (p, ds) = small_with(rule);
    assert_eq!(ds.train.len() + ds.test.len(), 10 * 20);
    for d in ds.train.iter().chain(&ds.test) {
        let m = &ds.maps[d.map];
        let start = d.path[0];
        assert_ne!(start, d.goal);
        assert!(m.cost[start.0 as usize * p.size + start.1 as usize].is_finite());
        assert!(m.cost[d.goal.0 as usize * p.size + d.goal.1 as usize].is_finite());
        let grid = ds.cost_grid(d.map);
        let ctg = ds.cost_to_go(d);
        let s = ctg[start.0 as usize * p.size + start.1 as usize];
        assert!(s.is_finite(), "start not connected to goal");
        let pc = grid.path_cost(&d.path_usize());
        assert!(
            (pc - s).abs() <= 1e-9 * s.max(1.0),
            "path cost {pc} != cost to go {s}"
        );
        // Every step is optimal, and the goal contributes a stay label.
        let labels = d.labels(p.size);
        assert_eq!(labels.len(), d.path.len());
        assert_eq!(labels.last().unwrap().1, 0);
        for &(cell, a) in &labels[..labels.len() - 1] {
            let (r, c) = (cell as usize / p.size, cell as usize % p.size);
            let set = grid.optimal_actions(&ctg, (r, c));
            assert!(set & (1 << a) != 0, "non-optimal action {a} at ({r}, {c})");
        }
    }
}

#[test]
fn split_is_by_map_90_10() {
    let (_, ds) = small();
    let train_maps: std::collections::BTreeSet<usize> = ds.train.iter().map(|d| d.map).collect();
    let test_maps: std::collections::BTreeSet<usize> = ds.test.iter().map(|d| d.map).collect();
    assert_eq!(train_maps.len(), 9);
    assert_eq!(test_maps.len(), 1);
    assert!(train_maps.is_disjoint(&test_maps));
}

#[test]
fn same_seed_same_maps_other_seed_differs() {
    let p = GridParams {
        maps: 3,
        demos_per_map: 5,
        ..Default::default()
    };
    let a = generate(&p, 1, &|| {});
    let b = generate(&p, 1, &|| {});
    let c = generate(&p, 2, &|| {});
    assert_eq!(a, b);
    assert_ne!(a.maps, c.maps);
}

#[test]
fn tie_rules_share_maps_and_endpoints_and_differ_only_on_ties() {
    let (_, lowest) = small_with(TieRule::Lowest);
    for rule in [TieRule::Random, TieRule::Dijkstra] {
        let (_, other) = small_with(rule);
        assert_eq!(lowest.maps, other.maps, "{rule:?}: maps differ");
        let pairs = |d: &Dataset| -> Vec<_> {
            d.train
                .iter()
                .chain(&d.test)
                .map(|d| (d.map, d.goal, d.path[0]))
                .collect()
        };
        assert_eq!(pairs(&lowest), pairs(&other), "{rule:?}: endpoints differ");
        let differ = lowest
            .train
            .iter()
            .zip(&other.train)
            .filter(|(a, b)| a.path != b.path)
            .count();
        assert!(
            differ > lowest.train.len() / 4,
            "{rule:?}: {differ} paths differ"
        );
    }
    // The lowest-index rule is the planner's own expert path.
    for d in &lowest.train {
        let ctg = lowest.cost_to_go(d);
        let (r, c) = (d.path[0].0 as usize, d.path[0].1 as usize);
        let want = lowest.cost_grid(d.map).expert_path(&ctg, (r, c)).unwrap();
        assert_eq!(d.path_usize(), want);
    }
}
