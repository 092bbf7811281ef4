//! Fused, differentiable value iteration (DESIGN.md section 3).
//!
//! One call runs all k updates of one sample over flat arrays; the backward
//! pass is derived by hand and needs only the value map of every iteration
//! (the tape), not an autograd graph.
//!
//! Layout: value maps are stored *padded*, `(H + 2) x (W + 2)`, with a border
//! of [`NEG`]. An action that leaves the grid then reads `NEG` and gets
//! `Q = l_a R + gamma NEG`, so it never wins the max, and its softmax weight
//! `fast_exp(beta (Q - m))` is exactly 0 (see [`fast_exp`]): the action is
//! masked, not zero-padded, without any bounds test in the inner loops. This
//! needs `beta * gamma * 1e30` to stay far beyond 87, i.e. `beta` and `gamma`
//! not absurdly small, and `beta <= 1e6` so that it cannot overflow;
//! [`ViParams::validate`] enforces both.
//!
//! Derivatives (soft update, valid actions a, p = softmax(beta Q)):
//! `V = sum_a p_a Q_a`, so `dV/dQ_a = p_a + sum_b Q_b beta p_b (delta_ab - p_a)
//! = p_a (1 + beta (Q_a - V))`. With `Q_n(s,a) = l_a R(s) + gamma V_n(s+d_a)`:
//! `dL/dR(s) += l_a gQ_n(s,a)` and `dL/dV_n(s+d_a) += gamma gQ_n(s,a)`.
//! Hard update: the whole gradient goes to the argmax (lowest index on ties).

use svin_core::ACTIONS;

/// Value of the off-grid border of padded value maps (see the module docs).
pub const NEG: f32 = -1.0e30;

/// exp(x) for training, accurate to about 2e-7 relative for x in [-87, 88];
/// exactly 0 below -87 (this is what masks off-grid actions); clamped at 88.
///
/// Cody-Waite range reduction `x = n ln2 + r`, |r| <= ln2/2, then
/// `1 + r + r^2 P(r)` with a fitted cubic P and an exponent built
/// from the bits of n. Branch-free, so loops over it vectorize; the fused
/// multiply-adds are `mul_add`, correctly rounded on every target (one
/// instruction where the CPU has FMA), so every build gives the same bits.
/// Used by the trainer only; the deployed backends use svin-core's exp.
#[inline(always)]
pub fn fast_exp(x: f32) -> f32 {
    let y = exp_reduced(x.clamp(-87.0, 88.0));
    if x < -87.0 {
        0.0
    } else {
        y
    }
}

/// [`fast_exp`] for `x <= 0` (softmax weights `exp(beta (Q_a - max Q))`),
/// exactly 0 below `cut` (>= -87): one clamp instead of two, and the cut
/// shares the select that masks off-grid actions.
#[inline(always)]
fn exp_nonpos(x: f32, cut: f32) -> f32 {
    let y = exp_reduced(x.max(-87.0));
    if x < cut {
        0.0
    } else {
        y
    }
}

