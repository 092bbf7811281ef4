//! Sliced planning against the one-shot plan: for random nets, configurations, maps, border
//! values, goals and slicings, `plan_begin` + `plan_advance` gives the bits of `plan` (report,
//! reward, value and policy maps, or the same error), on both backends.
#![allow(clippy::too_many_arguments)]
use proptest::prelude::*;
use svin_core::model::{Activation, MapChannel, UpdateRule};
use svin_core::{
    border_len, Cell, Goal, MapInput, Model, PlanError, PlanOptions, PlanReport, Scalar, Workspace,
    I16F16,
};
use svin_testkit::{
    config, encode_layers, random_layer, synthetic_model, terrain_layers, terrain_map, Rng,
    DEFAULT_STEP,
};

/// 12x12 grids, nets of up to 24 line rows.
type Ws<S> = Workspace<S, 12, 12, 24>;

/// A random net on the orbital image and the elevation: conv3x3(3->4)+ReLU, conv3x3(4->3),
/// conv1x1(3->1) when `deep`, else one conv3x3(3->1).
fn model_bytes(
    seed: u64,
    deep: bool,
    rule: UpdateRule,
    gamma: f32,
    k: u16,
    grouped: bool,
) -> Vec<u8> {
    let mut rng = Rng::new(seed);
    let s = 1.0 / 127.0;
    let layers = if deep {
        vec![
            random_layer(&mut rng, 3, 4, 3, Activation::Relu, s),
            random_layer(&mut rng, 4, 3, 3, Activation::Identity, s),
            random_layer(&mut rng, 3, 1, 1, Activation::Identity, s),
        ]
    } else {
        vec![random_layer(&mut rng, 3, 1, 3, Activation::Identity, s)]
    };
    let step = if grouped {
        DEFAULT_STEP
    } else {
        [1.0, 1.1, 1.4, 0.9, 1.5, 1.0, 1.3, 1.2, 1.6]
    };
    let channels = [MapChannel::OrbitalImage, MapChannel::Elevation];
    let cfg = config(12, 12, &channels, gamma, k, 2.0, step, rule);
    encode_layers(cfg, &layers)
}

/// What a plan left: its report (or error), and the bits of its maps.
type Outcome = Result<(PlanReport, Vec<u32>, Vec<u32>, Vec<u8>), PlanError>;

fn outcome<S: Scalar>(ws: &Ws<S>, r: Result<PlanReport, PlanError>) -> Outcome {
    let report = r?;
    let (h, w) = ws.grid()?;
    let bits = |copy: &dyn Fn(&mut [S]) -> Result<(), PlanError>| {
        let mut m = vec![S::ZERO; h * w];
        copy(&mut m).map(|()| m.iter().map(|x| x.to_f32().to_bits()).collect::<Vec<_>>())
    };
    let reward = bits(&|o| ws.copy_reward_map(o))?;
    let value = bits(&|o| ws.copy_value_map(o))?;
    let mut policy = vec![0u8; h * w];
    ws.copy_policy_map(&mut policy)?;
    Ok((report, reward, value, policy))
}

/// Plans once in one call and once in slices of `budgets` (cycled; a 0 budget must take no
/// step); both must leave the same outcome.
fn check<S: Scalar>(
    model: &Model<'_>,
    map: &MapInput<'_>,
    goal: Goal,
    opts: &PlanOptions,
    budgets: &[u32],
) {
    let mut one: Box<Ws<S>> = Box::new(Workspace::new());
    let r = one.plan(model, map, goal, opts);
    let want = outcome(&one, r);
    let mut ws: Box<Ws<S>> = Box::new(Workspace::new());
    let got = (|| {
        let mut p = ws.plan_begin(model, map, goal, opts)?;
        assert_eq!(ws.grid(), Err(PlanError::NotPlanned));
        for &b in budgets.iter().cycle() {
            if p.is_done() {
                break;
            }
            let before = p.steps;
            p = ws.plan_advance(model, map, b)?;
            assert!(p.steps <= p.steps_max);
            assert!(
                p.steps - before <= b,
                "a slice ran more steps than its budget"
            );
            assert!(p.is_done() || p.steps - before == b);
            assert_eq!(ws.plan_progress(), Ok(p));
        }
        // A done plan takes no more steps.
        let again = ws.plan_advance(model, map, 5)?;
        assert_eq!(again, p);
        p.report.ok_or(PlanError::Internal)
    })();
    if got.is_err() {
        assert_eq!(ws.plan_progress(), Err(PlanError::NotBegun));
        assert_eq!(ws.grid(), Err(PlanError::NotPlanned));
    }
    assert_eq!(outcome(&ws, got), want);
}

