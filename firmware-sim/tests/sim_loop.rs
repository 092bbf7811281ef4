//! Replanning simulator: safety, tile goal rule, local-planner optimality,
//! determinism and load errors. Uses a tiny hand-set model (16x16 tiles) so that it runs
//! fast in debug builds and does not depend on shipped weights.

use clap::Parser;
use firmware_sim::sim::backend::{Arith, Source};
use firmware_sim::sim::local::{self, Window};
use firmware_sim::sim::tile::{tile_goal, Tile};
use firmware_sim::sim::traverse::LoopConfig;
use firmware_sim::sim::{self, methods, MethodSpec, SimSetup, STEP_WEIGHTS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use svin_core::model::{Activation, MapChannel, UpdateRule};
use svin_core::ACTIONS;
use svin_nn::model::{FloatLayer, FloatModel};
use svin_testkit::synthetic_model;

/// The float twin of [`synthetic_model`]: `R = (6/127 * 10) * image + 10 * goal - 1.5`, the
/// ground model of the long-range method in these tests.
fn synthetic_float(grid: usize, k: usize) -> FloatModel {
    FloatModel {
        grid_height: grid,
        grid_width: grid,
        map_channels: vec![MapChannel::OrbitalImage],
        gamma: 0.98,
        iterations: k,
        beta: 1.0,
        step_weights: STEP_WEIGHTS,
        update: UpdateRule::Soft,
        units: None,
        layers: vec![FloatLayer {
            in_channels: 2,
            out_channels: 1,
            kernel: 1,
            activation: Activation::Identity,
            weights: vec![60.0 / 127.0, 10.0],
            biases: vec![-1.5],
        }],
    }
}

fn setup(seed: u64, scenarios: usize) -> SimSetup {
    let bytes = synthetic_model(16, 24);
    let global = methods::svin_q16_global(
        &bytes,
        "synthetic",
        synthetic_float(16, 24),
        "synthetic float",
    )
    .unwrap();
    SimSetup {
        methods: vec![
            global,
            MethodSpec {
                name: "svin_q16".into(),
                description: "synthetic".into(),
                source: Some(Source::core(bytes.clone(), Arith::Q16, "synthetic").unwrap()),
                ground: None,
                model: Some("synthetic".into()),
                ground_model: None,
            },
            MethodSpec {
                name: "svin_f32".into(),
                description: "synthetic".into(),
                source: Some(Source::core(bytes, Arith::F32, "synthetic").unwrap()),
                ground: None,
                model: Some("synthetic".into()),
                ground_model: None,
            },
            MethodSpec {
                name: "straight_line".into(),
                description: "baseline".into(),
                source: None,
                ground: None,
                model: None,
                ground_model: None,
            },
        ],
        scenarios,
        seed,
        size: 64,
        min_dist_fraction: 0.6,
        loop_cfg: LoopConfig {
            sensor_radius: 5,
            drive_steps: 3,
            max_steps_factor: 4.0,
            stall_cells: 60,
            revisit_penalty: 2.0,
            safe_slope_deg: 15.0,
            step_weights: STEP_WEIGHTS,
        },
        png_dir: None,
        progress: false,
    }
}

#[test]
fn no_hazard_entries_across_seeded_scenarios() {
    let (summary, scenarios, traverses) = sim::simulate(&setup(11, 5)).unwrap();
    let mut impassable_worlds = 0;
    for (scn, row) in scenarios.iter().zip(&traverses) {
        let w = scn.world.width;
        if scn.world.cost.iter().any(|c| !c.is_finite()) {
            impassable_worlds += 1;
        }
        for r in row {
            assert_eq!(r.path.first(), Some(&scn.start));
            for p in r.path.windows(2) {
                let d = (
                    p[1].0 as isize - p[0].0 as isize,
                    p[1].1 as isize - p[0].1 as isize,
                );
                assert!(
                    ACTIONS[1..]
                        .iter()
                        .any(|&(a, b)| (a as isize, b as isize) == d),
                    "scenario {}: {:?} -> {:?} is not one move",
                    scn.index,
                    p[0],
                    p[1]
                );
            }
            for &(row_, col) in &r.path {
                assert!(
                    scn.world.cost[row_ * w + col].is_finite(),
                    "scenario {}: rover entered impassable cell ({row_}, {col})",
                    scn.index
                );
            }
            assert_eq!(r.hazard_entries, 0);
            if r.success {
                assert_eq!(r.path.last(), Some(&scn.goal));
                assert!(r.cost + 1e-9 >= scn.expert_cost(), "cheaper than optimal?");
            }
        }
    }
    assert!(
        impassable_worlds >= 3,
        "the worlds must contain hazards for this test to mean anything"
    );
    for m in summary.methods.values() {
        assert_eq!(m.hazard_entries, 0);
    }
    // The loop must actually get somewhere on these small worlds.
    assert!(
        summary.methods["svin_q16"].successes >= 3,
        "{}",
        sim::table(&summary)
    );
    // The long-range method plans on the same tiles, toward the ground map's border values.
    assert!(
        summary.methods["svin_q16_global"].successes >= 3,
        "{}",
        sim::table(&summary)
    );
}

#[test]
fn determinism_same_seed_same_summary() {
    let strip = |s: &sim::Summary| {
        let mut v = serde_json::to_value(s).unwrap();
        v.as_object_mut().unwrap().remove("wall_seconds");
        for m in v["methods"].as_object_mut().unwrap().values_mut() {
            m.as_object_mut().unwrap().remove("timing");
        }
        v
    };
    let a = sim::simulate(&setup(5, 3)).unwrap().0;
    // The table and the summary name each row's model file.
    let table = sim::table(&a);
    let row = |name: &str| {
        table
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} row: {table}"))
            .to_string()
    };
    assert!(
        table.lines().next().unwrap().ends_with("  model"),
        "{table}"
    );
    assert!(row("svin_q16").ends_with("  synthetic"), "{table}");
    assert!(
        row("svin_q16_global").ends_with("  synthetic + synthetic float"),
        "{table}"
    );
    assert!(row("straight_line").ends_with("  -"), "{table}");
    let js = serde_json::to_value(&a).unwrap();
    assert_eq!(js["methods"]["svin_q16"]["model"], "synthetic");
    assert_eq!(
        js["methods"]["svin_q16_global"]["ground_model"],
        "synthetic float"
    );
    assert!(js["methods"]["straight_line"]["model"].is_null());
    let b = sim::simulate(&setup(5, 3)).unwrap().0;
    assert_eq!(strip(&a), strip(&b));
    let c = sim::simulate(&setup(6, 3)).unwrap().0;
    assert_ne!(strip(&a)["per_scenario"], strip(&c)["per_scenario"]);
}

