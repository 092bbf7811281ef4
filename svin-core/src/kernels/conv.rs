//! One output row of one output channel of a reward-net layer: the hot loop of the net.
//!
//! Same results as the contract's literal loop (crate docs, "Reward network"; the literal
//! form is kept as `reference` for the tests): every output keeps its own accumulator and
//! its own order ci, ky, kx, and taps outside the grid are skipped, never added as zeros.
//! What changes is only how outputs are grouped:
//! - columns go a tile at a time (8 or 16 columns, [`FLOAT_TILE`]), the taps left of the
//!   first tile and right of the last one skipped at compile time: each weight is
//!   loaded (and, in f32, converted) once for the whole tile, each input once per tap row,
//!   and the tile's accumulators live in registers;
//! - grids too narrow for that (fewer than a tile plus `2 * (K / 2)` columns) go one column at a
//!   time over its in-grid kx range.
//!
//! Rows outside the grid are skipped for a whole output row at once (they are the same for
//! every column).
//!
//! Q16.16 accumulates in i32 ([`Scalar::Narrow`]) instead of i64 when the largest `sum |w|`
//! of the layer's channels times the largest `|x|` of the row's in-grid input rows is at
//! most `i32::MAX`:
//! every partial sum is then an exact integer inside i32, so the sums are the i64 ones. On
//! the Cortex-M4F that is one MLA per tap instead of an SMLAL, and the tile's accumulators fit
//! the registers.
//!
//! On the Cortex-M4F the f32 tile compiles to VMLA.F32, which rounds the product before the
//! add (like VMUL then VADD), so it keeps the contract's bits. `thumbv7em-none-eabihf` builds
//! for a generic ARMv7E-M CPU, for which LLVM emits VMLA already; with `-C
//! target-cpu=cortex-m4` it would avoid VMLA unless also given `-C
//! target-feature=-slowfpvmlx`.

use crate::model::{Activation, MAX_KERNEL};
use crate::{PlanError, Scalar};
use core::marker::PhantomData;

#[cfg(test)]
mod reference;
mod tiles;

pub(crate) use tiles::{row_columns, tile_columns, tiled};
use tiles::{INTERIOR, LEFT, RIGHT};

/// Output columns computed together, measured on the M4F (terrain net, instructions per
/// MAC): f32 16 (2.16; 8: 2.77, 12: 2.68, 20: 2.69, 24: 2.52, 32: 2.44), its accumulators
/// half of the 32 single-precision registers and the inputs streamed through the rest.
const FLOAT_TILE: usize = 16;
/// Q16.16 with i32 sums: 8 (3.78; 4: 5.0, 6: 4.12, 10: 3.81).
const I32_TILE: usize = 8;
/// Q16.16 with i64 sums (which partly spill): 8, faster than 2, 4, 12 or 16.
const I64_TILE: usize = 8;
/// The inputs of one output row of a layer.
pub(crate) struct ConvRows<'a, S, const W: usize> {
    /// The layer's ring of input rows: row `y`, channel `ci` at `((y % kernel) * in + ci)`.
    pub pool: &'a [[S; W]],
    /// Input channels.
    pub in_channels: usize,
    /// Odd kernel side.
    pub kernel: usize,
    /// Output row being computed.
    pub out_row: usize,
    /// Runtime grid rows.
    pub height: usize,
    /// Runtime grid columns (<= W).
    pub width: usize,
    /// What the last input channel holds.
    pub last: LastChannel,
}

/// The last input channel of a layer: ordinary values, or the goal layer (layer 0), exactly
/// 1 at one cell `(row, col)` and 0 elsewhere (`None`: a goal beyond the grid, all 0).
///
/// The goal layer's zero taps are skipped and only its tap on the goal cell is added, last,
/// as in the contract's order: a zero product is `+0` or `-0`, and a sum that starts at `+0`
/// is never `-0` (an f32 sum is `-0` only if both terms are; an exact cancellation rounds to
/// `+0`), so adding a signed zero never changes its bits; integer sums trivially. On the
/// terrain net that is a third of layer 0's taps (M4F, f32 and Q16.16: see `weights/RESULTS.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum LastChannel {
    /// Summed like every other channel.
    Dense,
    /// The one-hot goal layer.
    OneHot(Option<(usize, usize)>),
}

