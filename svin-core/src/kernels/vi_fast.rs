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
use super::vi_backup::RowCtx;
use super::vi_group_maps::{group_maps, group_row, GroupMaps};
use super::vi_ops::BetaMul;
use super::vi_reference::{self as reference, Repeats, ViParams};
use super::vi_rows::{padded_row_update, row_update, Rows, Sides};
use crate::border::HaloView;
use crate::model::UpdateRule;
use crate::scalar::Scalar;
use crate::{PlanError, Stage};

/// Per-plan facts the fast kernels need.
#[derive(Clone, Copy)]
pub(super) struct Prepared<S> {
    /// Step weights (stay, straight, diagonal) when all straight ones and all diagonal ones
    /// have the same bits; `None` sends every cell through the generic path.
    groups: Option<[S; 3]>,
    /// Bound on every |l_a R(s)| (Q16.16 bits), `None` when one of them saturates.
    pub(super) lr_max: Option<u64>,
    /// `None` when beta is 1 (then beta * d = d exactly).
    beta: Option<S>,
}

impl<S: Scalar> Prepared<S> {
    pub(super) fn new<const W: usize>(p: &ViParams<S>, reward: &[[S; W]]) -> Self {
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
            beta_mul: BetaMul::of(self.beta),
        }
    }
}

/// The W = gamma * V rows of a sweep: V itself when gamma is 1, else a 3-row ring filled
/// one row ahead (row i in slot i mod 3); with border values, the W rows just outside the
/// grid (`edges`: above, below) and the border's W values beside each row.
pub(super) struct WRows<'a, S, const W: usize> {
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
    pub(super) fn new(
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
                    scale_into(dst, src, gamma);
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

    /// Rows r - 1, r, r + 1 of W (rows are visited in increasing order).
    pub(super) fn around(&mut self, r: usize) -> Rows<'_, S> {
        let (v, gamma, w, h, edges) = (self.v, self.gamma, self.w, self.h, self.edges);
        let Some(ring) = self.ring.as_deref_mut() else {
            return rows3(r, h, edges, |i| v.get(i).map(|x| &x[..]));
        };
        for i in [r, r + 1] {
            if (r == 0 || i > r) && i < h {
                if let (Some(dst), Some(src)) = (ring.get_mut(i % 3), v.get(i)) {
                    scale_into(dst, src.get(..w).unwrap_or(&[]), gamma);
                }
            }
        }
        let ring = &*ring;
        rows3(r, h, edges, |i| ring.get(i % 3).map(|x| &x[..]))
    }

    /// W = gamma * B left and right of rows r - 1, r, r + 1 (`None` without a border).
    pub(super) fn sides(&self, r: usize) -> Sides<S> {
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

/// Rows r - 1, r, r + 1 of W, row i being `at(i)`; outside 0..h the `edges` (above,
/// below), `None` without a border.
fn rows3<'b, S>(
    r: usize,
    h: usize,
    edges: [Option<&'b [S]>; 2],
    at: impl Fn(usize) -> Option<&'b [S]>,
) -> Rows<'b, S> {
    let above = match r.checked_sub(1) {
        Some(i) => at(i),
        None => edges[0],
    };
    let below = if r + 1 < h { at(r + 1) } else { edges[1] };
    [above, at(r), below]
}

/// `dst = gamma * src` element by element, a plain copy when gamma is 1 (the same bits:
/// `x * 1` is `x` on both backends). gamma is in (0, 1] (model validation), so it never
/// saturates and needs no counting.
fn scale_into<S: Scalar>(dst: &mut [S], src: &[S], gamma: S) {
    if gamma.same_bits(S::ONE) {
        for (d, &x) in dst.iter_mut().zip(src) {
            *d = x;
        }
    } else {
        for (d, &x) in dst.iter_mut().zip(src) {
            *d = gamma.mul_u(x);
        }
    }
}