/// The body of [`fast_exp`] for `xc` in [-87, 88].
#[inline(always)]
fn exp_reduced(xc: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // 1.5 * 2^23: adding it rounds to an integer.
    const MAGIC: f32 = 12_582_912.0;
    // P(r) ~ (exp(r) - 1 - r) / r^2, fitted for least maximum relative error
    // of exp on |r| <= ln2/2 (1.05e-7 in exact arithmetic; the f32 total is
    // checked by `fast_exp_accuracy`).
    const P: [f32; 4] = [8.312_525e-3, 4.189_011_5e-2, 1.666_711_4e-1, 4.999_923e-1];
    let t = xc.mul_add(LOG2E, MAGIC);
    let n = t - MAGIC;
    let ni = (t.to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
    let r = (-n).mul_add(LN2_HI, xc);
    let r = (-n).mul_add(LN2_LO, r);
    let mut poly = P[0];
    for &c in &P[1..] {
        poly = poly.mul_add(r, c);
    }
    let p = poly.mul_add(r * r, r) + 1.0;
    // 2^n as the bits of a float; n in [-126, 127] after the clamp.
    let scale = f32::from_bits(((ni + 127) as u32) << 23);
    p * scale
}

/// Settings of one value-iteration module.
#[derive(Debug, Clone, PartialEq)]
pub struct ViParams {
    /// Grid height.
    pub h: usize,
    /// Grid width.
    pub w: usize,
    /// Number of updates k (>= 1).
    pub k: usize,
    /// Discount.
    pub gamma: f32,
    /// Softmax inverse temperature (soft update only).
    pub beta: f32,
    /// Per-action reward weights l_a.
    pub l: [f32; 9],
    /// Hard (VIN) instead of soft (SVIN) update.
    pub hard: bool,
}

/// Default l_a (one definition, in [`crate::data`]), re-exported for VI callers.
pub use crate::data::DEFAULT_STEP_WEIGHTS;

impl ViParams {
    /// Checks the ranges the fused kernels rely on.
    pub fn validate(&self) -> anyhow::Result<()> {
        anyhow::ensure!(self.h >= 1 && self.w >= 1, "grid must be at least 1x1");
        anyhow::ensure!(self.k >= 1, "k must be >= 1");
        anyhow::ensure!(
            self.gamma.is_finite() && self.gamma >= 1e-6 && self.gamma <= 1.0,
            "gamma must be in [1e-6, 1], got {}",
            self.gamma
        );
        anyhow::ensure!(
            self.beta.is_finite() && (1e-6..=1e6).contains(&self.beta),
            "beta must be in [1e-6, 1e6], got {}",
            self.beta
        );
        anyhow::ensure!(
            self.l
                .iter()
                .all(|v| v.is_finite() && *v >= 0.0 && *v <= 1e3),
            "step weights must be finite, in [0, 1000]"
        );
        Ok(())
    }

    /// Padded width.
    fn pw(&self) -> usize {
        self.w + 2
    }

    /// Padded map size.
    fn psize(&self) -> usize {
        (self.h + 2) * (self.w + 2)
    }

    /// Offsets of s + d_a in a padded map.
    fn offsets(&self) -> [isize; 9] {
        let pw = self.pw() as isize;
        let mut o = [0isize; 9];
        for (a, &(dr, dc)) in ACTIONS.iter().enumerate() {
            o[a] = dr as isize * pw + dc as isize;
        }
        o
    }

    /// Whether action `a` stays on the grid from `(row, col)`.
    pub fn valid(&self, row: usize, col: usize, a: usize) -> bool {
        crate::planner::step(self.h, self.w, row, col, a).is_some()
    }
}

/// Cells per chunk of the fused kernels: one AVX-512 register of f32.
///
/// A chunk keeps its 9 Q vectors, their max and the softmax sums in registers
/// instead of streaming 9 rows of Q through memory. Every compiled version
/// (AVX-512, AVX2, baseline) uses the same chunking, and a row's last
/// `w % LANES` cells go through the same code one at a time, so each cell sees
/// the same operations and the scattered gradient sums arrive in the same
/// order everywhere: all versions give the same bits.
const LANES: usize = 16;

/// A fixed-size view `&s[at..at + L]` (lets the compiler drop bounds checks).
#[inline(always)]
fn lanes<const L: usize>(s: &[f32], at: usize) -> &[f32; L] {
    s[at..at + L].try_into().expect("slice of length L")
}

/// Mutable [`lanes`].
#[inline(always)]
fn lanes_mut<const L: usize>(s: &mut [f32], at: usize) -> &mut [f32; L] {
    (&mut s[at..at + L]).try_into().expect("slice of length L")
}

/// Where a chunk of `L` cells sits: padded and unpadded index of its first
/// cell, and its reward values.
struct Chunk<'a, const L: usize> {
    base: usize,
    cell: usize,
    r: &'a [f32; L],
}

