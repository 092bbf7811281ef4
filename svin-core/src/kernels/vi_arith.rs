//! The two ways a fast sweep does arithmetic, chosen per sweep by a bound:
//! - [`Proven`]: a bound shows that nothing in the sweep can saturate, so the unchecked
//!   primitives of [`super::vi_ops::ViOps`] give the reference's bits and the hard max may be
//!   factored over action groups;
//! - [`Counting`]: the reference's saturating primitives, each saturation counted as often as
//!   the reference performs that operation (a product the fast kernel computes once, such as
//!   `gamma * V(s')` or `l_a * R(s)` for a group of actions, is counted once per use).
//!
//! Both give the reference's values bit for bit; `Counting` also gives its saturation count,
//! so no plan ever needs the slow literal kernel.

use crate::scalar::Scalar;

/// Arithmetic of one fast sweep (see the module docs).
pub(crate) trait SweepArith<S: Scalar> {
    /// True when the hard max may be computed as `l_g R + max W` per group: only when no add
    /// can saturate (the reference counts each saturating add of each action).
    const FACTOR: bool;
    /// `a + b`.
    fn add(&mut self, a: S, b: S) -> S;
    /// `a - b`.
    fn sub(&mut self, a: S, b: S) -> S;
    /// `a * b`, counted once.
    fn mul(&mut self, a: S, b: S) -> S;
    /// `a * b`, computed once for `uses()` uses in the reference (`uses` is only evaluated
    /// when counting). Q16.16: `a = 1.0` gives `b` exactly (never saturates).
    fn mul_uses(&mut self, a: S, b: S, uses: impl FnOnce() -> u32) -> S;
    /// `|a - b|`.
    fn abs_diff(&mut self, a: S, b: S) -> S;
}

/// Unchecked arithmetic, exact while a bound rules saturation out.
pub(crate) struct Proven;

impl<S: Scalar> SweepArith<S> for Proven {
    const FACTOR: bool = true;
    #[inline(always)]
    fn add(&mut self, a: S, b: S) -> S {
        a.add_u(b)
    }
    #[inline(always)]
    fn sub(&mut self, a: S, b: S) -> S {
        a.sub_u(b)
    }
    #[inline(always)]
    fn mul(&mut self, a: S, b: S) -> S {
        a.mul_u(b)
    }
    #[inline(always)]
    fn mul_uses(&mut self, a: S, b: S, _uses: impl FnOnce() -> u32) -> S {
        S::step_times(a, b)
    }
    #[inline(always)]
    fn abs_diff(&mut self, a: S, b: S) -> S {
        a.abs_diff(b, &mut 0)
    }
}

/// The reference's saturating arithmetic, adding to its saturation counter.
pub(crate) struct Counting<'a> {
    /// The plan's saturation counter.
    pub sat: &'a mut u32,
}

impl<S: Scalar> SweepArith<S> for Counting<'_> {
    const FACTOR: bool = false;
    #[inline(always)]
    fn add(&mut self, a: S, b: S) -> S {
        a.add(b, self.sat)
    }
    #[inline(always)]
    fn sub(&mut self, a: S, b: S) -> S {
        a.sub(b, self.sat)
    }
    #[inline(always)]
    fn mul(&mut self, a: S, b: S) -> S {
        a.mul(b, self.sat)
    }
    #[inline(always)]
    fn mul_uses(&mut self, a: S, b: S, uses: impl FnOnce() -> u32) -> S {
        let mut hit = 0u32;
        let v = a.mul(b, &mut hit);
        if hit > 0 {
            *self.sat = self.sat.saturating_add(hit.saturating_mul(uses()));
        }
        v
    }
    #[inline(always)]
    fn abs_diff(&mut self, a: S, b: S) -> S {
        a.abs_diff(b, self.sat)
    }
}
