//! Fast value iteration and policy map, bit-identical to [`super::vi_reference`] in values
//! and in saturation count, for every input.
//!
//! Why it is faster and still exact:
//! - W = gamma * V is computed once per cell per sweep into a 3-row ring (the workspace line
//!   buffers, free after inference), not once per neighbour: the same product, the same bits.
//!   With gamma = 1, W = V exactly and the ring is skipped.
//! - Interior cells take a path without per-action bounds checks ([`super::vi_rows`]);
//!   border cells (and any cell when the step weights are not grouped as stay / straight /
//!   diagonal) take a generic path that skips invalid actions, as the reference does.
//! - Each sweep runs [`Proven`] (unchecked, hard max factored) when a bound shows that
//!   nothing can saturate ([`super::vi_ops::ViOps::proven_bound`]), else [`Counting`]
//!   (the reference's saturating operations, each saturation counted once per use).
//!   Exp and division: [`crate::arith::exp_q16_nonpos`] and [`super::vi_div`], equal to the reference's.
//!
//! - Border values (when given) are the W rows above row 0 and below row h - 1 and the W
//!   values left and right of each row ([`Sides`]), `gamma * B` computed once per sweep.
//!
//! Needs 3 free rows of scratch when gamma is not 1 (5 with border values); with fewer, the
//! reference runs.

use super::vi_arith::{Counting, Proven, SweepArith};
use super::vi_reference::{self as reference, ViOutcome, ViParams};
use super::vi_rows::{q_valid, row_update, RowCtx, Rows, Sides};
use crate::border::HaloView;
use crate::model::UpdateRule;
use crate::scalar::Scalar;
use crate::{PlanError, Stage};

/// Per-plan facts the fast kernels need.
#[derive(Clone, Copy)]
struct Prepared<S> {
    /// Step weights (stay, straight, diagonal) when all straight ones and all diagonal ones
    /// have the same bits; `None` sends every cell through the generic path.
    groups: Option<[S; 3]>,
    /// Bound on every |l_a R(s)| (Q16.16 bits), `None` when one of them saturates.
    lr_max: Option<u64>,
    /// `None` when beta is 1 (then beta * d = d exactly).
    beta: Option<S>,
}

impl<S: Scalar> Prepared<S> {
    fn new<const W: usize>(p: &ViParams<S>, reward: &[[S; W]]) -> Self {
        let l = &p.step;
        let grouped = [3, 5, 7].iter().all(|&a| l[a].same_bits(l[1]))
            && [4, 6, 8].iter().all(|&a| l[a].same_bits(l[2]));
        let mut sat = 0u32;
        let mut lr_max = 0u64;
        for row in reward.iter().take(p.height) {
            for &r in row.iter().take(p.width) {
                for &la in l {
                    lr_max = lr_max.max(la.mul(r, &mut sat).magnitude());
                }
            }
        }
        Self {
            groups: grouped.then_some([l[0], l[1], l[2]]),
            lr_max: (sat == 0).then_some(lr_max),
            beta: (!p.beta.same_bits(S::ONE)).then_some(p.beta),
        }
    }

    fn ctx<'a>(&self, p: &'a ViParams<S>) -> RowCtx<'a, S> {
        RowCtx {
            p,
            groups: self.groups,
            beta: self.beta,
        }
    }
}

/// The W = gamma * V rows of a sweep: V itself when gamma is 1, else a 3-row ring filled
/// one row ahead (row i in slot i mod 3); with border values, the W rows just outside the
/// grid (`edges`: above, below) and the border's W values beside each row.
struct WRows<'a, S, const W: usize> {
    v: &'a [[S; W]],
    ring: Option<&'a mut [[S; W]]>,
    edges: [Option<&'a [S]>; 2],
    halo: Option<HaloView<'a, S>>,
    gamma: S,
    h: usize,
    w: usize,
}

impl<'a, S: Scalar, const W: usize> WRows<'a, S, W> {
    /// `None` when gamma is not 1 and `scratch` holds fewer than 3 rows (5 with a border).
    fn new(
        p: &ViParams<S>,
        v: &'a [[S; W]],
        halo: Option<HaloView<'a, S>>,
        scratch: &'a mut [[S; W]],
    ) -> Option<Self> {
        let (gamma, w) = (p.gamma, p.width);
        let (ring, edges) = match (gamma.same_bits(S::ONE), halo) {
            (true, None) => (None, [None, None]),
            (true, Some(b)) => (None, [Some(b.top), Some(b.bottom)]),
            (false, None) => (Some(scratch.get_mut(..3)?), [None, None]),
            (false, Some(b)) => {
                let (ring, rest) = scratch.split_at_mut_checked(3)?;
                let [up, down, ..] = rest else {
                    return None;
                };
                for (dst, src) in [(&mut *up, b.top), (&mut *down, b.bottom)] {
                    for (d, &x) in dst.iter_mut().zip(src) {
                        *d = gamma.mul_u(x);
                    }
                }
                (Some(ring), [up.get(..w), down.get(..w)])
            }
        };
        Some(Self {
            v,
            ring,
            edges,
            halo,
            gamma,
            h: p.height,
            w,
        })
    }

