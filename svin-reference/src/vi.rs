//! The value-iteration half of the reference: Jacobi updates, Q_k, the greedy policy and
//! the rollout, with the border values of the contract ("Border values") as a padded grid.

use super::{target, Arith, Params, RefModel, ACTIONS};
use anyhow::{bail, Result};
use svin_core::RolloutOutcome as Outcome;

/// Border values on the ring of an (h + 2) x (w + 2) padded grid (converted once, in input
/// order: the row above from column -1 to w, the row below likewise, the column left of
/// rows 0..h, the column right of them).
pub struct Border<N> {
    padded: Vec<Option<N>>,
    w: usize,
}

impl<N: Copy + PartialOrd> Border<N> {
    /// Converts `values` (length `2 * (h + w) + 4`, checked by the caller) with `ar.param`.
    pub fn new<A: Arith<N = N>>(values: &[f32], h: usize, w: usize, ar: &mut A) -> Self {
        let pw = w + 2;
        let mut padded = vec![None; (h + 2) * pw];
        let mut ring = Vec::with_capacity(values.len());
        ring.extend(0..pw);
        ring.extend((0..pw).map(|c| (h + 1) * pw + c));
        ring.extend((1..=h).map(|r| r * pw));
        ring.extend((1..=h).map(|r| r * pw + w + 1));
        for (&at, &x) in ring.iter().zip(values) {
            padded[at] = Some(ar.param(x));
        }
        Border { padded, w }
    }

    /// The border value reached from grid cell (r, c) by action a (which leaves the grid).
    pub fn beyond(&self, r: usize, c: usize, a: usize) -> N {
        let (dr, dc) = ACTIONS[a];
        let pr = (r as i32 + 1 + dr) as usize;
        let pc = (c as i32 + 1 + dc) as usize;
        self.padded[pr * (self.w + 2) + pc].expect("a move off the grid lands on the ring")
    }

    /// Every value times `c` (the f32 soft backup's scaled domain, contract v4).
    pub fn scaled<A: Arith<N = N>>(&self, c: N, ar: &mut A) -> Self {
        let padded = self
            .padded
            .iter()
            .map(|x| x.map(|x| ar.mul(c, x)))
            .collect();
        Border { padded, w: self.w }
    }

    /// The smallest border value.
    pub fn min(&self) -> N {
        let mut vals = self.padded.iter().flatten();
        let first = *vals.next().expect("a border has values");
        vals.fold(first, |m, &x| if x < m { x } else { m })
    }
}

/// Value iteration: V_0 = 0 (the smallest border value with a border), k Jacobi updates.
pub(super) fn value_iteration<A: Arith>(
    model: &RefModel,
    p: &Params<A::N>,
    reward: &[A::N],
    h: usize,
    w: usize,
    ar: &mut A,
) -> Result<Vec<A::N>> {
    let start = p.border.as_ref().map_or(A::zero(), Border::min);
    let mut v = vec![start; h * w];
    for _ in 0..model.iterations {
        let mut next = vec![A::zero(); h * w];
        for r in 0..h {
            for c in 0..w {
                let t = q_values(p, reward, &v, h, w, r, c, ar);
                next[r * w + c] = if model.hard {
                    max_q(&q_only(&t))
                } else {
                    soft_value(&t, p.beta, ar)
                };
            }
        }
        if !next.iter().all(|&x| A::is_finite(x)) {
            bail!("value map is not finite");
        }
        v = next;
    }
    Ok(v)
}

/// Q_k (raw bits, `cell * 9 + a`, invalid actions 0) and the greedy policy.
pub(super) fn greedy<A: Arith>(
    p: &Params<A::N>,
    reward: &[A::N],
    v: &[A::N],
    h: usize,
    w: usize,
    ar: &mut A,
) -> Result<(Vec<u32>, Vec<u8>)> {
    let mut q_all = vec![0u32; h * w * 9];
    let mut policy = vec![0u8; h * w];
    for r in 0..h {
        for c in 0..w {
            let q = q_only(&q_values(p, reward, v, h, w, r, c, ar));
            let mut best = 0usize;
            let mut best_q = q[0].expect("stay is always valid");
            for (a, qa) in q.iter().enumerate() {
                if let Some(qa) = *qa {
                    if !A::is_finite(qa) {
                        bail!("Q map is not finite");
                    }
                    q_all[(r * w + c) * 9 + a] = A::bits(qa);
                    if qa > best_q {
                        best = a;
                        best_q = qa;
                    }
                }
            }
            policy[r * w + c] = best as u8;
        }
    }
    Ok((q_all, policy))
}

