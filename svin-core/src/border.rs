//! Border values: the fixed values B of the ring of cells just outside the grid, a boundary
//! condition of value iteration. A tile cut from a larger map then plans toward values that
//! a global plan gave its surroundings, instead of treating the world beyond the tile as
//! unreachable (crate docs, "Border values").

use crate::scalar::Scalar;

/// The border values of the last plan, converted to the backend, in the workspace (no
/// capacity arithmetic in the types: `2 * (H + W) + 4` is split into rows, columns and
/// corners). Whether the last plan had them is [`crate::view::State`]'s `border`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Halo<S, const H: usize, const W: usize> {
    /// Row -1, columns 0..w.
    pub(crate) top: [S; W],
    /// Row h, columns 0..w.
    pub(crate) bottom: [S; W],
    /// Column -1, rows 0..h.
    pub(crate) left: [S; H],
    /// Column w, rows 0..h.
    pub(crate) right: [S; H],
    /// (-1, -1), (-1, w), (h, -1), (h, w).
    pub(crate) corners: [S; 4],
}

impl<S: Scalar, const H: usize, const W: usize> Halo<S, H, W> {
    /// No border values.
    pub(crate) const fn new() -> Self {
        Self {
            top: [S::ZERO; W],
            bottom: [S::ZERO; W],
            left: [S::ZERO; H],
            right: [S::ZERO; H],
            corners: [S::ZERO; 4],
        }
    }

    /// Converts the (validated) border input of an `h x w` grid with [`Scalar::from_f32`], one
    /// value at a time in input order (saturations counted in that order); returns whether
    /// there was one.
    pub(crate) fn load(
        &mut self,
        border: Option<&[f32]>,
        h: usize,
        w: usize,
        sat: &mut u32,
    ) -> bool {
        let Some(b) = border else {
            return false;
        };
        let mut it = b.iter().map(|&x| S::from_f32(x, &mut *sat));
        let mut next = || it.next().unwrap_or(S::ZERO);
        for (row, corner) in [(&mut self.top, 0), (&mut self.bottom, 2)] {
            if let Some(c) = self.corners.get_mut(corner) {
                *c = next();
            }
            for v in row.iter_mut().take(w) {
                *v = next();
            }
            if let Some(c) = self.corners.get_mut(corner + 1) {
                *c = next();
            }
        }
        for col in [&mut self.left, &mut self.right] {
            for v in col.iter_mut().take(h) {
                *v = next();
            }
        }
        true
    }

    /// Multiplies every value by `c` (the f32 soft backup's scaled domain, contract v4; the
    /// plan reloads the values afterwards, as the policy and the queries read them unscaled).
    pub(crate) fn scale(&mut self, c: S) {
        let mut sat = 0;
        let parts = [
            &mut self.top[..],
            &mut self.bottom[..],
            &mut self.left[..],
            &mut self.right[..],
            &mut self.corners[..],
        ];
        for part in parts {
            for x in part {
                *x = c.mul(*x, &mut sat);
            }
        }
    }

    /// The capacity-free view for an `h x w` plan (that had border values).
    pub(crate) fn view(&self, h: usize, w: usize) -> Option<HaloView<'_, S>> {
        Some(HaloView {
            top: self.top.get(..w)?,
            bottom: self.bottom.get(..w)?,
            left: self.left.get(..h)?,
            right: self.right.get(..h)?,
            corners: &self.corners,
        })
    }
}

/// The border values of the last plan as the queries read them: one pointer in
/// [`crate::PlanView`], whatever the workspace capacity (the C ABI builds views of four
/// workspace types, so a small view keeps its code small).
pub(crate) trait BorderValues<S> {
    /// B at (`row`, `col`) of an `h x w` plan that had border values, `None` unless the cell
    /// is on the ring.
    fn at(&self, grid: (usize, usize), row: isize, col: isize) -> Option<S>;
}

/// Named, not printed: a `Debug` in the vtable would link float formatting into flight code.
impl<S> core::fmt::Debug for dyn BorderValues<S> + '_ {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("BorderValues")
    }
}

impl<S: Scalar, const H: usize, const W: usize> BorderValues<S> for Halo<S, H, W> {
    fn at(&self, (h, w): (usize, usize), row: isize, col: isize) -> Option<S> {
        self.view(h, w)?.at(row, col)
    }
}

/// Border values of one plan, as slices of the grid's length.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HaloView<'a, S> {
    pub(crate) top: &'a [S],
    pub(crate) bottom: &'a [S],
    pub(crate) left: &'a [S],
    pub(crate) right: &'a [S],
    pub(crate) corners: &'a [S; 4],
}

impl<S: Scalar> HaloView<'_, S> {
    /// B at (`row`, `col`) (grid coordinates, -1 and h / w just outside), `None` unless the
    /// cell is on the ring.
    pub(crate) fn at(&self, row: isize, col: isize) -> Option<S> {
        let (h, w) = (self.left.len() as isize, self.top.len() as isize);
        let line = |s: &[S], i: isize| usize::try_from(i).ok().and_then(|i| s.get(i)).copied();
        let edge = |r: isize| (r == -1 || r == h).then_some(usize::from(r == h) * 2);
        match (edge(row), col) {
            (Some(k), -1) => self.corners.get(k).copied(),
            (Some(k), c) if c == w => self.corners.get(k + 1).copied(),
            (Some(0), c) => line(self.top, c),
            (Some(_), c) => line(self.bottom, c),
            (None, -1) => line(self.left, row),
            (None, c) if c == w => line(self.right, row),
            (None, _) => None,
        }
    }

    /// Every border value, in storage order (a plain nested loop: small code).
    fn fold<T>(&self, init: T, mut f: impl FnMut(T, S) -> T) -> T {
        let mut acc = init;
        for part in [
            self.top,
            self.bottom,
            self.left,
            self.right,
            &self.corners[..],
        ] {
            for &x in part {
                acc = f(acc, x);
            }
        }
        acc
    }

    /// The smallest border value: `V_0` of a plan with border values.
    pub(crate) fn min(&self) -> S {
        let first = self.corners[0];
        self.fold(first, |m, x| if x < m { x } else { m })
    }

    /// Largest |B| (Q16.16 bits; 0 for f32), for the fast kernels' saturation proof.
    pub(crate) fn magnitude(&self) -> u64 {
        self.fold(0, |m, x| m.max(x.magnitude()))
    }
}
