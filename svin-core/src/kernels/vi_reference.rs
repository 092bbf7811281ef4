//! The literal value-iteration kernels: the readable specification of the crate docs'
//! "Value iteration" and "Outputs" sections, one backup per cell with every product
//! recomputed. The fast kernels ([`super::vi_fast`]) must agree with these bit for bit
//! (property test in `vi_tests`); plans fall back to them where the fast path's
//! preconditions do not hold.

use crate::border::HaloView;
use crate::model::UpdateRule;
use crate::scalar::Scalar;
use crate::{PlanError, QValues, Stage, ACTIONS};

/// Parameters of one value iteration, converted to the backend once per plan.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ViParams<S> {
    /// Runtime grid rows (1..=capacity).
    pub height: usize,
    /// Runtime grid columns (1..=capacity).
    pub width: usize,
    /// Discount.
    pub gamma: S,
    /// Softmax inverse temperature (soft rule).
    pub beta: S,
    /// l_a per action.
    pub step: [S; 9],
    /// Soft or hard backup.
    pub rule: UpdateRule,
    /// k, the most updates to run.
    pub iterations: u16,
    /// Early-stop tolerance, converted.
    pub tol: Option<S>,
}

/// What a value iteration did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ViOutcome {
    /// Which of the two value buffers holds V_k.
    pub cur: usize,
    /// Updates performed.
    pub done: u16,
    /// True when early stop ended the loop before k updates.
    pub early: bool,
}

/// One action's Q value and its two parts: `q = lr + w` with `lr = l_a * R(s)` and
/// `w = gamma * V(s + d_a)` (the soft backup's `d` reads the parts in f32,
/// [`Scalar::SOFT_D_FROM_W`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Term<S> {
    pub lr: S,
    pub w: S,
    pub q: S,
}

impl<S: Scalar> Term<S> {
    /// All zero (an invalid action's slot).
    pub(crate) const ZERO: Self = Self {
        lr: S::ZERO,
        w: S::ZERO,
        q: S::ZERO,
    };
}

/// Per-cell work of one value-iteration update: returns V_{n+1}(s).
#[inline]
pub(crate) fn backup<S: Scalar>(
    t: &[Term<S>; 9],
    valid: &[bool; 9],
    rule: UpdateRule,
    beta: S,
    sat: &mut u32,
) -> S {
    // m = max over valid actions, a increasing (stay is always valid).
    let mut m = t[0].q;
    for (ta, &ok) in t.iter().zip(valid.iter()).skip(1) {
        if ok && ta.q > m {
            m = ta.q;
        }
    }
    match rule {
        UpdateRule::Hard => m,
        UpdateRule::Soft => {
            let mut se = S::ZERO;
            let mut sq = S::ZERO;
            for (ta, &ok) in t.iter().zip(valid.iter()) {
                if ok {
                    let d = if S::SOFT_D_FROM_W {
                        ta.w.sub(m.sub(ta.lr, sat), sat)
                    } else {
                        ta.q.sub(m, sat)
                    };
                    let e = beta.mul(d, sat).exp(sat);
                    se = se.add(e, sat);
                    sq = sq.add(e.mul(d, sat), sat);
                }
            }
            m.add(sq.div(se, sat), sat)
        }
    }
}

/// Q_n(s, .) with each Q's parts ([`Term`]) from reward `r_s = R(s)` and
/// `neighbour(d_row, d_col)`, the value V_n of the cell at that offset (or its border
/// value), `None` where the action is invalid: `q_a = (l_a * R(s)) + (gamma * V(s + d_a))`.
#[inline]
pub(crate) fn terms_with<S: Scalar>(
    neighbour: impl Fn(isize, isize) -> Option<S>,
    r_s: S,
    gamma: S,
    step: &[S; 9],
    sat: &mut u32,
) -> ([Term<S>; 9], [bool; 9]) {
    let mut t = [Term::ZERO; 9];
    let mut valid = [false; 9];
    for ((&(dr, dc), &la), (ta, ok)) in ACTIONS.iter().zip(step).zip(t.iter_mut().zip(&mut valid)) {
        if let Some(vn) = neighbour(isize::from(dr), isize::from(dc)) {
            let (lr, w) = (la.mul(r_s, sat), gamma.mul(vn, sat));
            *ta = Term {
                lr,
                w,
                q: lr.add(w, sat),
            };
            *ok = true;
        }
    }
    (t, valid)
}

