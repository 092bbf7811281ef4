//! End-to-end training tests on tiny synthetic grid worlds: learning
//! happens, runs are deterministic across thread counts, and a resumed run
//! equals an uninterrupted one bit for bit.

mod train_support;

use svin_metrics::evaluate_float;
use svin_nn::net::presets::NetPreset;
use svin_train::checkpoint::Checkpoint;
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
        wall_weight: 0.0,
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
    svin_nn::float_model::save_float_model(&p, &m).unwrap();
    assert_eq!(svin_nn::float_model::load_float_model(&p).unwrap(), m);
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
    let maps = |d: &[svin_worlds::Demo]| -> std::collections::BTreeSet<usize> {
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

/// The file of an earlier checkpoint version: `magic`, then this version's body
/// without the configuration's last `dropped` bytes (the fields added since), and a
/// fresh CRC.
fn older_checkpoint(ck: &Checkpoint, magic: &[u8; 8], dropped: usize) -> Vec<u8> {
    let now = ck.to_bytes().unwrap();
    let config_end = 8 + postcard::to_allocvec(&ck.config).unwrap().len();
    let mut old = magic.to_vec();
    old.extend_from_slice(&now[8..config_end - dropped]);
    old.extend_from_slice(&now[config_end..now.len() - 4]);
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(&old);
    old.extend_from_slice(&crc.to_le_bytes());
    old
}

#[test]
fn older_checkpoints_resume_without_the_later_fields() {
    let data = tiny_gridworld(6, 8, 9, 9, 3);
    let mut t = Trainer::new(config(4), &data).unwrap();
    t.train_step(&data).unwrap();
    let ck = t.checkpoint(2.0);
    // The config ends with the QAT flag (1 byte, version 3) and the wall weight (an
    // f32, 4 bytes, version 4), both off here.
    assert_eq!(&ck.to_bytes().unwrap()[..8], b"SVINCKP4");
    assert_eq!(
        Checkpoint::from_bytes(&older_checkpoint(&ck, b"SVINCKP3", 4)).unwrap(),
        ck
    );
    assert_eq!(
        Checkpoint::from_bytes(&older_checkpoint(&ck, b"SVINCKP2", 5)).unwrap(),
        ck
    );
    // A QAT run of version 3 keeps its flag.
    let mut qat = ck.clone();
    qat.config.qat = true;
    assert_eq!(
        Checkpoint::from_bytes(&older_checkpoint(&qat, b"SVINCKP3", 4)).unwrap(),
        qat
    );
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
    let ck = svin_train::checkpoint::Checkpoint::from_bytes(&t.checkpoint(1.0).to_bytes().unwrap())
        .unwrap();
    assert!(ck.config.qat);
    assert_eq!(ck.model, float);
    let mut resumed = Trainer::resume(ck, &data).unwrap();
    t.train_step(&data).unwrap();
    resumed.train_step(&data).unwrap();
    assert_eq!(resumed.params(), t.params());
}

/// Mean wall loss (the policy's log-odds of stepping onto impassable ground, at
/// every passable cell next to it) of a model over the test maps.
fn mean_wall_loss(t: &Trainer, data: &svin_worlds::Dataset) -> f64 {
    use svin_nn::float_plan::{float_reward, FloatScratch, Setup};
    use svin_train::wall_loss::{avoid_loss, wall_moves};
    let model = t.model().unwrap();
    let (h, w) = (data.meta.height, data.meta.width);
    let setup = Setup::from_model(&model, h, w).unwrap();
    let params = setup.net.params_of(&model);
    let (mut sum, mut n) = (0.0, 0);
    for d in &data.test {
        let map = &data.maps[d.map];
        let goal = (d.goal.0 as usize, d.goal.1 as usize);
        let r = float_reward(
            &setup,
            &params,
            &map.layers,
            goal,
            &mut FloatScratch::default(),
        );
        let mut tape = svin_nn::vi::ViTape::default();
        tape.forward(&setup.vi, &r);
        for (cell, mask) in wall_moves(&map.cost, h, w) {
            let q = tape.q_at(&setup.vi, &r, cell as usize / w, cell as usize % w);
            sum += avoid_loss(&q, mask).0;
            n += 1;
        }
    }
    sum / n as f64
}

#[test]
fn wall_term_keeps_the_policy_off_impassable_cells() {
    let data = tiny_gridworld(30, 10, 10, 10, 3);
    // The trainer itself refuses a weight that is no weight, whoever calls it.
    for bad in [f32::NAN, -1.0, f32::INFINITY] {
        let c = TrainConfig {
            wall_weight: bad,
            ..config(8)
        };
        assert!(Trainer::new(c, &data).is_err(), "wall weight {bad}");
    }
    let mut plain = Trainer::new(config(8), &data).unwrap();
    let mut walled = Trainer::new(
        TrainConfig {
            wall_weight: 2.0,
            ..config(8)
        },
        &data,
    )
    .unwrap();
    for _ in 0..150 {
        plain.train_step(&data).unwrap();
        walled.train_step(&data).unwrap();
    }
    let (a, b) = (
        mean_wall_loss(&plain, &data),
        mean_wall_loss(&walled, &data),
    );
    println!("held-out wall loss: paper's loss {a:.4}, with the wall term {b:.4}");
    assert!(b < 0.7 * a, "wall loss {a} -> {b}");
    // The demonstrations are still learned.
    let after = evaluate_float(&walled.model().unwrap(), &data, &data.test).unwrap();
    assert!(after.accuracy > 0.5, "test accuracy {}", after.accuracy);
}