/// Padded W rows of a sweep, for [`padded_row_update`]: row i of W in slot i mod 3 as
/// `[pad, W(i, 0..w), pad]`, filled one row ahead, and the padded rows above row 0 and
/// below row h - 1 (`edges`). A pad is gamma * B where border values are given, else the
/// sentinel `off` ([`super::vi_ops::ViOps::off_grid`]). Needs `5 * (w + 2)` values of scratch.
struct PaddedRows<'a, S, const W: usize> {
    v: &'a [[S; W]],
    ring: &'a mut [S],
    edges: &'a mut [S],
    halo: Option<HaloView<'a, S>>,
    off: S,
    gamma: S,
    h: usize,
    w: usize,
}

impl<'a, S: Scalar, const W: usize> PaddedRows<'a, S, W> {
    /// `None` when `scratch` is too small.
    fn new(
        p: &ViParams<S>,
        v: &'a [[S; W]],
        halo: Option<HaloView<'a, S>>,
        scratch: &'a mut [[S; W]],
        off: S,
    ) -> Option<Self> {
        let (h, w, gamma) = (p.height, p.width, p.gamma);
        let n = w + 2;
        let (ring, rest) = scratch.as_flattened_mut().split_at_mut_checked(3 * n)?;
        let edges = rest.get_mut(..2 * n)?;
        let pad = pad_fn(halo, gamma, off);
        // split_at, not chunks_exact: the latter keeps a panic for a chunk size of 0.
        let (top, bottom) = edges.split_at_mut_checked(n)?;
        for (dst, row) in [(top, -1), (bottom, h as isize)] {
            for (d, c) in dst.iter_mut().zip(-1..) {
                *d = pad(row, c);
            }
        }
        Some(Self {
            v,
            ring,
            edges,
            halo,
            off,
            gamma,
            h,
            w,
        })
    }

    /// Padded rows r - 1, r, r + 1 of W (rows are visited in increasing order).
    fn around(&mut self, r: usize) -> Rows<'_, S> {
        let (h, w, n) = (self.h, self.w, self.w + 2);
        let pad = pad_fn(self.halo, self.gamma, self.off);
        for i in [r, r + 1] {
            if (r == 0 || i > r) && i < h {
                let dst = self.ring.get_mut(i % 3 * n..(i % 3 + 1) * n);
                let src = self.v.get(i).and_then(|x| x.get(..w));
                if let (Some([first, mid @ .., last]), Some(src)) = (dst, src) {
                    (*first, *last) = (pad(i as isize, -1), pad(i as isize, w as isize));
                    scale_into(mid, src, self.gamma);
                }
            }
        }
        let (ring, edges) = (&*self.ring, &*self.edges);
        let edges = [edges.get(..n), edges.get(n..2 * n)];
        rows3(r, h, edges, |i| ring.get(i % 3 * n..(i % 3 + 1) * n))
    }
}

/// The W value at (row, col) beside the grid: gamma * B with border values, else `off`.
fn pad_fn<S: Scalar>(
    halo: Option<HaloView<'_, S>>,
    gamma: S,
    off: S,
) -> impl Fn(isize, isize) -> S + '_ {
    move |row, col| match halo {
        Some(b) => gamma.mul_u(b.at(row, col).unwrap_or(S::ZERO)),
        None => off,
    }
}

/// Largest |V(s)| over the grid (Q16.16 bits; 0 for f32).
pub(super) fn v_max<S: Scalar, const W: usize>(v: &[[S; W]], h: usize, w: usize) -> u64 {
    let cells = v.iter().take(h).flat_map(|row| row.iter().take(w));
    cells.map(|x| x.magnitude()).max().unwrap_or(0)
}

