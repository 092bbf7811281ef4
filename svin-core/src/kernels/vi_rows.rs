//! Row kernels of the fast value iteration: one output row of V_{n+1} from three rows of
//! W = gamma * V_n, with an interior path (all nine actions valid, no per-action bounds
//! checks) and a generic path for border cells, both over a [`SweepArith`].

use super::vi_arith::SweepArith;
use crate::model::UpdateRule;
use crate::scalar::Scalar;
use crate::ACTIONS;

use super::vi_reference::ViParams;

/// W rows above, at and below the current row (`None` outside the grid without border
/// values).
pub(crate) type Rows<'a, S> = [Option<&'a [S]>; 3];

/// With border values: W = gamma * B just left (`[0]`) and right (`[1]`) of the rows above,
/// at and below the current row.
pub(crate) type Sides<S> = Option<[[S; 3]; 2]>;

/// What a row kernel needs besides the rows.
pub(crate) struct RowCtx<'a, S> {
    pub p: &'a ViParams<S>,
    /// Step weights (stay, straight, diagonal) when all straight ones and all diagonal ones
    /// have the same bits, for the interior path; `None` sends every cell the generic way.
    pub groups: Option<[S; 3]>,
    /// `None` when beta is 1 (then beta * d = d exactly).
    pub beta: Option<S>,
}

/// max(straight, stay) as the reference's scan finds it: the stay action comes first and
/// wins ties, so the straight group must be strictly greater.
#[inline(always)]
fn l0_merge<S: Scalar>(straight: S, stay: S) -> S {
    if straight > stay {
        straight
    } else {
        stay
    }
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
/// `d <= 0` even when saturated, so `exp_nonpos` (never saturating) is the reference's exp.
#[inline(always)]
fn soft_term<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    (se, sq): (S, S),
    q: S,
    m: S,
    beta: Option<S>,
) -> (S, S) {
    let d = ar.sub(q, m);
    let x = match beta {
        None => d,
        Some(b) => ar.mul(b, d),
    };
    let e = x.exp_nonpos();
    let ed = ar.mul(e, d);
    (ar.add(se, e), ar.add(sq, ed))
}

/// `m + sq / se`: the division never saturates (`sq <= 0`, `se >= 1`).
#[inline(always)]
fn soft_value<S: Scalar>(ar: &mut impl SweepArith<S>, m: S, (se, sq): (S, S)) -> S {
    ar.add(m, sq.div_nonpos(se))
}

/// The reference backup over the valid Q values `q` (in action order).
#[inline(always)]
fn backup<S: Scalar>(ar: &mut impl SweepArith<S>, q: &[S], rule: UpdateRule, beta: Option<S>) -> S {
    let m = first_max(q);
    match rule {
        UpdateRule::Hard => m,
        UpdateRule::Soft => {
            let mut acc = (S::ZERO, S::ZERO);
            for &qa in q {
                acc = soft_term(ar, acc, qa, m, beta);
            }
            soft_value(ar, m, acc)
        }
    }
}

/// [`backup`] (soft) of an interior cell, its nine terms unrolled so Q stays in registers.
#[inline(always)]
fn soft9<S: Scalar>(ar: &mut impl SweepArith<S>, q: [S; 9], beta: Option<S>) -> S {
    let m = first_max(&q);
    let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = q;
    let mut acc = soft_term(ar, (S::ZERO, S::ZERO), q0, m, beta);
    acc = soft_term(ar, acc, q1, m, beta);
    acc = soft_term(ar, acc, q2, m, beta);
    acc = soft_term(ar, acc, q3, m, beta);
    acc = soft_term(ar, acc, q4, m, beta);
    acc = soft_term(ar, acc, q5, m, beta);
    acc = soft_term(ar, acc, q6, m, beta);
    acc = soft_term(ar, acc, q7, m, beta);
    acc = soft_term(ar, acc, q8, m, beta);
    soft_value(ar, m, acc)
}

/// Q values of cell (row of `rows[1]`, `c`) in action order and which actions are valid
/// (stay on the grid or reach a border value; invalid ones are zero).
#[inline(always)]
pub(crate) fn q_valid<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    rows: &Rows<'_, S>,
    sides: &Sides<S>,
    c: usize,
    w: usize,
    r: S,
    l: &[S; 9],
) -> ([S; 9], [bool; 9]) {
    let mut q = [S::ZERO; 9];
    let mut valid = [false; 9];
    for (((&(dr, dc), &la), qa), ok) in ACTIONS.iter().zip(l).zip(&mut q).zip(&mut valid) {
        let nc = c.wrapping_add_signed(isize::from(dc));
        let i = (dr + 1) as usize;
        let row = rows.get(i).copied().flatten();
        let wn = match row.and_then(|row| row.get(..w)) {
            Some(row) if nc < w => row.get(nc).copied(),
            Some(_) => sides.and_then(|s| s.get(usize::from(dc > 0))?.get(i).copied()),
            None => None,
        };
        if let Some(wn) = wn {
            let lr = ar.mul_uses(la, r, || 1);
            *qa = ar.add(lr, wn);
            *ok = true;
        }
    }
    (q, valid)
}

