//! The interior row kernel of the fast value iteration: every cell whose nine neighbours
//! all lie in the given W rows (columns 1..w-1 of an unpadded row, every column of a padded
//! one), without per-action bounds checks; under [`super::vi_arith::Proven`] its max is
//! factored over the stay, straight and diagonal groups.

use super::vi_arith::SweepArith;
use super::vi_backup::{first_max, soft_term, soft_value, RowCtx};
use super::vi_group_rewards::{GroupRewards, SharedStraight, UnitStraight, Weighted};
use super::vi_ops::BetaMul;
use crate::model::UpdateRule;
use crate::scalar::Scalar;

/// [`BetaMul`] variants as the const parameter of [`Interior::soft_factored`].
const BETA_ONE: u8 = 0;
const BETA_SHIFT: u8 = 1;
const BETA_BY: u8 = 2;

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

/// The soft backup (`vi_rows::backup`) of an interior cell, its nine terms unrolled so Q stays in registers.
#[inline(always)]
fn soft9<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    q: [S; 9],
    parts: [(S, S); 9],
    beta: Option<S>,
) -> S {
    let m = first_max(&q);
    let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = q;
    let [p0, p1, p2, p3, p4, p5, p6, p7, p8] = parts;
    let mut acc = soft_term(ar, (S::ZERO, S::ZERO), q0, p0, m, beta);
    acc = soft_term(ar, acc, q1, p1, m, beta);
    acc = soft_term(ar, acc, q2, p2, m, beta);
    acc = soft_term(ar, acc, q3, p3, m, beta);
    acc = soft_term(ar, acc, q4, p4, m, beta);
    acc = soft_term(ar, acc, q5, p5, m, beta);
    acc = soft_term(ar, acc, q6, p6, m, beta);
    acc = soft_term(ar, acc, q7, p7, m, beta);
    acc = soft_term(ar, acc, q8, p8, m, beta);
    soft_value(ar, m, acc)
}

/// Three W rows whose windows of three are the neighbourhoods of consecutive output
/// cells, starting at column `first` (1 on unpadded rows: columns 1..w-1; 0 on padded rows:
/// every column), and the group weights (stay, straight, diagonal).
pub(super) struct Interior<'a, S> {
    up: &'a [S],
    mid: &'a [S],
    dn: &'a [S],
    first: usize,
    l0: S,
    ls: S,
    ld: S,
    cx: &'a RowCtx<'a, S>,
}

