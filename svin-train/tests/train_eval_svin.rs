//! `eval` of an exported `.svin` model through svin-core agrees with the
//! float model it was quantized from.

mod train_support;

use svin_core::model::*;
use svin_host::deployed::Arithmetic;
use svin_metrics::evaluate_float;
use svin_nn::net::presets::NetPreset;
use svin_train::cli::eval_svin::evaluate_svin;
use svin_train::train::{TrainConfig, Trainer};
use train_support::tiny_gridworld;

/// Per-output-channel symmetric int8 quantization (test-only exporter).
fn export(m: &svin_nn::model::FloatModel) -> Vec<u8> {
    let qs: Vec<(Vec<u8>, Vec<f32>)> = m
        .layers
        .iter()
        .map(|l| {
            let per = l.weights.len() / l.out_channels;
            let mut bytes = Vec::new();
            let mut scales = Vec::new();
            for o in 0..l.out_channels {
                let ws = &l.weights[o * per..(o + 1) * per];
                let mx = ws.iter().fold(0.0f32, |a, v| a.max(v.abs())).max(1e-12);
                let s = mx / 127.0;
                scales.push(s);
                bytes.extend(ws.iter().map(|v| ((v / s).round() as i8) as u8));
            }
            (bytes, scales)
        })
        .collect();
    let file = ModelFile {
        magic: MODEL_MAGIC,
        version: MODEL_FORMAT_VERSION,
        config: ModelConfig {
            grid_height: m.grid_height as u16,
            grid_width: m.grid_width as u16,
            map_channels: heapless::Vec::from_slice(&m.map_channels).unwrap(),
            gamma: m.gamma,
            iterations: m.iterations as u16,
            beta: m.beta,
            step_weights: m.step_weights,
            update: m.update,
            action_model: ActionModel::KingWithStay,
            units: m.units(),
        },
        layers: m
            .layers
            .iter()
            .zip(&qs)
            .map(|(l, (b, s))| LayerSpec {
                in_channels: l.in_channels as u8,
                out_channels: l.out_channels as u8,
                kernel: l.kernel as u8,
                activation: l.activation,
                weights: b,
                scales: heapless::Vec::from_slice(s).unwrap(),
                biases: heapless::Vec::from_slice(&l.biases).unwrap(),
            })
            .collect(),
    };
    svin_testkit::model::encode(&file)
}

#[test]
fn svin_backends_track_the_float_model() {
    let data = tiny_gridworld(30, 10, 10, 10, 8);
    let config = TrainConfig {
        net: NetPreset::Gridworld,
        lr: 0.01,
        batch: 10,
        k: 16,
        gamma: 0.98,
        beta: 1.0,
        hard: false,
        seed: 2,
        schedule: svin_train::schedule::LrSchedule::Constant,
        validation: svin_train::selection::ValidationSplit::NONE,
        qat: false,
        wall_weight: 0.0,
    };
    let mut t = Trainer::new(config, &data).unwrap();
    for _ in 0..150 {
        t.train_step(&data).unwrap();
    }
    let m = t.model().unwrap();
    let float = evaluate_float(&m, &data, &data.test).unwrap();
    let bytes = export(&m);
    let f32r = evaluate_svin(&bytes, Arithmetic::F32, &data, &data.test).unwrap();
    let q16 = evaluate_svin(&bytes, Arithmetic::Q16, &data, &data.test).unwrap();
    println!("float {float:?}\nsvin-f32 {f32r:?}\nsvin-q16 {q16:?}");
    assert!(float.accuracy > 0.5);
    for r in [&f32r, &q16] {
        assert_eq!(r.states, float.states);
        assert!(
            (r.accuracy - float.accuracy).abs() < 0.05,
            "{r:?} vs {float:?}"
        );
        assert!((r.rollout_success - float.rollout_success).abs() < 0.1);
    }
    let mut bad = bytes.clone();
    bad[10] ^= 1;
    assert!(evaluate_svin(&bad, Arithmetic::F32, &data, &data.test).is_err());
}
