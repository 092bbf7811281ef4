//! The group rewards `l_g R(s)` (stay, straight, diagonal) of one cell as the interior
//! kernel (`vi_interior.rs`) reads them: precomputed, or from `R(s)` and the weights, with the
//! shapes of step weights whose groups share one product.

use crate::scalar::Scalar;

/// A cell's group rewards `l_g R(s)` (stay, straight, diagonal): read from the plan's maps,
/// or computed from the weights when asked, so that the hard backup with merged stay and
/// straight weights never computes the stay one (f32 hard: 62.9 -> 58.9 per cell-iteration).
pub(super) trait GroupRewards<S>: Copy {
    /// The stay and straight rewards are the same value, known at compile time.
    const MERGED: bool = false;
    fn stay(self) -> S;
    fn straight(self) -> S;
    fn diagonal(self) -> S;
    fn all(self) -> (S, S, S) {
        (self.stay(), self.straight(), self.diagonal())
    }
}

/// Precomputed `(l_0 R, l_s R, l_d R)`.
impl<S: Copy> GroupRewards<S> for (S, S, S) {
    #[inline(always)]
    fn stay(self) -> S {
        self.0
    }
    #[inline(always)]
    fn straight(self) -> S {
        self.1
    }
    #[inline(always)]
    fn diagonal(self) -> S {
        self.2
    }
}

/// `R(s)` with stay and straight weights 1 (the usual l_a: 1 straight, sqrt 2 diagonal):
/// `1 * R = R` exactly on both backends, so only the diagonal product is computed, and the
/// stay and straight groups share one max (f32 soft: one VMUL and one VADD fewer per cell).
#[derive(Clone, Copy)]
pub(super) struct UnitStraight<S> {
    pub(super) r: S,
    pub(super) ld: S,
}

impl<S: Scalar> GroupRewards<S> for UnitStraight<S> {
    const MERGED: bool = true;
    #[inline(always)]
    fn stay(self) -> S {
        self.r
    }
    #[inline(always)]
    fn straight(self) -> S {
        self.r
    }
    #[inline(always)]
    fn diagonal(self) -> S {
        S::step_times(self.ld, self.r)
    }
}

/// `R(s)` with equal stay and straight weights `ls` (the f32 soft backup's scaled weights,
/// contract v4: `C * 1` twice): the two groups share one product and one max.
#[derive(Clone, Copy)]
pub(super) struct SharedStraight<S> {
    pub(super) r: S,
    pub(super) ls: S,
    pub(super) ld: S,
}

impl<S: Scalar> GroupRewards<S> for SharedStraight<S> {
    const MERGED: bool = true;
    #[inline(always)]
    fn stay(self) -> S {
        S::step_times(self.ls, self.r)
    }
    #[inline(always)]
    fn straight(self) -> S {
        S::step_times(self.ls, self.r)
    }
    #[inline(always)]
    fn diagonal(self) -> S {
        S::step_times(self.ld, self.r)
    }
    #[inline(always)]
    fn all(self) -> (S, S, S) {
        let s = self.straight();
        (s, s, self.diagonal())
    }
}

/// `R(s)` and the group weights `(l_0, l_s, l_d)`.
#[derive(Clone, Copy)]
pub(super) struct Weighted<S> {
    pub(super) r: S,
    pub(super) l: [S; 3],
}

impl<S: Scalar> GroupRewards<S> for Weighted<S> {
    #[inline(always)]
    fn stay(self) -> S {
        S::step_times(self.l[0], self.r)
    }
    #[inline(always)]
    fn straight(self) -> S {
        S::step_times(self.l[1], self.r)
    }
    #[inline(always)]
    fn diagonal(self) -> S {
        S::step_times(self.l[2], self.r)
    }
}
