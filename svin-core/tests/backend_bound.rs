//! Q16.16 against f32 on realistic reward maps, within the error bound derived in the README
//! ("Backend error bound"): a per-layer bound e_R for the reward net, then a per-cell running
//! bound e_n(s) through value iteration.
#![allow(clippy::too_many_arguments)]
use svin_core::arith;
use svin_core::model::{MapChannel, Model, UpdateRule};
use svin_core::{Cell, MapInput, PlanOptions, Scalar, Workspace, I16F16};
use svin_testkit::*;

const LSB: f64 = 1.0 / 65536.0;
const U: f64 = 1.0 / 16_777_216.0; // f32 unit roundoff 2^-24

/// e_R: bound on |R_q16 - R_f32| over the map, from the layers (README, "reward net").
fn reward_bound(layers: &[OwnedLayer], x0: f64) -> f64 {
    let (mut e, mut x) = (0.5 * LSB, x0); // input conversion: half an LSB; goal layer exact
    for l in layers {
        let taps = l.in_channels as usize * l.kernel as usize * l.kernel as usize;
        let (mut e_next, mut x_next) = (0.0f64, 0.0f64);
        for co in 0..l.out_channels as usize {
            let w = &l.weights[co * taps..(co + 1) * taps];
            let sum_w: f64 = w.iter().map(|&b| (b as i8 as f64).abs()).sum();
            let s = l.scales[co] as f64;
            let s_q = arith::scale_to_q32(l.scales[co]).0 as f64 / 4_294_967_296.0;
            let b = (l.biases[co] as f64).abs();
            let acc = sum_w * x; // bound on |acc|
            let f32_acc = 2.0 * taps as f64 * U * acc; // 2 roundings per tap
            let err = s_q * sum_w * e          // propagated input error
                + (s_q - s).abs() * acc        // Q32 scale rounding
                + s * f32_acc                  // f32 accumulation
                + 0.5 * LSB                    // apply_scale rounding
                + 0.5 * LSB                    // bias conversion
                + 2.0 * U * (s * acc + b); // f32 mul and add of scale/bias
            e_next = e_next.max(err);
            x_next = x_next.max(s * acc + b);
        }
        e = e_next;
        x = x_next;
    }
    e
}

/// Per-cell running bound e_k(s) on |V_q16 - V_f32| given a bound `er[s]` on the reward error
/// (README, "Backend error bound"). Evaluated along the f64 trajectory of the f32 rewards.
///
/// `nonexpansive`: replace the soft update's gain sum_a w_a |1 + beta (q_a - V)| (which can
/// exceed 1: the Boltzmann operator is not a sup-norm non-expansion) by the softmax weights
/// w_a themselves, i.e. assume errors are not amplified and only local rounding accumulates.
fn vi_bound(
    r: &[f64],
    er: &[f64],
    h: usize,
    w: usize,
    step_weights: &[f32; 9],
    c: &Case,
    nonexpansive: bool,
) -> Vec<f64> {
    let step: Vec<f64> = step_weights.iter().map(|&x| x as f64).collect();
    let step_err: Vec<f64> = step_weights
        .iter()
        .map(|&x| (arith::q16_to_f32(arith::f32_to_q16(x).0) as f64 - x as f64).abs())
        .collect();
    let gamma = c.gamma as f64;
    let gamma_err = (arith::q16_to_f32(arith::f32_to_q16(c.gamma).0) as f64 - gamma).abs();
    let beta = c.beta as f64;
    let beta_q = arith::q16_to_f32(arith::f32_to_q16(c.beta).0) as f64;
    let mut v = vec![0.0f64; h * w];
    let mut e = vec![0.0f64; h * w];
    for _ in 0..c.k {
        let mut vn = vec![0.0f64; h * w];
        let mut en = vec![0.0f64; h * w];
        for row in 0..h {
            for col in 0..w {
                let s = row * w + col;
                let (mut q, mut eq) = (Vec::with_capacity(9), Vec::with_capacity(9));
                for (a, &(dr, dc)) in svin_core::ACTIONS.iter().enumerate() {
                    let (nr, nc) = (row as i64 + dr as i64, col as i64 + dc as i64);
                    if nr < 0 || nc < 0 || nr >= h as i64 || nc >= w as i64 {
                        continue;
                    }
                    let sp = nr as usize * w + nc as usize;
                    let (lr, gv) = (step[a] * r[s], gamma * v[sp]);
                    q.push(lr + gv);
                    eq.push(
                        (step[a] + step_err[a]) * er[s] + step_err[a] * r[s].abs()
                            + (gamma + gamma_err) * e[sp] + gamma_err * v[sp].abs()
                            + LSB // two Q16.16 mul roundings
                            + 3.0 * U * (lr.abs() + gv.abs()), // f32: mul, mul, add
                    );
                }
                let m = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let eq_max = eq.iter().cloned().fold(0.0, f64::max);
                match c.rule {
                    UpdateRule::Hard => {
                        vn[s] = m;
                        en[s] = eq_max; // |max x - max y| <= max |x - y|
                    }
                    UpdateRule::Soft => {
                        let ex: Vec<f64> = q.iter().map(|&qa| (beta * (qa - m)).exp()).collect();
                        let se: f64 = ex.iter().sum();
                        let sq: f64 = ex.iter().zip(&q).map(|(&ea, &qa)| ea * (qa - m)).sum();
                        let val = m + sq / se;
                        // Mean value theorem on B(q) = sum softmax_a(beta q) q_a: dB/dq_a =
                        // w_a (1 + beta (q_a - B)); over the box |xi - q| <= e, w_a(xi) <=
                        // w_a(q) e^(2 beta e_max) and |B(xi) - B(q)| <= 3.2 e_max.
                        let grow = if nonexpansive {
                            1.0
                        } else {
                            (2.0 * beta * eq_max).exp()
                        };
                        let prop: f64 = ex
                            .iter()
                            .zip(&q)
                            .zip(&eq)
                            .map(|((&ea, &qa), &e_a)| {
                                let gain = if nonexpansive {
                                    1.0
                                } else {
                                    (1.0 + beta * (qa - val)).abs() + 4.2 * beta * eq_max
                                };
                                grow * ea / se * gain * e_a
                            })
                            .sum();
                        // Local rounding of one Q16.16 backup, in LSB: beta conversion and
                        // mul_q16(beta, d) (0.5 + 0.5 |d|), times e_a, plus exp_q16's 0.5;
                        // mul_q16(e, d) 0.5 + |d| eps_a; div_q16 0.5; sums exact.
                        let mut num = 0.0;
                        let mut eps_sum = 0.0;
                        for (&ea, &qa) in ex.iter().zip(&q) {
                            let d = (qa - m).abs();
                            let eps = 0.5 + ea * (0.5 + 0.5 * d + (beta_q - beta).abs() * d / LSB);
                            num += 0.5 + d * eps;
                            eps_sum += eps;
                        }
                        let local = (0.5 + num / se + (sq / se).abs() * eps_sum / se) * LSB
                            + 40.0 * U * (m.abs() + 1.0); // f32 backup rounding
                        vn[s] = val;
                        en[s] = prop + local;
                    }
                }
            }
        }
        v = vn;
        e = en;
    }
    e
}