/// `(lr, w, Q)` with `lr = l_a * R(s)`, `w = gamma * V(s + d_a)` and `Q(s, a) = lr + w` for
/// valid actions (inside the grid, or onto a border value), `None` for invalid.
#[allow(clippy::too_many_arguments)]
fn q_values<A: Arith>(
    p: &Params<A::N>,
    reward: &[A::N],
    v: &[A::N],
    h: usize,
    w: usize,
    r: usize,
    c: usize,
    ar: &mut A,
) -> [Option<Term<A::N>>; 9] {
    let mut q = [None; 9];
    for (a, slot) in q.iter_mut().enumerate() {
        let next = match target(h, w, r, c, a) {
            Some((nr, nc)) => Some(v[nr * w + nc]),
            None => p.border.as_ref().map(|b| b.beyond(r, c, a)),
        };
        if let Some(vn) = next {
            let lr = ar.mul(p.l[a], reward[r * w + c]);
            let gv = ar.mul(p.gamma, vn);
            *slot = Some((lr, gv, ar.add(lr, gv)));
        }
    }
    q
}

/// max over valid actions, scanning from a = 0, replacing only on strictly greater.
fn max_q<N: Copy + PartialOrd>(q: &[Option<N>; 9]) -> N {
    let mut m = q[0].expect("stay is always valid");
    for qa in q.iter().flatten() {
        if *qa > m {
            m = *qa;
        }
    }
    m
}

/// One valid action's `(l_a R(s), gamma V(s + d_a), Q(s, a))`.
type Term<N> = (N, N, N);

/// The Q values of [`q_values`]' terms.
fn q_only<N: Copy>(t: &[Option<Term<N>>; 9]) -> [Option<N>; 9] {
    t.map(|t| t.map(|(_, _, q)| q))
}

/// The soft update `m + sum e_a d_a / sum e_a` with `e_a = exp(beta d_a)` and, for the
/// action `Q_a = lr_a + w_a` (`t` holds `(lr_a, w_a, Q_a)`), `d_a = w_a - (m - lr_a)` in
/// f32 and `d_a = Q_a - m` in Q16.16 (contract v3, [`Arith::SOFT_D_FROM_W`]).
fn soft_value<A: Arith>(t: &[Option<Term<A::N>>; 9], beta: A::N, ar: &mut A) -> A::N {
    let m = max_q(&q_only(t));
    let mut se = A::zero();
    let mut sq = A::zero();
    for &(lr, w, q) in t.iter().flatten() {
        let d = if A::SOFT_D_FROM_W {
            let g = ar.sub(m, lr);
            ar.sub(w, g)
        } else {
            ar.sub(q, m)
        };
        let bd = ar.mul(beta, d);
        let e = ar.exp(bd);
        se = ar.add(se, e);
        let ed = ar.mul(e, d);
        sq = ar.add(sq, ed);
    }
    let ratio = ar.div(sq, se);
    ar.add(m, ratio)
}

/// Greedy rollout as documented for `Workspace::rollout`: at each cell, in this order,
/// goal -> reached; greedy stay -> blocked; next cell outside the grid -> exited; next cell
/// already on the path -> loop; path holds `max_len` cells -> max length; else step.
pub fn rollout(
    policy: &[u8],
    h: usize,
    w: usize,
    goal: Option<(usize, usize)>,
    start: (usize, usize),
    max_len: usize,
) -> (Vec<(u16, u16)>, Outcome) {
    let mut path: Vec<(u16, u16)> = Vec::new();
    if max_len == 0 {
        return (path, Outcome::MaxLength);
    }
    let mut cur = start;
    path.push((cur.0 as u16, cur.1 as u16));
    loop {
        if Some(cur) == goal {
            return (path, Outcome::Reached);
        }
        let a = usize::from(policy[cur.0 * w + cur.1]);
        if a == 0 {
            return (path, Outcome::Blocked);
        }
        let Some(next) = target(h, w, cur.0, cur.1, a) else {
            return (path, Outcome::Exited);
        };
        let next16 = (next.0 as u16, next.1 as u16);
        if path.contains(&next16) {
            return (path, Outcome::Loop);
        }
        if path.len() >= max_len {
            return (path, Outcome::MaxLength);
        }
        path.push(next16);
        cur = next;
    }
}
