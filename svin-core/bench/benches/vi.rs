//! Soft value iteration on 64x64 with k = 150 (the paper's terrain setting), f32 and Q16.16,
//! reported as cell updates per second (criterion "elements/s" = 64 * 64 * 150 per plan).
//! Run: `cargo bench -p svin-core-bench --bench vi`.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use svin_core::model::UpdateRule;
use svin_core::{Cell, MapInput, Model, PlanOptions, Scalar, Workspace, I16F16};
use svin_testkit::{direct_reward_model, DEFAULT_STEP};

const H: usize = 64;
const W: usize = 64;
const K: u16 = 150;

/// Model whose reward is map channel 0 (a 1x1 conv: 4096 MACs, negligible next to VI).
fn model_bytes() -> Vec<u8> {
    direct_reward_model(
        H as u16,
        W as u16,
        1.0,
        K,
        1.0,
        DEFAULT_STEP,
        UpdateRule::Soft,
    )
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
    let bytes = model_bytes();
    let model = Model::parse(&bytes).unwrap();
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
