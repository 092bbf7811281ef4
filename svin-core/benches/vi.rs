//! Soft value iteration on 64x64 with k = 150 (the paper's terrain setting), f32 and Q16.16,
//! reported as cell updates per second (criterion "elements/s" = 64 * 64 * 150 per plan).
//! Run: `cargo bench -p svin-core --features fixed --bench vi`.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use svin_core::model::*;
use svin_core::{Cell, MapInput, Model, PlanOptions, Scalar, Workspace, I16F16};

const H: usize = 64;
const W: usize = 64;
const K: u16 = 150;

/// Model whose reward is map channel 0 (a 1x1 conv: 4096 MACs, negligible next to VI).
fn model_bytes(buf: &mut [u8]) -> &[u8] {
    let s2 = core::f32::consts::SQRT_2;
    let file = ModelFile {
        magic: MODEL_MAGIC,
        version: MODEL_FORMAT_VERSION,
        config: ModelConfig {
            grid_height: H as u16,
            grid_width: W as u16,
            map_channels: heapless::Vec::from_slice(&[MapChannel::Elevation]).unwrap(),
            gamma: 1.0,
            iterations: K,
            beta: 1.0,
            step_weights: [1.0, 1.0, s2, 1.0, s2, 1.0, s2, 1.0, s2],
            update: UpdateRule::Soft,
            action_model: ActionModel::KingWithStay,
        },
        layers: heapless::Vec::from_slice(&[LayerSpec {
            in_channels: 2,
            out_channels: 1,
            kernel: 1,
            activation: Activation::Identity,
            weights: &[1, 0],
            scales: heapless::Vec::from_slice(&[1.0]).unwrap(),
            biases: heapless::Vec::from_slice(&[0.0]).unwrap(),
        }])
        .unwrap(),
    };
    postcard::to_slice_crc32(&file, buf, MODEL_CRC.digest()).unwrap()
}

fn cost_map() -> Vec<f32> {
    (0..H * W)
        .map(|i| {
            let (r, c) = ((i / W) as f32, (i % W) as f32);
            -(0.1 + 0.5 * ((r * 0.2).sin() * (c * 0.15).cos()).abs())
        })
        .collect()
}

fn bench_backend<S: Scalar>(c: &mut Criterion, name: &str) {
    let mut buf = [0u8; 256];
    let model = Model::parse(model_bytes(&mut buf)).unwrap();
    let map = cost_map();
    let mut ws: Box<Workspace<S, H, W, 2>> = Box::new(Workspace::new());
    let mut g = c.benchmark_group("soft_vi_64x64_k150");
    g.throughput(Throughput::Elements((H * W) as u64 * u64::from(K)));
    g.sample_size(10);
    g.bench_function(name, |b| {
        b.iter(|| {
            let rep = ws
                .plan(
                    &model,
                    &MapInput::new(H, W, black_box(&map)),
                    Cell::new(60, 60),
                    &PlanOptions::default(),
                )
                .unwrap();
            black_box(rep)
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_backend::<f32>(c, "f32");
    bench_backend::<I16F16>(c, "q16.16");
}

criterion_group!(vi, benches);
criterion_main!(vi);
