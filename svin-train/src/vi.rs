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
/// Cody-Waite range reduction `x = n ln2 + r`, |r| <= ln2/2, then the degree-7
/// Taylor polynomial of exp(r) (truncation error < 1.5e-8) and an exponent
/// built from the bits of n. Branch-free, so loops over it vectorize. Used by
/// the trainer only; the deployed backends use svin-core's documented exp.
#[inline(always)]
pub fn fast_exp(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23: adding it rounds to an integer.
    let xc = if x < -87.0 { -87.0 } else { x };
    let xc = if xc > 88.0 { 88.0 } else { xc };
    let t = xc * LOG2E + MAGIC;
    let n = t - MAGIC;
    let ni = (t.to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
    let r = (xc - n * LN2_HI) - n * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0
                    + r * (1.0 / 24.0
                        + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    // 2^n as the bits of a float; n in [-126, 127] after the clamp.
    let scale = f32::from_bits(((ni + 127) as u32) << 23);
    let y = p * scale;
    if x < -87.0 {
        0.0
    } else {
        y
    }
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

/// Row scratch shared by the kernels.
#[derive(Default, Debug)]
struct Rows {
    q: Vec<f32>,
    e: Vec<f32>,
    m: Vec<f32>,
    s: Vec<f32>,
    t: Vec<f32>,
    idx: Vec<u8>,
}

impl Rows {
    fn ensure(&mut self, w: usize) {
        for v in [&mut self.q, &mut self.e] {
            v.resize(9 * w, 0.0);
        }
        for v in [&mut self.m, &mut self.s, &mut self.t] {
            v.resize(w, 0.0);
        }
        self.idx.resize(w, 0);
    }
}

/// Q of one row for all 9 actions into `q[a * w + c]`, and its max into `m`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_q(
    w: usize,
    base: usize,
    offs: &[isize; 9],
    l: &[f32; 9],
    gamma: f32,
    rrow: &[f32],
    v: &[f32],
    q: &mut [f32],
    m: &mut [f32],
) {
    let rrow = &rrow[..w];
    for a in 0..9 {
        let start = (base as isize + offs[a]) as usize;
        let src = &v[start..start + w];
        let qa = &mut q[a * w..a * w + w];
        let la = l[a];
        for c in 0..w {
            qa[c] = la * rrow[c] + gamma * src[c];
        }
    }
    let m = &mut m[..w];
    m.copy_from_slice(&q[..w]);
    for a in 1..9 {
        let qa = &q[a * w..a * w + w];
        for c in 0..w {
            if qa[c] > m[c] {
                m[c] = qa[c];
            }
        }
    }
}

/// One forward update `vin -> vout` (padded maps; vout's border is left alone).
#[inline(always)]
fn update_body(p: &ViParams, r: &[f32], vin: &[f32], vout: &mut [f32], rows: &mut Rows) {
    let (h, w, pw) = (p.h, p.w, p.pw());
    let offs = p.offsets();
    let Rows { q, m, s, t, .. } = rows;
    for row in 0..h {
        let base = (row + 1) * pw + 1;
        row_q(w, base, &offs, &p.l, p.gamma, &r[row * w..], vin, q, m);
        let out = &mut vout[base..base + w];
        if p.hard {
            out.copy_from_slice(&m[..w]);
            continue;
        }
        let (s, t, m) = (&mut s[..w], &mut t[..w], &m[..w]);
        s.fill(0.0);
        t.fill(0.0);
        for a in 0..9 {
            let qa = &q[a * w..a * w + w];
            for c in 0..w {
                let d = qa[c] - m[c];
                let e = fast_exp(p.beta * d);
                s[c] += e;
                t[c] += e * d;
            }
        }
        for c in 0..w {
            out[c] = m[c] + t[c] / s[c];
        }
    }
}

/// One backward update: from `gnext = dL/dV_{n+1}` to `gcur += dL/dV_n` and
/// `gr += dL/dR` through `V_{n+1} = update(Q_n)`, `Q_n` from `vin = V_n`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn backward_body(
    p: &ViParams,
    r: &[f32],
    vin: &[f32],
    vnext: &[f32],
    gnext: &[f32],
    gcur: &mut [f32],
    gr: &mut [f32],
    rows: &mut Rows,
) {
    let (h, w, pw) = (p.h, p.w, p.pw());
    let offs = p.offsets();
    let Rows {
        q, e, m, s, t, idx, ..
    } = rows;
    for row in 0..h {
        let base = (row + 1) * pw + 1;
        row_q(w, base, &offs, &p.l, p.gamma, &r[row * w..], vin, q, m);
        let g = &gnext[base..base + w];
        let grow = &mut gr[row * w..row * w + w];
        if p.hard {
            let idx = &mut idx[..w];
            idx.fill(0);
            let best = &mut s[..w];
            best.copy_from_slice(&q[..w]);
            for a in 1..9 {
                let qa = &q[a * w..a * w + w];
                for c in 0..w {
                    if qa[c] > best[c] {
                        best[c] = qa[c];
                        idx[c] = a as u8;
                    }
                }
            }
            for c in 0..w {
                let a = idx[c] as usize;
                grow[c] += p.l[a] * g[c];
                let dst = (base as isize + offs[a]) as usize + c;
                gcur[dst] += p.gamma * g[c];
            }
            continue;
        }
        let (s, inv, m) = (&mut s[..w], &mut t[..w], &m[..w]);
        s.fill(0.0);
        for a in 0..9 {
            let qa = &q[a * w..a * w + w];
            let ea = &mut e[a * w..a * w + w];
            for c in 0..w {
                let x = fast_exp(p.beta * (qa[c] - m[c]));
                ea[c] = x;
                s[c] += x;
            }
        }
        let vrow = &vnext[base..base + w];
        for c in 0..w {
            inv[c] = g[c] / s[c];
        }
        for a in 0..9 {
            let qa = &q[a * w..a * w + w];
            let ea = &e[a * w..a * w + w];
            let la = p.l[a];
            let start = (base as isize + offs[a]) as usize;
            let dst = &mut gcur[start..start + w];
            for c in 0..w {
                let gq = inv[c] * ea[c] * (1.0 + p.beta * (qa[c] - vrow[c]));
                grow[c] += la * gq;
                dst[c] += p.gamma * gq;
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn has_avx2() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
}

#[cfg(target_arch = "x86_64")]
fn has_avx512() -> bool {
    std::is_x86_feature_detected!("avx512f")
        && std::is_x86_feature_detected!("avx512vl")
        && std::env::var_os("SVIN_NO_AVX512").is_none()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
unsafe fn update_avx512(p: &ViParams, r: &[f32], vin: &[f32], vout: &mut [f32], rows: &mut Rows) {
    update_body(p, r, vin, vout, rows)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn backward_avx512(
    p: &ViParams,
    r: &[f32],
    vin: &[f32],
    vnext: &[f32],
    gnext: &[f32],
    gcur: &mut [f32],
    gr: &mut [f32],
    rows: &mut Rows,
) {
    backward_body(p, r, vin, vnext, gnext, gcur, gr, rows)
}

/// The same code compiled with AVX2 (or AVX-512) enabled. Rust never
/// contracts a*b+c into an FMA and the per-cell sums run in the same action
/// order in every version, so all versions give the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn update_avx2(p: &ViParams, r: &[f32], vin: &[f32], vout: &mut [f32], rows: &mut Rows) {
    update_body(p, r, vin, vout, rows)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn backward_avx2(
    p: &ViParams,
    r: &[f32],
    vin: &[f32],
    vnext: &[f32],
    gnext: &[f32],
    gcur: &mut [f32],
    gr: &mut [f32],
    rows: &mut Rows,
) {
    backward_body(p, r, vin, vnext, gnext, gcur, gr, rows)
}

fn update(p: &ViParams, r: &[f32], vin: &[f32], vout: &mut [f32], rows: &mut Rows) {
    #[cfg(target_arch = "x86_64")]
    if has_avx512() {
        // SAFETY: the CPU supports the features the function was compiled for.
        unsafe { update_avx512(p, r, vin, vout, rows) };
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports the features the function was compiled for.
        unsafe { update_avx2(p, r, vin, vout, rows) };
        return;
    }
    update_body(p, r, vin, vout, rows)
}

#[allow(clippy::too_many_arguments)]
fn backward_step(
    p: &ViParams,
    r: &[f32],
    vin: &[f32],
    vnext: &[f32],
    gnext: &[f32],
    gcur: &mut [f32],
    gr: &mut [f32],
    rows: &mut Rows,
) {
    #[cfg(target_arch = "x86_64")]
    if has_avx512() {
        // SAFETY: the CPU supports the features the function was compiled for.
        unsafe { backward_avx512(p, r, vin, vnext, gnext, gcur, gr, rows) };
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports the features the function was compiled for.
        unsafe { backward_avx2(p, r, vin, vnext, gnext, gcur, gr, rows) };
        return;
    }
    backward_body(p, r, vin, vnext, gnext, gcur, gr, rows)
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
    rows: Rows,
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
        self.rows.ensure(p.w);
        init_padded(p, &mut self.vs[..ps]);
        for n in 0..p.k {
            let (done, rest) = self.vs.split_at_mut((n + 1) * ps);
            let vin = &done[n * ps..];
            let vout = &mut rest[..ps];
            // The update writes every interior cell; only the border needs setting.
            set_border(p, vout);
            update(p, r, vin, vout, &mut self.rows);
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
            self.gb.fill(0.0);
            let vin = &self.vs[n * ps..(n + 1) * ps];
            let vnext = &self.vs[(n + 1) * ps..(n + 2) * ps];
            backward_step(p, r, vin, vnext, &self.ga, &mut self.gb, gr, &mut self.rows);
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
    let mut rows = Rows::default();
    rows.ensure(p.w);
    for _ in 0..p.k {
        update(p, r, &a, &mut b, &mut rows);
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
            x += 0.0137;
        }
        assert!(worst < 3e-7, "worst relative error {worst}");
        assert_eq!(fast_exp(-87.5), 0.0);
        assert_eq!(fast_exp(NEG), 0.0);
        assert_eq!(fast_exp(0.0), 1.0);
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