#[test]
fn tile_around_is_clamped_and_contains_rover() {
    for &(r, c) in &[(0, 0), (5, 250), (128, 128), (255, 255), (31, 32)] {
        let t = Tile::around((r, c), 64, 64, 256, 256);
        assert!(t.contains((r, c)));
        assert!(t.row0 + 64 <= 256 && t.col0 + 64 <= 256);
    }
    let t = Tile::around((128, 100), 64, 64, 256, 256);
    assert_eq!((t.row0, t.col0), (96, 68));
    assert_eq!(t.local((128, 100)), (32, 32));
}

#[test]
fn tile_goal_on_the_line_to_the_goal() {
    let (h, w) = (200, 200);
    let flat = vec![0.0f32; h * w];
    let t = Tile {
        row0: 50,
        col0: 60,
        h: 64,
        w: 64,
    };
    // The rover at the tile's centre, local (32, 32).
    let centre = (82, 92);
    // Inside: the goal itself.
    assert_eq!(tile_goal(&t, centre, (70, 90), &flat, w, 15.0), (20, 30));
    // Outside: where the line from the rover to the goal leaves the tile. East, 12 rows up
    // over 98 columns: the right column (31 columns on), 31 * 12 / 98 = 3.8 rows up.
    assert_eq!(tile_goal(&t, centre, (70, 190), &flat, w, 15.0), (28, 63));
    // The nearest tile cell to these goals would be a corner ((0, 0), (63, 20)...): the
    // line keeps the direction instead.
    assert_eq!(tile_goal(&t, centre, (0, 0), &flat, w, 15.0), (3, 0));
    assert_eq!(tile_goal(&t, centre, (199, 80), &flat, w, 15.0), (63, 29));
    assert_eq!(tile_goal(&t, centre, (10, 199), &flat, w, 15.0), (11, 63));
    // Straight along an axis, and exactly through a corner.
    assert_eq!(tile_goal(&t, centre, (82, 0), &flat, w, 15.0), (32, 0));
    assert_eq!(tile_goal(&t, centre, (199, 92), &flat, w, 15.0), (63, 32));
    assert_eq!(tile_goal(&t, centre, (18, 154), &flat, w, 15.0), (0, 63));
    // Every exit of an outside goal lies on the border ring and on the line from the rover
    // (off by at most half a cell on the axis it does not leave by), from any rover cell.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..2000 {
        let g = (rng.random_range(0..h), rng.random_range(0..w));
        let rover = (rng.random_range(50..114), rng.random_range(60..124));
        let l = tile_goal(&t, rover, g, &flat, w, 15.0);
        if t.contains(g) {
            assert_eq!(t.world(l), g);
            continue;
        }
        assert!(
            l.0 == 0 || l.1 == 0 || l.0 == 63 || l.1 == 63,
            "{rover:?} -> {g:?}: {l:?}"
        );
        let (rl, gl) = (t.local(rover), (g.0 as i64 - 50, g.1 as i64 - 60));
        let (dr, dc) = (gl.0 - rl.0 as i64, gl.1 - rl.1 as i64);
        let (er, ec) = (l.0 as i64 - rl.0 as i64, l.1 as i64 - rl.1 as i64);
        // Same side of the rover as the goal on both axes, and near the line.
        assert!(er * dr >= 0 && ec * dc >= 0, "{rover:?} -> {g:?}: {l:?}");
        let cross = (er * dc - ec * dr).abs();
        assert!(
            2 * cross <= dr.abs().max(dc.abs()),
            "{rover:?} -> {g:?}: {l:?} is {cross} off the line"
        );
    }
    // A steep exit cell moves along the ring to the nearest gentle one.
    let mut slope = flat.clone();
    for r in 60..=75 {
        // Right border column (col 123) steep from local row 10 to 25.
        slope[r * w + 123] = 30.0;
    }
    // Rover and goal on local row 20: exit (20, 63) steep; rows 10..=25 steep; nearest
    // gentle ring cells are (9, 63) (11 up) and (26, 63) (6 down) -> (26, 63).
    assert_eq!(
        tile_goal(&t, (70, 92), (70, 190), &slope, w, 15.0),
        (26, 63)
    );
    // Steep local rows 15..=25 of the right column. Exit at local row 20: (14, 63) and
    // (26, 63) are both 6 ring steps away and equally far from the goal: clockwise wins.
    let mut slope2 = flat.clone();
    for r in 65..=75 {
        slope2[r * w + 123] = 30.0;
    }
    assert_eq!(
        tile_goal(&t, (70, 92), (70, 190), &slope2, w, 15.0),
        (26, 63)
    );
    // Exit at local row 16: (14, 63) is 2 steps up, (26, 63) 10 down; at 24 the other way.
    assert_eq!(
        tile_goal(&t, (66, 92), (66, 190), &slope2, w, 15.0),
        (14, 63)
    );
    assert_eq!(
        tile_goal(&t, (74, 92), (74, 190), &slope2, w, 15.0),
        (26, 63)
    );
    // Exit through the steep top-right corner: at equal ring distance, the cell down the
    // right column is nearer a goal more east than north of the corner, the one along the
    // top row nearer a goal more north than east.
    let mut slope4 = flat.clone();
    slope4[50 * w + 123] = 30.0;
    assert_eq!(
        tile_goal(&t, (80, 92), (20, 154), &slope4, w, 15.0),
        (1, 63)
    );
    assert_eq!(tile_goal(&t, centre, (18, 154), &slope4, w, 15.0), (0, 62));
    // Ring walk wraps around the corner.
    let mut slope3 = flat.clone();
    for r in 50..50 + 64 {
        slope3[r * w + 123] = 30.0; // whole right column steep
    }
    for c in 118..124 {
        slope3[50 * w + c] = 30.0; // top row near the right corner steep
    }
    // Exit at the top-right corner (0, 63); top row cols 58..=63 steep, right column
    // steep: nearest gentle ring cell is (0, 57).
    assert_eq!(tile_goal(&t, centre, (18, 154), &slope3, w, 15.0), (0, 57));
    // Ring enumeration covers each border cell exactly once.
    let mut seen = std::collections::HashSet::new();
    for i in 0..t.ring_len() {
        let c = t.ring_cell(i);
        assert!(c.0 == 0 || c.1 == 0 || c.0 == 63 || c.1 == 63);
        assert!(seen.insert(c));
    }
    assert_eq!(seen.len(), 4 * 63);
}

