//! Border values: the fixed values B of the ring of cells just outside the grid, a boundary
//! condition of value iteration. A tile cut from a larger map then plans toward values that
//! a global plan gave its surroundings, instead of treating the world beyond the tile as
//! unreachable (crate docs, "Border values").

use crate::scalar::Scalar;

/// The border values of the last plan, converted to the backend, in the workspace (no
/// capacity arithmetic in the types: `2 * (H + W) + 4` is split into rows, columns and
/// corners).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Halo<S, const H: usize, const W: usize> {
    /// The last plan had border values.
    pub(crate) on: bool,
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
            on: false,
            top: [S::ZERO; W],
            bottom: [S::ZERO; W],
            left: [S::ZERO; H],
            right: [S::ZERO; H],
            corners: [S::ZERO; 4],
        }
    }

    /// Converts the (validated) border input of an `h x w` grid with [`Scalar::from_f32`], one
    /// value at a time in input order (saturations counted in that order); `None` clears.
    pub(crate) fn load(&mut self, border: Option<&[f32]>, h: usize, w: usize, sat: &mut u32) {
        self.on = false;
        let Some(b) = border else {
            return;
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
        self.on = true;
    }

    /// The capacity-free view for an `h x w` plan, `None` without border values.
    pub(crate) fn view(&self, h: usize, w: usize) -> Option<HaloView<'_, S>> {
        self.on.then_some(HaloView {
            top: self.top.get(..w)?,
            bottom: self.bottom.get(..w)?,
            left: self.left.get(..h)?,
            right: self.right.get(..h)?,
            corners: &self.corners,
        })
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

    /// Every border value: rows (corners included), then columns.
    fn values(&self) -> impl Iterator<Item = S> + '_ {
        let (t, b, l, r) = (self.top, self.bottom, self.left, self.right);
        let rows = t.iter().chain(b).chain(self.corners.iter());
        rows.chain(l).chain(r).copied()
    }

    /// The smallest border value: `V_0` of a plan with border values.
    pub(crate) fn min(&self) -> S {
        let mut it = self.values();
        let first = it.next().unwrap_or(S::ZERO);
        it.fold(first, |m, x| if x < m { x } else { m })
    }

    /// Largest |B| (Q16.16 bits; 0 for f32), for the fast kernels' saturation proof.
    pub(crate) fn magnitude(&self) -> u64 {
        self.values().map(|x| x.magnitude()).max().unwrap_or(0)
    }
}