struct Case {
    h: usize,
    w: usize,
    gamma: f32,
    beta: f32,
    k: u16,
    rule: UpdateRule,
}

/// Runs both backends and checks |V_q - V_f| <= e_k(s) cell by cell. Returns (worst measured,
/// bound at that cell, worst ratio).
fn check(
    bytes: &[u8],
    layers_for_bound: Option<&[OwnedLayer]>,
    map: &[f32],
    goal: Cell,
    c: &Case,
) -> (f64, f64, f64) {
    let model = Model::parse(bytes).unwrap();
    let (h, w) = (c.h, c.w);
    let mut wf: Box<Workspace<f32, 64, 64, 119>> = Box::new(Workspace::new());
    let mut wq: Box<Workspace<I16F16, 64, 64, 119>> = Box::new(Workspace::new());
    let input = MapInput::new(h, w, map);
    wf.plan(&model, &input, goal, &PlanOptions::default())
        .unwrap();
    let rep = wq
        .plan(&model, &input, goal, &PlanOptions::default())
        .unwrap();
    assert_eq!(rep.saturations, 0, "realistic maps must not saturate");
    let mut rf = vec![0.0f32; h * w];
    let mut rq = vec![I16F16::ZERO; h * w];
    wf.copy_reward_map(&mut rf).unwrap();
    wq.copy_reward_map(&mut rq).unwrap();
    let measured_r = rf
        .iter()
        .zip(&rq)
        .map(|(&a, b)| (a as f64 - b.to_f32() as f64).abs())
        .fold(0.0, f64::max);
    let e_r = match layers_for_bound {
        Some(l) => reward_bound(l, map.iter().fold(1.0f64, |a, &b| a.max((b as f64).abs()))),
        None => 0.5 * LSB, // direct-reward model: only the input conversion
    };
    assert!(measured_r <= e_r, "reward error {measured_r} > bound {e_r}");

    let cfg = model.config();
    let r: Vec<f64> = rf.iter().map(|&x| x as f64).collect();
    let er_measured: Vec<f64> = rf
        .iter()
        .zip(&rq)
        .map(|(&a, b)| (a as f64 - b.to_f32() as f64).abs())
        .collect();
    let e_tight = vi_bound(&r, &er_measured, h, w, &cfg.step_weights, c, false);
    let e = vi_bound(&r, &vec![e_r; h * w], h, w, &cfg.step_weights, c, false);
    let e_ne = vi_bound(&r, &er_measured, h, w, &cfg.step_weights, c, true);
    let mut vf = vec![0.0f32; h * w];
    let mut vq = vec![I16F16::ZERO; h * w];
    wf.copy_value_map(&mut vf).unwrap();
    wq.copy_value_map(&mut vq).unwrap();
    let (mut worst, mut worst_bound, mut worst_ratio) = (0.0f64, 0.0f64, 0.0f64);
    for s in 0..h * w {
        let d = (vf[s] as f64 - vq[s].to_f32() as f64).abs();
        assert!(d <= e[s], "cell {s}: |V_q - V_f| = {d} > bound {}", e[s]);
        assert!(
            d <= e_tight[s],
            "cell {s}: |V_q - V_f| = {d} > bound given R error {}",
            e_tight[s]
        );
        assert!(
            d <= e_ne[s],
            "cell {s}: |V_q - V_f| = {d} > non-expansive bound {}",
            e_ne[s]
        );
        if d > worst {
            worst = d;
            worst_bound = e[s];
        }
        worst_ratio = worst_ratio.max(d / e_tight[s]);
    }
    let max_bound = e.iter().cloned().fold(0.0, f64::max);
    let max_tight = e_tight.iter().cloned().fold(0.0, f64::max);
    let max_ne = e_ne.iter().cloned().fold(0.0, f64::max);
    println!(
        "{}x{} {:?} beta {} gamma {} k {}: |R_q-R_f| {measured_r:.2e} <= e_R {e_r:.2e}; max |V_q-V_f| {worst:.2e}; bound from e_R: max {max_bound:.2e} ({worst_bound:.2e} there); bound from measured R error: max {max_tight:.2e}, worst measured/bound {worst_ratio:.2}; non-expansive bound max {max_ne:.2e}",
        h, w, c.rule, c.beta, c.gamma, c.k
    );
    (worst, worst_bound, worst_ratio)
}