fn goal_of(kind: u8, h: usize, w: usize, pick: (usize, usize)) -> Goal {
    let (r, c) = ((pick.0 % h) as u16, (pick.1 % w) as u16);
    let (last_r, last_c) = (h as u16 - 1, w as u16 - 1);
    match kind % 6 {
        0 => Goal::Cell(Cell::new(0, 0)),
        1 => Goal::Cell(Cell::new(last_r, last_c)),
        2 => Goal::Cell(Cell::new(0, c)),
        3 => Goal::Cell(Cell::new(r, last_c)),
        4 => Goal::Beyond,
        _ => Goal::Cell(Cell::new(r, c)),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        option_env!("PROPTEST_CASES").and_then(|s| s.parse().ok()).unwrap_or(160)
    ))]

    #[test]
    fn sliced_plan_is_the_one_shot_plan(
        seed in any::<u64>(),
        (h, w) in (1usize..=12, 1usize..=12),
        deep in any::<bool>(),
        soft in any::<bool>(),
        gamma_one in any::<bool>(),
        grouped in any::<bool>(),
        k in 1u16..=20,
        map_scale in prop_oneof![Just(1.0f32), Just(50.0), Just(40000.0), Just(1e30)],
        flat in any::<bool>(),
        border_kind in 0u8..3,
        goal_kind in any::<u8>(),
        pick in (0usize..12, 0usize..12),
        tol in prop_oneof![Just(None), Just(Some(0.0f32)), (0.0f32..0.5).prop_map(Some)],
        budgets in proptest::collection::vec(
            prop_oneof![4 => 1u32..=4, 1 => Just(0u32), 1 => 5u32..=40, 1 => Just(u32::MAX)],
            1..8,
        ),
    ) {
        // A 0-only slicing would never end: every third slice has at least one step.
        let budgets: Vec<u32> = budgets.iter().enumerate()
            .map(|(i, &b)| if i % 3 == 0 { b.max(1) } else { b }).collect();
        let rule = if soft { UpdateRule::Soft } else { UpdateRule::Hard };
        let gamma = if gamma_one { 1.0 } else { 0.93 };
        let bytes = model_bytes(seed, deep, rule, gamma, k, grouped);
        let model = Model::parse(&bytes).unwrap();
        let mut rng = Rng::new(seed ^ 0x5eed);
        let mut layers: Vec<f32> = (0..2 * h * w)
            .map(|_| if flat { 0.5 } else { rng.range(-1.0, 1.0) as f32 } * map_scale.min(1e4))
            .collect();
        if map_scale > 1e4 {
            // Extreme values in a few cells: Q16.16 saturates, f32 may overflow to inf.
            for i in (0..layers.len()).step_by(3) {
                layers[i] = map_scale * if i % 2 == 0 { 1.0 } else { -1.0 };
            }
        }
        let border: Vec<f32> = (0..border_len(h, w))
            .map(|i| match border_kind {
                1 => -3.0,
                _ => rng.range(-20.0, 5.0) as f32 + (i % 2) as f32,
            })
            .collect();
        let mut map = MapInput::new(h, w, &layers);
        if border_kind > 0 {
            map = map.with_border(&border);
        }
        let goal = match goal_of(goal_kind, h, w, pick) {
            Goal::Beyond if border_kind == 0 => Goal::Cell(Cell::new(0, 0)),
            g => g,
        };
        let opts = PlanOptions { early_stop_tol: tol };
        check::<f32>(&model, &map, goal, &opts, &budgets);
        check::<I16F16>(&model, &map, goal, &opts, &budgets);
    }
}

