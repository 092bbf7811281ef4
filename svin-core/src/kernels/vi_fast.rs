//! Fast value iteration and policy map, bit-identical to [`super::vi_reference`].
//!
//! Why it is faster and still exact:
//! - W = gamma * V is computed once per cell per sweep into a 3-row ring (the workspace line
//!   buffers, free after inference), not once per neighbour: the same product, the same bits.
//!   With gamma = 1, W = V exactly and the ring is skipped.
//! - Interior cells take a path without per-action bounds checks; border cells (and any
//!   cell when the step weights are not grouped as stay / straight / diagonal) take a
//!   generic path that skips invalid actions, as the reference does.
//! - Hard rule: the max is factored (`l_g R + max W` over each group, a sliding column
//!   max): rounding is monotone, so the value is the same; only `+0` / `-0` can differ, so an
//!   f32 zero result is recomputed in action order.
//! - Q16.16: the kernels run without saturation checks only when a bound proves that nothing
//!   in the sweep can saturate ([`super::vi_ops::ViOps::sweep_is_unsaturated`]); otherwise the reference
//!   sweep runs and counts. Exp and division: [`super::vi_exp`], equal to the reference's.

use super::vi_reference::{self as reference, ViOutcome, ViParams};
use crate::model::UpdateRule;
use crate::scalar::Scalar;
use crate::{PlanError, Stage, ACTIONS};

/// Per-plan facts the fast kernels need.
#[derive(Clone, Copy)]
struct Prepared<S> {
    /// Step weights (stay, straight, diagonal) when all straight ones and all diagonal ones
    /// have the same bits; `None` sends every cell through the generic path.
    groups: Option<[S; 3]>,
    /// Bound on every |l_a R(s)| (Q16.16 bits), `None` when one of them saturates.
    lr_max: Option<u64>,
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
        }
    }
}

/// `l * r` as the backend computes it best (the same bits as `l.mul(r)`).
#[inline(always)]
fn scaled<S: Scalar>(l: S, r: S) -> S {
    S::step_times(l, r)
}

/// First maximum in slice order, replacing only on strictly greater (the reference's scan).
#[inline(always)]
fn first_max<S: Scalar>(q: &[S]) -> S {
    let mut m = q.first().copied().unwrap_or(S::ZERO);
    for &x in q {
        if x > m {
            m = x;
        }
    }
    m
}

/// One term of the soft sums: `(se + e, sq + e * d)` with `d = q - m`, `e = exp(beta * d)`.
#[inline(always)]
fn soft_term<S: Scalar>((se, sq): (S, S), q: S, m: S, beta: Option<S>) -> (S, S) {
    let d = q.sub_u(m);
    let x = match beta {
        None => d,
        Some(b) => b.mul_u(d),
    };
    let e = x.exp_nonpos();
    (se.add_u(e), sq.add_u(e.mul_u(d)))
}

/// The reference backup over the valid Q values `q` (in action order), unchecked ops.
#[inline(always)]
fn backup<S: Scalar>(q: &[S], rule: UpdateRule, beta: Option<S>) -> S {
    let m = first_max(q);
    match rule {
        UpdateRule::Hard => m,
        UpdateRule::Soft => {
            let (se, sq) = q
                .iter()
                .fold((S::ZERO, S::ZERO), |acc, &qa| soft_term(acc, qa, m, beta));
            m.add_u(sq.div_nonpos(se))
        }
    }
}

/// [`backup`] (soft) of an interior cell, its nine terms unrolled so Q stays in registers.
#[inline(always)]
fn soft9<S: Scalar>(q: [S; 9], beta: Option<S>) -> S {
    let m = first_max(&q);
    let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = q;
    let mut acc = soft_term((S::ZERO, S::ZERO), q0, m, beta);
    acc = soft_term(acc, q1, m, beta);
    acc = soft_term(acc, q2, m, beta);
    acc = soft_term(acc, q3, m, beta);
    acc = soft_term(acc, q4, m, beta);
    acc = soft_term(acc, q5, m, beta);
    acc = soft_term(acc, q6, m, beta);
    acc = soft_term(acc, q7, m, beta);
    acc = soft_term(acc, q8, m, beta);
    m.add_u(acc.1.div_nonpos(acc.0))
}

/// W rows above, at and below the current row (`None` outside the grid).
type Rows<'a, S> = [Option<&'a [S]>; 3];

