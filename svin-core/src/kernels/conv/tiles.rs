//! Which output columns of a reward-net row go together (a tile) and which taps of a tile may
//! fall outside the grid; and how many columns a row computes, for the worst-case bound.

use super::{FLOAT_TILE, I32_TILE, I64_TILE};
use crate::Scalar;

/// Which taps of a tile fall outside the grid (compile-time, so the tile loop has no tests).
pub(super) const INTERIOR: u8 = 0;
/// The tile starts at column 0: taps left of the grid are skipped.
pub(super) const LEFT: u8 = 1;
/// The tile ends at the last column: taps right of the grid are skipped.
pub(super) const RIGHT: u8 = 2;

// Which rows go a tile at a time depends on the backend only, never on the values (the
// accumulator a Q16.16 row takes does): the worst-case bound counts on it.
const _: () = assert!(I32_TILE == I64_TILE);

/// Output columns of one tile on backend `S`.
pub(crate) const fn tile_columns<S: Scalar>() -> usize {
    if S::EXACT_SUMS {
        I32_TILE
    } else {
        FLOAT_TILE
    }
}

/// Whether a row `width` columns wide goes a tile of `tile` columns at a time with an odd
/// kernel side `kernel` (else column by column): a tile and the kernel's margins must fit.
pub(crate) const fn tiled(width: usize, kernel: usize, tile: usize) -> bool {
    width >= tile + 2 * (kernel / 2)
}

/// The tile `RowTiler::row` computes after the columns before `next` are done (the same
/// branches; there each calls its own tile; `bound`'s tests pin the tile counts): its first
/// column and which of its taps may fall outside the grid ([`LEFT`], [`INTERIOR`],
/// [`RIGHT`]), for a row [`tiled`] with tiles of `tile` columns, kernel margin `p`.
const fn next_tile(next: usize, width: usize, tile: usize, p: usize) -> (usize, u8) {
    if next == 0 {
        (0, LEFT)
    } else if next + tile + p <= width {
        (next, INTERIOR)
    } else if next + tile < width {
        // More than a tile left, but its last taps would leave the grid: end p early.
        (width - tile - p, INTERIOR)
    } else {
        (width - tile, RIGHT)
    }
}

/// Output columns one row of `width` columns computes, kernel side `kernel`, tiles of
/// `tile` columns: each tile's (overlapping tiles computed in full), or each column once
/// when the row is not [`tiled`]. The same schedule as `RowTiler::row`.
pub(crate) const fn row_columns(width: usize, kernel: usize, tile: usize) -> usize {
    if !tiled(width, kernel, tile) {
        return width;
    }
    let (mut next, mut columns) = (0, 0);
    while next < width {
        let (start, _) = next_tile(next, width, tile, kernel / 2);
        columns += tile;
        next = start + tile;
    }
    columns
}
