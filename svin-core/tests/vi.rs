//! Value iteration, policy and rollout against hand-computed values and independent oracles.
#![allow(clippy::too_many_arguments)]
use svin_core::model::UpdateRule;
use svin_core::{Cell, MapInput, Model, PlanOptions, RolloutOutcome, Scalar, Workspace, I16F16};
use svin_testkit::*;

type Ws<S> = Workspace<S, 16, 16, 4>;

/// Plans with the direct-reward model (reward = map) and returns V_k row-major as f32.
fn values<S: Scalar>(
    r: &[f32],
    h: usize,
    w: usize,
    gamma: f32,
    k: u16,
    beta: f32,
    step: [f32; 9],
    rule: UpdateRule,
) -> Vec<f32> {
    let bytes = direct_reward_model(h as u16, w as u16, gamma, k, beta, step, rule);
    let model = Model::parse(&bytes).unwrap();
    let mut ws: Box<Ws<S>> = Box::new(Workspace::new());
    let rep = ws
        .plan(
            &model,
            &MapInput::new(h, w, r),
            Cell::new(0, 0),
            &PlanOptions::default(),
        )
        .unwrap();
    assert_eq!(rep.iterations, k);
    let mut out = vec![S::ZERO; h * w];
    ws.copy_value_map(&mut out).unwrap();
    out.iter().map(|x| x.to_f32()).collect()
}

fn assert_close(got: &[f32], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len());
    for (i, (&g, &w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g as f64 - w).abs() <= tol,
            "{what}: cell {i}: got {g}, want {w} (tol {tol})"
        );
    }
}

const R3: [f32; 9] = [-1.0, -2.0, -1.0, -3.0, 0.0, -1.0, -1.0, -1.0, -4.0];

#[test]
fn hand_3x3_hard() {
    // k = 2, gamma = 0.9, l = (1, sqrt2 diagonals). V_1 = R (R <= 0, stay/straight have l = 1).
    // V_2(0,0) = max(-1 + .9*-1, -1 + .9*-2, -sqrt2 + .9*0, -1 + .9*-3) = -sqrt2 (SE).
    // V_2(2,2) = max(stay -7.6, N -4.9, NW -4 sqrt2 = -5.657, W -4.9) = -4.9.
    let s2 = std::f64::consts::SQRT_2;
    let want = [-s2, -2.0, -s2, -3.0, 0.0, -1.0, -s2, -1.0, -4.9];
    assert_close(
        &values::<f32>(&R3, 3, 3, 0.9, 2, 1.0, DEFAULT_STEP, UpdateRule::Hard),
        &want,
        1e-6,
        "f32",
    );
    assert_close(
        &values::<I16F16>(&R3, 3, 3, 0.9, 2, 1.0, DEFAULT_STEP, UpdateRule::Hard),
        &want,
        1e-4,
        "q16",
    );
}

#[test]
fn hand_3x3_soft() {
    // k = 1, corner (0,0), R = -1: valid Q = (-1, -1, -sqrt2, -1) for stay, E, SE, S; m = -1,
    // d_SE = 1 - sqrt2, V_1 = -1 + e^d d / (3 + e^d) = -1.0747749...
    let d = 1.0 - std::f64::consts::SQRT_2;
    let v1 = -1.0 + d.exp() * d / (3.0 + d.exp());
    let got = values::<f32>(&R3, 3, 3, 0.9, 1, 1.0, DEFAULT_STEP, UpdateRule::Soft);
    assert!((got[0] as f64 - v1).abs() < 1e-6, "{} vs {v1}", got[0]);
    // k = 2 (values from the same formula applied twice, written out by a script).
    let want = [
        -1.873727296560498,
        -2.670726893540401,
        -1.8282510967097259,
        -3.6470070236045338,
        -0.7642417774414664,
        -1.6600018305074777,
        -1.7994160461399005,
        -1.6302750138700972,
        -5.195413767440272,
    ];
    assert_close(
        &values::<f32>(&R3, 3, 3, 0.9, 2, 1.0, DEFAULT_STEP, UpdateRule::Soft),
        &want,
        2e-6,
        "f32",
    );
    assert_close(
        &values::<I16F16>(&R3, 3, 3, 0.9, 2, 1.0, DEFAULT_STEP, UpdateRule::Soft),
        &want,
        2e-4,
        "q16",
    );
}