/// The generic path for one cell: any position, any step weights.
#[inline(never)]
fn cell_generic<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    cx: &RowCtx<'_, S>,
    (rows, sides): (&Rows<'_, S>, &Sides<S>),
    c: usize,
    r: S,
) -> S {
    let (q, valid) = q_valid(ar, rows, sides, c, cx.p.width, r, &cx.p.step);
    let mut packed = [S::ZERO; 9];
    let mut n = 0;
    for (&x, _) in q.iter().zip(valid).filter(|(_, ok)| *ok) {
        if let Some(slot) = packed.get_mut(n) {
            *slot = x;
            n += 1;
        }
    }
    backup(ar, packed.get(..n).unwrap_or(&packed), cx.p.rule, cx.beta)
}

/// One output row: V_{n+1} into `out`; returns (max |V_{n+1} - V_n| over the row if `track`,
/// finiteness accumulator).
pub(crate) fn row_update<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    cx: &RowCtx<'_, S>,
    rows: &Rows<'_, S>,
    sides: &Sides<S>,
    (rew, old, out): (&[S], &[S], &mut [S]),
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
            cx,
            rows,
            sides,
        };
        fin = g.update(ar, rew, out);
        for c in [0, w - 1] {
            if let (Some(o), Some(&r)) = (out.get_mut(c), rew.get(c)) {
                *o = cell_generic(ar, cx, (rows, sides), c, r);
                fin = S::finite_acc(fin, *o);
            }
        }
    } else {
        for (c, (o, &r)) in out.iter_mut().zip(rew.iter()).take(w).enumerate() {
            *o = cell_generic(ar, cx, (rows, sides), c, r);
            fin = S::finite_acc(fin, *o);
        }
    }
    let mut max_diff = S::ZERO;
    if track {
        for (&v, &o) in out.iter().zip(old.iter()).take(w) {
            let d = ar.abs_diff(v, o);
            if d > max_diff {
                max_diff = d;
            }
        }
    }
    (max_diff, fin)
}

/// Three W rows (`width` long) and the group weights of an interior row (1 <= row < h - 1,
/// w >= 3), with the row context and rows for the generic path.
struct Interior<'a, S> {
    up: &'a [S],
    mid: &'a [S],
    dn: &'a [S],
    l0: S,
    ls: S,
    ld: S,
    cx: &'a RowCtx<'a, S>,
    rows: &'a Rows<'a, S>,
    sides: &'a Sides<S>,
}

