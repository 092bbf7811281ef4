//! Finite-difference checks of the hand-derived backward passes: the f32
//! fused VI and reward net against central differences of independent,
//! plain f64 reference implementations.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use svin_core::model::Activation;
use svin_core::ACTIONS;
use svin_nn::net::{Net, NetWorkspace};
use svin_nn::vi::{ViParams, ViTape, DEFAULT_STEP_WEIGHTS};

/// Plain f64 value iteration: returns Q_k as `q[cell][a]` (None off-grid).
fn vi_ref(p: &ViParams, r: &[f64]) -> Vec<[Option<f64>; 9]> {
    let (h, w) = (p.h, p.w);
    let q_of = |v: &[f64], s: usize| {
        let (row, col) = (s / w, s % w);
        let mut q = [None; 9];
        for (a, &(dr, dc)) in ACTIONS.iter().enumerate() {
            let (nr, nc) = (row as isize + dr as isize, col as isize + dc as isize);
            if nr >= 0 && nc >= 0 && (nr as usize) < h && (nc as usize) < w {
                let t = nr as usize * w + nc as usize;
                q[a] = Some(p.l[a] as f64 * r[s] + p.gamma as f64 * v[t]);
            }
        }
        q
    };
    let mut v = vec![0.0f64; h * w];
    for _ in 0..p.k {
        v = (0..h * w)
            .map(|s| {
                let q: Vec<f64> = q_of(&v, s).iter().flatten().copied().collect();
                let m = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                if p.hard {
                    m
                } else {
                    let b = p.beta as f64;
                    let (mut se, mut st) = (0.0, 0.0);
                    for &x in &q {
                        let e = (b * (x - m)).exp();
                        se += e;
                        st += e * (x - m);
                    }
                    m + st / se
                }
            })
            .collect();
    }
    (0..h * w).map(|s| q_of(&v, s)).collect()
}

fn check_vi(hard: bool) {
    let mut rng = ChaCha8Rng::seed_from_u64(if hard { 7 } else { 3 });
    let p = ViParams {
        h: 5,
        w: 6,
        k: 7,
        gamma: 0.9,
        beta: 1.7,
        l: DEFAULT_STEP_WEIGHTS,
        hard,
    };
    let n = p.h * p.w;
    let r: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..0.3)).collect();
    // Loss = sum over a few cells of c . Q_k(cell, .) with random c.
    let cells = [0usize, 7, 14, 23, 29];
    let coef: Vec<[f64; 9]> = cells
        .iter()
        .map(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
        .collect();
    let loss = |r: &[f64]| -> f64 {
        let q = vi_ref(&p, r);
        cells
            .iter()
            .zip(&coef)
            .map(|(&s, c)| {
                (0..9)
                    .filter_map(|a| q[s][a].map(|v| v * c[a]))
                    .sum::<f64>()
            })
            .sum()
    };
    let r32: Vec<f32> = r.iter().map(|&x| x as f32).collect();
    let mut tape = ViTape::default();
    tape.forward(&p, &r32);
    // Forward agrees with the reference.
    let qref = vi_ref(&p, &r);
    for (s, qs) in qref.iter().enumerate() {
        let q = tape.q_at(&p, &r32, s / p.w, s % p.w);
        for a in 0..9 {
            match qs[a] {
                Some(v) => assert!((q[a] as f64 - v).abs() < 1e-4, "Q mismatch {} vs {v}", q[a]),
                None => assert_eq!(q[a], f32::NEG_INFINITY),
            }
        }
    }
    let gq: Vec<(usize, [f32; 9])> = cells
        .iter()
        .zip(&coef)
        .map(|(&s, c)| (s, std::array::from_fn(|a| c[a] as f32)))
        .collect();
    let mut gr = vec![0.0f32; n];
    tape.backward(&p, &r32, &gq, &mut gr);
    let eps = 1e-6;
    let mut worst = 0.0f64;
    let scale = gr.iter().fold(0.0f32, |m, v| m.max(v.abs())) as f64;
    assert!(scale > 0.1, "gradient should not vanish");
    for i in 0..n {
        let mut rp = r.clone();
        rp[i] += eps;
        let mut rm = r.clone();
        rm[i] -= eps;
        let fd = (loss(&rp) - loss(&rm)) / (2.0 * eps);
        worst = worst.max((fd - gr[i] as f64).abs() / scale);
    }
    println!("VI gradcheck hard={hard}: max |analytic - fd| / max|grad| = {worst:.2e}");
    assert!(worst < 1e-4, "VI backward (hard={hard}) disagrees: {worst}");
}

