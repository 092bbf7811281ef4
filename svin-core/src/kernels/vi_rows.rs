//! Row kernels of the fast value iteration: one output row of V_{n+1} from three rows of
//! W = gamma * V_n, with an interior path (all nine actions valid, no per-action bounds
//! checks) and a generic path for border cells, both over a [`SweepArith`].

use super::vi_arith::{Proven, SweepArith};
use super::vi_backup::{first_max, soft_term, soft_value, RowCtx};
use super::vi_interior::Interior;
use crate::model::UpdateRule;
use crate::scalar::Scalar;
use crate::ACTIONS;

/// W rows above, at and below the current row (`None` outside the grid without border
/// values).
pub(crate) type Rows<'a, S> = [Option<&'a [S]>; 3];

/// With border values: W = gamma * B just left (`[0]`) and right (`[1]`) of the rows above,
/// at and below the current row.
pub(crate) type Sides<S> = Option<[[S; 3]; 2]>;

/// The reference backup over the valid Q values `q` (in action order) and their parts
/// `(l_a R, W)` (read by f32's soft `d` only, [`Scalar::SOFT_D_FROM_W`]).
#[inline(always)]
fn backup<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    q: &[S],
    parts: &[(S, S)],
    rule: UpdateRule,
    beta: Option<S>,
) -> S {
    let m = first_max(q);
    match rule {
        UpdateRule::Hard => m,
        UpdateRule::Soft => {
            let mut acc = (S::ZERO, S::ZERO);
            for (&qa, &pa) in q.iter().zip(parts) {
                acc = soft_term(ar, acc, qa, pa, m, beta);
            }
            soft_value(ar, m, acc)
        }
    }
}

/// Q values of cell (row of `rows[1]`, `c`) in action order, which actions are valid (stay
/// on the grid or reach a border value; invalid ones are zero), and each Q's parts
/// `(l_a R, W)`. The parts are an array of their own, not the reference's `Term` beside
/// each Q, so that the paths that never read them (hard, Q16.16) drop them: with `Term`
/// arrays the saturating grid-world VIN Q16.16 case cost 16% more on the M4F.
#[inline(always)]
pub(crate) fn q_valid<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    rows: &Rows<'_, S>,
    sides: &Sides<S>,
    c: usize,
    w: usize,
    r: S,
    l: &[S; 9],
) -> ([S; 9], [bool; 9], [(S, S); 9]) {
    let mut q = [S::ZERO; 9];
    let mut valid = [false; 9];
    let mut parts = [(S::ZERO, S::ZERO); 9];
    let slots = q.iter_mut().zip(&mut valid).zip(&mut parts);
    for ((&(dr, dc), &la), ((qa, ok), pa)) in ACTIONS.iter().zip(l).zip(slots) {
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
            *pa = (lr, wn);
            *ok = true;
        }
    }
    (q, valid, parts)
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
    let (q, valid, parts) = q_valid(ar, rows, sides, c, cx.p.width, r, &cx.p.step);
    let mut packed = [S::ZERO; 9];
    let mut packed_parts = [(S::ZERO, S::ZERO); 9];
    let mut n = 0;
    for ((&x, _), &pa) in q.iter().zip(valid).zip(&parts).filter(|((_, ok), _)| *ok) {
        if let (Some(slot), Some(pslot)) = (packed.get_mut(n), packed_parts.get_mut(n)) {
            *slot = x;
            if S::SOFT_D_FROM_W {
                *pslot = pa;
            }
            n += 1;
        }
    }
    let q = packed.get(..n).unwrap_or(&packed);
    backup(ar, q, &packed_parts, cx.p.rule, cx.beta)
}

/// One output row: V_{n+1} into `out`; returns (max |V_{n+1} - V_n| over the row if `track`,
/// finiteness accumulator). `lr`: the row's group rewards `l_g R` (stay, straight,
/// diagonal) when the plan computed them ([`Interior::update`]).
pub(crate) fn row_update<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    cx: &RowCtx<'_, S>,
    rows: &Rows<'_, S>,
    sides: &Sides<S>,
    (rew, old, out): (&[S], &[S], &mut [S]),
    lr: Option<[&[S]; 3]>,
    track: bool,
) -> (S, S) {
    let w = cx.p.width;
    let [up, mid, dn] = rows.map(|x| x.and_then(|x| x.get(..w)));
    let mut fin = S::ZERO;
    if let (Some(groups), Some(up), Some(mid), Some(dn), true) = (cx.groups, up, mid, dn, w >= 3) {
        let g = Interior::new(cx, groups, [up, mid, dn], 1);
        fin = g.update(ar, rew, lr, out);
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
    (max_change(ar, out, old, w, track), fin)
}

/// One output row from padded W rows (`width + 2` long: the W value just left of column 0,
/// the row, the value just right of column w - 1), every cell on the factored path; a cell
/// off the grid without border values holds [`super::vi_ops::ViOps::off_grid`]'s sentinel,
/// whose terms vanish exactly. Only [`Proven`] sweeps factor, hence the type. Returns what
/// [`row_update`] does; `None` without grouped step weights.
pub(crate) fn padded_row_update<S: Scalar>(
    ar: &mut Proven,
    cx: &RowCtx<'_, S>,
    rows: Rows<'_, S>,
    (rew, old, out): (&[S], &[S], &mut [S]),
    lr: Option<[&[S]; 3]>,
    track: bool,
) -> Option<(S, S)> {
    let w = cx.p.width;
    let rows = rows.map(|x| x?.get(..w + 2));
    let [Some(up), Some(mid), Some(dn)] = rows else {
        return None;
    };
    let fin = Interior::new(cx, cx.groups?, [up, mid, dn], 0).update(ar, rew, lr, out);
    Some((max_change(ar, out, old, w, track), fin))
}

/// max |V_{n+1} - V_n| over the first `w` cells of a row (zero unless `track`).
fn max_change<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    out: &[S],
    old: &[S],
    w: usize,
    track: bool,
) -> S {
    let mut max_diff = S::ZERO;
    if track {
        for (&v, &o) in out.iter().zip(old.iter()).take(w) {
            let d = ar.abs_diff(v, o);
            if d > max_diff {
                max_diff = d;
            }
        }
    }
    max_diff
}