/// Q values of cell (row of `rows[1]`, `c`) in action order and which actions stay on the
/// grid (invalid ones are zero).
#[inline(always)]
fn q_valid<S: Scalar>(
    rows: &Rows<'_, S>,
    c: usize,
    w: usize,
    r: S,
    l: &[S; 9],
) -> ([S; 9], [bool; 9]) {
    let mut q = [S::ZERO; 9];
    let mut valid = [false; 9];
    for (((&(dr, dc), &la), qa), ok) in ACTIONS.iter().zip(l).zip(&mut q).zip(&mut valid) {
        let nc = c.wrapping_add_signed(isize::from(dc));
        let row = rows.get((dr + 1) as usize).copied().flatten();
        if let Some(&wn) = row.and_then(|row| row.get(..w)).and_then(|row| row.get(nc)) {
            *qa = scaled(la, r).add_u(wn);
            *ok = true;
        }
    }
    (q, valid)
}

/// The valid Q values of a cell, packed in action order, and how many there are.
#[inline(always)]
fn cell_q<S: Scalar>(rows: &Rows<'_, S>, c: usize, w: usize, r: S, l: &[S; 9]) -> ([S; 9], usize) {
    let (q, valid) = q_valid(rows, c, w, r, l);
    let mut packed = [S::ZERO; 9];
    let mut n = 0;
    for (&x, _) in q.iter().zip(valid).filter(|(_, ok)| *ok) {
        if let Some(slot) = packed.get_mut(n) {
            *slot = x;
            n += 1;
        }
    }
    (packed, n)
}

/// The generic path for one cell: any position, any step weights.
#[inline(never)]
fn cell_generic<S: Scalar>(
    p: &ViParams<S>,
    rows: &Rows<'_, S>,
    c: usize,
    r: S,
    beta: Option<S>,
) -> S {
    let (q, n) = cell_q(rows, c, p.width, r, &p.step);
    backup(q.get(..n).unwrap_or(&q), p.rule, beta)
}

/// What a row kernel needs besides the rows.
struct RowCtx<'a, S> {
    p: &'a ViParams<S>,
    /// Group step weights, for the interior path.
    groups: Option<[S; 3]>,
    /// `None` when beta is 1 (then beta * d = d exactly).
    beta: Option<S>,
}

/// One output row: V_{n+1} into `out`, returns (max |V_{n+1} - V_n| over the row if `track`,
/// finiteness accumulator).
fn row_update<S: Scalar>(
    cx: &RowCtx<'_, S>,
    rows: &Rows<'_, S>,
    rew: &[S],
    old: &[S],
    out: &mut [S],
    track: bool,
) -> (S, S) {
    let w = cx.p.width;
    let [up, mid, dn] = rows.map(|x| x.and_then(|x| x.get(..w)));
    let mut fin = S::ZERO;
    if let (Some([l0, ls, ld]), Some(up), Some(mid), Some(dn), true) =
        (cx.groups, up, mid, dn, w >= 3)
    {
        let g = Interior {
            up,
            mid,
            dn,
            l0,
            ls,
            ld,
        };
        fin = match cx.p.rule {
            UpdateRule::Soft => g.soft(cx, rew, out),
            UpdateRule::Hard => g.hard(cx, rows, rew, out),
        };
        for c in [0, w - 1] {
            if let (Some(o), Some(&r)) = (out.get_mut(c), rew.get(c)) {
                *o = cell_generic(cx.p, rows, c, r, cx.beta);
                fin = S::finite_acc(fin, *o);
            }
        }
    } else {
        for (c, (o, &r)) in out.iter_mut().zip(rew.iter()).take(w).enumerate() {
            *o = cell_generic(cx.p, rows, c, r, cx.beta);
            fin = S::finite_acc(fin, *o);
        }
    }
    let mut max_diff = S::ZERO;
    if track {
        let mut sat = 0u32; // never counts: the sweep's bound covers |V_{n+1} - V_n|
        for (&v, &o) in out.iter().zip(old.iter()).take(w) {
            let d = v.abs_diff(o, &mut sat);
            if d > max_diff {
                max_diff = d;
            }
        }
    }
    (max_diff, fin)
}

/// Three W rows (`width` long) and the group weights of an interior row (1 <= row < h - 1,
/// w >= 3).
struct Interior<'a, S> {
    up: &'a [S],
    mid: &'a [S],
    dn: &'a [S],
    l0: S,
    ls: S,
    ld: S,
}