impl<S: Scalar> Interior<'_, S> {
    /// `l_g * R(s)` for the stay, straight and diagonal groups (one, four and four uses).
    #[inline(always)]
    fn group_rewards(&self, ar: &mut impl SweepArith<S>, r: S) -> (S, S, S) {
        (
            ar.mul_uses(self.l0, r, || 1),
            ar.mul_uses(self.ls, r, || 4),
            ar.mul_uses(self.ld, r, || 4),
        )
    }

    /// Columns 1..w-1, all nine actions valid: `backup` of each cell's Q values (in action
    /// order) into `out`; returns the finiteness accumulator.
    #[inline(always)]
    fn each_cell<A: SweepArith<S>>(
        &self,
        ar: &mut A,
        rew: &[S],
        out: &mut [S],
        backup: impl Fn(&mut A, [S; 9]) -> S,
    ) -> S {
        let mut fin = S::ZERO;
        let (up, mid, dn) = (self.up, self.mid, self.dn);
        let cells = up.windows(3).zip(mid.windows(3)).zip(dn.windows(3));
        for (((u, m), d), (o, &r)) in cells.zip(out.iter_mut().skip(1).zip(rew.iter().skip(1))) {
            let (&[u0, u1, u2], &[m0, m1, m2], &[d0, d1, d2]) = (u, m, d) else {
                continue;
            };
            let (l0, ls, ld) = self.group_rewards(ar, r);
            let q = [
                ar.add(l0, m1),
                ar.add(ls, u1),
                ar.add(ld, u2),
                ar.add(ls, m2),
                ar.add(ld, d2),
                ar.add(ls, d1),
                ar.add(ld, d0),
                ar.add(ls, m0),
                ar.add(ld, u0),
            ];
            *o = backup(ar, q);
            fin = S::finite_acc(fin, *o);
        }
        fin
    }

    /// The backup of columns 1..w-1 by the plan's rule; returns the finiteness accumulator.
    /// Without saturation ([`SweepArith::FACTOR`]) the max is factored over the stay,
    /// straight and diagonal groups (`l_g R + max W` per group, a sliding column max):
    /// rounding is monotone, so the value is the same; only `+0` / `-0` can differ, so an
    /// f32 zero result is recomputed in action order. Else each action's Q is computed (and
    /// counted) as the reference does.
    fn update<A: SweepArith<S>>(&self, ar: &mut A, rew: &[S], out: &mut [S]) -> S {
        match (self.cx.p.rule, A::FACTOR, self.cx.beta) {
            (UpdateRule::Soft, true, None) => self.soft_factored(ar, rew, out, None),
            (UpdateRule::Soft, true, Some(b)) => self.soft_factored(ar, rew, out, Some(b)),
            (UpdateRule::Soft, false, None) => {
                self.each_cell(ar, rew, out, |ar, q| soft9(ar, q, None))
            }
            (UpdateRule::Soft, false, Some(b)) => {
                self.each_cell(ar, rew, out, |ar, q| soft9(ar, q, Some(b)))
            }
            (UpdateRule::Hard, true, _) => self.hard_factored(ar, rew, out),
            (UpdateRule::Hard, false, _) => self.each_cell(ar, rew, out, |_, q| first_max(&q)),
        }
    }

    /// Soft backup of columns 1..w-1 without saturation ([`SweepArith::FACTOR`]): the max
    /// `m` factored over the stay, straight and diagonal groups with a sliding column max
    /// (rounding is monotone, so it is the reference's value; an f32 zero is recomputed in
    /// action order for its sign), then each action's term from its group constant and W.
    // Not inlined: inside the sweep the register allocator spilled its hot loop (measured
    // 305 -> 279 instructions per cell-iteration on the M4F with it out of line).
    #[inline(never)]
    fn soft_factored(
        &self,
        ar: &mut impl SweepArith<S>,
        rew: &[S],
        out: &mut [S],
        beta: Option<S>,
    ) -> S {
        let mut fin = S::ZERO;
        let (up, mid, dn) = (self.up, self.mid, self.dn);
        let vmax = |a: S, b: S| if b > a { b } else { a };
        let (mut vprev, mut vcur) = match (up, dn) {
            ([u0, u1, ..], [d0, d1, ..]) => (vmax(*u0, *d0), vmax(*u1, *d1)),
            _ => return fin,
        };
        let cells = up.windows(3).zip(mid.windows(3)).zip(dn.windows(3));
        let cols = cells.zip(out.iter_mut().skip(1).zip(rew.iter().skip(1)));
        for (c, (((u, m), d), (o, &r))) in cols.enumerate() {
            let (&[u0, u1, u2], &[m0, m1, m2], &[d0, d1, d2]) = (u, m, d) else {
                continue;
            };
            let vnext = vmax(u2, d2);
            let (l0, ls, ld) = self.group_rewards(ar, r);
            let straight = l0_merge(ls.add_u(vmax(vmax(vcur, m0), m2)), l0.add_u(m1));
            let mx = vmax(straight, ld.add_u(vmax(vprev, vnext)));
            vprev = vcur;
            vcur = vnext;
            if S::SIGNED_ZERO && mx.is_zero() {
                *o = cell_generic(ar, self.cx, (self.rows, self.sides), c + 1, r);
                fin = S::finite_acc(fin, *o);
                continue;
            }
            let (g0, gs, gd) = (
                S::soft_group(l0, mx),
                S::soft_group(ls, mx),
                S::soft_group(ld, mx),
            );
            let mut sums = S::SOFT_START;
            for (g, w) in [
                (g0, m1),
                (gs, u1),
                (gd, u2),
                (gs, m2),
                (gd, d2),
                (gs, d1),
                (gd, d0),
                (gs, m0),
                (gd, u0),
            ] {
                sums = S::soft_add(sums, g, w, mx, beta);
            }
            *o = S::soft_value(sums, mx);
            fin = S::finite_acc(fin, *o);
        }
        fin
    }

    /// Hard backup of columns 1..w-1, max factored (see [`Interior::update`]). Not inlined,
    /// like [`Interior::soft_factored`] (83.7 instead of 85.7 per cell-iteration).
    #[inline(never)]
    fn hard_factored(&self, ar: &mut impl SweepArith<S>, rew: &[S], out: &mut [S]) -> S {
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
            let (ls, ld) = (S::step_times(self.ls, r), S::step_times(self.ld, r));
            let best = if merged {
                vmax(ls.add_u(vmax(m1, straight)), ld.add_u(diag))
            } else {
                let s = vmax(S::step_times(self.l0, r).add_u(m1), ls.add_u(straight));
                vmax(s, ld.add_u(diag))
            };
            *o = if S::SIGNED_ZERO && best.is_zero() {
                cell_generic(ar, self.cx, (self.rows, self.sides), c + 1, r)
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