#[test]
fn q16_vs_f32_within_bound_terrain_net() {
    let mut rng = Rng(2024);
    for (i, c) in [
        Case {
            h: 32,
            w: 32,
            gamma: 0.99,
            beta: 1.0,
            k: 60,
            rule: UpdateRule::Soft,
        },
        Case {
            h: 24,
            w: 40,
            gamma: 1.0,
            beta: 2.0,
            k: 60,
            rule: UpdateRule::Soft,
        },
        Case {
            h: 32,
            w: 32,
            gamma: 1.0,
            beta: 1.0,
            k: 60,
            rule: UpdateRule::Hard,
        },
    ]
    .iter()
    .enumerate()
    {
        let layers = terrain_layers(&mut rng);
        let cfg = config(
            c.h as u16,
            c.w as u16,
            &[MapChannel::OrbitalImage, MapChannel::Elevation],
            c.gamma,
            c.k,
            c.beta,
            DEFAULT_STEP,
            c.rule,
        );
        let bytes = encode_layers(cfg, &layers);
        let map = terrain_map(&mut rng, c.h, c.w);
        let goal = Cell::new(rng.below(c.h) as u16, rng.below(c.w) as u16);
        let _ = i;
        check(&bytes, Some(&layers), &map, goal, c);
    }
}

/// Trained-like reward maps fed directly: negative costs from terrain slope and roughness,
/// 0 at the goal; 64x64 with the paper's k = 150.
#[test]
fn q16_vs_f32_within_bound_cost_maps() {
    let mut rng = Rng(99);
    for rule in [UpdateRule::Soft, UpdateRule::Hard] {
        let (h, w) = (64, 64);
        let t = terrain_map(&mut rng, h, w);
        let goal = (rng.below(h), rng.below(w));
        let mut r = vec![0.0f32; h * w];
        for row in 0..h {
            for col in 0..w {
                let e = t[h * w + row * w + col];
                let right = t[h * w + row * w + (col + 1).min(w - 1)];
                let down = t[h * w + (row + 1).min(h - 1) * w + col];
                let slope = ((right - e).abs() + (down - e).abs()) as f64;
                r[row * w + col] =
                    -(0.05 + 2.0 * slope + 0.3 * (1.0 - t[row * w + col] as f64)) as f32;
            }
        }
        r[goal.0 * w + goal.1] = 0.0;
        let c = Case {
            h,
            w,
            gamma: 1.0,
            beta: 1.0,
            k: 150,
            rule,
        };
        let bytes =
            direct_reward_model(h as u16, w as u16, c.gamma, c.k, c.beta, DEFAULT_STEP, rule);
        check(
            &bytes,
            None,
            &r,
            Cell::new(goal.0 as u16, goal.1 as u16),
            &c,
        );
    }
}