/// What follows the sum for each output value: scale and bias, then the activation.
pub(crate) struct Epilogue<S: Scalar> {
    /// The channel's scale in backend form.
    pub scale: S::Scale,
    /// The channel's bias.
    pub bias: S,
    /// The layer's activation.
    pub activation: Activation,
}

impl<S: Scalar> Epilogue<S> {
    /// `finish(acc, scale, bias)`, then the activation.
    #[inline]
    fn apply(&self, acc: S::Acc, sat: &mut u32) -> S {
        let y = S::finish(acc, self.scale, self.bias, sat);
        match self.activation {
            Activation::Relu => y.relu(),
            Activation::Identity => y,
        }
    }
}

/// The in-grid tap rows of one output row: `ky` in `ky_lo..ky_hi`, ring offset `ring[ky]`.
struct TapRows {
    ky_lo: usize,
    ky_hi: usize,
    ring: [usize; MAX_KERNEL as usize],
}

impl TapRows {
    fn new<S, const W: usize>(rows: &ConvRows<'_, S, W>) -> Self {
        let (k, o) = (rows.kernel, rows.out_row);
        let p = k / 2;
        let ky_lo = p.saturating_sub(o);
        let ky_hi = k.min((rows.height + p).saturating_sub(o));
        let mut ring = [0usize; MAX_KERNEL as usize];
        for (ky, slot) in ring.iter_mut().enumerate().take(ky_hi).skip(ky_lo) {
            // o + ky >= p here; k > 0 for every validated layer.
            *slot = ((o + ky - p) % k.max(1)) * rows.in_channels;
        }
        Self { ky_lo, ky_hi, ring }
    }
}

/// The largest `sum |w|` over the output channels of a layer (`channel_len` weights each):
/// with it, [`ConvRows::fits_narrow`] decides for every channel of an output row at once.
pub(crate) fn layer_weight_bound(weights: &[u8], channel_len: usize) -> u64 {
    let sums = weights.chunks(channel_len.max(1));
    let abs = |ch: &[u8]| {
        ch.iter()
            .map(|&b| u64::from((b as i8).unsigned_abs()))
            .sum()
    };
    sums.map(abs).max().unwrap_or(0)
}

impl<S: Scalar, const W: usize> ConvRows<'_, S, W> {
    /// Whether [`Scalar::Narrow`] sums are exact for this output row: `sum_w *
    /// max |x| <= NARROW_LIMIT` over the in-grid input rows, every channel (`x` as
    /// [`crate::kernels::vi_ops::ViOps::magnitude`]); `sum_w` is [`layer_weight_bound`]. The
    /// scan stops at the first input too large, so a saturated map costs almost nothing.
    pub(crate) fn fits_narrow(&self, sum_w: u64) -> bool {
        let Some(limit) = S::NARROW_LIMIT else {
            return true;
        };
        let cap = limit / sum_w.max(1);
        let t = TapRows::new(self);
        let rings = t.ring.iter().take(t.ky_hi).skip(t.ky_lo);
        let rows = rings.flat_map(|&r| self.pool.iter().skip(r).take(self.in_channels));
        let mut cells = rows.flat_map(|row| row.iter().take(self.width));
        cells.all(|x| x.magnitude() <= cap)
    }
}

