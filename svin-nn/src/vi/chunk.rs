//! Chunks of cells that the fused kernels process in registers, and the Q values of
//! a chunk that the forward and backward updates share.

use super::ViParams;

/// Cells per chunk of the fused kernels: one AVX-512 register of f32.
///
/// A chunk keeps its 9 Q vectors, their max and the softmax sums in registers
/// instead of streaming 9 rows of Q through memory. Every compiled version
/// (AVX-512, AVX2, baseline) uses the same chunking, and a row's last
/// `w % LANES` cells go through the same code one at a time, so each cell sees
/// the same operations and the scattered gradient sums arrive in the same
/// order everywhere: all versions give the same bits.
pub(super) const LANES: usize = 16;

/// A fixed-size view `&s[at..at + L]` (lets the compiler drop bounds checks).
#[inline(always)]
pub(super) fn lanes<const L: usize>(s: &[f32], at: usize) -> &[f32; L] {
    s[at..at + L].try_into().expect("slice of length L")
}

/// Mutable [`lanes`].
#[inline(always)]
pub(super) fn lanes_mut<const L: usize>(s: &mut [f32], at: usize) -> &mut [f32; L] {
    (&mut s[at..at + L]).try_into().expect("slice of length L")
}

/// Where a chunk of `L` cells sits: padded and unpadded index of its first
/// cell, and its reward values.
pub(super) struct Chunk<'a, const L: usize> {
    pub(super) base: usize,
    pub(super) cell: usize,
    pub(super) r: &'a [f32; L],
}

/// `Q_a = l_a R + gamma V(s + d_a)` for the 9 actions of a chunk, and their max.
#[inline(always)]
pub(super) fn chunk_q<const L: usize>(
    p: &ViParams,
    offs: &[isize; 9],
    ch: &Chunk<'_, L>,
    v: &[f32],
) -> ([[f32; L]; 9], [f32; L]) {
    let mut q = [[0.0f32; L]; 9];
    for a in 0..9 {
        let src = lanes::<L>(v, (ch.base as isize + offs[a]) as usize);
        let la = p.l[a];
        for j in 0..L {
            q[a][j] = la * ch.r[j] + p.gamma * src[j];
        }
    }
    let mut m = q[0];
    for qa in &q[1..] {
        for j in 0..L {
            if qa[j] > m[j] {
                m[j] = qa[j];
            }
        }
    }
    (q, m)
}

/// Calls `f(c0, chunk)` over one row in chunks of [`LANES`] cells, then the
/// remaining cells one at a time.
macro_rules! for_chunks {
    ($p:expr, $r:expr, $row:expr, |$ch:ident| $body:expr) => {{
        let (w, pw) = ($p.w, $p.pw());
        let base = ($row + 1) * pw + 1;
        let rrow = &$r[$row * w..($row + 1) * w];
        let mut c0 = 0;
        while c0 + LANES <= w {
            let $ch = Chunk::<LANES> {
                base: base + c0,
                cell: $row * w + c0,
                r: lanes(rrow, c0),
            };
            $body;
            c0 += LANES;
        }
        while c0 < w {
            let $ch = Chunk::<1> {
                base: base + c0,
                cell: $row * w + c0,
                r: lanes(rrow, c0),
            };
            $body;
            c0 += 1;
        }
    }};
}

pub(super) use for_chunks;
