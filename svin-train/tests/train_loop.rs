//! End-to-end training tests on tiny synthetic grid worlds: learning
//! happens, runs are deterministic across thread counts, and a resumed run
//! equals an uninterrupted one bit for bit.

mod train_support;

use svin_train::io::Checkpoint;
use svin_train::metrics::evaluate_float;
use svin_train::nn::presets::NetPreset;
use svin_train::train::{TrainConfig, Trainer};
use train_support::tiny_gridworld;

fn config(seed: u64) -> TrainConfig {
    TrainConfig {
        net: NetPreset::Gridworld,
        lr: 0.01,
        batch: 10,
        k: 16,
        gamma: 0.98,
        beta: 1.0,
        hard: false,
        seed,
        schedule: svin_train::schedule::LrSchedule::Constant,
        validation: svin_train::selection::ValidationSplit::NONE,
        qat: false,
    }
}

#[test]
fn training_reduces_loss_and_beats_chance() {
    let data = tiny_gridworld(40, 10, 10, 10, 1);
    let mut t = Trainer::new(config(5), &data).unwrap();
    let before = evaluate_float(&t.model().unwrap(), &data, &data.test).unwrap();
    let mut first = 0.0;
    let mut last = 0.0;
    for s in 0..300 {
        let l = t.train_step(&data).unwrap();
        if s < 20 {
            first += l / 20.0;
        }
        if s >= 280 {
            last += l / 20.0;
        }
    }
    let after = evaluate_float(&t.model().unwrap(), &data, &data.test).unwrap();
    println!("before {before:?}\nafter {after:?}\ntrain loss {first:.3} -> {last:.3}");
    assert!(last < 0.7 * first, "training loss {first} -> {last}");
    assert!(after.loss < before.loss);
    // 9 actions: chance is about 0.11-0.2; demand far more.
    assert!(after.accuracy > 0.6, "test accuracy {}", after.accuracy);
    assert!(
        after.rollout_success > 0.5,
        "rollout success {}",
        after.rollout_success
    );
    assert!(after.cost_ratio >= 1.0 - 1e-9);
}