impl<S: Scalar> Interior<'_, S> {
    /// Soft backup of columns 1..w-1, all nine actions valid, in action order; returns the
    /// finiteness accumulator.
    fn soft(&self, cx: &RowCtx<'_, S>, rew: &[S], out: &mut [S]) -> S {
        let mut fin = S::ZERO;
        let (up, mid, dn) = (self.up, self.mid, self.dn);
        let cells = up.windows(3).zip(mid.windows(3)).zip(dn.windows(3));
        for (((u, m), d), (o, &r)) in cells.zip(out.iter_mut().skip(1).zip(rew.iter().skip(1))) {
            let (&[u0, u1, u2], &[m0, m1, m2], &[d0, d1, d2]) = (u, m, d) else {
                continue;
            };
            let (l0, ls, ld) = (scaled(self.l0, r), scaled(self.ls, r), scaled(self.ld, r));
            let q = [
                l0.add_u(m1),
                ls.add_u(u1),
                ld.add_u(u2),
                ls.add_u(m2),
                ld.add_u(d2),
                ls.add_u(d1),
                ld.add_u(d0),
                ls.add_u(m0),
                ld.add_u(u0),
            ];
            *o = soft9(q, cx.beta);
            fin = S::finite_acc(fin, *o);
        }
        fin
    }

    /// Hard backup of columns 1..w-1 with the factored max and a sliding column max; returns
    /// the finiteness accumulator.
    fn hard(&self, cx: &RowCtx<'_, S>, rows: &Rows<'_, S>, rew: &[S], out: &mut [S]) -> S {
        let mut fin = S::ZERO;
        let (up, mid, dn) = (self.up, self.mid, self.dn);
        let vmax = |a: S, b: S| if b > a { b } else { a };
        let merged = self.l0.same_bits(self.ls);
        let (mut vprev, mut vcur) = match (up, dn) {
            ([u0, u1, ..], [d0, d1, ..]) => (vmax(*u0, *d0), vmax(*u1, *d1)),
            _ => return fin,
        };
        let rest = up.iter().skip(2).zip(dn.iter().skip(2));
        let cols = rest
            .zip(mid.windows(3))
            .zip(out.iter_mut().skip(1).zip(rew.iter().skip(1)));
        for (c, (((&u2, &d2), m), (o, &r))) in cols.enumerate() {
            let &[m0, m1, m2] = m else {
                continue;
            };
            let vnext = vmax(u2, d2);
            let straight = vmax(vmax(vcur, m0), m2);
            let diag = vmax(vprev, vnext);
            let (ls, ld) = (scaled(self.ls, r), scaled(self.ld, r));
            let best = if merged {
                vmax(ls.add_u(vmax(m1, straight)), ld.add_u(diag))
            } else {
                let s = vmax(scaled(self.l0, r).add_u(m1), ls.add_u(straight));
                vmax(s, ld.add_u(diag))
            };
            *o = if S::SIGNED_ZERO && best.is_zero() {
                cell_generic(cx.p, rows, c + 1, r, cx.beta)
            } else {
                best
            };
            fin = S::finite_acc(fin, *o);
            vprev = vcur;
            vcur = vnext;
        }
        fin
    }
}

/// The W = gamma * V rows of a sweep: V itself when gamma is 1, else a 3-row ring filled
/// one row ahead (row i in slot i mod 3).
struct WRows<'a, S, const W: usize> {
    v: &'a [[S; W]],
    ring: Option<&'a mut [[S; W]]>,
    gamma: S,
    h: usize,
    w: usize,
}

impl<'a, S: Scalar, const W: usize> WRows<'a, S, W> {
    /// `None` when gamma is not 1 and `scratch` holds fewer than 3 rows.
    fn new(p: &ViParams<S>, v: &'a [[S; W]], scratch: &'a mut [[S; W]]) -> Option<Self> {
        let ring = if p.gamma.same_bits(S::ONE) {
            None
        } else {
            Some(scratch.get_mut(..3)?)
        };
        Some(Self {
            v,
            ring,
            gamma: p.gamma,
            h: p.height,
            w: p.width,
        })
    }

    /// Rows r - 1, r, r + 1 of W (rows are visited in increasing order).
    fn around(&mut self, r: usize) -> Rows<'_, S> {
        let (v, gamma, w, h) = (self.v, self.gamma, self.w, self.h);
        let Some(ring) = self.ring.as_deref_mut() else {
            return rows3(v, r, h, |i| i);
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
        rows3(ring, r, h, |i| i % 3)
    }
}