const R4: [f32; 16] = [
    -1.0, -1.0, -1.0, -1.0, -1.0, -5.0, -5.0, -1.0, -1.0, -1.0, -1.0, -1.0, -2.0, -1.0, -1.0, 0.0,
];

#[test]
fn hand_4x4_hard_and_soft() {
    // Hard, gamma 1, k 3: the goal-like cell (3,3) has R = 0, so V(3,3) = 0 and its neighbours
    // get -1 (one straight step) or -sqrt2 (diagonal) as in a shortest path.
    let s2 = std::f64::consts::SQRT_2;
    let hard = [
        -3.0,
        -3.0,
        -3.0,
        -3.0,
        -3.0,
        -7.0,
        -5.0 - s2,
        -2.0,
        -3.0,
        -1.0 - s2,
        -s2,
        -1.0,
        -4.0,
        -2.0,
        -1.0,
        0.0,
    ];
    assert_close(
        &values::<f32>(&R4, 4, 4, 1.0, 3, 1.0, DEFAULT_STEP, UpdateRule::Hard),
        &hard,
        1e-6,
        "hard f32",
    );
    assert_close(
        &values::<I16F16>(&R4, 4, 4, 1.0, 3, 1.0, DEFAULT_STEP, UpdateRule::Hard),
        &hard,
        1e-4,
        "hard q16",
    );
    // Soft, beta 2, gamma 1, k 3.
    let soft = [
        -3.11373473161015,
        -3.1561602903669765,
        -3.1561602903669765,
        -3.11373473161015,
        -3.2251789386530034,
        -7.204986741886147,
        -7.049760038079852,
        -2.669519575973456,
        -3.261532732487485,
        -3.009102406103388,
        -2.05270727230716,
        -1.532013683614776,
        -4.317654428382726,
        -2.732853054938636,
        -1.5461797226911589,
        -0.5282305393860524,
    ];
    assert_close(
        &values::<f32>(&R4, 4, 4, 1.0, 3, 2.0, DEFAULT_STEP, UpdateRule::Soft),
        &soft,
        5e-6,
        "soft f32",
    );
    assert_close(
        &values::<I16F16>(&R4, 4, 4, 1.0, 3, 2.0, DEFAULT_STEP, UpdateRule::Soft),
        &soft,
        5e-4,
        "soft q16",
    );
}

/// Reverse Dijkstra: cost-to-go to `goal` where leaving s by action a costs l_a * cost(s).
fn dijkstra(cost: &[f64], h: usize, w: usize, goal: usize, step: &[f32; 9]) -> Vec<f64> {
    let mut dist = vec![f64::INFINITY; h * w];
    let mut done = vec![false; h * w];
    dist[goal] = 0.0;
    for _ in 0..h * w {
        let mut u = usize::MAX;
        for i in 0..h * w {
            if !done[i] && (u == usize::MAX || dist[i] < dist[u]) {
                u = i;
            }
        }
        done[u] = true;
        let (ur, uc) = ((u / w) as i64, (u % w) as i64);
        // Predecessors s with s + d_a = u.
        for (a, &(dr, dc)) in svin_core::ACTIONS.iter().enumerate().skip(1) {
            let (sr, sc) = (ur - dr as i64, uc - dc as i64);
            if sr < 0 || sc < 0 || sr >= h as i64 || sc >= w as i64 {
                continue;
            }
            let s = sr as usize * w + sc as usize;
            let nd = dist[u] + step[a] as f64 * cost[s];
            if nd < dist[s] {
                dist[s] = nd;
            }
        }
    }
    dist
}