/// Minimum of D(t) + T(t) over every simple path in the window, by exhaustive search.
#[allow(clippy::too_many_arguments)]
fn brute(
    cost: &[f32],
    win: &Window,
    goal: (usize, usize),
    term: &dyn Fn((usize, usize)) -> Option<f64>,
    cur: (usize, usize),
    acc: f64,
    visited: &mut Vec<(usize, usize)>,
    best: &mut f64,
) {
    let w = win.world_w;
    let t = if cur == goal {
        Some(0.0)
    } else if win.is_horizon(cur.0, cur.1) {
        term(cur)
    } else {
        None
    };
    if let Some(t) = t {
        *best = best.min(acc + t);
    }
    for (a, &(dr, dc)) in ACTIONS.iter().enumerate().skip(1) {
        let (r, c) = (cur.0 as isize + dr as isize, cur.1 as isize + dc as isize);
        if !win.contains(r, c) {
            continue;
        }
        let n = (r as usize, c as usize);
        if !cost[n.0 * w + n.1].is_finite() || visited.contains(&n) {
            continue;
        }
        visited.push(n);
        let step = STEP_WEIGHTS[a] as f64 * cost[cur.0 * w + cur.1] as f64;
        brute(cost, win, goal, term, n, acc + step, visited, best);
        visited.pop();
    }
}