/// A shipped-size net on a 12x12 grid, sliced one step at a time on both backends.
#[test]
fn terrain_shaped_net_one_step_at_a_time() {
    let mut rng = Rng::new(7);
    let layers = terrain_layers(&mut rng);
    let channels = [MapChannel::OrbitalImage, MapChannel::Elevation];
    let cfg = config(
        12,
        12,
        &channels,
        1.0,
        30,
        8.0,
        DEFAULT_STEP,
        UpdateRule::Soft,
    );
    let bytes = encode_layers(cfg, &layers);
    let model = Model::parse(&bytes).unwrap();
    let map_values = terrain_map(&mut rng, 12, 12);
    let map = MapInput::new(12, 12, &map_values);
    type Big<S> = Workspace<S, 12, 12, 119>;
    fn run<S: Scalar>(model: &Model<'_>, map: &MapInput<'_>) {
        let goal = Cell::new(11, 0);
        let mut one: Box<Big<S>> = Box::new(Workspace::new());
        let want = one.plan(model, map, goal, &PlanOptions::default()).unwrap();
        let mut ws: Box<Big<S>> = Box::new(Workspace::new());
        let mut p = ws
            .plan_begin(model, map, goal, &PlanOptions::default())
            .unwrap();
        // (layers + 1) * h net steps, one to prepare, k sweeps, one for the policy.
        assert_eq!(p.steps_max, 5 * 12 + 1 + 30 + 1);
        while !p.is_done() {
            p = ws.plan_advance(model, map, 1).unwrap();
        }
        assert_eq!((p.report, p.steps), (Some(want), p.steps_max));
        let mut a = vec![S::ZERO; 144];
        let mut b = vec![S::ZERO; 144];
        one.copy_value_map(&mut a).unwrap();
        ws.copy_value_map(&mut b).unwrap();
        assert!(a
            .iter()
            .zip(&b)
            .all(|(x, y)| x.to_f32().to_bits() == y.to_f32().to_bits()));
    }
    run::<f32>(&model, &map);
    run::<I16F16>(&model, &map);
}

#[test]
fn advance_refuses_no_plan_and_other_inputs() {
    let bytes = synthetic_model(8, 16);
    let model = Model::parse(&bytes).unwrap();
    let image = [0.2f32; 64];
    let other = [0.2f32; 64];
    let map = MapInput::new(8, 8, &image);
    let mut ws: Box<Workspace<f32, 8, 8, 2>> = Box::new(Workspace::new());
    let opts = PlanOptions::default();
    assert_eq!(ws.plan_advance(&model, &map, 1), Err(PlanError::NotBegun));
    assert_eq!(ws.plan_progress(), Err(PlanError::NotBegun));
    ws.plan_begin(&model, &map, Cell::new(7, 7), &opts).unwrap();
    ws.plan_advance(&model, &map, 3).unwrap();
    // The same values elsewhere are another map; the plan is dropped.
    let moved = MapInput::new(8, 8, &other);
    assert_eq!(
        ws.plan_advance(&model, &moved, 1),
        Err(PlanError::InputsChanged)
    );
    assert_eq!(ws.plan_advance(&model, &map, 1), Err(PlanError::NotBegun));
    // Another model, and a smaller grid of the same layers, are refused too.
    let bytes2 = synthetic_model(8, 16);
    let model2 = Model::parse(&bytes2).unwrap();
    ws.plan_begin(&model, &map, Cell::new(7, 7), &opts).unwrap();
    assert_eq!(
        ws.plan_advance(&model2, &map, 1),
        Err(PlanError::InputsChanged)
    );
    ws.plan_begin(&model, &map, Cell::new(7, 7), &opts).unwrap();
    let smaller = MapInput::new(4, 8, &image[..32]);
    assert_eq!(
        ws.plan_advance(&model, &smaller, 1),
        Err(PlanError::InputsChanged)
    );
    // A refused begin leaves no plan in progress; a copy of the model is the same model.
    assert!(ws.plan_begin(&model, &map, Cell::new(8, 0), &opts).is_err());
    assert_eq!(ws.plan_advance(&model, &map, 1), Err(PlanError::NotBegun));
    let copy = model.clone();
    ws.plan_begin(&model, &map, Cell::new(7, 7), &opts).unwrap();
    let p = ws.plan_advance(&copy, &map, u32::MAX).unwrap();
    assert!(p.is_done());
}
