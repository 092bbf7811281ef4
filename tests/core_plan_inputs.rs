//! Plan, query and rollout with every bad input the API admits: a specific error or
//! a reported saturation, never a wrap or a panic.
#![allow(clippy::too_many_arguments)]
use svin_core::model::*;
use svin_core::{Cell, MapInput, PlanError, PlanOptions, Scalar, Stage, Workspace, I16F16};
use svin_testkit::*;

type WsF = Workspace<f32, 16, 16, 40>;
type WsQ = Workspace<I16F16, 16, 16, 40>;

fn model_bytes(rule: UpdateRule) -> Vec<u8> {
    let mut rng = Rng(8);
    let layers = vec![
        random_layer(&mut rng, 3, 4, 3, Activation::Relu, 0.01),
        random_layer(&mut rng, 4, 1, 1, Activation::Identity, 0.01),
    ];
    encode_layers(
        config(
            16,
            16,
            &[MapChannel::OrbitalImage, MapChannel::Elevation],
            1.0,
            20,
            1.0,
            DEFAULT_STEP,
            rule,
        ),
        &layers,
    )
}

fn bad_inputs<S: Scalar>() {
    let bytes = model_bytes(UpdateRule::Soft);
    let model = Model::parse(&bytes).unwrap();
    let mut ws: Box<Workspace<S, 16, 16, 40>> = Box::new(Workspace::new());
    let opts = PlanOptions::default();
    let good = vec![0.5f32; 2 * 8 * 8];
    let g = Cell::new(1, 1);
    // Queries before any plan.
    assert_eq!(ws.value(g), Err(PlanError::NotPlanned));
    let mut path: heapless::Vec<Cell, 8> = heapless::Vec::new();
    assert_eq!(
        ws.policy().rollout(g, 8, &mut path),
        Err(PlanError::NotPlanned)
    );
    // Dimensions.
    assert_eq!(
        ws.plan(&model, &MapInput::new(0, 8, &[]), g, &opts),
        Err(PlanError::EmptyGrid)
    );
    assert_eq!(
        ws.plan(&model, &MapInput::new(8, 0, &[]), g, &opts),
        Err(PlanError::EmptyGrid)
    );
    let big = vec![0.0f32; 2 * 17 * 8];
    assert_eq!(
        ws.plan(&model, &MapInput::new(17, 8, &big), g, &opts),
        Err(PlanError::GridTooLarge {
            height: 17,
            width: 8,
            cap_height: 16,
            cap_width: 16
        })
    );
    assert_eq!(
        ws.plan(
            &model,
            &MapInput::new(usize::MAX, usize::MAX, &big),
            g,
            &opts
        ),
        Err(PlanError::GridTooLarge {
            height: usize::MAX,
            width: usize::MAX,
            cap_height: 16,
            cap_width: 16
        })
    );
    assert_eq!(
        ws.plan(&model, &MapInput::new(8, 8, &good[1..]), g, &opts),
        Err(PlanError::MapSize {
            expected: 128,
            found: 127
        })
    );
    assert_eq!(
        ws.plan(&model, &MapInput::new(8, 7, &good), g, &opts),
        Err(PlanError::MapSize {
            expected: 112,
            found: 128
        })
    );
    // Non-finite values anywhere.
    for (i, v) in [
        (0usize, f32::NAN),
        (77, f32::INFINITY),
        (127, f32::NEG_INFINITY),
    ] {
        let mut m = good.clone();
        m[i] = v;
        assert_eq!(
            ws.plan(&model, &MapInput::new(8, 8, &m), g, &opts),
            Err(PlanError::NonFiniteInput { index: i })
        );
    }
    // Goal outside the runtime grid (inside the capacity) and far outside.
    for goal in [
        Cell::new(8, 0),
        Cell::new(0, 8),
        Cell::new(u16::MAX, u16::MAX),
    ] {
        assert_eq!(
            ws.plan(&model, &MapInput::new(8, 8, &good), goal, &opts),
            Err(PlanError::GoalOutOfBounds(goal))
        );
    }
    // Tolerance.
    for t in [f32::NAN, -1.0, f32::INFINITY] {
        assert_eq!(
            ws.plan(
                &model,
                &MapInput::new(8, 8, &good),
                g,
                &PlanOptions {
                    early_stop_tol: Some(t)
                }
            ),
            Err(PlanError::BadTolerance)
        );
    }
    // A good plan, then bad queries.
    ws.plan(&model, &MapInput::new(8, 8, &good), g, &opts)
        .unwrap();
    for c in [Cell::new(8, 0), Cell::new(0, 8), Cell::new(u16::MAX, 0)] {
        assert_eq!(ws.value(c), Err(PlanError::CellOutOfBounds(c)));
        assert_eq!(ws.reward(c), Err(PlanError::CellOutOfBounds(c)));
        assert_eq!(
            ws.q_values(c).map(|_| ()),
            Err(PlanError::CellOutOfBounds(c))
        );
        assert_eq!(ws.greedy_action(c), Err(PlanError::CellOutOfBounds(c)));
        assert_eq!(
            ws.policy().rollout(c, 8, &mut path),
            Err(PlanError::CellOutOfBounds(c))
        );
        assert!(path.is_empty());
    }
    let mut out = vec![S::ZERO; 63];
    assert_eq!(
        ws.copy_value_map(&mut out),
        Err(PlanError::OutputSize {
            expected: 64,
            found: 63
        })
    );
    let mut pol = vec![0u8; 65];
    assert_eq!(
        ws.copy_policy_map(&mut pol),
        Err(PlanError::OutputSize {
            expected: 64,
            found: 65
        })
    );
    // A failed plan leaves no stale results behind.
    assert_eq!(
        ws.plan(&model, &MapInput::new(8, 8, &good[1..]), g, &opts),
        Err(PlanError::MapSize {
            expected: 128,
            found: 127
        })
    );
    assert_eq!(ws.value(g), Err(PlanError::NotPlanned));
}