/// Rows r - 1, r, r + 1 of `buf` (slot of row i: `slot(i)`), `None` outside 0..h.
fn rows3<S, const W: usize>(
    buf: &[[S; W]],
    r: usize,
    h: usize,
    slot: impl Fn(usize) -> usize,
) -> Rows<'_, S> {
    let at = |i: usize| buf.get(slot(i)).map(|x| &x[..]);
    let below = if r + 1 < h { at(r + 1) } else { None };
    [r.checked_sub(1).and_then(at), at(r), below]
}

/// Largest |V(s)| over the grid (Q16.16 bits; 0 for f32).
fn v_max<S: Scalar, const W: usize>(v: &[[S; W]], h: usize, w: usize) -> u64 {
    let cells = v.iter().take(h).flat_map(|row| row.iter().take(w));
    cells.map(|x| x.magnitude()).max().unwrap_or(0)
}

/// Bound on |gamma * V| given |V| <= `v_bound` (mul_q16 rounds by at most one unit).
fn w_bound<S: Scalar>(gamma: S, v_bound: u64) -> u64 {
    ((gamma.magnitude() * v_bound) >> 16) + 1
}

/// One fast Jacobi update; returns `max |V_{n+1} - V_n|` when early stop is on.
fn sweep<S: Scalar, const W: usize>(
    cx: &RowCtx<'_, S>,
    reward: &[[S; W]],
    rows: &mut WRows<'_, S, W>,
    dst: &mut [[S; W]],
) -> Result<S, PlanError> {
    let (h, track) = (cx.p.height, cx.p.tol.is_some());
    let (mut max_diff, mut fin) = (S::ZERO, S::ZERO);
    let src = rows.v;
    for (r, ((out, rew), old)) in dst.iter_mut().zip(reward).zip(src).take(h).enumerate() {
        let (d, f) = row_update(cx, &rows.around(r), rew, old, out, track);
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

/// Value iteration with the fast sweep wherever it is exact, else the reference sweep.
/// `scratch`: free rows (the line buffers) for the W ring.
pub(crate) fn value_iteration<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    value: &mut [[[S; W]; H]; 2],
    scratch: &mut [[S; W]],
    sat: &mut u32,
) -> Result<ViOutcome, PlanError> {
    let prep = Prepared::new(p, reward);
    let Some(lr_max) = prep.lr_max else {
        return reference::value_iteration(p, reward, value, sat);
    };
    let beta = (!p.beta.same_bits(S::ONE)).then_some(p.beta);
    let cx = RowCtx {
        p,
        groups: prep.groups,
        beta,
    };
    // Bound on |V_n| (Q16.16 bits), None when unknown (then measured).
    let mut v_bound = Some(0u64);
    reference::iterate(p, value, sat, |src, dst, sat| {
        let fits = |vb| S::sweep_is_unsaturated(lr_max, w_bound(p.gamma, vb), p.beta);
        let vb = match v_bound {
            Some(vb) if fits(vb) => vb,
            _ => v_max(src, p.height, p.width),
        };
        let rows = fits(vb).then(|| WRows::new(p, src, scratch)).flatten();
        match rows {
            Some(mut rows) => {
                v_bound = Some(lr_max + w_bound(p.gamma, vb) + 5);
                sweep(&cx, reward, &mut rows, dst)
            }
            None => {
                v_bound = None;
                reference::sweep(p, reward, src, dst, sat)
            }
        }
    })
}

/// The greedy policy map from Q_k, fast where exact, else the reference one.
pub(crate) fn policy_map<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    vk: &[[S; W]; H],
    policy: &mut [[u8; W]; H],
    scratch: &mut [[S; W]],
    sat: &mut u32,
) -> Result<(), PlanError> {
    let prep = Prepared::new(p, reward);
    let vb = v_max(vk, p.height, p.width);
    let exact = prep
        .lr_max
        .is_some_and(|lr| S::sweep_is_unsaturated(lr, w_bound(p.gamma, vb), p.beta));
    let rows = exact.then(|| WRows::new(p, vk, scratch)).flatten();
    let Some(mut rows) = rows else {
        return reference::policy_map(p, reward, vk, policy, sat);
    };
    for (r, (p_row, r_row)) in policy
        .iter_mut()
        .zip(reward.iter())
        .take(p.height)
        .enumerate()
    {
        let around = rows.around(r);
        for (c, (a, &r_s)) in p_row.iter_mut().zip(r_row.iter()).take(p.width).enumerate() {
            let (q, valid) = q_valid(&around, c, p.width, r_s, &p.step);
            *a = reference::greedy_of(q, valid)?;
        }
    }
    Ok(())
}