#[test]
fn local_planner_is_optimal_on_small_windows() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let (h, w) = (9, 9);
    let mut checked = 0;
    for trial in 0..150 {
        let cost: Vec<f32> = (0..h * w)
            .map(|_| {
                if rng.random_bool(0.25) {
                    f32::INFINITY
                } else {
                    rng.random_range(1.0f32..4.0)
                }
            })
            .collect();
        let mut cost = cost;
        let center = (rng.random_range(0..h), rng.random_range(0..w));
        cost[center.0 * w + center.1] = 1.5;
        let win = Window {
            center,
            radius: 2,
            world_h: h,
            world_w: w,
        };
        let goal = (rng.random_range(0..h), rng.random_range(0..w));
        let hv: Vec<f64> = (0..h * w).map(|_| rng.random_range(0.0..6.0)).collect();
        let term = |c: (usize, usize)| Some(hv[c.0 * w + c.1]);
        let plan = local::plan_window(&cost, &win, &STEP_WEIGHTS, goal, &term, None);
        let mut best = f64::INFINITY;
        brute(
            &cost,
            &win,
            goal,
            &term,
            center,
            0.0,
            &mut vec![center],
            &mut best,
        );
        match plan {
            None => assert!(
                best.is_infinite(),
                "trial {trial}: planner found nothing, brute {best}"
            ),
            Some(p) => {
                assert!(
                    (p.objective - best).abs() < 1e-9,
                    "trial {trial}: {} vs brute {best}",
                    p.objective
                );
                // The returned path is valid, safe, in the window, and costs what it claims.
                assert_eq!(p.path[0], center);
                let grid = svin_worlds::planner::CostGrid::new(&cost, h, w, &STEP_WEIGHTS);
                let pc = grid.path_cost(&p.path);
                assert!((pc - p.path_cost).abs() < 1e-9);
                for &(r, c) in &p.path {
                    assert!(cost[r * w + c].is_finite());
                    assert!(win.contains(r as isize, c as isize));
                }
                let end = *p.path.last().unwrap();
                let t = if end == goal {
                    0.0
                } else {
                    hv[end.0 * w + end.1]
                };
                assert!((p.path_cost + t - p.objective).abs() < 1e-9);
                checked += 1;
            }
        }
    }
    assert!(checked > 100);
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: sim::Args,
}