#[test]
fn hard_vi_is_shortest_path() {
    let mut rng = Rng(7);
    for trial in 0..6 {
        let (h, w) = (4 + rng.below(9), 4 + rng.below(9));
        let goal = rng.below(h * w);
        let cost: Vec<f64> = (0..h * w).map(|_| rng.range(0.1, 2.0)).collect();
        let mut r: Vec<f32> = cost.iter().map(|&c| -c as f32).collect();
        r[goal] = 0.0;
        let cost32: Vec<f64> = r.iter().map(|&x| -x as f64).collect();
        let want: Vec<f64> = dijkstra(&cost32, h, w, goal, &DEFAULT_STEP)
            .iter()
            .map(|d| -d)
            .collect();
        let k = (h * w) as u16; // a shortest path visits each cell at most once
        let got = values::<f32>(&r, h, w, 1.0, k, 1.0, DEFAULT_STEP, UpdateRule::Hard);
        assert_close(&got, &want, 1e-4, &format!("trial {trial} f32"));
        let got = values::<I16F16>(&r, h, w, 1.0, k, 1.0, DEFAULT_STEP, UpdateRule::Hard);
        // Q16.16: each of the <= h*w edges on a path adds <= 1 LSB of rounding plus the
        // representation error of cost and l_a: < 2e-3 here.
        assert_close(&got, &want, 2e-3, &format!("trial {trial} q16"));
        // Plain kernel (all l_a = 1) too.
        let ones = [1.0f32; 9];
        let want: Vec<f64> = dijkstra(&cost32, h, w, goal, &ones)
            .iter()
            .map(|d| -d)
            .collect();
        let got = values::<f32>(&r, h, w, 1.0, k, 1.0, ones, UpdateRule::Hard);
        assert_close(&got, &want, 1e-4, &format!("trial {trial} ones"));
    }
}

/// Soft VI in f64, the `docs/DESIGN.md` section 3 formula.
pub fn soft_vi_f64(
    r: &[f64],
    h: usize,
    w: usize,
    gamma: f64,
    k: usize,
    beta: f64,
    step: &[f32; 9],
) -> Vec<f64> {
    let mut v = vec![0.0f64; h * w];
    for _ in 0..k {
        let mut n = vec![0.0f64; h * w];
        for row in 0..h {
            for col in 0..w {
                let mut qs = Vec::new();
                for (a, &(dr, dc)) in svin_core::ACTIONS.iter().enumerate() {
                    let (nr, nc) = (row as i64 + dr as i64, col as i64 + dc as i64);
                    if nr >= 0 && nc >= 0 && nr < h as i64 && nc < w as i64 {
                        qs.push(
                            step[a] as f64 * r[row * w + col]
                                + gamma * v[nr as usize * w + nc as usize],
                        );
                    }
                }
                let m = qs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let (mut se, mut sq) = (0.0, 0.0);
                for &q in &qs {
                    let e = (beta * (q - m)).exp();
                    se += e;
                    sq += e * (q - m);
                }
                n[row * w + col] = m + sq / se;
            }
        }
        v = n;
    }
    v
}

#[test]
fn soft_vi_matches_f64() {
    let mut rng = Rng(11);
    for trial in 0..5 {
        let (h, w) = (5 + rng.below(12), 5 + rng.below(12));
        let beta = rng.range(0.5, 3.0) as f32;
        let gamma = rng.range(0.9, 1.0) as f32;
        let k = 20 + rng.below(40) as u16;
        let r: Vec<f32> = (0..h * w).map(|_| rng.range(-2.0, 0.5) as f32).collect();
        let r64: Vec<f64> = r.iter().map(|&x| x as f64).collect();
        let want = soft_vi_f64(
            &r64,
            h,
            w,
            gamma as f64,
            k as usize,
            beta as f64,
            &DEFAULT_STEP,
        );
        let got = values::<f32>(&r, h, w, gamma, k, beta, DEFAULT_STEP, UpdateRule::Soft);
        let scale = want.iter().fold(1.0f64, |a, &b| a.max(b.abs()));
        // f32 rounding grows about linearly with k: a few ulp of the largest |V| per update.
        assert_close(
            &got,
            &want,
            4e-7 * scale * k as f64,
            &format!("trial {trial}"),
        );
    }
}

fn plan_direct<S: Scalar>(
    r: &[f32],
    h: usize,
    w: usize,
    goal: Cell,
    step: [f32; 9],
    gamma: f32,
    k: u16,
    rule: UpdateRule,
) -> Box<Ws<S>> {
    let bytes = direct_reward_model(h as u16, w as u16, gamma, k, 1.0, step, rule);
    let model = Model::parse(&bytes).unwrap();
    let mut ws: Box<Ws<S>> = Box::new(Workspace::new());
    ws.plan(
        &model,
        &MapInput::new(h, w, r),
        goal,
        &PlanOptions::default(),
    )
    .unwrap();
    ws
}

