//! Value iteration: Q values of one cell, the per-cell Bellman backup (soft or hard), and
//! the Jacobi sweep over the grid with its optional early stop.

use crate::error::{PlanError, Stage};
use crate::model::{ModelConfig, UpdateRule};
use crate::scalar::Scalar;
use crate::types::PlanOptions;
use crate::ACTIONS;

/// The model's value-iteration parameters in the backend's arithmetic, converted once per
/// plan.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Params<S> {
    /// Discount gamma.
    pub(crate) gamma: S,
    /// Soft-max inverse temperature beta.
    pub(crate) beta: S,
    /// Step weights l_a, in action order.
    pub(crate) step: [S; 9],
    /// Early-stop tolerance, if any.
    pub(crate) tol: Option<S>,
    /// Soft or hard backup.
    pub(crate) rule: UpdateRule,
    /// k, the most updates.
    pub(crate) iterations: u16,
}

impl<S: Scalar> Params<S> {
    /// Converts gamma, beta, every l_a, then the tolerance, in that order (the order their
    /// saturations are counted in).
    pub(crate) fn convert(cfg: &ModelConfig, opts: &PlanOptions, sat: &mut u32) -> Self {
        let gamma = S::from_f32(cfg.gamma, sat);
        let beta = S::from_f32(cfg.beta, sat);
        let mut step = [S::ZERO; 9];
        for (s, &l) in step.iter_mut().zip(cfg.step_weights.iter()) {
            *s = S::from_f32(l, sat);
        }
        let tol = opts.early_stop_tol.map(|t| S::from_f32(t, sat));
        Self {
            gamma,
            beta,
            step,
            tol,
            rule: cfg.update,
            iterations: cfg.iterations,
        }
    }
}

/// What value iteration did.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sweeps {
    /// Which of the two value buffers holds V_k.
    pub(crate) cur: usize,
    /// Updates performed.
    pub(crate) done: u16,
    /// True when early stop ended the loop before k updates.
    pub(crate) early: bool,
}

/// Per-cell work of one value-iteration update: returns V_{n+1}(s).
#[inline]
pub(crate) fn backup<S: Scalar>(
    q: &[S; 9],
    valid: &[bool; 9],
    rule: UpdateRule,
    beta: S,
    sat: &mut u32,
) -> S {
    // m = max over valid actions, a increasing (stay is always valid).
    let mut m = q[0];
    for (&qa, &ok) in q.iter().zip(valid.iter()).skip(1) {
        if ok && qa > m {
            m = qa;
        }
    }
    match rule {
        UpdateRule::Hard => m,
        UpdateRule::Soft => {
            let mut se = S::ZERO;
            let mut sq = S::ZERO;
            for (&qa, &ok) in q.iter().zip(valid.iter()) {
                if ok {
                    let d = qa.sub(m, sat);
                    let e = beta.mul(d, sat).exp(sat);
                    se = se.add(e, sat);
                    sq = sq.add(e.mul(d, sat), sat);
                }
            }
            m.add(sq.div(se, sat), sat)
        }
    }
}

/// Q_n(s, .) from reward `r_s = R(s)` and value map `v`:
/// `q_a = (l_a * R(s)) + (gamma * V(s + d_a))` for actions inside the `h x w` grid.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn q_of<S: Scalar, const W: usize>(
    v: &[[S; W]],
    h: usize,
    w: usize,
    row: usize,
    col: usize,
    r_s: S,
    gamma: S,
    step: &[S; 9],
    sat: &mut u32,
) -> ([S; 9], [bool; 9]) {
    let mut q = [S::ZERO; 9];
    let mut valid = [false; 9];
    for (a, &(dr, dc)) in ACTIONS.iter().enumerate() {
        let nr = row.wrapping_add_signed(isize::from(dr));
        let nc = col.wrapping_add_signed(isize::from(dc));
        if nr >= h || nc >= w {
            continue;
        }
        if let (Some(vn), Some(&la), Some(qa), Some(ok)) = (
            v.get(nr).and_then(|r| r.get(nc)),
            step.get(a),
            q.get_mut(a),
            valid.get_mut(a),
        ) {
            *qa = la.mul(r_s, sat).add(gamma.mul(*vn, sat), sat);
            *ok = true;
        }
    }
    (q, valid)
}

/// Value iteration, Jacobi: V_0 = 0 in buffer 0; update n reads buffer `cur`, writes the
/// other. At most k updates (k <= [`crate::MAX_ITERATIONS`]); with a tolerance, stops after
/// the first update whose largest change is within it.
pub(crate) fn value_iteration<S: Scalar, const H: usize, const W: usize>(
    value: &mut [[[S; W]; H]; 2],
    reward: &[[S; W]; H],
    p: &Params<S>,
    h: usize,
    w: usize,
    sat: &mut u32,
) -> Result<Sweeps, PlanError> {
    for row in value[0].iter_mut().take(h) {
        for v in row.iter_mut().take(w) {
            *v = S::ZERO;
        }
    }
    let mut cur = 0usize;
    let mut done = 0u16;
    let mut early = false;
    let [v0, v1] = value;
    for _ in 0..p.iterations {
        let (src, dst) = if cur == 0 {
            (&*v0, &mut *v1)
        } else {
            (&*v1, &mut *v0)
        };
        let max_diff = update(src, dst, reward, p, h, w, sat)?;
        cur = 1 - cur;
        done += 1;
        if let Some(t) = p.tol {
            if max_diff <= t {
                early = done < p.iterations;
                break;
            }
        }
    }
    Ok(Sweeps { cur, done, early })
}

/// One update V_{n+1} = backup(Q_n) over the `h x w` grid, row-major; returns
/// `max |V_{n+1} - V_n|` when a tolerance is set (else zero). Refuses a non-finite value.
fn update<S: Scalar, const H: usize, const W: usize>(
    src: &[[S; W]; H],
    dst: &mut [[S; W]; H],
    reward: &[[S; W]; H],
    p: &Params<S>,
    h: usize,
    w: usize,
    sat: &mut u32,
) -> Result<S, PlanError> {
    let mut max_diff = S::ZERO;
    for (row, (dst_row, r_row)) in dst.iter_mut().zip(reward.iter()).take(h).enumerate() {
        for (col, (d, &r_s)) in dst_row.iter_mut().zip(r_row.iter()).take(w).enumerate() {
            let (q, valid) = q_of(&src[..], h, w, row, col, r_s, p.gamma, &p.step, sat);
            let v = backup(&q, &valid, p.rule, p.beta, sat);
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
