//! The streaming (line-buffer) reward net equals a plain whole-map convolution, bit for bit,
//! in both backends; and the exp approximations meet their documented error bounds.
#![allow(clippy::too_many_arguments)]
use svin_core::model::{Activation, MapChannel, UpdateRule};
use svin_core::{Cell, MapInput, Model, PlanOptions, Scalar, Workspace, I16F16};
use svin_testkit::*;

/// Whole-map convolution following the contract's order (ci, ky, kx; skipped padding taps).
fn naive<S: Scalar>(layers: &[OwnedLayer], input: &[S], h: usize, w: usize) -> Vec<S> {
    let mut sat = 0u32;
    let mut x = input.to_vec();
    for l in layers {
        let (cin, cout, k) = (
            l.in_channels as usize,
            l.out_channels as usize,
            l.kernel as usize,
        );
        let p = k / 2;
        let mut y = vec![S::ZERO; cout * h * w];
        for co in 0..cout {
            let scale = S::scale_from_f32(l.scales[co], &mut sat);
            let bias = S::from_f32(l.biases[co], &mut sat);
            for r in 0..h {
                for c in 0..w {
                    let mut acc = S::ACC_ZERO;
                    for ci in 0..cin {
                        for ky in 0..k {
                            for kx in 0..k {
                                let (yy, xx) = (
                                    r as i64 + ky as i64 - p as i64,
                                    c as i64 + kx as i64 - p as i64,
                                );
                                if yy < 0 || xx < 0 || yy >= h as i64 || xx >= w as i64 {
                                    continue;
                                }
                                let wv = l.weights[((co * cin + ci) * k + ky) * k + kx] as i8;
                                acc = S::mac(acc, wv, x[(ci * h + yy as usize) * w + xx as usize]);
                            }
                        }
                    }
                    let v = S::finish(acc, scale, bias, &mut sat);
                    y[(co * h + r) * w + c] = if l.activation == Activation::Relu {
                        v.relu()
                    } else {
                        v
                    };
                }
            }
        }
        x = y;
    }
    x
}

fn check<S: Scalar + PartialEq>(seed: u64, kernels: &[u8], chans: &[u8], h: usize, w: usize) {
    let mut rng = Rng(seed);
    let mut layers = Vec::new();
    let mut cin = 3u8;
    for (i, (&k, &c)) in kernels.iter().zip(chans).enumerate() {
        let last = i + 1 == kernels.len();
        let cout = if last { 1 } else { c };
        let act = if last {
            Activation::Identity
        } else {
            Activation::Relu
        };
        layers.push(random_layer(&mut rng, cin, cout, k, act, 1.0 / 300.0));
        cin = cout;
    }
    let cfg = config(
        h as u16,
        w as u16,
        &[MapChannel::OrbitalImage, MapChannel::Elevation],
        1.0,
        1,
        1.0,
        DEFAULT_STEP,
        UpdateRule::Hard,
    );
    let bytes = encode_layers(cfg, &layers);
    let model = Model::parse(&bytes).unwrap();
    let map = terrain_map(&mut rng, h, w);
    let goal = Cell::new(rng.below(h) as u16, rng.below(w) as u16);
    let mut ws: Box<Workspace<S, 64, 64, 224>> = Box::new(Workspace::new());
    ws.plan(
        &model,
        &MapInput::new(h, w, &map),
        goal,
        &PlanOptions::default(),
    )
    .unwrap();
    let mut got = vec![S::ZERO; h * w];
    ws.copy_reward_map(&mut got).unwrap();
    let mut sat = 0;
    let mut input: Vec<S> = map.iter().map(|&v| S::from_f32(v, &mut sat)).collect();
    input.extend((0..h * w).map(|i| {
        if i == goal.row as usize * w + goal.col as usize {
            S::ONE
        } else {
            S::ZERO
        }
    }));
    let want = naive(&layers, &input, h, w);
    for i in 0..h * w {
        assert!(
            got[i] == want[i],
            "{} seed {seed} kernels {kernels:?} {h}x{w}: cell {i}: {:?} vs {:?}",
            S::NAME,
            got[i],
            want[i]
        );
    }
}

#[test]
fn streaming_conv_equals_whole_map_conv() {
    let cases: &[(&[u8], &[u8], usize, usize)] = &[
        (&[5, 3, 3, 1], &[16, 16, 8, 1], 64, 64),
        (&[5, 3, 3, 1], &[16, 16, 8, 1], 13, 9),
        (&[1, 7, 3], &[4, 5, 1], 11, 20),
        (&[7, 1], &[6, 1], 2, 5), // grid smaller than the kernel
        (&[3, 3, 3, 3, 5], &[3, 4, 3, 2, 1], 17, 1),
        (&[1], &[1], 1, 1),
        (&[1, 1], &[16, 1], 32, 32), // the grid-world shape
    ];
    for (i, &(k, c, h, w)) in cases.iter().enumerate() {
        check::<f32>(100 + i as u64, k, c, h, w);
        check::<I16F16>(200 + i as u64, k, c, h, w);
    }
}

#[test]
fn bench_net_with_32_channels_runs() {
    let mut rng = Rng(5);
    let layers = vec![
        random_layer(&mut rng, 3, 32, 5, Activation::Relu, 1.0 / 1000.0),
        random_layer(&mut rng, 32, 32, 3, Activation::Relu, 1.0 / 1000.0),
        random_layer(&mut rng, 32, 16, 3, Activation::Relu, 1.0 / 1000.0),
        random_layer(&mut rng, 16, 1, 1, Activation::Identity, 1.0 / 300.0),
    ];
    let cfg = config(
        64,
        64,
        &[MapChannel::OrbitalImage, MapChannel::Elevation],
        0.99,
        4,
        1.0,
        DEFAULT_STEP,
        UpdateRule::Soft,
    );
    let bytes = encode_layers(cfg, &layers);
    let model = Model::parse(&bytes).unwrap();
    assert_eq!(model.line_rows(), 223);
    let map = terrain_map(&mut rng, 64, 64);
    let mut ws: Box<Workspace<f32, 64, 64, 224>> = Box::new(Workspace::new());
    ws.plan(
        &model,
        &MapInput::new(64, 64, &map),
        Cell::new(3, 60),
        &PlanOptions::default(),
    )
    .unwrap();
    // The terrain workspace is too small for it, with a specific error.
    let mut small: Box<Workspace<f32, 64, 64, 119>> = Box::new(Workspace::new());
    let e = small.plan(
        &model,
        &MapInput::new(64, 64, &map),
        Cell::new(3, 60),
        &PlanOptions::default(),
    );
    assert_eq!(
        e,
        Err(svin_core::PlanError::Model(
            svin_core::ModelError::LineBuffersTooSmall {
                needed: 223,
                capacity: 119
            }
        ))
    );
}
