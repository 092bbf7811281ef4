//! Parity item 1 of DESIGN.md section 7: the trainer's independent reference
//! implementation of the arithmetic contract against svin-core, both backends,
//! bit for bit, on random models and inputs (including inputs that saturate
//! Q16.16, grids smaller than the model's and every kernel size).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use svin_core::model::{Activation, MapChannel, UpdateRule};
use svin_core::{Model, I16F16};
use svin_golden::{self as golden, Backend};
use svin_host::deployed;
use svin_nn::model::{FloatLayer, FloatModel};
use svin_reference::{self as reference, RefInput, RefModel};
use svin_train::quant;

fn random_model(rng: &mut ChaCha8Rng) -> FloatModel {
    let map_channels = if rng.random_bool(0.5) {
        vec![MapChannel::Obstacle]
    } else {
        vec![MapChannel::OrbitalImage, MapChannel::Elevation]
    };
    let n_layers = rng.random_range(1..=3);
    let mut cin = map_channels.len() + 1;
    let mut layers = Vec::new();
    for i in 0..n_layers {
        let last = i + 1 == n_layers;
        let cout = if last { 1 } else { rng.random_range(1..=6) };
        let kernel = [1, 3, 5, 7][rng.random_range(0..4)];
        let n = cout * cin * kernel * kernel;
        let amp: f32 = [0.05, 0.5, 3.0][rng.random_range(0..3)];
        layers.push(FloatLayer {
            in_channels: cin,
            out_channels: cout,
            kernel,
            activation: if !last && rng.random_bool(0.7) {
                Activation::Relu
            } else {
                Activation::Identity
            },
            weights: (0..n).map(|_| rng.random_range(-amp..amp)).collect(),
            biases: (0..cout).map(|_| rng.random_range(-1.0..1.0)).collect(),
        });
        cin = cout;
    }
    let mut step_weights = svin_worlds::DEFAULT_STEP_WEIGHTS;
    if rng.random_bool(0.3) {
        for l in &mut step_weights {
            *l = rng.random_range(0.0..2.0);
        }
    }
    FloatModel {
        grid_height: 16,
        grid_width: 16,
        map_channels,
        gamma: [1.0, 0.98, 0.9, 0.5][rng.random_range(0..4)],
        iterations: rng.random_range(1..=24),
        beta: [1.0, 0.5, 3.0][rng.random_range(0..3)],
        step_weights,
        update: if rng.random_bool(0.5) {
            UpdateRule::Soft
        } else {
            UpdateRule::Hard
        },
        units: None,
        layers,
    }
}

#[test]
fn reference_matches_svin_core_bit_for_bit_on_random_models() {
    let mut wf = deployed::workspace::<f32>();
    let mut wq = deployed::workspace::<I16F16>();
    let (mut compared, mut saturating, mut f32_errors, mut bordered) = (0, 0, 0, 0);
    for seed in 0..120u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let fm = random_model(&mut rng);
        let bytes = quant::quantize(&fm, quant::ScaleRule::MaxAbs).expect("quantize");
        let core = Model::parse(&bytes).expect("svin-core parses the export");
        let refm = RefModel::from_bytes(&bytes).expect("reference decodes");
        let h = rng.random_range(1..=16);
        let w = rng.random_range(1..=16);
        let c = fm.map_channels.len();
        let extreme = seed % 5 == 4;
        let maps: Vec<f32> = (0..c * h * w)
            .map(|_| {
                let v: f32 = rng.random_range(-1.5..1.5);
                if extreme {
                    v * 1.0e5
                } else {
                    v
                }
            })
            .collect();
        let goal = (rng.random_range(0..h), rng.random_range(0..w));
        let start = (rng.random_range(0..h), rng.random_range(0..w));
        let max_rollout = rng.random_range(0..=h * w + 2);
        // Every third plan has border values (half of those with the goal beyond the grid).
        let border: Option<Vec<f32>> = (seed % 3 == 1).then(|| {
            let scale = if extreme { 1.0e5 } else { 20.0 };
            (0..2 * (h + w) + 4)
                .map(|_| -rng.random_range(0.0f32..1.0) * scale)
                .collect()
        });
        let beyond = border.is_some() && seed % 2 == 0;
        let input = RefInput {
            height: h,
            width: w,
            maps: &maps,
            border: border.as_deref(),
            goal: (!beyond).then_some(goal),
            start,
            max_rollout,
        };
        for backend in [Backend::F32, Backend::Q16] {
            let r = reference::run_backend(backend, &refm, &input);
            let mut query = deployed::Query::new(&core, h, w, &maps, goal);
            if let Some(b) = &border {
                query = query.with_border(b);
            }
            if beyond {
                query = query.beyond();
            }
            let k = match backend {
                Backend::F32 => deployed::run_core(&mut wf, &query, start, max_rollout),
                Backend::Q16 => deployed::run_core(&mut wq, &query, start, max_rollout),
            };
            match (r, k) {
                (Ok(r), Ok(k)) => {
                    if let Err(m) = golden::compare(&r, &k) {
                        panic!(
                            "seed {seed} ({h}x{w}, {:?}, k {}, layers {:?}): reference vs svin-core: {m}",
                            fm.update,
                            fm.iterations,
                            fm.layers.iter().map(|l| (l.in_channels, l.out_channels, l.kernel)).collect::<Vec<_>>()
                        );
                    }
                    compared += 1;
                    saturating += usize::from(r.saturations > 0);
                    bordered += usize::from(border.is_some());
                }
                (Err(_), Err(_)) => f32_errors += 1,
                (r, k) => panic!(
                    "seed {seed} {}: one side failed: reference {:?}, svin-core {:?}",
                    backend.name(),
                    r.err(),
                    k.err()
                ),
            }
        }
    }
    eprintln!("{compared} plans equal bit for bit, {saturating} of them saturating Q16.16, {f32_errors} refused by both, {bordered} with border values");
    assert!(compared >= 200, "too few comparisons: {compared}");
    assert!(saturating >= 10, "too few saturating cases: {saturating}");
    assert!(
        bordered >= 60,
        "too few plans with border values: {bordered}"
    );
}

#[test]
fn reference_detects_a_changed_weight() {
    // The check can fail: perturb one int8 weight and the outputs must differ.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let fm = random_model(&mut rng);
    let bytes = quant::quantize(&fm, quant::ScaleRule::MaxAbs).unwrap();
    let a = RefModel::from_bytes(&bytes).unwrap();
    let mut b = a.clone();
    let wt = &mut b.layers[0].weights[0];
    *wt = if *wt == 127 { 126 } else { *wt + 1 };
    let maps: Vec<f32> = (0..fm.map_channels.len() * 64)
        .map(|i| (i % 7) as f32 / 7.0)
        .collect();
    let input = RefInput {
        height: 8,
        width: 8,
        maps: &maps,
        border: None,
        goal: Some((3, 4)),
        start: (7, 0),
        max_rollout: 64,
    };
    let ra = reference::run_q16(&a, &input).unwrap();
    let rb = reference::run_q16(&b, &input).unwrap();
    assert!(golden::compare(&ra, &rb).is_err());
}

#[test]
fn reference_action_table_is_svin_cores() {
    let core: Vec<(i32, i32)> = svin_core::ACTIONS
        .iter()
        .map(|&(dr, dc)| (i32::from(dr), i32::from(dc)))
        .collect();
    assert_eq!(reference::ACTIONS.to_vec(), core);
}