/// One fast Jacobi update, each output row by `row(r, (reward row, V_n row, V_{n+1} row))`
/// (which returns that row's max change and finiteness accumulator); returns
/// `max |V_{n+1} - V_n|` when early stop is on.
fn sweep<S: Scalar, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]],
    (src, dst): (&[[S; W]], &mut [[S; W]]),
    mut row: impl FnMut(usize, (&[S], &[S], &mut [S])) -> Result<(S, S), PlanError>,
) -> Result<S, PlanError> {
    let (mut max_diff, mut fin) = (S::ZERO, S::ZERO);
    let rows = dst.iter_mut().zip(reward).zip(src).take(p.height);
    for (r, ((out, rew), old)) in rows.enumerate() {
        let (d, f) = row(r, (rew, old, out))?;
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

/// A sweep on unpadded W rows: interior cells factored under [`Proven`] (reading `maps`
/// when given), border cells (or all, under [`Counting`]) on the generic path.
fn sweep_unpadded<S: Scalar, const W: usize>(
    ar: &mut impl SweepArith<S>,
    cx: &RowCtx<'_, S>,
    (reward, maps): (&[[S; W]], Option<&GroupMaps<'_, S, W>>),
    rows: &mut WRows<'_, S, W>,
    dst: &mut [[S; W]],
) -> Result<S, PlanError> {
    let track = cx.p.tol.is_some();
    sweep(cx.p, reward, (rows.v, dst), |r, bufs| {
        let sides = rows.sides(r);
        let around = rows.around(r);
        let lr = group_row(maps, r);
        Ok(row_update(ar, cx, &around, &sides, bufs, lr, track))
    })
}

/// A sweep on padded W rows: every cell factored (see [`PaddedRows`]).
fn sweep_padded<S: Scalar, const W: usize>(
    cx: &RowCtx<'_, S>,
    (reward, maps): (&[[S; W]], Option<&GroupMaps<'_, S, W>>),
    rows: &mut PaddedRows<'_, S, W>,
    dst: &mut [[S; W]],
) -> Result<S, PlanError> {
    let track = cx.p.tol.is_some();
    sweep(cx.p, reward, (rows.v, dst), |r, bufs| {
        let around = rows.around(r);
        let lr = group_row(maps, r);
        padded_row_update(&mut Proven, cx, around, bufs, lr, track).ok_or(PlanError::Internal)
    })
}

/// A fast value iteration between two sweeps: the run's cursor and the per-plan facts its
/// sweeps read (the group maps stay in the front of the scratch rows between sweeps).
#[derive(Clone, Copy)]
pub(crate) struct FastVi<S> {
    /// Updates done, buffer of V_n, whether the run has ended.
    pub(crate) it: reference::ViCursor,
    prep: Prepared<S>,
    /// Bound on |V_n| (Q16.16 bits) from the previous sweep's proof, None when not proven.
    v_bound: Option<u64>,
    /// Largest |B| of the border values (Q16.16 bits), 0 without them.
    b_max: u64,
    /// The scratch is too small for the fast rows: every sweep is the reference's.
    literal: bool,
}

impl<S: Scalar> FastVi<S> {
    /// No run (all zero bytes, see the sliced plan's job).
    pub(crate) const IDLE: Self = Self {
        it: reference::ViCursor {
            out: reference::ViOutcome {
                cur: 0,
                done: 0,
                early: false,
            },
            finished: false,
        },
        prep: Prepared {
            groups: None,
            lr_max: None,
            beta: None,
        },
        v_bound: None,
        b_max: 0,
        literal: false,
    };
}

/// `V_0 = 0` (the smallest border value with border values) and the per-plan facts of the
/// fast sweeps: step-weight groups, the `l_a R(s)` bound, the group maps (computed here into
/// the front of `scratch`, the reward net's line buffers, free after inference).
pub(crate) fn vi_begin<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    halo: Option<HaloView<'_, S>>,
    value: &mut [[[S; W]; H]; 2],
    scratch: &mut [[S; W]],
) -> FastVi<S> {
    let literal = WRows::new(p, &value[0], halo, scratch).is_none();
    let prep = Prepared::new(p, reward);
    if !literal {
        let grouped = prep.groups.filter(|_| prep.lr_max.is_some());
        let _ = group_maps(p, grouped, reward, scratch, true);
    }
    FastVi {
        it: reference::start(p, halo.as_ref(), value),
        prep,
        v_bound: Some(0),
        b_max: halo.map_or(0, |b| b.magnitude()),
        literal,
    }
}

/// One Jacobi sweep of the run `vi` ([`Proven`] where a bound allows, else [`Counting`]),
/// then early stop per `PlanOptions::early_stop_tol`; nothing once the run has ended.
/// `scratch` must be what [`vi_begin`] was given, its group maps untouched since.
pub(crate) fn vi_sweep<S: Scalar, const H: usize, const W: usize>(
    vi: &mut FastVi<S>,
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    halo: Option<HaloView<'_, S>>,
    value: &mut [[[S; W]; H]; 2],
    scratch: &mut [[S; W]],
    sat: &mut u32,
) -> Result<(), PlanError> {
    if vi.literal {
        let h = halo.as_ref();
        return reference::step(p, &mut vi.it, value, sat, Repeats::All, |src, dst, sat| {
            reference::sweep(p, reward, h, src, dst, sat)
        });
    }
    let (b_max, prep) = (vi.b_max, vi.prep);
    let cx = prep.ctx(p);
    // The maps need every l_a R(s) unsaturated, which `lr_max` proves.
    let grouped = prep.groups.filter(|_| prep.lr_max.is_some());
    let (maps, scratch) = group_maps(p, grouped, reward, scratch, false);
    let maps = maps.as_ref();
    let soft = p.rule == UpdateRule::Soft;
    let v_bound = &mut vi.v_bound;
    reference::step(
        p,
        &mut vi.it,
        value,
        sat,
        Repeats::SkipSaturatedFixpoint,
        |src, dst, sat| {
            // Q reads V_n and the border values: bound both. A proof gives the bound on
            // |V_{n+1}| and, where it also holds, the padded path's off-grid value.
            let proof = |vb: u64| {
                let (lr, wb) = (prep.lr_max?, vb.max(b_max));
                let next = S::proven_bound(lr, wb, p.gamma, p.beta, soft)?;
                Some((
                    next,
                    S::off_grid(lr, wb, p.beta).filter(|_| prep.groups.is_some()),
                ))
            };
            let proof = (*v_bound)
                .and_then(proof)
                .or_else(|| proof(v_max(src, p.height, p.width)));
            *v_bound = proof.map(|(next, _)| next);
            if let Some((_, Some(off))) = proof {
                if let Some(mut rows) = PaddedRows::new(p, src, halo, scratch, off) {
                    return sweep_padded(&cx, (reward, maps), &mut rows, dst);
                }
            }
            let Some(mut rows) = WRows::new(p, src, halo, scratch) else {
                return Err(PlanError::Internal);
            };
            match proof {
                Some(_) => sweep_unpadded(&mut Proven, &cx, (reward, maps), &mut rows, dst),
                None => sweep_unpadded(&mut Counting { sat }, &cx, (reward, None), &mut rows, dst),
            }
        },
    )
}

/// `V_0`, then up to k fast sweeps ([`vi_begin`], then [`vi_sweep`] to the end of the run).
#[cfg(test)]
pub(crate) fn value_iteration<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    halo: Option<HaloView<'_, S>>,
    value: &mut [[[S; W]; H]; 2],
    scratch: &mut [[S; W]],
    sat: &mut u32,
) -> Result<reference::ViOutcome, PlanError> {
    let mut vi = vi_begin(p, reward, halo, value, scratch);
    while !vi.it.finished {
        vi_sweep(&mut vi, p, reward, halo, value, scratch, sat)?;
    }
    Ok(vi.it.out)
}