impl<'a, S: Scalar> Interior<'a, S> {
    pub(super) fn new(
        cx: &'a RowCtx<'a, S>,
        [l0, ls, ld]: [S; 3],
        [up, mid, dn]: [&'a [S]; 3],
        first: usize,
    ) -> Self {
        Self {
            up,
            mid,
            dn,
            first,
            l0,
            ls,
            ld,
            cx,
        }
    }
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

    /// The nine Q values' parts `(l_g R, W)` in action order of the cell whose neighbourhood
    /// is windows `u`, `m`, `d` (above, at, below), with the group rewards `(l0, ls, ld)` of
    /// the cell.
    #[inline(always)]
    fn parts9(
        (l0, ls, ld): (S, S, S),
        [u0, u1, u2]: [S; 3],
        [m0, m1, m2]: [S; 3],
        [d0, d1, d2]: [S; 3],
    ) -> [(S, S); 9] {
        [
            (l0, m1),
            (ls, u1),
            (ld, u2),
            (ls, m2),
            (ld, d2),
            (ls, d1),
            (ld, d0),
            (ls, m0),
            (ld, u0),
        ]
    }

    /// The nine Q values of [`Interior::parts9`]'s parts.
    #[inline(always)]
    fn q9(ar: &mut impl SweepArith<S>, parts: &[(S, S); 9]) -> [S; 9] {
        let [p0, p1, p2, p3, p4, p5, p6, p7, p8] = *parts;
        let mut q = |(lr, w): (S, S)| ar.add(lr, w);
        [
            q(p0),
            q(p1),
            q(p2),
            q(p3),
            q(p4),
            q(p5),
            q(p6),
            q(p7),
            q(p8),
        ]
    }

    /// The nine Q values' parts in action order of the cell whose W windows (3 values each,
    /// the rows above, at and below it) are `win`, with group rewards `g`, for the rare f32
    /// zero of a factored max, whose sign only the action order decides.
    #[inline(always)]
    fn parts9_of(win: [&[S]; 3], g: (S, S, S)) -> [(S, S); 9] {
        let three = |row: &[S]| match *row {
            [a, b, d, ..] => [a, b, d],
            _ => [S::ZERO; 3],
        };
        let [up, mid, dn] = win;
        Self::parts9(g, three(up), three(mid), three(dn))
    }

    /// The reference's hard backup of window `c`'s cell (see [`Interior::parts9_of`]). Cold
    /// and out of line so the hot loop keeps its registers.
    #[cold]
    #[inline(never)]
    fn first_max_at(&self, ar: &mut impl SweepArith<S>, c: usize, g: (S, S, S)) -> S {
        let win = [self.up, self.mid, self.dn].map(|row| row.get(c..).unwrap_or(&[]));
        first_max(&Self::q9(ar, &Self::parts9_of(win, g)))
    }

    /// The reference's soft backup of the cell with W windows `win` and group rewards
    /// `(l0r, lsr, ldr)` (see [`Interior::parts9_of`]). Cold and out of line: inlined, it made
    /// the soft loop spill (M4F 257 -> 299 per cell-iteration). It takes the windows, not a
    /// column index, so the hot loop keeps no counter, and the rewards as scalars, which
    /// travel in registers, not as one aggregate, which the hot loop stored to the stack for
    /// every cell (M4F 200.7 -> 197.7 per cell-iteration).
    #[cold]
    #[inline(never)]
    fn soft_at(
        ar: &mut impl SweepArith<S>,
        win: [&[S]; 3],
        (l0r, lsr): (S, S),
        ldr: S,
        beta: Option<S>,
    ) -> S {
        let parts = Self::parts9_of(win, (l0r, lsr, ldr));
        let q = Self::q9(ar, &parts);
        soft9(ar, q, parts, beta)
    }

    /// Every window's cell, all nine actions valid: `backup` of each cell's Q values (in
    /// action order) into `out`; returns the finiteness accumulator.
    #[inline(always)]
    fn each_cell<A: SweepArith<S>>(
        &self,
        ar: &mut A,
        rew: &[S],
        out: &mut [S],
        backup: impl Fn(&mut A, [S; 9], [(S, S); 9]) -> S,
    ) -> S {
        let mut fin = S::ZERO;
        let (up, mid, dn, first) = (self.up, self.mid, self.dn, self.first);
        let cells = up.windows(3).zip(mid.windows(3)).zip(dn.windows(3));
        let cols = out.iter_mut().skip(first).zip(rew.iter().skip(first));
        for (((u, m), d), (o, &r)) in cells.zip(cols) {
            let (&[u0, u1, u2], &[m0, m1, m2], &[d0, d1, d2]) = (u, m, d) else {
                continue;
            };
            let g = self.group_rewards(ar, r);
            let parts = Self::parts9(g, [u0, u1, u2], [m0, m1, m2], [d0, d1, d2]);
            let q = Self::q9(ar, &parts);
            *o = backup(ar, q, parts);
            fin = S::finite_acc(fin, *o);
        }
        fin
    }

    /// The backup of every window's cell by the plan's rule; returns the finiteness accumulator.
    /// Without saturation ([`SweepArith::FACTOR`]) the max is factored over the stay,
    /// straight and diagonal groups (`l_g R + max W` per group, a sliding column max):
    /// rounding is monotone, so the value is the same; only `+0` / `-0` can differ, so an
    /// f32 zero result is recomputed in action order. Its group rewards `l_g R` are read
    /// from `lr` (the plan's rows of them, same columns as `rew`) when given, else computed
    /// per cell. Else each action's Q is computed (and counted) as the reference does.
    /// Padded rows of the hard backup skip the finiteness accumulator: their sweep's proof
    /// ([`super::vi_ops::ViOps::off_grid`]) bounds every value far below f32's overflow, so it
    /// could never fire. The soft backup keeps it on every row: its exp overflows to inf well
    /// inside that bound, where rounding makes the arg-max's scaled `d` exceed 2^30 (scaled
    /// values near 2^53; Q16.16's accumulator costs nothing).
    pub(super) fn update<A: SweepArith<S>>(
        &self,
        ar: &mut A,
        rew: &[S],
        lr: Option<[&[S]; 3]>,
        out: &mut [S],
    ) -> S {
        if A::FACTOR {
            let first = self.first;
            fn skip<T>(row: &[T], first: usize) -> &[T] {
                row.get(first..).unwrap_or(&[])
            }
            // Only backends that use maps get this loop compiled (f32 never has them).
            return match lr.filter(|_| S::GROUP_MAPS) {
                Some([l0, ls, ld]) => {
                    let g = skip(l0, first)
                        .iter()
                        .zip(skip(ls, first))
                        .zip(skip(ld, first));
                    self.factored(ar, g.map(|((&a, &b), &c)| (a, b, c)), out)
                }
                None if self.l0.same_bits(S::ONE) && self.ls.same_bits(S::ONE) => {
                    let ld = self.ld;
                    let g = skip(rew, first)
                        .iter()
                        .map(move |&r| UnitStraight { r, ld });
                    self.factored(ar, g, out)
                }
                None if self.l0.same_bits(self.ls) => {
                    let (ls, ld) = (self.ls, self.ld);
                    let g = skip(rew, first)
                        .iter()
                        .map(move |&r| SharedStraight { r, ls, ld });
                    self.factored(ar, g, out)
                }
                None => {
                    let l = [self.l0, self.ls, self.ld];
                    let g = skip(rew, first).iter().map(move |&r| Weighted { r, l });
                    self.factored(ar, g, out)
                }
            };
        }
        match (self.cx.p.rule, self.cx.beta) {
            (UpdateRule::Soft, None) => {
                self.each_cell(ar, rew, out, |ar, q, p| soft9(ar, q, p, None))
            }
            (UpdateRule::Soft, Some(b)) => {
                self.each_cell(ar, rew, out, |ar, q, p| soft9(ar, q, p, Some(b)))
            }
            (UpdateRule::Hard, _) => self.each_cell(ar, rew, out, |_, q, _| first_max(&q)),
        }
    }

    /// The factored backups (see [`Interior::update`]) with each cell's group rewards from
    /// `groups`.
    #[inline(always)]
    fn factored<A: SweepArith<S>>(
        &self,
        ar: &mut A,
        groups: impl Iterator<Item = impl GroupRewards<S>>,
        out: &mut [S],
    ) -> S {
        let padded = self.first == 0;
        let out = out.get_mut(self.first..).unwrap_or(&mut []);
        // beta's form is a const parameter of the loop, so that the cell loop does not test it.
        let beta = self.cx.beta_mul;
        let (b, k) = match beta {
            BetaMul::One => (S::ONE, 0),
            BetaMul::Shift(k) => (S::ONE, k),
            BetaMul::By(b) => (b, 0),
        };
        match (self.cx.p.rule, beta, padded) {
            (UpdateRule::Soft, BetaMul::One, _) => {
                self.soft_factored::<_, BETA_ONE>(ar, groups, out, b, k)
            }
            (UpdateRule::Soft, BetaMul::Shift(_), _) => {
                self.soft_factored::<_, BETA_SHIFT>(ar, groups, out, b, k)
            }
            (UpdateRule::Soft, BetaMul::By(_), _) => {
                self.soft_factored::<_, BETA_BY>(ar, groups, out, b, k)
            }
            (UpdateRule::Hard, _, true) => self.hard_factored::<false>(ar, groups, out),
            (UpdateRule::Hard, _, false) => self.hard_factored::<true>(ar, groups, out),
        }
    }

    /// Soft backup of every window's cell without saturation ([`SweepArith::FACTOR`]): the max
    /// `m` factored over the stay, straight and diagonal groups with a sliding column max
    /// (rounding is monotone, so it is the reference's value; an f32 zero is recomputed in
    /// action order for its sign, [`Interior::soft_at`]), then each action's term from its
    /// group constant and W.
    // Not inlined: inside the sweep the register allocator spilled its hot loop (measured
    // 305 -> 279 instructions per cell-iteration on the M4F with it out of line).
    #[inline(never)]
    fn soft_factored<G: GroupRewards<S>, const BETA: u8>(
        &self,
        ar: &mut impl SweepArith<S>,
        groups: impl Iterator<Item = G>,
        out: &mut [S],
        beta: S,
        shift: u32,
    ) -> S {
        let beta_mul = match BETA {
            BETA_SHIFT => BetaMul::Shift(shift),
            BETA_BY => BetaMul::By(beta),
            _ => BetaMul::One,
        };
        // The cold per-cell path takes beta as the reference does (`None` for 1).
        let beta = self.cx.beta;
        let mut fin = S::ZERO;
        let (up, mid, dn) = (self.up, self.mid, self.dn);
        let vmax = |a: S, b: S| if b > a { b } else { a };
        let (mut vprev, mut vcur) = match (up, dn) {
            ([u0, u1, ..], [d0, d1, ..]) => (vmax(*u0, *d0), vmax(*u1, *d1)),
            _ => return fin,
        };
        let cells = up.windows(3).zip(mid.windows(3)).zip(dn.windows(3));
        let cols = out.iter_mut().zip(groups);
        for (((u, m), d), (o, g)) in cells.zip(cols) {
            let (&[u0, u1, u2], &[m0, m1, m2], &[d0, d1, d2]) = (u, m, d) else {
                continue;
            };
            let vnext = vmax(u2, d2);
            let (l0, ls, ld) = g.all();
            let straight = if G::MERGED {
                ls.add_u(vmax(vmax(vmax(vcur, m0), m2), m1))
            } else {
                l0_merge(ls.add_u(vmax(vmax(vcur, m0), m2)), l0.add_u(m1))
            };
            let mx = vmax(straight, ld.add_u(vmax(vprev, vnext)));
            vprev = vcur;
            vcur = vnext;
            if S::SIGNED_ZERO && mx.is_zero() {
                *o = Self::soft_at(ar, [u, m, d], (l0, ls), ld, beta);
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
                sums = S::soft_add(sums, g, w, mx, beta_mul);
            }
            *o = S::soft_value(sums, mx);
            fin = S::finite_acc(fin, *o);
        }
        fin
    }

    /// Hard backup of every window's cell, max factored (see [`Interior::update`]). Not inlined,
    /// like [`Interior::soft_factored`] (83.7 instead of 85.7 per cell-iteration). Its W
    /// streams are plain slices, not `skip` adaptors, so the zip runs on one index (with the
    /// padded rows' finiteness skip, M4F 63.2 -> 57.3 per cell-iteration).
    #[inline(never)]
    fn hard_factored<const CHECK: bool>(
        &self,
        ar: &mut impl SweepArith<S>,
        groups: impl Iterator<Item = impl GroupRewards<S>>,
        out: &mut [S],
    ) -> S {
        let mut fin = S::ZERO;
        let (up, mid, dn) = (self.up, self.mid, self.dn);
        let vmax = |a: S, b: S| if b > a { b } else { a };
        let merged = self.l0.same_bits(self.ls);
        let (mut vprev, mut vcur) = match (up, dn) {
            ([u0, u1, ..], [d0, d1, ..]) => (vmax(*u0, *d0), vmax(*u1, *d1)),
            _ => return fin,
        };
        let (Some(u2s), Some(d2s)) = (up.get(2..), dn.get(2..)) else {
            return fin;
        };
        let rest = u2s.iter().zip(d2s);
        let cols = rest.zip(mid.windows(3)).zip(out.iter_mut().zip(groups));
        for (c, (((&u2, &d2), m), (o, g))) in cols.enumerate() {
            let &[m0, m1, m2] = m else {
                continue;
            };
            let vnext = vmax(u2, d2);
            let straight = vmax(vmax(vcur, m0), m2);
            let diag = vmax(vprev, vnext);
            let (ls, ld) = (g.straight(), g.diagonal());
            let best = if merged {
                vmax(ls.add_u(vmax(m1, straight)), ld.add_u(diag))
            } else {
                let s = vmax(g.stay().add_u(m1), ls.add_u(straight));
                vmax(s, ld.add_u(diag))
            };
            *o = if S::SIGNED_ZERO && best.is_zero() {
                self.first_max_at(ar, c, g.all())
            } else {
                best
            };
            if CHECK {
                fin = S::finite_acc(fin, *o);
            }
            vprev = vcur;
            vcur = vnext;
        }
        fin
    }
}