#[test]
fn rollout_outcomes() {
    // Reached: 4x4 costs, goal at (3,3), path along the diagonal.
    let ws = plan_direct::<f32>(
        &R4,
        4,
        4,
        Cell::new(3, 3),
        DEFAULT_STEP,
        1.0,
        16,
        UpdateRule::Hard,
    );
    let mut path: heapless::Vec<Cell, 32> = heapless::Vec::new();
    assert_eq!(
        ws.policy().rollout(Cell::new(0, 0), 32, &mut path).unwrap(),
        RolloutOutcome::Reached
    );
    assert_eq!(path.first(), Some(&Cell::new(0, 0)));
    assert_eq!(path.last(), Some(&Cell::new(3, 3)));
    // Start at the goal: a one-cell path.
    assert_eq!(
        ws.policy().rollout(Cell::new(3, 3), 32, &mut path).unwrap(),
        RolloutOutcome::Reached
    );
    assert_eq!(path.as_slice(), &[Cell::new(3, 3)]);
    // MaxLength: the same path cut at 2 cells, and max_len 0 gives an empty path.
    assert_eq!(
        ws.policy().rollout(Cell::new(0, 0), 2, &mut path).unwrap(),
        RolloutOutcome::MaxLength
    );
    assert_eq!(path.len(), 2);
    let mut tiny: heapless::Vec<Cell, 2> = heapless::Vec::new();
    assert_eq!(
        ws.policy()
            .rollout(Cell::new(0, 0), 100, &mut tiny)
            .unwrap(),
        RolloutOutcome::MaxLength
    );
    assert_eq!(tiny.len(), 2);
    assert_eq!(
        ws.policy().rollout(Cell::new(0, 0), 0, &mut path).unwrap(),
        RolloutOutcome::MaxLength
    );
    assert!(path.is_empty());

    // Loop: 2x2 grid, all rewards +1, l_diag = sqrt2 > 1: every cell's best action is its
    // diagonal (by symmetry all V are equal), so (0,0) -> (1,1) -> (0,0).
    let ones = [1.0f32; 4];
    let ws = plan_direct::<f32>(
        &ones,
        2,
        2,
        Cell::new(0, 1),
        DEFAULT_STEP,
        0.5,
        4,
        UpdateRule::Hard,
    );
    assert_eq!(ws.greedy_action(Cell::new(0, 0)).unwrap(), 4);
    assert_eq!(
        ws.policy().rollout(Cell::new(0, 0), 10, &mut path).unwrap(),
        RolloutOutcome::Loop
    );
    assert_eq!(path.as_slice(), &[Cell::new(0, 0), Cell::new(1, 1)]);

    // Blocked: the start cell has the best reward and is not the goal: greedy action is stay.
    let mut r = [-1.0f32; 9];
    r[0] = 1.0;
    let ws = plan_direct::<f32>(
        &r,
        3,
        3,
        Cell::new(2, 2),
        DEFAULT_STEP,
        0.9,
        10,
        UpdateRule::Hard,
    );
    assert_eq!(
        ws.policy().rollout(Cell::new(0, 0), 10, &mut path).unwrap(),
        RolloutOutcome::Blocked
    );
    assert_eq!(path.as_slice(), &[Cell::new(0, 0)]);
    // ... and from elsewhere the path runs into the blocked cell.
    assert_eq!(
        ws.policy().rollout(Cell::new(2, 2), 10, &mut path).unwrap(),
        RolloutOutcome::Reached
    );
    assert_eq!(
        ws.policy().rollout(Cell::new(1, 1), 10, &mut path).unwrap(),
        RolloutOutcome::Blocked
    );
    assert_eq!(path.as_slice(), &[Cell::new(1, 1), Cell::new(0, 0)]);
}