/// Computes output row `rows.out_row` of one output channel into `dst[..width]`.
/// `weights` are the channel's `in * k * k` int8 weights, layout `[ci][ky][kx]`; `narrow`
/// is [`ConvRows::fits_narrow`] (it picks the accumulator, never the result).
pub(crate) fn conv_channel_row<S: Scalar, const W: usize>(
    rows: &ConvRows<'_, S, W>,
    weights: &[u8],
    epilogue: &Epilogue<S>,
    narrow: bool,
    dst: &mut [S; W],
    sat: &mut u32,
) -> Result<(), PlanError> {
    let taps = &TapRows::new(rows);
    let (dense, goal) = match rows.last {
        LastChannel::Dense => (rows.in_channels, None),
        LastChannel::OneHot(cell) => {
            let dense = rows.in_channels.checked_sub(1).ok_or(PlanError::Internal)?;
            (
                dense,
                cell.and_then(|c| GoalTap::new(rows, weights, dense, c)),
            )
        }
    };
    let input = ChannelInput {
        rows,
        taps,
        weights,
        dense,
        goal,
    };
    // The row for the layer's kernel side, accumulating with `$m`.
    macro_rules! by_kernel {
        ($m:ty, $t:expr) => {
            match rows.kernel {
                1 => RowTiler::<S, $m, W, 1, $t, $t>::new(input).row(epilogue, dst, sat),
                3 => RowTiler::<S, $m, W, 3, $t, { $t + 2 }>::new(input).row(epilogue, dst, sat),
                5 => RowTiler::<S, $m, W, 5, $t, { $t + 4 }>::new(input).row(epilogue, dst, sat),
                7 => RowTiler::<S, $m, W, 7, $t, { $t + 6 }>::new(input).row(epilogue, dst, sat),
                _ => Err(PlanError::Internal),
            }
        };
    }
    // f32's narrow accumulator is f32 itself: it always takes it.
    match (S::EXACT_SUMS, narrow) {
        (false, _) => by_kernel!(Narrow, FLOAT_TILE),
        (true, true) => by_kernel!(Narrow, I32_TILE),
        (true, false) => by_kernel!(Wide, I64_TILE),
    }
}

/// How a tile sums its taps (`into` widens a sum for the epilogue).
trait Accumulate<S: Scalar> {
    type A: Copy + Default + Into<S::Acc>;
    /// Whether the tile goes kernel row by kernel row ([`RowTiler::tile_by_tap_row`]): only
    /// for exact integer sums, and measured faster only for i32 ones (M4F, terrain net:
    /// 4.62 -> 3.78 instructions per MAC; i64 sums 4.98 -> 5.41, so they keep the order).
    const BY_TAP_ROW: bool;
    fn mac(a: Self::A, w: i8, x: S) -> Self::A;
}

/// The contract's accumulator, [`Scalar::mac`].
struct Wide;
/// [`Scalar::mac_narrow`], only where [`Scalar::NARROW_LIMIT`] holds.
struct Narrow;

impl<S: Scalar> Accumulate<S> for Wide {
    type A = S::Acc;
    const BY_TAP_ROW: bool = false;
    fn mac(a: S::Acc, w: i8, x: S) -> S::Acc {
        S::mac(a, w, x)
    }
}

impl<S: Scalar> Accumulate<S> for Narrow {
    type A = S::Narrow;
    const BY_TAP_ROW: bool = S::EXACT_SUMS;
    fn mac(a: S::Narrow, w: i8, x: S) -> S::Narrow {
        S::mac_narrow(a, w, x)
    }
}

/// What one output channel's row reads: the input rows, the kernel rows that fall on the
/// grid, the channel's `in * k * k` int8 weights (layout `[ci][ky][kx]`), how many input
/// channels are summed tap by tap, and the goal layer's one tap ([`LastChannel::OneHot`]).
struct ChannelInput<'a, S, const W: usize> {
    rows: &'a ConvRows<'a, S, W>,
    taps: &'a TapRows,
    weights: &'a [u8],
    dense: usize,
    goal: Option<GoalTap<'a>>,
}

/// The goal layer's nonzero taps for one output row: the goal's column and the goal
/// channel's kernel row that falls on the goal's row.
#[derive(Clone, Copy)]
struct GoalTap<'a> {
    col: usize,
    w_row: &'a [u8],
}

impl<'a> GoalTap<'a> {
    /// `None` when the goal's row is not under the kernel of output row `rows.out_row`.
    fn new<S, const W: usize>(
        rows: &ConvRows<'_, S, W>,
        weights: &'a [u8],
        goal_channel: usize,
        (row, col): (usize, usize),
    ) -> Option<Self> {
        let k = rows.kernel;
        let ky = (row + k / 2)
            .checked_sub(rows.out_row)
            .filter(|&ky| ky < k)?;
        let first = (goal_channel * k + ky) * k;
        let w_row = weights.get(first..first + k)?;
        Some(Self { col, w_row })
    }

