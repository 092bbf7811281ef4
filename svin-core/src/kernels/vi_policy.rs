//! The greedy policy map of a plan from its final value map, on the fast rows of
//! [`super::vi_fast`] (the same W rows and saturation proof as its sweeps).

use super::vi_arith::{Counting, Proven, SweepArith};
use super::vi_fast::{v_max, Prepared, WRows};
use super::vi_reference::{self as reference, ViParams};
use super::vi_rows::q_valid;
use crate::border::HaloView;
use crate::scalar::Scalar;
use crate::PlanError;

/// The greedy policy map: argmax over valid actions of Q_k (lowest index on ties) for every
/// cell, from the final value map `vk`, counting saturations as the reference does; the f32
/// backend refuses any non-finite Q value.
pub(crate) fn policy_map<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    halo: Option<HaloView<'_, S>>,
    vk: &[[S; W]; H],
    policy: &mut [[u8; W]; H],
    scratch: &mut [[S; W]],
    sat: &mut u32,
) -> Result<(), PlanError> {
    let prep = Prepared::new(p, reward);
    let vb = v_max(vk, p.height, p.width).max(halo.map_or(0, |b| b.magnitude()));
    let proven = prep
        .lr_max
        .and_then(|lr| S::proven_bound(lr, vb, p.gamma, p.beta, false));
    let Some(mut rows) = WRows::new(p, vk, halo, scratch) else {
        return reference::policy_map(p, reward, halo.as_ref(), vk, policy, sat);
    };
    match proven {
        Some(_) => greedy_rows(&mut Proven, p, reward, &mut rows, policy),
        None => greedy_rows(&mut Counting { sat }, p, reward, &mut rows, policy),
    }
}

/// The greedy action of every cell from the W rows of V_k.
fn greedy_rows<S: Scalar, const H: usize, const W: usize>(
    ar: &mut impl SweepArith<S>,
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    rows: &mut WRows<'_, S, W>,
    policy: &mut [[u8; W]; H],
) -> Result<(), PlanError> {
    let rows_iter = policy.iter_mut().zip(reward.iter()).take(p.height);
    for (r, (p_row, r_row)) in rows_iter.enumerate() {
        let sides = rows.sides(r);
        let around = rows.around(r);
        for (c, (a, &r_s)) in p_row.iter_mut().zip(r_row.iter()).take(p.width).enumerate() {
            let (q, valid, _) = q_valid(ar, &around, &sides, c, p.width, r_s, &p.step);
            *a = reference::greedy_of(q, valid)?;
        }
    }
    Ok(())
}