/// Q_n(s, .) with each Q's parts (see [`terms_with`]) of cell (`row`, `col`) from value map
/// `v` over the `h x w` grid, actions leaving the grid reading the border values `halo`
/// (invalid without them).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn terms_of<S: Scalar, const W: usize>(
    v: &[[S; W]],
    h: usize,
    w: usize,
    (row, col): (usize, usize),
    r_s: S,
    gamma: S,
    step: &[S; 9],
    halo: Option<&HaloView<'_, S>>,
    sat: &mut u32,
) -> ([Term<S>; 9], [bool; 9]) {
    let neighbour = |dr: isize, dc: isize| {
        let (nr, nc) = (row as isize + dr, col as isize + dc);
        if (0..h as isize).contains(&nr) && (0..w as isize).contains(&nc) {
            v.get(nr as usize).and_then(|r| r.get(nc as usize)).copied()
        } else {
            halo.and_then(|b| b.at(nr, nc))
        }
    };
    terms_with(neighbour, r_s, gamma, step, sat)
}

/// One Jacobi update V_{n+1} = backup(Q_n) over the grid; returns `max |V_{n+1} - V_n|`
/// when early stop is on (zero otherwise).
pub(crate) fn sweep<S: Scalar, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]],
    halo: Option<&HaloView<'_, S>>,
    src: &[[S; W]],
    dst: &mut [[S; W]],
    sat: &mut u32,
) -> Result<S, PlanError> {
    let (h, w) = (p.height, p.width);
    let mut max_diff = S::ZERO;
    for (row, (dst_row, r_row)) in dst.iter_mut().zip(reward.iter()).take(h).enumerate() {
        for (col, (d, &r_s)) in dst_row.iter_mut().zip(r_row.iter()).take(w).enumerate() {
            let (t, valid) = terms_of(src, h, w, (row, col), r_s, p.gamma, &p.step, halo, sat);
            let v = backup(&t, &valid, p.rule, p.beta, sat);
            if !v.is_finite() {
                return Err(PlanError::NonFinite {
                    stage: Stage::ValueIteration,
                });
            }
            if p.tol.is_some() {
                let old = src
                    .get(row)
                    .and_then(|r| r.get(col))
                    .copied()
                    .unwrap_or(S::ZERO);
                let diff = v.abs_diff(old, sat);
                if diff > max_diff {
                    max_diff = diff;
                }
            }
            *d = v;
        }
    }
    Ok(max_diff)
}

/// How [`iterate`] may end a run of updates early without changing its result.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Repeats {
    /// Every update is performed (the reference).
    All,
    /// After an update that saturated and left V unchanged bit for bit, the remaining ones
    /// are not performed: each would read the same V and R, so it would write the same V
    /// and count the same saturations, which are added as if performed. (A saturated map
    /// reaches such a fixpoint within a few updates; an unsaturated one almost never, so
    /// unsaturated updates skip the comparison.)
    SkipSaturatedFixpoint,
}

/// Where a value iteration stands between two updates: the [`ViOutcome`] so far and whether
/// it has ended (k updates, early stop, or a saturated fixpoint).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ViCursor {
    /// V_n so far (`cur`, `done`, `early`).
    pub out: ViOutcome,
    /// No update is left to run.
    pub finished: bool,
}

/// Starts a Jacobi value iteration: V_0 = 0 in buffer 0 (the smallest border value with
/// border values), no update performed.
pub(crate) fn start<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    halo: Option<&HaloView<'_, S>>,
    value: &mut [[[S; W]; H]; 2],
) -> ViCursor {
    let start = halo.map_or(S::ZERO, |b| b.min());
    for row in value[0].iter_mut().take(p.height) {
        for v in row.iter_mut().take(p.width) {
            *v = start;
        }
    }
    ViCursor {
        out: ViOutcome {
            cur: 0,
            done: 0,
            early: false,
        },
        finished: p.iterations == 0,
    }
}