#[test]
fn ties_go_to_lowest_action_and_invalid_actions_are_marked() {
    // All rewards equal: every Q ties, stay (action 0) wins.
    let r = [-1.0f32; 9];
    let ws = plan_direct::<f32>(
        &r,
        3,
        3,
        Cell::new(2, 2),
        [1.0; 9],
        1.0,
        3,
        UpdateRule::Hard,
    );
    let mut pol = [9u8; 9];
    ws.copy_policy_map(&mut pol).unwrap();
    assert_eq!(pol, [0; 9]);
    let q = ws.q_values(Cell::new(0, 0)).unwrap();
    // Corner (0,0): only stay, E, SE, S are on the grid.
    assert_eq!(
        q.valid,
        [true, false, false, true, true, true, false, false, false]
    );
    assert_eq!(q.get(1), None);
    assert_eq!(q.get(3), Some(q.q[3]));
    // Two equal best neighbours: E (3) and S (5) of (0,0) lead to equally good cells; the
    // diagonal is worse. Reward map with 0 at (0,1) and (1,0), -5 elsewhere.
    let mut r = [-5.0f32; 9];
    r[1] = 0.0;
    r[3] = 0.0;
    let ws = plan_direct::<f32>(
        &r,
        3,
        3,
        Cell::new(2, 2),
        [1.0; 9],
        1.0,
        3,
        UpdateRule::Hard,
    );
    assert_eq!(ws.greedy_action(Cell::new(0, 0)).unwrap(), 3);
    let q = ws.q_values(Cell::new(0, 0)).unwrap();
    assert_eq!(q.q[3], q.q[5]);
    assert_eq!(q.greedy(), 3);
}

#[test]
fn early_stop_reports_iterations() {
    let bytes = direct_reward_model(4, 4, 0.5, 500, 1.0, DEFAULT_STEP, UpdateRule::Soft);
    let model = Model::parse(&bytes).unwrap();
    let mut ws: Box<Ws<f32>> = Box::new(Workspace::new());
    let map = MapInput::new(4, 4, &R4);
    let full = ws
        .plan(&model, &map, Cell::new(3, 3), &PlanOptions::default())
        .unwrap();
    assert_eq!((full.iterations, full.early_stopped), (500, false));
    let opts = PlanOptions {
        early_stop_tol: Some(1e-4),
    };
    let rep = ws.plan(&model, &map, Cell::new(3, 3), &opts).unwrap();
    assert!(rep.early_stopped && rep.iterations < 40, "{rep:?}");
    // tol 0 in f32 still stops once V is an exact fixed point, never runs past k.
    let rep = ws
        .plan(
            &model,
            &map,
            Cell::new(3, 3),
            &PlanOptions {
                early_stop_tol: Some(0.0),
            },
        )
        .unwrap();
    assert!(rep.iterations <= 500);
}

#[test]
fn workspace_sizes() {
    use core::mem::size_of;
    use svin_core::*;
    // The shipped configurations (svin-ffi's kinds) and the host's widest net.
    let sizes = [
        (
            "32x32, 18 lines, f32",
            size_of::<Workspace<f32, 32, 32, 18>>(),
        ),
        (
            "32x32, 18 lines, Q16.16",
            size_of::<Workspace<I16F16, 32, 32, 18>>(),
        ),
        (
            "64x64, 119 lines, f32",
            size_of::<Workspace<f32, 64, 64, 119>>(),
        ),
        (
            "64x64, 119 lines, Q16.16",
            size_of::<Workspace<I16F16, 64, 64, 119>>(),
        ),
        (
            "64x64, 224 lines, f32",
            size_of::<Workspace<f32, 64, 64, 224>>(),
        ),
        (
            "64x64, 224 lines, Q16.16",
            size_of::<Workspace<I16F16, 64, 64, 224>>(),
        ),
        ("Model", size_of::<Model<'static>>()),
    ];
    for (n, s) in sizes {
        println!("{n}: {s} bytes ({:.1} KiB)", s as f64 / 1024.0);
    }
    // `docs/DESIGN.md` section 7: the flight configuration fits 128 KiB with room for the stack.
    type TerrainQ16 = Workspace<I16F16, 64, 64, 119>;
    assert!(size_of::<TerrainQ16>() <= 128 * 1024);
    // Formula from the Workspace docs: 4 * W * (LINES + 3H) + W * H + 8 * (H + W) + state
    // (the last plan's state and a sliced plan's cursor).
    let formula = 4 * 64 * (119 + 3 * 64) + 64 * 64 + 8 * (64 + 64);
    assert!(size_of::<TerrainQ16>() >= formula && size_of::<TerrainQ16>() < formula + 768);
}