/// `Q_a = l_a R + gamma V(s + d_a)` for the 9 actions of a chunk, and their max.
#[inline(always)]
fn chunk_q<const L: usize>(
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

crate::simd::simd_fn! {
    /// One forward update `vin -> vout` (padded maps; vout's border is left alone).
    fn update(p: &ViParams, r: &[f32], vin: &[f32], vout: &mut [f32]) {
        let offs = p.offsets();
        for row in 0..p.h {
            for_chunks!(p, r, row, |ch| update_chunk(p, &offs, ch, vin, vout));
        }
    }
}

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
    fn backward_step(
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

/// Fills a padded map: border `NEG`, interior 0.
fn init_padded(p: &ViParams, v: &mut [f32]) {
    let pw = p.pw();
    v.fill(NEG);
    for row in 0..p.h {
        let base = (row + 1) * pw + 1;
        v[base..base + p.w].fill(0.0);
    }
}

/// Reusable buffers of the fused op: the tape `V_0..V_k` (padded) and scratch.
/// Keep one per thread so steady-state training allocates nothing.
#[derive(Default, Debug)]
pub struct ViTape {
    vs: Vec<f32>,
    ga: Vec<f32>,
    gb: Vec<f32>,
    ring: Vec<f32>,
    k: usize,
    psize: usize,
}

impl ViTape {
    /// Runs k updates on reward map `r` (`row * W + col`), keeping every V_n.
    pub fn forward(&mut self, p: &ViParams, r: &[f32]) {
        assert_eq!(r.len(), p.h * p.w, "reward map size");
        let ps = p.psize();
        self.k = p.k;
        self.psize = ps;
        self.vs.resize((p.k + 1) * ps, 0.0);
        init_padded(p, &mut self.vs[..ps]);
        for n in 0..p.k {
            let (done, rest) = self.vs.split_at_mut((n + 1) * ps);
            let vin = &done[n * ps..];
            let vout = &mut rest[..ps];
            // The update writes every interior cell; only the border needs setting.
            set_border(p, vout);
            update(p, r, vin, vout);
        }
    }

    /// The padded V_k of the last [`ViTape::forward`].
    pub fn value_padded(&self) -> &[f32] {
        &self.vs[self.k * self.psize..(self.k + 1) * self.psize]
    }

    /// V_k unpadded (`row * W + col`).
    pub fn value(&self, p: &ViParams) -> Vec<f32> {
        unpad(p, self.value_padded())
    }

    /// Q_k at one cell (`f32::NEG_INFINITY` for off-grid actions).
    pub fn q_at(&self, p: &ViParams, r: &[f32], row: usize, col: usize) -> [f32; 9] {
        q_at_padded(p, r, self.value_padded(), row, col)
    }

    /// Backward pass of the last forward. `gq` holds dL/dQ_k(s, .) at some
    /// cells `(row * W + col, grads)`; entries of off-grid actions are
    /// ignored. Writes dL/dR into `gr` (overwritten).
    pub fn backward(&mut self, p: &ViParams, r: &[f32], gq: &[(usize, [f32; 9])], gr: &mut [f32]) {
        assert_eq!(self.k, p.k, "backward needs a forward with the same k");
        let ps = p.psize();
        let (w, pw) = (p.w, p.pw());
        let offs = p.offsets();
        self.ga.resize(ps, 0.0);
        self.gb.resize(ps, 0.0);
        self.ring.resize(27 * pw, 0.0);
        gr.fill(0.0);
        self.ga.fill(0.0);
        for &(cell, g) in gq {
            let (row, col) = (cell / w, cell % w);
            let pc = (row + 1) * pw + col + 1;
            for a in 0..9 {
                if p.valid(row, col, a) {
                    gr[cell] += p.l[a] * g[a];
                    self.ga[(pc as isize + offs[a]) as usize] += p.gamma * g[a];
                }
            }
        }
        for n in (0..p.k).rev() {
            let vin = &self.vs[n * ps..(n + 1) * ps];
            let vnext = &self.vs[(n + 1) * ps..(n + 2) * ps];
            backward_step(p, r, vin, vnext, &self.ga, &mut self.gb, gr, &mut self.ring);
            std::mem::swap(&mut self.ga, &mut self.gb);
        }
    }
}

/// Sets the border of a padded map to `NEG` (interior untouched).
fn set_border(p: &ViParams, v: &mut [f32]) {
    let pw = p.pw();
    v[..pw].fill(NEG);
    v[(p.h + 1) * pw..(p.h + 2) * pw].fill(NEG);
    for row in 1..=p.h {
        v[row * pw] = NEG;
        v[row * pw + pw - 1] = NEG;
    }
}

/// Drops the border of a padded map.
fn unpad(p: &ViParams, v: &[f32]) -> Vec<f32> {
    let pw = p.pw();
    let mut out = Vec::with_capacity(p.h * p.w);
    for row in 0..p.h {
        let base = (row + 1) * pw + 1;
        out.extend_from_slice(&v[base..base + p.w]);
    }
    out
}

fn pad(p: &ViParams, v: &[f32]) -> Vec<f32> {
    let mut out = vec![0.0; p.psize()];
    init_padded(p, &mut out);
    let pw = p.pw();
    for row in 0..p.h {
        let base = (row + 1) * pw + 1;
        out[base..base + p.w].copy_from_slice(&v[row * p.w..(row + 1) * p.w]);
    }
    out
}

fn q_at_padded(p: &ViParams, r: &[f32], vp: &[f32], row: usize, col: usize) -> [f32; 9] {
    let offs = p.offsets();
    let pc = (row + 1) * p.pw() + col + 1;
    let mut q = [f32::NEG_INFINITY; 9];
    for a in 0..9 {
        if p.valid(row, col, a) {
            q[a] = p.l[a] * r[row * p.w + col] + p.gamma * vp[(pc as isize + offs[a]) as usize];
        }
    }
    q
}

/// Forward-only value iteration with two buffers: V_k (`row * W + col`).
pub fn value_iteration(p: &ViParams, r: &[f32]) -> Vec<f32> {
    assert_eq!(r.len(), p.h * p.w, "reward map size");
    let ps = p.psize();
    let mut a = vec![0.0; ps];
    let mut b = vec![0.0; ps];
    init_padded(p, &mut a);
    init_padded(p, &mut b);
    for _ in 0..p.k {
        update(p, r, &a, &mut b);
        std::mem::swap(&mut a, &mut b);
    }
    unpad(p, &a)
}

/// Q_k(s, .) from V_k (unpadded) for one cell; off-grid actions are -inf.
pub fn q_values(p: &ViParams, r: &[f32], v: &[f32], row: usize, col: usize) -> [f32; 9] {
    let offs = p.offsets();
    let mut q = [f32::NEG_INFINITY; 9];
    let _ = offs;
    for (a, &(dr, dc)) in ACTIONS.iter().enumerate() {
        if p.valid(row, col, a) {
            let nr = (row as isize + dr as isize) as usize;
            let nc = (col as isize + dc as isize) as usize;
            q[a] = p.l[a] * r[row * p.w + col] + p.gamma * v[nr * p.w + nc];
        }
    }
    q
}

/// Q_k for every cell, `q[cell * 9 + a]`, off-grid actions -inf.
pub fn q_map(p: &ViParams, r: &[f32], v: &[f32]) -> Vec<f32> {
    let vp = pad(p, v);
    let mut out = Vec::with_capacity(9 * p.h * p.w);
    for row in 0..p.h {
        for col in 0..p.w {
            out.extend_from_slice(&q_at_padded(p, r, &vp, row, col));
        }
    }
    out
}

/// Index of the largest entry, lowest index on ties (the greedy policy rule).
pub fn argmax9(q: &[f32]) -> usize {
    let mut best = 0;
    for a in 1..q.len() {
        if q[a] > q[best] {
            best = a;
        }
    }
    best
}

/// Greedy policy argmax_a Q_k(s, a) for every cell (`row * W + col`).
pub fn greedy_policy(p: &ViParams, r: &[f32], v: &[f32]) -> Vec<u8> {
    q_map(p, r, v)
        .chunks_exact(9)
        .map(|q| argmax9(q) as u8)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_accuracy() {
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x <= 88.0 {
            let y = fast_exp(x) as f64;
            let e = (x as f64).exp();
            worst = worst.max(((y - e) / e).abs());
            x += 0.000_37;
        }
        eprintln!("fast_exp worst relative error {worst:e}");
        assert!(worst < 3e-7, "worst relative error {worst}");
        assert_eq!(fast_exp(-87.5), 0.0);
        assert_eq!(fast_exp(NEG), 0.0);
        assert_eq!(fast_exp(0.0), 1.0);
        let mut x = -100.0f32;
        while x <= 0.0 {
            let want = if x < -40.0 { 0.0 } else { fast_exp(x) };
            assert_eq!(exp_nonpos(x, -40.0).to_bits(), want.to_bits(), "x = {x}");
            assert_eq!(
                exp_nonpos(x, -87.0).to_bits(),
                fast_exp(x).to_bits(),
                "x = {x}"
            );
            x += 0.0071;
        }
    }

    #[test]
    fn hard_vi_on_open_grid_is_minus_distance() {
        // R = -1 everywhere, gamma 1, plain kernel: V_k(s) = max over paths of
        // -(steps) ... with stay allowed and no goal, V_k = -k everywhere.
        let p = ViParams {
            h: 4,
            w: 5,
            k: 3,
            gamma: 1.0,
            beta: 1.0,
            l: [1.0; 9],
            hard: true,
        };
        let v = value_iteration(&p, &[-1.0; 20]);
        assert!(v.iter().all(|&x| x == -3.0));
        // A goal with reward 0: values rise toward it, policy points at it.
        let mut r = vec![-1.0; 20];
        r[2 * 5 + 4] = 0.0;
        let p = ViParams { k: 10, ..p };
        let v = value_iteration(&p, &r);
        let pol = greedy_policy(&p, &r, &v);
        assert_eq!(pol[2 * 5 + 4], 0);
        assert_eq!(pol[2 * 5 + 3], 3); // E
        assert_eq!(pol[0], 3); // E and SE tie from (0,0): lowest index
        assert_eq!(pol[2], 4); // only SE is optimal from (0,2)
    }

    #[test]
    fn tape_matches_two_buffer_forward() {
        let p = ViParams {
            h: 6,
            w: 7,
            k: 9,
            gamma: 0.9,
            beta: 2.0,
            l: DEFAULT_STEP_WEIGHTS,
            hard: false,
        };
        let r: Vec<f32> = (0..42)
            .map(|i| ((i * 37 % 11) as f32 - 5.0) * 0.1)
            .collect();
        let mut tape = ViTape::default();
        tape.forward(&p, &r);
        assert_eq!(tape.value(&p), value_iteration(&p, &r));
    }
}