#[test]
fn missing_and_corrupt_weights_name_the_file() {
    let dir = std::env::temp_dir().join(format!("sim-weights-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("nope.svin");
    let args = Cli::parse_from(["x", "--model", missing.to_str().unwrap()]).args;
    let e = format!("{:#}", sim::cli_methods(&args).err().unwrap());
    assert!(e.contains("nope.svin") && e.contains("not found"), "{e}");

    let corrupt = dir.join("corrupt.svin");
    let mut b = synthetic_model(16, 8);
    let n = b.len();
    b[n / 2] ^= 0x55;
    std::fs::write(&corrupt, &b).unwrap();
    let args = Cli::parse_from(["x", "--model", corrupt.to_str().unwrap()]).args;
    let e = format!("{:#}", sim::cli_methods(&args).err().unwrap());
    assert!(
        e.contains("corrupt.svin") && e.contains("not a valid model file"),
        "{e}"
    );

    let good = dir.join("good.svin");
    std::fs::write(&good, synthetic_model(16, 8)).unwrap();
    let args = Cli::parse_from([
        "x",
        "--model",
        good.to_str().unwrap(),
        "--weights",
        dir.to_str().unwrap(),
    ])
    .args;
    let (methods, skipped) = sim::cli_methods(&args).unwrap();
    let names: Vec<&str> = methods.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        ["svin_q16", "svin_f32", "hard_vi_q16", "straight_line"]
    );
    assert!(skipped.contains_key("svin_float") && skipped.contains_key("vin_q16"));

    // An unknown method lists the valid ones (the skipped ones too).
    let args = Cli::parse_from([
        "x",
        "--model",
        good.to_str().unwrap(),
        "--weights",
        dir.to_str().unwrap(),
        "--methods",
        "svin_q16,foo",
    ])
    .args;
    let e = format!("{:#}", sim::cli_methods(&args).err().unwrap());
    assert_eq!(
        e,
        "--methods: unknown method \"foo\"; valid: svin_q16, svin_f32, hard_vi_q16, \
         straight_line, svin_float, svin_q16_global, vin_q16"
    );

    // An --out folder with an earlier run's summary is refused unless --force.
    let out = dir.join("out");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let with_out = |extra: &[&str]| {
        let mut a = vec![
            "x",
            "--model",
            good.to_str().unwrap(),
            "--weights",
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        Cli::parse_from(a).args
    };
    let args = with_out(&["--size", "64"]);
    sim::args::batch_setup(&args, sim::cli_methods(&args).unwrap().0).unwrap();
    std::fs::write(out.join("summary.json"), "{}").unwrap();
    let e = format!(
        "{:#}",
        sim::args::batch_setup(&args, sim::cli_methods(&args).unwrap().0)
            .err()
            .unwrap()
    );
    assert!(
        e.contains("summary.json of an earlier run already exists; pass --force"),
        "{e}"
    );
    let args = with_out(&["--size", "64", "--force"]);
    sim::args::batch_setup(&args, sim::cli_methods(&args).unwrap().0).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}
