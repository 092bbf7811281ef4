//! Property test: the fast value iteration and policy map agree bit for bit with the
//! reference on random reward maps, grids from 1x1 to 64x64, goals anywhere (borders
//! included), with and without border values, both rules, both backends, early stop on and
//! off, and Q16.16 inputs that saturate (the saturation count must agree too).

use super::vi_fast;
use super::vi_reference::{self as reference, ViOutcome, ViParams};
use crate::border::{Halo, HaloView};
use crate::model::UpdateRule;
use crate::scalar::Scalar;
use crate::{PlanError, I16F16};
use proptest::prelude::*;
// proptest's re-exports of alloc types: this crate stays `no_std` even in its tests.
use proptest::std_facade::{vec, Box, Vec};

const N: usize = 64;

type Grid<S> = [[S; N]; N];

/// Exact bits of a backend value.
trait Bits: Scalar {
    fn bits(self) -> u32;
}
impl Bits for f32 {
    fn bits(self) -> u32 {
        self.to_bits()
    }
}
impl Bits for I16F16 {
    fn bits(self) -> u32 {
        self.to_bits() as u32
    }
}

/// Everything a plan's VI stage produces: outcome, V_k bits, policy, saturations.
type Run = Result<(ViOutcome, Vec<u32>, Vec<u8>, u32), PlanError>;

fn run<S: Bits>(
    p: &ViParams<S>,
    reward: &Grid<S>,
    halo: Option<HaloView<'_, S>>,
    (lines, fast, sat0): (usize, bool, u32),
) -> Run {
    let mut value: Box<[Grid<S>; 2]> = Box::new([[[S::ZERO; N]; N]; 2]);
    let mut policy: Box<[[u8; N]; N]> = Box::new([[0; N]; N]);
    let mut scratch = vec![[S::ONE; N]; lines];
    let mut sat = sat0;
    let vi = if fast {
        vi_fast::value_iteration(p, reward, halo, &mut value, &mut scratch, &mut sat)?
    } else {
        reference::value_iteration(p, reward, halo.as_ref(), &mut value, &mut sat)?
    };
    let vk = value.get(vi.cur).ok_or(PlanError::Internal)?;
    if fast {
        super::vi_policy::policy_map(p, reward, halo, vk, &mut policy, &mut scratch, &mut sat)?;
    } else {
        reference::policy_map(p, reward, halo.as_ref(), vk, &mut policy, &mut sat)?;
    }
    let (h, w) = (p.height, p.width);
    let bits = vk
        .iter()
        .take(h)
        .flat_map(|r| r.iter().take(w).map(|x| x.bits()));
    let pol = policy
        .iter()
        .take(h)
        .flat_map(|r| r.iter().take(w).copied());
    Ok((vi, bits.collect(), pol.collect(), sat))
}

/// One random case, as f32 inputs (converted per backend like a plan converts them).
#[derive(Debug, Clone)]
struct Case {
    h: usize,
    w: usize,
    reward: Vec<f32>,
    goal: (usize, usize),
    goal_reward: f32,
    gamma: f32,
    beta: f32,
    step: [f32; 9],
    soft: bool,
    k: u16,
    tol: Option<f32>,
    lines: usize,
    border: Option<Vec<f32>>,
}

fn side() -> impl Strategy<Value = usize> {
    prop_oneof![1usize..=4, 1usize..=12, 1usize..=64]
}

fn step_weights() -> impl Strategy<Value = [f32; 9]> {
    let s2 = core::f32::consts::SQRT_2;
    prop_oneof![
        Just([1.0, 1.0, s2, 1.0, s2, 1.0, s2, 1.0, s2]),
        Just([1.0; 9]),
        Just([-0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        (0.0f32..3.0, 0.0f32..3.0, 0.0f32..3.0).prop_map(|(a, b, c)| [a, b, c, b, c, b, c, b, c]),
        // Equal stay and straight weights other than 1, as the f32 soft backup's scaled
        // domain has them (contract v4: C * l_a).
        (0.0f32..3.0, 0.0f32..3.0).prop_map(|(b, c)| [b, b, c, b, c, b, c, b, c]),
        Just([1.0, 1.0, s2, 1.0, s2, 1.0, s2, 1.0, s2].map(|l| l * crate::arith::EXP_F32_SCALE)),
        prop::array::uniform9(0.0f32..3.0),
    ]
}

fn reward_value(scale: f32) -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -1.0f32..1.0,
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
    ]
    .prop_map(move |x| x * scale)
}

fn case() -> impl Strategy<Value = Case> {
    let scale = prop_oneof![Just(1.0f32), Just(8.0), Just(3000.0), Just(40000.0)];
    (side(), side(), scale).prop_flat_map(|(h, w, scale)| {
        let rest = (
            prop_oneof![Just(1.0f32), Just(0.98), 0.01f32..=1.0],
            // Powers of two from 2 take the Q16.16 shift path (`ViOps::beta_shift`; its limits
            // are unit-tested in vi_ops).
            prop_oneof![
                Just(1.0f32),
                Just(0.5),
                Just(2.0),
                Just(4.0),
                Just(8.0),
                0.05f32..20.0
            ],
            step_weights(),
            any::<bool>(),
            1u16..=10,
            prop_oneof![Just(None), Just(Some(0.0f32)), (0.0f32..2.0).prop_map(Some)],
            // Scratch rows: none, the sweeps' minimum, and room for one, two or three
            // group maps of up to 64 rows (`vi_fast::GroupMaps`).
            prop_oneof![
                Just(0usize),
                Just(3),
                Just(5),
                Just(7),
                Just(69),
                Just(133),
                Just(197)
            ],
            prop_oneof![
                Just(None),
                prop::collection::vec(reward_value(scale * 20.0), 2 * (h + w) + 4).prop_map(Some)
            ],
        );
        let goal = prop_oneof![
            (0..h, 0..w),
            (Just(0), 0..w),
            (Just(h - 1), 0..w),
            (0..h, Just(0)),
            (0..h, Just(w - 1))
        ];
        (
            prop::collection::vec(reward_value(scale), h * w),
            goal,
            prop_oneof![Just(1.0f32), 0.0f32..10.0, Just(1.0e30)],
            rest,
        )
            .prop_map(move |(reward, goal, goal_reward, r)| Case {
                h,
                w,
                reward,
                goal,
                goal_reward,
                gamma: r.0,
                beta: r.1,
                step: r.2,
                soft: r.3,
                k: r.4,
                tol: r.5,
                lines: r.6,
                border: r.7.clone(),
            })
    })
}

