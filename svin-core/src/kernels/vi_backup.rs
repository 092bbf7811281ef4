//! What the row kernels of the fast value iteration share: the per-plan context of a row
//! kernel ([`RowCtx`]) and the pieces of one cell's backup (the reference's first maximum,
//! one soft term, the soft value), which the generic path (`vi_rows`) and the
//! interior path (`vi_interior`) both build on. Each function is `#[inline(always)]`,
//! so where it lives does not change the code either path compiles to.

use super::vi_arith::SweepArith;
use super::vi_ops::BetaMul;
use super::vi_reference::ViParams;
use crate::scalar::Scalar;

/// What a row kernel needs besides the rows.
pub(crate) struct RowCtx<'a, S> {
    pub p: &'a ViParams<S>,
    /// Step weights (stay, straight, diagonal) when all straight ones and all diagonal ones
    /// have the same bits, for the interior path; `None` sends every cell the generic way.
    pub groups: Option<[S; 3]>,
    /// `None` when beta is 1 (then beta * d = d exactly).
    pub beta: Option<S>,
    /// The same beta as the factored soft loop multiplies by it (`BetaMul::of(beta)`, once
    /// per plan).
    pub beta_mul: BetaMul<S>,
}

/// First maximum in slice order, replacing only on strictly greater (the reference's scan).
#[inline(always)]
pub(super) fn first_max<S: Scalar>(q: &[S]) -> S {
    let mut m = q.first().copied().unwrap_or(S::ZERO);
    for &x in q {
        if x > m {
            m = x;
        }
    }
    m
}

/// One term of the soft sums: `(se + e, sq + e * d)` with `d` of the contract (f32
/// `w - (m - lr)`, Q16.16 `q - m`), `e = exp(beta * d)`. Q16.16 `d <= 0` even when
/// saturated, so `exp_nonpos` (never saturating) is the reference's exp.
#[inline(always)]
pub(super) fn soft_term<S: Scalar>(
    ar: &mut impl SweepArith<S>,
    (se, sq): (S, S),
    q: S,
    (lr, w): (S, S),
    m: S,
    beta: Option<S>,
) -> (S, S) {
    let d = if S::SOFT_D_FROM_W {
        let g = ar.sub(m, lr);
        ar.sub(w, g)
    } else {
        ar.sub(q, m)
    };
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
pub(super) fn soft_value<S: Scalar>(ar: &mut impl SweepArith<S>, m: S, (se, sq): (S, S)) -> S {
    ar.add(m, sq.div_nonpos(se))
}