#[test]
fn same_seed_same_bits_any_thread_count() {
    let data = tiny_gridworld(6, 8, 9, 9, 2);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut c = config(9);
            c.net = NetPreset::Terrain;
            let mut t = Trainer::new(c, &data).unwrap();
            for _ in 0..5 {
                t.train_step(&data).unwrap();
            }
            t.params().to_vec()
        })
    };
    let a = run(1);
    let b = run(3);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn resumed_run_equals_uninterrupted_run() {
    let data = tiny_gridworld(6, 8, 9, 9, 3);
    let mut c = config(4);
    c.hard = true;
    let mut full = Trainer::new(c.clone(), &data).unwrap();
    // batch 10 over ~40 demos: 12 steps cross epoch boundaries.
    for _ in 0..12 {
        full.train_step(&data).unwrap();
    }
    let mut first = Trainer::new(c, &data).unwrap();
    for _ in 0..7 {
        first.train_step(&data).unwrap();
    }
    let bytes = first.checkpoint(1.5).to_bytes().unwrap();
    drop(first);
    let ck = Checkpoint::from_bytes(&bytes).unwrap();
    assert_eq!(ck.step, 7);
    let mut resumed = Trainer::resume(ck, &data).unwrap();
    for _ in 0..5 {
        resumed.train_step(&data).unwrap();
    }
    assert_eq!(resumed.step, full.step);
    assert!(resumed
        .params()
        .iter()
        .zip(full.params())
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    // Corruption is caught.
    let mut bad = bytes.clone();
    bad[40] ^= 1;
    assert!(Checkpoint::from_bytes(&bad).is_err());
    assert!(Checkpoint::from_bytes(&bytes[..bytes.len() - 1]).is_err());
}

#[test]
fn model_json_round_trips_exactly() {
    let data = tiny_gridworld(4, 5, 8, 8, 6);
    let mut c = config(1);
    c.net = NetPreset::Terrain;
    let mut t = Trainer::new(c, &data).unwrap();
    for _ in 0..3 {
        t.train_step(&data).unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("model.json");
    let m = t.model().unwrap();
    svin_train::io::save_float_model(&p, &m).unwrap();
    assert_eq!(svin_train::io::load_float_model(&p).unwrap(), m);
}

#[test]
fn validation_maps_are_held_out_of_training() {
    let data = tiny_gridworld(20, 5, 8, 8, 3);
    let mut c = config(1);
    c.validation = svin_train::selection::ValidationSplit {
        fraction: 0.25,
        seed: 7,
    };
    let t = Trainer::new(c, &data).unwrap();
    let (train, val) = (t.training_demos(&data, 0), t.validation_demos(&data, 0));
    assert_eq!(train.len() + val.len(), data.train.len());
    assert_eq!(t.train_len(), train.len());
    let maps = |d: &[svin_train::data::Demo]| -> std::collections::BTreeSet<usize> {
        d.iter().map(|d| d.map).collect()
    };
    assert_eq!(maps(&val).len(), 4);
    assert!(maps(&val).is_disjoint(&maps(&train)));
    assert_eq!(t.validation_demos(&data, 3).len(), 3);
}

#[test]
fn warm_start_takes_the_weights_and_keeps_its_own_vi_settings() {
    let data = tiny_gridworld(6, 8, 9, 9, 5);
    let mut hard = config(2);
    hard.hard = true;
    let mut vin = Trainer::new(hard, &data).unwrap();
    for _ in 0..4 {
        vin.train_step(&data).unwrap();
    }
    let trained = vin.model().unwrap();
    let mut svin = Trainer::new(config(3), &data).unwrap();
    assert_ne!(svin.params(), vin.params());
    svin.init_weights_from(&trained).unwrap();
    assert_eq!(svin.params(), vin.params());
    let m = svin.model().unwrap();
    assert_eq!(m.layers, trained.layers);
    assert_eq!(m.update, svin_core::model::UpdateRule::Soft);
    // It trains on from there, under soft VI.
    let l = svin.train_step(&data).unwrap();
    assert!(l.is_finite());

    // Another net's weights are refused, and the run is left as it was.
    let mut c = config(3);
    c.net = NetPreset::Terrain;
    let mut other = Trainer::new(c, &data).unwrap();
    let before = other.params().to_vec();
    let e = other.init_weights_from(&trained).unwrap_err();
    assert!(format!("{e:#}").contains("layers"), "{e:#}");
    assert_eq!(other.params(), &before[..]);
    // Only before the first step.
    assert!(svin.init_weights_from(&trained).is_err());
}

#[test]
fn version_2_checkpoints_resume_without_qat() {
    let data = tiny_gridworld(6, 8, 9, 9, 3);
    let mut t = Trainer::new(config(4), &data).unwrap();
    t.train_step(&data).unwrap();
    let ck = t.checkpoint(2.0);
    let v3 = ck.to_bytes().unwrap();
    // Version 2 is version 3 without the config's last field, the one-byte QAT flag.
    let flag = 8 + postcard::to_allocvec(&ck.config).unwrap().len() - 1;
    assert_eq!(v3[flag], 0);
    let mut v2 = b"SVINCKP2".to_vec();
    v2.extend_from_slice(&v3[8..flag]);
    v2.extend_from_slice(&v3[flag + 1..v3.len() - 4]);
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(&v2);
    v2.extend_from_slice(&crc.to_le_bytes());
    assert_eq!(Checkpoint::from_bytes(&v2).unwrap(), ck);
}

#[test]
fn qat_trains_the_float_weights_and_saves_their_int8_rounding() {
    use svin_train::quant::{dequantized, quantize_layers, ScaleRule};
    let data = tiny_gridworld(6, 8, 9, 9, 4);
    let mut c = config(6);
    c.net = NetPreset::Terrain;
    c.qat = true;
    let mut t = Trainer::new(c.clone(), &data).unwrap();
    let mut plain = Trainer::new(
        TrainConfig {
            qat: false,
            ..c.clone()
        },
        &data,
    )
    .unwrap();
    for _ in 0..4 {
        t.train_step(&data).unwrap();
        plain.train_step(&data).unwrap();
    }
    // The forward pass saw the rounded weights, so the run went elsewhere.
    assert_ne!(t.params(), plain.params());
    let float = t.float_model();
    let saved = t.model().unwrap();
    assert_ne!(saved.layers, float.layers);
    assert_eq!(saved, dequantized(&float, ScaleRule::MaxAbs).unwrap());
    // Exporting the saved model gives the int8 weights the run trained through.
    let (a, b) = (
        quantize_layers(&saved, ScaleRule::MaxAbs).unwrap(),
        quantize_layers(&float, ScaleRule::MaxAbs).unwrap(),
    );
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.weights, y.weights);
        for (s, r) in x.scales.iter().zip(&y.scales) {
            assert!((s - r).abs() <= r * 2.0 * f32::EPSILON, "{s} vs {r}");
        }
    }
    // The checkpoint holds the float weights, and a resumed run goes on bit for bit.
    let ck =
        svin_train::io::Checkpoint::from_bytes(&t.checkpoint(1.0).to_bytes().unwrap()).unwrap();
    assert!(ck.config.qat);
    assert_eq!(ck.model, float);
    let mut resumed = Trainer::resume(ck, &data).unwrap();
    t.train_step(&data).unwrap();
    resumed.train_step(&data).unwrap();
    assert_eq!(resumed.params(), t.params());
}
