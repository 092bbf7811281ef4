//! Property tests of the fuzz targets' properties, run on stable in CI: the parser
//! and plan + rollout never panic on arbitrary bytes, and errors are the typed ones.
#![allow(clippy::too_many_arguments)]
use proptest::prelude::*;
use svin_core::model::*;
use svin_core::{
    Cell, MapInput, PlanError, PlanOptions, RolloutOutcome, Scalar, Workspace, I16F16,
};
use svin_testkit::*;

fn grid_world() -> Vec<u8> {
    let mut rng = Rng(2);
    let layers = vec![
        random_layer(&mut rng, 2, 16, 1, Activation::Relu, 0.01),
        random_layer(&mut rng, 16, 1, 3, Activation::Identity, 0.01),
    ];
    encode_layers(
        config(
            12,
            12,
            &[MapChannel::Obstacle],
            0.95,
            12,
            1.0,
            DEFAULT_STEP,
            UpdateRule::Soft,
        ),
        &layers,
    )
}

/// Plans and rolls out on whatever the bytes give; checks the results are consistent.
fn plan_any<S: Scalar>(
    model: &Model<'_>,
    h: usize,
    w: usize,
    map: &[f32],
    goal: Cell,
    start: Cell,
    tol: Option<f32>,
) {
    let mut ws: Box<Workspace<S, 12, 12, 64>> = Box::new(Workspace::new());
    match ws.plan(
        model,
        &MapInput::new(h, w, map),
        goal,
        &PlanOptions {
            early_stop_tol: tol,
        },
    ) {
        Ok(rep) => {
            assert!(rep.iterations >= 1 && rep.iterations <= model.config().iterations);
            let mut path: heapless::Vec<Cell, 200> = heapless::Vec::new();
            match ws.policy().rollout(start, 200, &mut path) {
                Ok(outcome) => {
                    assert!(!path.is_empty() && path.len() <= 200);
                    assert_eq!(path[0], start);
                    if outcome == RolloutOutcome::Reached {
                        assert_eq!(path.last(), Some(&goal));
                    }
                    for p in path.windows(2) {
                        let (dr, dc) = (
                            p[1].row as i32 - p[0].row as i32,
                            p[1].col as i32 - p[0].col as i32,
                        );
                        assert!(dr.abs() <= 1 && dc.abs() <= 1 && (dr, dc) != (0, 0));
                    }
                }
                Err(PlanError::CellOutOfBounds(_)) => {
                    assert!(start.row as usize >= h || start.col as usize >= w)
                }
                Err(e) => panic!("rollout: {e:?}"),
            }
        }
        Err(PlanError::NonFinite { .. }) => assert!(S::NAME == "f32"),
        Err(
            PlanError::Model(_)
            | PlanError::EmptyGrid
            | PlanError::GridTooLarge { .. }
            | PlanError::MapSize { .. }
            | PlanError::NonFiniteInput { .. }
            | PlanError::GoalOutOfBounds(_)
            | PlanError::BadTolerance,
        ) => {}
        Err(e) => panic!("plan: {e:?}"),
    }
}

fn value() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -2.0f32..2.0,
        1 => any::<f32>(),
        1 => Just(f32::MAX),
        1 => Just(-f32::MAX),
        1 => Just(f32::NAN),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn parse_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = Model::parse(&bytes);
        // With magic and version in place the parser gets past the header checks.
        let mut b = b"SVIN\x02".to_vec();
        b.extend_from_slice(&bytes);
        let _ = Model::parse(&b);
    }

    #[test]
    fn parse_never_panics_on_mutated_models_with_fixed_crc(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
        cut in any::<usize>(),
    ) {
        let good = grid_world();
        let mut body = good[..good.len() - 4].to_vec();
        for (i, v) in edits {
            let n = body.len();
            body[i % n] = v;
        }
        body.truncate(5 + cut % (body.len() - 4));
        body.extend_from_slice(&MODEL_CRC.checksum(&body).to_le_bytes());
        let parsed = Model::parse(&body);
        if let Ok(m) = &parsed {
            // Whatever parses is fully usable: plan on a neutral map.
            let n = m.map_channels() * 6 * 6;
            let map = vec![0.25f32; n];
            plan_any::<f32>(m, 6, 6, &map, Cell::new(5, 5), Cell::new(0, 0), None);
            plan_any::<I16F16>(m, 6, 6, &map, Cell::new(5, 5), Cell::new(0, 0), None);
        }
        drop(parsed);
    }

    #[test]
    fn plan_and_rollout_never_panic(
        h in 0usize..14, w in 0usize..14,
        extra in 0usize..3,
        vals in proptest::collection::vec(value(), 0..400),
        goal in (0u16..15, 0u16..15),
        start in (0u16..15, 0u16..15),
        tol in proptest::option::of(prop_oneof![Just(0.0f32), 0.0f32..1.0, Just(f32::NAN), Just(-1.0)]),
    ) {
        let bytes = grid_world();
        let model = Model::parse(&bytes).unwrap();
        // Mostly correctly sized maps (so planning runs), sometimes not.
        let n = if extra == 0 { h * w } else { vals.len() };
        let map: Vec<f32> = (0..n).map(|i| vals.get(i % vals.len().max(1)).copied().unwrap_or(0.0)).collect();
        let (goal, start) = (Cell::new(goal.0, goal.1), Cell::new(start.0, start.1));
        plan_any::<f32>(&model, h, w, &map, goal, start, tol);
        plan_any::<I16F16>(&model, h, w, &map, goal, start, tol);
    }
}
