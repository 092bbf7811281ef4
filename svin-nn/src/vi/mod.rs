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

mod backward;
mod chunk;
mod exp;
mod forward;

use backward::backward_step;
pub use exp::fast_exp;
use forward::update;
use svin_core::ACTIONS;

/// Value of the off-grid border of padded value maps (see the module docs).
pub const NEG: f32 = -1.0e30;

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

/// Default l_a (one definition, in [`svin_worlds`]), re-exported for VI callers.
pub use svin_worlds::DEFAULT_STEP_WEIGHTS;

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
        svin_worlds::planner::step(self.h, self.w, row, col, a).is_some()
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
