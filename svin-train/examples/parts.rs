//! Times the parts of one training sample (development aid).
use std::time::Instant;
use svin_train::nn::presets::{init_params, NetPreset};
use svin_train::nn::{Net, NetWorkspace};
use svin_train::vi::{ViParams, ViTape, DEFAULT_STEP_WEIGHTS};

fn main() {
    for (h, k, preset) in [(32, 64, NetPreset::Gridworld), (64, 150, NetPreset::Bench)] {
        let w = h;
        let net = Net::new(&preset.specs(2)).unwrap();
        let params = init_params(&net, 1);
        let input: Vec<f32> = (0..2 * h * w)
            .map(|i| ((i * 7919) % 101) as f32 / 101.0)
            .collect();
        let mut ws = NetWorkspace::default();
        let p = ViParams {
            h,
            w,
            k,
            gamma: 0.98,
            beta: 1.0,
            l: DEFAULT_STEP_WEIGHTS,
            hard: false,
        };
        let mut tape = ViTape::default();
        let n = 5;
        let t = Instant::now();
        let mut r = Vec::new();
        for _ in 0..n {
            r = net.forward(&params, &input, h, w, &mut ws).to_vec();
        }
        let cnn_f = t.elapsed().as_secs_f64() * 1e3 / n as f64;
        let t = Instant::now();
        for _ in 0..n {
            tape.forward(&p, &r);
        }
        let vi_f = t.elapsed().as_secs_f64() * 1e3 / n as f64;
        let gq: Vec<(usize, [f32; 9])> = (0..40).map(|i| ((i * 97) % (h * w), [0.01; 9])).collect();
        let mut gr = vec![0.0; h * w];
        let t = Instant::now();
        for _ in 0..n {
            tape.backward(&p, &r, &gq, &mut gr);
        }
        let vi_b = t.elapsed().as_secs_f64() * 1e3 / n as f64;
        let mut grad = vec![0.0; net.n_params];
        let t = Instant::now();
        for _ in 0..n {
            net.backward(&params, h, w, &mut ws, &gr, &mut grad);
        }
        let cnn_b = t.elapsed().as_secs_f64() * 1e3 / n as f64;
        println!("{h}x{w} k{k}: per sample ms: cnn fwd {cnn_f:.3} vi fwd {vi_f:.3} vi bwd {vi_b:.3} cnn bwd {cnn_b:.3}");
    }
}
