//! The forward update of the fused VI: hard max or soft expectation, chunked.

use super::chunk::{chunk_q, for_chunks, lanes, lanes_mut, Chunk, LANES};
use super::exp::exp_nonpos;
use super::ViParams;

/// Forward update of one chunk: hard `V = max_a Q`, soft `V = sum_a p_a Q_a`
/// computed as `m + sum_a e_a d_a / sum_a e_a` with `d_a = Q_a - m`.
#[inline(always)]
fn update_chunk<const L: usize>(
    p: &ViParams,
    offs: &[isize; 9],
    ch: Chunk<'_, L>,
    vin: &[f32],
    vout: &mut [f32],
) {
    let (q, m) = chunk_q(p, offs, &ch, vin);
    let out = lanes_mut::<L>(vout, ch.base);
    if p.hard {
        *out = m;
        return;
    }
    let mut s = [0.0f32; L];
    let mut t = [0.0f32; L];
    for qa in &q {
        for j in 0..L {
            let d = qa[j] - m[j];
            let e = exp_nonpos(p.beta * d, -87.0);
            s[j] += e;
            t[j] += e * d;
        }
    }
    for j in 0..L {
        out[j] = m[j] + t[j] / s[j];
    }
}

crate::simd::simd_fn! {
    /// One forward update `vin -> vout` (padded maps; vout's border is left alone).
    pub(super) fn update(p: &ViParams, r: &[f32], vin: &[f32], vout: &mut [f32]) {
        let offs = p.offsets();
        for row in 0..p.h {
            for_chunks!(p, r, row, |ch| update_chunk(p, &offs, ch, vin, vout));
        }
    }
}