/// One update of a Jacobi value iteration: it reads buffer `cur`, writes the other, then
/// ends the run on k updates or early stop. `sweep_fn` is one update (the reference [`sweep`]
/// or a fast kernel with the same results); `repeats` may end the run where the remaining
/// updates cannot change anything. Nothing happens once the run has ended.
pub(crate) fn step<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    it: &mut ViCursor,
    value: &mut [[[S; W]; H]; 2],
    sat: &mut u32,
    repeats: Repeats,
    sweep_fn: impl FnOnce(&[[S; W]], &mut [[S; W]], &mut u32) -> Result<S, PlanError>,
) -> Result<(), PlanError> {
    if it.finished {
        return Ok(());
    }
    let [v0, v1] = value;
    let (src, dst) = if it.out.cur == 0 {
        (&*v0, &mut *v1)
    } else {
        (&*v1, &mut *v0)
    };
    let before = *sat;
    let max_diff = sweep_fn(&src[..], &mut dst[..], sat)?;
    let o = &mut it.out;
    o.cur = 1 - o.cur;
    o.done += 1;
    it.finished = o.done >= p.iterations;
    if let Some(t) = p.tol {
        if max_diff <= t {
            o.early = o.done < p.iterations;
            it.finished = true;
            return Ok(());
        }
    }
    let fixpoint = !it.finished
        && repeats == Repeats::SkipSaturatedFixpoint
        && *sat != before
        && same_bits(&src[..], &dst[..], p.height, p.width);
    if fixpoint {
        let rest = p.iterations - o.done;
        // The counter saturates at u32::MAX, as `rest` more increments of it would.
        *sat = sat.saturating_add((*sat - before).saturating_mul(u32::from(rest)));
        o.cur ^= usize::from(rest % 2 == 1);
        o.done = p.iterations;
        it.finished = true;
    }
    Ok(())
}

/// Value iteration, Jacobi, to the end: [`start`], then [`step`] until the run ends. Loop
/// bound: k <= MAX_ITERATIONS updates.
#[cfg(test)]
pub(crate) fn iterate<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    halo: Option<&HaloView<'_, S>>,
    value: &mut [[[S; W]; H]; 2],
    sat: &mut u32,
    repeats: Repeats,
    mut sweep_fn: impl FnMut(&[[S; W]], &mut [[S; W]], &mut u32) -> Result<S, PlanError>,
) -> Result<ViOutcome, PlanError> {
    let mut it = start(p, halo, value);
    for _ in 0..p.iterations {
        step(p, &mut it, value, sat, repeats, &mut sweep_fn)?;
    }
    Ok(it.out)
}

/// Whether the first `h` x `w` cells of two value maps have the same bits.
fn same_bits<S: Scalar, const W: usize>(a: &[[S; W]], b: &[[S; W]], h: usize, w: usize) -> bool {
    let rows = a.iter().zip(b).take(h);
    rows.flat_map(|(ra, rb)| ra.iter().zip(rb).take(w))
        .all(|(x, y)| x.same_bits(*y))
}

/// The reference value iteration: [`iterate`] with the literal [`sweep`].
#[cfg(test)]
pub(crate) fn value_iteration<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    halo: Option<&HaloView<'_, S>>,
    value: &mut [[[S; W]; H]; 2],
    sat: &mut u32,
) -> Result<ViOutcome, PlanError> {
    iterate(p, halo, value, sat, Repeats::All, |src, dst, sat| {
        sweep(p, reward, halo, src, dst, sat)
    })
}

/// The reference greedy policy map from Q_k (V_k in `vk`).
pub(crate) fn policy_map<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    halo: Option<&HaloView<'_, S>>,
    vk: &[[S; W]; H],
    policy: &mut [[u8; W]; H],
    sat: &mut u32,
) -> Result<(), PlanError> {
    let (h, w) = (p.height, p.width);
    for (row, (p_row, r_row)) in policy.iter_mut().zip(reward.iter()).take(h).enumerate() {
        for (col, (a, &r_s)) in p_row.iter_mut().zip(r_row.iter()).take(w).enumerate() {
            let (t, valid) = terms_of(&vk[..], h, w, (row, col), r_s, p.gamma, &p.step, halo, sat);
            *a = greedy_of(t.map(|t| t.q), valid)?;
        }
    }
    Ok(())
}

/// The greedy action of one cell's Q_k; the f32 backend refuses an inf/NaN valid Q.
#[inline]
pub(crate) fn greedy_of<S: Scalar>(q: [S; 9], valid: [bool; 9]) -> Result<u8, PlanError> {
    if q.iter().zip(valid).any(|(x, ok)| ok && !x.is_finite()) {
        return Err(PlanError::NonFinite {
            stage: Stage::Policy,
        });
    }
    Ok(QValues {
        q,
        valid,
        saturations: 0,
    }
    .greedy())
}