#[test]
fn bad_inputs_f32() {
    bad_inputs::<f32>();
}

#[test]
fn bad_inputs_q16() {
    bad_inputs::<I16F16>();
}

/// Maximum-magnitude inputs: Q16.16 saturates and says so; f32 refuses the overflow.
#[test]
fn extreme_values() {
    for rule in [UpdateRule::Soft, UpdateRule::Hard] {
        let bytes = model_bytes(rule);
        let model = Model::parse(&bytes).unwrap();
        for fill in [f32::MAX, -f32::MAX, 32767.0, -32768.0, 1e-45] {
            let map = vec![fill; 2 * 16 * 16];
            let input = MapInput::new(16, 16, &map);
            let mut wq: Box<WsQ> = Box::new(Workspace::new());
            let rep = wq
                .plan(&model, &input, Cell::new(0, 0), &PlanOptions::default())
                .unwrap();
            if fill.abs() > 32767.0 {
                assert!(rep.saturations > 0, "{fill}: {rep:?}");
            }
            let mut path: heapless::Vec<Cell, 300> = heapless::Vec::new();
            wq.policy()
                .rollout(Cell::new(15, 15), 300, &mut path)
                .unwrap();
            let mut wf: Box<WsF> = Box::new(Workspace::new());
            match wf.plan(&model, &input, Cell::new(0, 0), &PlanOptions::default()) {
                Ok(_) => {
                    wf.policy()
                        .rollout(Cell::new(15, 15), 300, &mut path)
                        .unwrap();
                }
                Err(PlanError::NonFinite { .. }) => {}
                Err(e) => panic!("{fill}: {e:?}"),
            }
        }
    }
    // Huge rewards directly: f32 refuses with the stage, Q16.16 saturates.
    let bytes = direct_reward_model(4, 4, 1.0, 50, 1.0, DEFAULT_STEP, UpdateRule::Hard);
    let model = Model::parse(&bytes).unwrap();
    let map = vec![-3e38f32; 16];
    let mut wf: Box<WsF> = Box::new(Workspace::new());
    assert_eq!(
        wf.plan(
            &model,
            &MapInput::new(4, 4, &map),
            Cell::new(0, 0),
            &PlanOptions::default()
        ),
        Err(PlanError::NonFinite {
            stage: Stage::ValueIteration
        })
    );
    let mut wq: Box<WsQ> = Box::new(Workspace::new());
    let rep = wq
        .plan(
            &model,
            &MapInput::new(4, 4, &map),
            Cell::new(0, 0),
            &PlanOptions::default(),
        )
        .unwrap();
    assert!(rep.saturations > 0);
    // Saturation means clamping, never wrapping: every value is at the negative rail or in range,
    // and V (-inf in exact arithmetic) is pinned at the minimum instead of wrapping positive.
    assert_eq!(wq.value(Cell::new(2, 2)).unwrap(), I16F16::MIN);
    // Huge model parameters: beta, l_a, biases, scales at the f32 limits.
    let mut rng = Rng(9);
    let mut layers = vec![
        random_layer(&mut rng, 2, 3, 3, Activation::Relu, 0.01),
        random_layer(&mut rng, 3, 1, 1, Activation::Identity, 0.01),
    ];
    layers[0].scales = vec![f32::MAX; 3];
    layers[1].biases = vec![-1e30];
    let cfg = config(
        8,
        8,
        &[MapChannel::Obstacle],
        1.0,
        30,
        3e38,
        [3e38; 9],
        UpdateRule::Soft,
    );
    let bytes = encode_layers(cfg, &layers);
    let model = Model::parse(&bytes).unwrap();
    let map = vec![1.0f32; 64];
    let rep = wq
        .plan(
            &model,
            &MapInput::new(8, 8, &map),
            Cell::new(7, 7),
            &PlanOptions::default(),
        )
        .unwrap();
    assert!(rep.saturations > 0);
    assert!(matches!(
        wf.plan(
            &model,
            &MapInput::new(8, 8, &map),
            Cell::new(7, 7),
            &PlanOptions::default()
        ),
        Err(PlanError::NonFinite { .. })
    ));
    // Tiny scales underflow to zero in Q32.32 and are counted too.
    layers[0].scales = vec![1e-20; 3];
    let cfg = config(
        8,
        8,
        &[MapChannel::Obstacle],
        1.0,
        3,
        1.0,
        DEFAULT_STEP,
        UpdateRule::Soft,
    );
    let bytes = encode_layers(cfg, &layers);
    let model = Model::parse(&bytes).unwrap();
    let rep = wq
        .plan(
            &model,
            &MapInput::new(8, 8, &map),
            Cell::new(7, 7),
            &PlanOptions::default(),
        )
        .unwrap();
    assert!(rep.saturations >= 3);
}