    /// Adds the goal tap, `w * 1`, to the accumulators of output columns `start..` (`acc[j]`
    /// is column `start + j`) whose kernel covers the goal.
    #[inline]
    fn add_to<S: Scalar, M: Accumulate<S>>(&self, acc: &mut [M::A], start: usize) {
        let p = self.w_row.len() / 2;
        for (kx, &wb) in self.w_row.iter().enumerate() {
            // Output column x reads input column x + kx - p = col.
            let j = (self.col + p)
                .checked_sub(kx)
                .and_then(|x| x.checked_sub(start));
            if let Some(a) = j.and_then(|j| acc.get_mut(j)) {
                *a = M::mac(*a, wb as i8, S::ONE);
            }
        }
    }
}

/// The row for kernel side `K`, `T` columns per tile (`N = T + K - 1` input columns),
/// accumulating with `M`.
struct RowTiler<'a, S, M, const W: usize, const K: usize, const T: usize, const N: usize> {
    input: ChannelInput<'a, S, W>,
    acc: PhantomData<M>,
}

impl<
        'a,
        S: Scalar,
        M: Accumulate<S>,
        const W: usize,
        const K: usize,
        const T: usize,
        const N: usize,
    > RowTiler<'a, S, M, W, K, T, N>
{
    fn new(input: ChannelInput<'a, S, W>) -> Self {
        Self {
            input,
            acc: PhantomData,
        }
    }

    /// Tiles go left to right: the first starts at column 0 ([`LEFT`]), the last ends at the
    /// last column ([`RIGHT`]) and may overlap the one before it, in which case only its
    /// columns not yet written are finished (so each output is finished, and its saturations
    /// counted, exactly once). Grids narrower than `T + 2 * (K / 2)` go column by column.
    fn row(
        &self,
        epilogue: &Epilogue<S>,
        dst: &mut [S; W],
        sat: &mut u32,
    ) -> Result<(), PlanError> {
        let (w, p) = (self.input.rows.width.min(W), K / 2);
        if !tiled(w, K, T) {
            for (x, d) in dst.iter_mut().enumerate().take(w) {
                let mut acc = [self.column(x).ok_or(PlanError::Internal)?];
                if let Some(g) = &self.input.goal {
                    g.add_to::<S, M>(&mut acc, x);
                }
                *d = epilogue.apply(acc[0].into(), sat);
            }
            return Ok(());
        }
        let mut next = 0;
        while next < w {
            // The schedule of `next_tile`, written out so that each branch calls its own tile.
            let (start, acc) = if next == 0 {
                (0, self.tile::<LEFT>(0))
            } else if next + T + p <= w {
                (next, self.tile::<INTERIOR>(next))
            } else if next + T < w {
                // More than a tile left, but its last taps would leave the grid: end p early.
                let start = w - T - p;
                (start, self.tile::<INTERIOR>(start))
            } else {
                (w - T, self.tile::<RIGHT>(w - T))
            };
            let mut acc = acc.ok_or(PlanError::Internal)?;
            if let Some(g) = &self.input.goal {
                g.add_to::<S, M>(&mut acc, start);
            }
            let out = dst.get_mut(start..start + T).ok_or(PlanError::Internal)?;
            for (d, &a) in out.iter_mut().zip(acc.iter()).skip(next - start) {
                *d = epilogue.apply(a.into(), sat);
            }
            next = start + T;
        }
        Ok(())
    }

    /// Accumulator of output column `x` over its in-grid taps (any column, any grid width).
    fn column(&self, x: usize) -> Option<M::A> {
        let ChannelInput {
            rows,
            taps,
            weights,
            dense,
            ..
        } = &self.input;
        let k = rows.kernel;
        let p = k / 2;
        let kx_lo = p.saturating_sub(x);
        let kx_hi = k.min((rows.width + p).saturating_sub(x));
        let mut acc = M::A::default();
        for (ci, w_ci) in weights
            .chunks_exact((k * k).max(1))
            .enumerate()
            .take(*dense)
        {
            let tap_rows = w_ci.chunks_exact(k.max(1)).zip(taps.ring.iter());
            for (w_row, &ring) in tap_rows.take(taps.ky_hi).skip(taps.ky_lo) {
                let src = rows.pool.get(ring + ci)?;
                let xs = src.get(x + kx_lo - p..x + kx_hi - p)?;
                for (&wb, &v) in w_row.get(kx_lo..kx_hi)?.iter().zip(xs.iter()) {
                    acc = M::mac(acc, wb as i8, v);
                }
            }
        }
        Some(acc)
    }

    /// Accumulators of the `T` outputs from column `start` (`T + 2 * (K / 2) <= width`;
    /// `start >= K / 2` unless `EDGE` is [`LEFT`]; `start + T + K / 2 <= width` unless it is
    /// [`RIGHT`]).
    #[inline(always)]
    fn tile<const EDGE: u8>(&self, start: usize) -> Option<[M::A; T]> {
        if M::BY_TAP_ROW {
            self.tile_by_tap_row::<EDGE>(start)
        } else {
            self.tile_in_order::<EDGE>(start)
        }
    }

    /// Input columns `start - p .. start + T + p` (`N` of them), clipped to the grid; tap
    /// `(j, kx)` reads the window's column `j + kx`, minus `p` after a left clip.
    #[inline(always)]
    fn span<const EDGE: u8>(start: usize) -> core::ops::Range<usize> {
        let p = K / 2;
        match EDGE {
            LEFT => 0..T + p,
            RIGHT => start - p..start + T,
            _ => start - p..start - p + N,
        }
    }

    /// Adds one kernel row's taps (`w_row`, over the input row window `win`) to the tile.
    #[inline(always)]
    fn add_tap_row<const EDGE: u8>(acc: &mut [M::A; T], w_row: &[u8; K], win: &[S]) -> Option<()> {
        let p = K / 2;
        for (j, a) in acc.iter_mut().enumerate() {
            for (kx, &wb) in w_row.iter().enumerate() {
                let v = j + kx;
                let tap = match EDGE {
                    LEFT => v.checked_sub(p),
                    RIGHT => (v < T + p).then_some(v),
                    _ => Some(v),
                };
                if let Some(i) = tap {
                    *a = M::mac(*a, wb as i8, *win.get(i)?);
                }
            }
        }
        Some(())
    }

    /// The tile in the contract's order ci, ky, kx (f32, whose sums depend on it).
    // Always inlined: measured on the M4F, 2.80 -> 2.77 instructions per MAC in f32.
    #[inline(always)]
    fn tile_in_order<const EDGE: u8>(&self, start: usize) -> Option<[M::A; T]> {
        let ChannelInput {
            rows,
            taps,
            weights,
            dense,
            ..
        } = &self.input;
        let span = Self::span::<EDGE>(start);
        let mut acc = [M::A::default(); T];
        for ci in 0..*dense {
            let w_ci = weights.get(ci * K * K..(ci + 1) * K * K)?;
            for ky in taps.ky_lo..taps.ky_hi {
                let w_row: &[u8; K] = w_ci.get(ky * K..ky * K + K)?.try_into().ok()?;
                let src = rows.pool.get(taps.ring.get(ky)? + ci)?;
                Self::add_tap_row::<EDGE>(&mut acc, w_row, src.get(span.clone())?)?;
            }
        }
        Some(acc)
    }

    /// The tile for exact integer sums ([`Scalar::EXACT_SUMS`]), whose value no order
    /// changes: kernel rows outer, input channels inner, so that one kernel row's input rows
    /// are one run of the ring, checked once, and the channel loop is a plain zip.
    #[inline(always)]
    fn tile_by_tap_row<const EDGE: u8>(&self, start: usize) -> Option<[M::A; T]> {
        let ChannelInput {
            rows,
            taps,
            weights,
            dense,
            ..
        } = &self.input;
        let span = Self::span::<EDGE>(start);
        let mut acc = [M::A::default(); T];
        for ky in taps.ky_lo..taps.ky_hi {
            let first = *taps.ring.get(ky)?;
            let srcs = rows.pool.get(first..first + dense)?;
            for (src, w_ci) in srcs.iter().zip(weights.chunks_exact(K * K)) {
                let w_row: &[u8; K] = w_ci.get(ky * K..ky * K + K)?.try_into().ok()?;
                Self::add_tap_row::<EDGE>(&mut acc, w_row, src.get(span.clone())?)?;
            }
        }
        Some(acc)
    }
}
