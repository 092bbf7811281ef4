//! The backward update of the fused VI: dL/dR and dL/dV_n from dL/dV_{n+1},
//! hard (all to the argmax) or soft (through the softmax weights), chunked.

use super::chunk::{chunk_q, for_chunks, lanes, lanes_mut, Chunk, LANES};
use super::exp::exp_nonpos;
use super::ViParams;
use svin_core::ACTIONS;

/// Gradients below this magnitude are set to 0 in the backward.
///
/// Without it, dL/dV decays through tiny softmax weights (moves into cells of
/// very low reward) into subnormal floats, and subnormal arithmetic is ~100x
/// slower on x86: it made real grid-world training steps several times slower
/// than the benchmark's. Gradients of the mean loss are of order 1e-6..1e-2,
/// so dropping parts below 1e-15 changes nothing visible; an explicit flush
/// (not the CPU's FTZ mode, which Rust code must not switch) gives the same
/// bits on every target.
const FLUSH_GRAD: f32 = 1e-15;

/// Softmax weights below `exp(FLUSH_LOG_WEIGHT)` (4e-18) are 0 in the
/// backward, so that weight times gradient (>= 1e-15) stays a normal float.
const FLUSH_LOG_WEIGHT: f32 = -40.0;

/// `x`, or 0 if `|x| < FLUSH_GRAD`.
#[inline(always)]
fn flush(x: f32) -> f32 {
    if x.abs() < FLUSH_GRAD {
        0.0
    } else {
        x
    }
}

/// Scratch of the backward: dL/dQ_n(s, a) of three consecutive padded rows
/// (a ring), `[slot][a][padded column]`, 0 on the border columns. Three rows
/// of 9 actions stay in L1, and the gather that reads them needs no stores
/// into overlapping neighbours (which stall on store-to-load forwarding).
struct GqRing<'a> {
    buf: &'a mut [f32],
    pw: usize,
}

impl GqRing<'_> {
    /// Offset of action `a` of padded row `prow`.
    #[inline(always)]
    fn at(&self, prow: usize, a: usize) -> usize {
        ((prow % 3) * 9 + a) * self.pw
    }

    /// Zeroes padded row `prow` (for the top and bottom border rows).
    fn clear(&mut self, prow: usize) {
        let at = self.at(prow, 0);
        self.buf[at..at + 9 * self.pw].fill(0.0);
    }
}

/// Backward of one chunk: `gr += dL/dR` and dL/dQ_n(s, .) into the ring,
/// from `gnext = dL/dV_{n+1}` (0 for off-grid actions, whose softmax weight
/// is exactly 0).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn backward_chunk<const L: usize>(
    p: &ViParams,
    offs: &[isize; 9],
    ch: Chunk<'_, L>,
    vin: &[f32],
    vnext: &[f32],
    gnext: &[f32],
    gr: &mut [f32],
    ring: &mut GqRing<'_>,
) {
    let (prow, pcol) = (ch.base / ring.pw, ch.base % ring.pw);
    let (q, m) = chunk_q(p, offs, &ch, vin);
    let g = lanes::<L>(gnext, ch.base);
    let grow = lanes_mut::<L>(gr, ch.cell);
    if p.hard {
        // The whole gradient goes to the first maximizing action.
        let mut best = [0u32; L];
        for (a, qa) in q.iter().enumerate().rev() {
            for j in 0..L {
                if qa[j] == m[j] {
                    best[j] = a as u32;
                }
            }
        }
        for a in 0..9 {
            let la = p.l[a];
            let at = ring.at(prow, a) + pcol;
            let dst = lanes_mut::<L>(ring.buf, at);
            for j in 0..L {
                // g or +0.0, as a bit mask so that it stays vectorized.
                let keep = if best[j] == a as u32 { u32::MAX } else { 0 };
                dst[j] = f32::from_bits(g[j].to_bits() & keep);
                grow[j] += la * dst[j];
            }
        }
        return;
    }
    let mut e = [[0.0f32; L]; 9];
    let mut s = [0.0f32; L];
    for (ea, qa) in e.iter_mut().zip(&q) {
        for j in 0..L {
            // Weights below e^-40 only feed underflow (see `flush`).
            let x = exp_nonpos(p.beta * (qa[j] - m[j]), FLUSH_LOG_WEIGHT);
            ea[j] = x;
            s[j] += x;
        }
    }
    let vrow = lanes::<L>(vnext, ch.base);
    let mut inv = [0.0f32; L];
    for j in 0..L {
        inv[j] = g[j] / s[j];
    }
    for a in 0..9 {
        let la = p.l[a];
        let at = ring.at(prow, a) + pcol;
        let dst = lanes_mut::<L>(ring.buf, at);
        for j in 0..L {
            let gq = inv[j] * e[a][j] * (1.0 + p.beta * (q[a][j] - vrow[j]));
            let gq = flush(gq);
            grow[j] += la * gq;
            dst[j] = gq;
        }
    }
}

/// `dL/dV_n(s) = gamma sum_a dL/dQ_n(s - d_a, a)` for one chunk: a gather
/// from the ring in fixed action order, so the bits do not depend on the
/// chunking.
#[inline(always)]
fn gather_chunk<const L: usize>(
    p: &ViParams,
    ch: Chunk<'_, L>,
    ring: &GqRing<'_>,
    gcur: &mut [f32],
) {
    let (prow, pcol) = (ch.base / ring.pw, ch.base % ring.pw);
    let mut acc = [0.0f32; L];
    for (a, &(dr, dc)) in ACTIONS.iter().enumerate() {
        let src_row = (prow as isize - dr as isize) as usize;
        let at = (ring.at(src_row, a) + pcol) as isize - dc as isize;
        let src = lanes::<L>(ring.buf, at as usize);
        for j in 0..L {
            acc[j] += src[j];
        }
    }
    let out = lanes_mut::<L>(gcur, ch.base);
    for j in 0..L {
        out[j] = flush(p.gamma * acc[j]);
    }
}

crate::simd::simd_fn! {
    /// One backward update through `V_{n+1} = update(Q_n)`, `Q_n` from `vin = V_n`:
    /// `gr += dL/dR`, and `gcur = dL/dV_n` on the interior. `ring` is scratch of
    /// `27 * (W + 2)` values.
    pub(super) fn backward_step(
        p: &ViParams,
        r: &[f32],
        vin: &[f32],
        vnext: &[f32],
        gnext: &[f32],
        gcur: &mut [f32],
        gr: &mut [f32],
        ring: &mut [f32],
    ) {
        let offs = p.offsets();
        let mut ring = GqRing {
            buf: ring,
            pw: p.pw(),
        };
        // Padded row 0 is the top border; row `row` of the map is padded row + 1.
        ring.clear(0);
        ring.clear(1);
        ring.clear(2);
        for_chunks!(p, r, 0, |ch| backward_chunk(
            p, &offs, ch, vin, vnext, gnext, gr, &mut ring
        ));
        for row in 0..p.h {
            if row + 1 < p.h {
                for_chunks!(p, r, row + 1, |ch| backward_chunk(
                    p, &offs, ch, vin, vnext, gnext, gr, &mut ring
                ));
            } else {
                ring.clear(row + 2);
            }
            for_chunks!(p, r, row, |ch| gather_chunk(p, ch, &ring, gcur));
        }
    }
}