/// Runs `c` through both paths and asserts they agree; returns the reference's run (`None`
/// when the plan would refuse the reward map before value iteration).
fn check<S: Bits>(c: &Case) -> Result<Option<Run>, TestCaseError> {
    let mut sat = 0u32;
    let mut reward: Box<Grid<S>> = Box::new([[S::ZERO; N]; N]);
    for (i, &x) in c.reward.iter().enumerate() {
        reward[i / c.w][i % c.w] = S::from_f32(x, &mut sat);
    }
    reward[c.goal.0][c.goal.1] = S::from_f32(c.goal_reward, &mut sat);
    if !reward.iter().flatten().all(|x| x.is_finite()) {
        return Ok(None); // the plan refuses such a reward map before value iteration
    }
    let mut step = [S::ZERO; 9];
    for (s, &l) in step.iter_mut().zip(&c.step) {
        *s = S::from_f32(l, &mut sat);
    }
    let p = ViParams {
        height: c.h,
        width: c.w,
        gamma: S::from_f32(c.gamma, &mut sat),
        beta: S::from_f32(c.beta, &mut sat),
        step,
        rule: if c.soft {
            UpdateRule::Soft
        } else {
            UpdateRule::Hard
        },
        iterations: c.k,
        tol: c.tol.map(|t| S::from_f32(t, &mut sat)),
    };
    let mut halo: Box<Halo<S, N, N>> = Box::new(Halo::new());
    let bordered = halo.load(c.border.as_deref(), c.h, c.w, &mut sat);
    let view = halo.view(c.h, c.w).filter(|_| bordered);
    let want = run(&p, &reward, view, (c.lines, false, sat));
    let got = run(&p, &reward, view, (c.lines, true, sat));
    prop_assert_eq!(&got, &want, "{} {:?}", S::NAME, c);
    Ok(Some(want))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(super::proptest_cases(400)))]
    #[test]
    fn fast_vi_matches_reference_bit_for_bit(c in case()) {
        check::<f32>(&c)?;
        check::<I16F16>(&c)?;
    }
}

/// A saturated map reaches a bitwise fixpoint after a few updates, where the fast path stops
/// and adds the remaining updates' saturations ([`reference::Repeats`]): values, buffer,
/// update count and saturation count must still be the reference's, for an even and an odd
/// number of remaining updates, hard and soft, with and without border values.
#[test]
fn saturated_fixpoint_matches_reference() {
    for (k, soft, border) in [
        (150, true, false),
        (149, false, false),
        (150, false, true),
        (77, true, true),
    ] {
        let (h, w) = (12, 17);
        let c = Case {
            h,
            w,
            reward: (0..h * w).map(|i| -30000.0 - (i % 7) as f32).collect(),
            goal: (3, 5),
            goal_reward: 1.0e30,
            gamma: 1.0,
            beta: 1.0,
            step: [1.0, 1.0, 1.5, 1.0, 1.5, 1.0, 1.5, 1.0, 1.5],
            soft,
            k,
            tol: None,
            lines: 0,
            border: border.then(|| vec![-20000.0; 2 * (h + w) + 4]),
        };
        check::<I16F16>(&c).expect("fast path equals the reference");
    }
}

/// f32 soft backup, beta 1, the scaled domain's weights (contract v4), rewards near 1e9:
/// the scaled values pass 2^53, where the arg-max's `d` rounds above 2^30 and its exp
/// overflows. Both paths refuse the plan in value iteration (the fast padded rows once
/// skipped the finiteness check there, and the error surfaced only at the policy).
#[test]
fn f32_soft_exp_overflow_is_refused_in_value_iteration() {
    let c = crate::arith::EXP_F32_SCALE;
    let s2 = core::f32::consts::SQRT_2;
    for (h, w, scale, k) in [
        (8, 9, 1.0e9f32, 20),
        (16, 16, 3.0e9, 40),
        (5, 7, 2.0e10, 10),
    ] {
        let case = Case {
            h,
            w,
            reward: (0..h * w)
                .map(|i| -scale * (1.0 + (i % 5) as f32 * 0.37))
                .collect(),
            goal: (0, 0),
            goal_reward: 1.0,
            gamma: 1.0,
            beta: 1.0,
            step: [1.0, 1.0, s2, 1.0, s2, 1.0, s2, 1.0, s2].map(|l| l * c),
            soft: true,
            k,
            tol: None,
            lines: 3,
            border: None,
        };
        let want = check::<f32>(&case).expect("fast path equals the reference");
        let stage = crate::Stage::ValueIteration;
        assert!(
            matches!(want, Some(Err(PlanError::NonFinite { stage: s })) if s == stage),
            "{h}x{w} at {scale}: {want:?}"
        );
    }
}