    /// Rows r - 1, r, r + 1 of W (rows are visited in increasing order). gamma is in
    /// (0, 1] (model validation), so gamma * V never saturates and needs no counting.
    fn around(&mut self, r: usize) -> Rows<'_, S> {
        let (v, gamma, w, h, edges) = (self.v, self.gamma, self.w, self.h, self.edges);
        let Some(ring) = self.ring.as_deref_mut() else {
            return rows3(v, r, h, edges, |i| i);
        };
        for i in [r, r + 1] {
            if (r == 0 || i > r) && i < h {
                if let (Some(dst), Some(src)) = (ring.get_mut(i % 3), v.get(i)) {
                    for (d, &x) in dst.iter_mut().zip(src.iter()).take(w) {
                        *d = gamma.mul_u(x);
                    }
                }
            }
        }
        rows3(ring, r, h, edges, |i| i % 3)
    }

    /// W = gamma * B left and right of rows r - 1, r, r + 1 (`None` without a border).
    fn sides(&self, r: usize) -> Sides<S> {
        let b = self.halo?;
        let side = |col: isize| {
            [0, 1, 2].map(|i| {
                let row = r as isize - 1 + i;
                self.gamma.mul_u(b.at(row, col).unwrap_or(S::ZERO))
            })
        };
        Some([side(-1), side(self.w as isize)])
    }
}

/// Rows r - 1, r, r + 1 of `buf` (slot of row i: `slot(i)`); outside 0..h the `edges`
/// (above, below), `None` without a border.
fn rows3<'b, S, const W: usize>(
    buf: &'b [[S; W]],
    r: usize,
    h: usize,
    edges: [Option<&'b [S]>; 2],
    slot: impl Fn(usize) -> usize,
) -> Rows<'b, S> {
    let at = |i: usize| buf.get(slot(i)).map(|x| &x[..]);
    let above = match r.checked_sub(1) {
        Some(i) => at(i),
        None => edges[0],
    };
    let below = if r + 1 < h { at(r + 1) } else { edges[1] };
    [above, at(r), below]
}

/// Largest |V(s)| over the grid (Q16.16 bits; 0 for f32).
fn v_max<S: Scalar, const W: usize>(v: &[[S; W]], h: usize, w: usize) -> u64 {
    let cells = v.iter().take(h).flat_map(|row| row.iter().take(w));
    cells.map(|x| x.magnitude()).max().unwrap_or(0)
}

/// One fast Jacobi update; returns `max |V_{n+1} - V_n|` when early stop is on.
fn sweep<S: Scalar, const W: usize>(
    ar: &mut impl SweepArith<S>,
    cx: &RowCtx<'_, S>,
    reward: &[[S; W]],
    rows: &mut WRows<'_, S, W>,
    dst: &mut [[S; W]],
) -> Result<S, PlanError> {
    let (h, track) = (cx.p.height, cx.p.tol.is_some());
    let (mut max_diff, mut fin) = (S::ZERO, S::ZERO);
    let src = rows.v;
    for (r, ((out, rew), old)) in dst.iter_mut().zip(reward).zip(src).take(h).enumerate() {
        let sides = rows.sides(r);
        let around = rows.around(r);
        let (d, f) = row_update(ar, cx, &around, &sides, (rew, old, out), track);
        fin = fin.add_u(f);
        if d > max_diff {
            max_diff = d;
        }
    }
    if !fin.is_finite() {
        return Err(PlanError::NonFinite {
            stage: Stage::ValueIteration,
        });
    }
    Ok(max_diff)
}

/// `V_0 = 0`, then up to k Jacobi sweeps over the two value buffers (early stop per
/// `PlanOptions::early_stop_tol`), each [`Proven`] where a bound allows, else [`Counting`].
/// `scratch`: free rows (the reward net's line buffers, free after inference) for the ring
/// of gamma-scaled value rows.
pub(crate) fn value_iteration<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    halo: Option<HaloView<'_, S>>,
    value: &mut [[[S; W]; H]; 2],
    scratch: &mut [[S; W]],
    sat: &mut u32,
) -> Result<ViOutcome, PlanError> {
    if WRows::new(p, &value[0], halo, scratch).is_none() {
        return reference::value_iteration(p, reward, halo.as_ref(), value, sat);
    }
    let b_max = halo.map_or(0, |b| b.magnitude());
    let prep = Prepared::new(p, reward);
    let cx = prep.ctx(p);
    let soft = p.rule == UpdateRule::Soft;
    // Bound on |V_n| (Q16.16 bits) from the previous sweep's proof, None when not proven.
    let mut v_bound = Some(0u64);
    reference::iterate(p, halo.as_ref(), value, sat, |src, dst, sat| {
        // Q reads V_n and the border values: bound both.
        let proven = |vb: u64| {
            let lr = prep.lr_max?;
            S::proven_bound(lr, vb.max(b_max), p.gamma, p.beta, soft)
        };
        let next = v_bound
            .and_then(proven)
            .or_else(|| proven(v_max(src, p.height, p.width)));
        v_bound = next;
        let Some(mut rows) = WRows::new(p, src, halo, scratch) else {
            return Err(PlanError::Internal);
        };
        match next {
            Some(_) => sweep(&mut Proven, &cx, reward, &mut rows, dst),
            None => sweep(&mut Counting { sat }, &cx, reward, &mut rows, dst),
        }
    })
}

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
            let (q, valid) = q_valid(ar, &around, &sides, c, p.width, r_s, &p.step);
            *a = reference::greedy_of(q, valid)?;
        }
    }
    Ok(())
}
