//! Criterion benchmark of one full training step (forward, backward, Adam)
//! for the two configurations of `svin-train bench` (see `svin_train::bench`).
//! Run: `cargo bench -p svin-train --bench train_step`.

use criterion::{criterion_group, criterion_main, Criterion};
use svin_train::bench::{BenchCase, BenchConfig};

fn train_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("train_step");
    g.sample_size(10);
    for cfg in [BenchConfig::Gridworld, BenchConfig::Terrain] {
        let mut case = BenchCase::new(cfg);
        g.bench_function(cfg.name(), |b| b.iter(|| case.step()));
    }
    g.finish();
}

criterion_group!(benches, train_step);
criterion_main!(benches);