#[test]
fn soft_vi_backward_matches_finite_differences() {
    check_vi(false);
}

#[test]
fn hard_vi_backward_matches_finite_differences() {
    check_vi(true);
}

/// Plain f64 conv stack (stride 1, zero same padding).
fn net_ref(net: &Net, params: &[f64], input: &[f64], h: usize, w: usize) -> Vec<f64> {
    let mut x = input.to_vec();
    for l in &net.layers {
        let p = (l.kernel / 2) as isize;
        let mut y = vec![0.0; l.cout * h * w];
        for o in 0..l.cout {
            for row in 0..h {
                for col in 0..w {
                    let mut acc = params[l.b_off + o];
                    for i in 0..l.cin {
                        for ky in 0..l.kernel {
                            for kx in 0..l.kernel {
                                let sr = row as isize + ky as isize - p;
                                let sc = col as isize + kx as isize - p;
                                if sr < 0 || sc < 0 || sr >= h as isize || sc >= w as isize {
                                    continue;
                                }
                                let wi =
                                    l.w_off + ((o * l.cin + i) * l.kernel + ky) * l.kernel + kx;
                                acc += params[wi] * x[(i * h + sr as usize) * w + sc as usize];
                            }
                        }
                    }
                    y[(o * h + row) * w + col] = if l.relu { acc.max(0.0) } else { acc };
                }
            }
        }
        x = y;
    }
    x
}

#[test]
fn reward_net_backward_matches_finite_differences() {
    use Activation::{Identity, Relu};
    let net = Net::new(&[
        (3, 4, 3, Relu),
        (4, 3, 5, Relu),
        (3, 2, 1, Relu),
        (2, 1, 3, Identity),
    ])
    .unwrap();
    let (h, w) = (5, 7);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let params: Vec<f64> = (0..net.n_params)
        .map(|_| rng.random_range(-0.6..0.6))
        .collect();
    let input: Vec<f64> = (0..3 * h * w)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let c: Vec<f64> = (0..h * w).map(|_| rng.random_range(-1.0..1.0)).collect();
    let loss = |p: &[f64]| -> f64 {
        net_ref(&net, p, &input, h, w)
            .iter()
            .zip(&c)
            .map(|(a, b)| a * b)
            .sum()
    };
    let p32: Vec<f32> = params.iter().map(|&v| v as f32).collect();
    let in32: Vec<f32> = input.iter().map(|&v| v as f32).collect();
    let mut ws = NetWorkspace::default();
    let out = net.forward(&p32, &in32, h, w, &mut ws).to_vec();
    let rf = net_ref(&net, &params, &input, h, w);
    for (a, b) in out.iter().zip(&rf) {
        assert!((*a as f64 - b).abs() < 1e-4, "forward {a} vs {b}");
    }
    let c32: Vec<f32> = c.iter().map(|&v| v as f32).collect();
    let mut grad = vec![0.0f32; net.n_params];
    net.backward(&p32, h, w, &mut ws, &c32, &mut grad);
    let scale = grad.iter().fold(0.0f32, |m, v| m.max(v.abs())) as f64;
    assert!(scale > 0.1);
    let eps = 1e-6;
    let mut worst = 0.0f64;
    for i in 0..net.n_params {
        let mut pp = params.clone();
        pp[i] += eps;
        let mut pm = params.clone();
        pm[i] -= eps;
        let fd = (loss(&pp) - loss(&pm)) / (2.0 * eps);
        worst = worst.max((fd - grad[i] as f64).abs() / scale);
    }
    println!("reward net gradcheck: max |analytic - fd| / max|grad| = {worst:.2e}");
    assert!(worst < 1e-4, "reward net backward disagrees: {worst}");
}
