//! An independent reference implementation of svin-core's deployed arithmetic
//! contract (svin-core crate docs, "Arithmetic contract"; DESIGN.md section 7),
//! for both backends.
//!
//! Written from the contract text, for clarity, not speed: whole maps in
//! `Vec`s, one plain loop per formula. It calls only svin-core's scalar
//! primitives ([`svin_core::arith`]: exp, saturating Q16.16 ops, conversions,
//! scale application) and decodes the model file with svin-core's serde schema
//! types; it uses none of svin-core's layer, value-iteration, policy or
//! rollout code. Parity item 1 of DESIGN.md section 7 is this module against
//! svin-core, bit for bit (test `tests/reference_parity.rs`), and the golden
//! vectors of `weights/golden/` are its outputs.

mod arith;
mod vi;

pub mod golden_gen;

pub use arith::{Arith, F32Arith, Q16Arith};
use vi::{greedy, value_iteration};
pub use vi::{rollout, Border};

use anyhow::{bail, ensure, Context, Result};
use svin_core::model::{Activation, ModelFile, UpdateRule};
use svin_golden::{Backend, PlanRecord};

/// Action offsets (d_row, d_col) of DESIGN.md section 5, in action order: stay, then
/// the eight compass moves clockwise from north, each diagonal the sum of its two
/// straight moves. Built here from that text rather than taken from svin-core, on
/// purpose: the reference must not share the table it checks.
pub const ACTIONS: [(i32, i32); 9] = {
    const N: (i32, i32) = (-1, 0);
    const E: (i32, i32) = (0, 1);
    const S: (i32, i32) = (1, 0);
    const W: (i32, i32) = (0, -1);
    const fn and(a: (i32, i32), b: (i32, i32)) -> (i32, i32) {
        (a.0 + b.0, a.1 + b.1)
    }
    [
        (0, 0),
        N,
        and(N, E),
        E,
        and(S, E),
        S,
        and(S, W),
        W,
        and(N, W),
    ]
};

/// One int8 convolution layer.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLayer {
    /// Input channels.
    pub cin: usize,
    /// Output channels.
    pub cout: usize,
    /// Kernel side (odd).
    pub k: usize,
    /// ReLU after the bias.
    pub relu: bool,
    /// Weights `[co][ci][ky][kx]`.
    pub weights: Vec<i8>,
    /// Per-output-channel scale.
    pub scales: Vec<f32>,
    /// Per-output-channel bias.
    pub biases: Vec<f32>,
}

/// A model as the reference sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct RefModel {
    /// Map layers (goal layer not included).
    pub map_channels: usize,
    /// Discount.
    pub gamma: f32,
    /// Softmax inverse temperature.
    pub beta: f32,
    /// l_a.
    pub step_weights: [f32; 9],
    /// Updates k.
    pub iterations: usize,
    /// Hard (VIN) instead of soft (SVIN).
    pub hard: bool,
    /// Layers, first to last.
    pub layers: Vec<RefLayer>,
}

impl RefModel {
    /// Decodes `.svin` bytes with the format's own decoder ([`ModelFile::decode`]: header,
    /// CRC-32 trailer, schema). Only the structural checks the reference itself needs are
    /// made here; svin-core's planner validates files its own way.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let file = ModelFile::decode(bytes)
            .map_err(|e| anyhow::anyhow!("model file does not decode: {e}"))?;
        let layers: Vec<RefLayer> = file
            .layers
            .iter()
            .map(|l| RefLayer {
                cin: usize::from(l.in_channels),
                cout: usize::from(l.out_channels),
                k: usize::from(l.kernel),
                relu: l.activation == Activation::Relu,
                weights: l.weights.iter().map(|&b| b as i8).collect(),
                scales: l.scales.to_vec(),
                biases: l.biases.to_vec(),
            })
            .collect();
        let m = RefModel {
            map_channels: file.config.map_channels.len(),
            gamma: file.config.gamma,
            beta: file.config.beta,
            step_weights: file.config.step_weights,
            iterations: usize::from(file.config.iterations),
            hard: file.config.update == UpdateRule::Hard,
            layers,
        };
        ensure!(!m.layers.is_empty(), "model has no layers");
        let mut c = m.map_channels + 1;
        for (i, l) in m.layers.iter().enumerate() {
            ensure!(
                l.cin == c && l.k % 2 == 1 && l.weights.len() == l.cout * l.cin * l.k * l.k,
                "layer {i} has an inconsistent shape"
            );
            ensure!(
                l.scales.len() == l.cout && l.biases.len() == l.cout,
                "layer {i} scale/bias count"
            );
            c = l.cout;
        }
        ensure!(c == 1, "last layer must have one output channel");
        Ok(m)
    }
}

/// One planning problem.
#[derive(Debug, Clone, Copy)]
pub struct RefInput<'a> {
    /// Grid rows.
    pub height: usize,
    /// Grid columns.
    pub width: usize,
    /// Map layers `(ch * height + row) * width + col` (goal layer not included).
    pub maps: &'a [f32],
    /// Values of the cells just outside the grid (svin-core's `MapInput::with_border`
    /// order), `None`: actions leaving the grid are invalid.
    pub border: Option<&'a [f32]>,
    /// Goal (row, col); `None`: beyond the grid (goal layer all 0; needs a border).
    pub goal: Option<(usize, usize)>,
    /// Rollout start (row, col).
    pub start: (usize, usize),
    /// Rollout length limit (cells, start included).
    pub max_rollout: usize,
}

/// The cell reached from (r, c) by action a, if it is inside the h x w grid.
pub fn target(h: usize, w: usize, r: usize, c: usize, a: usize) -> Option<(usize, usize)> {
    let (dr, dc) = ACTIONS[a];
    let nr = r as i32 + dr;
    let nc = c as i32 + dc;
    if nr < 0 || nc < 0 || nr >= h as i32 || nc >= w as i32 {
        None
    } else {
        Some((nr as usize, nc as usize))
    }
}

/// Checks the input against the model: shapes, finite map values, goal and start.
fn check_input(model: &RefModel, input: &RefInput) -> Result<()> {
    let (h, w) = (input.height, input.width);
    ensure!(h > 0 && w > 0, "empty grid");
    ensure!(
        input.maps.len() == model.map_channels * h * w,
        "map has {} values, expected {}",
        input.maps.len(),
        model.map_channels * h * w
    );
    ensure!(
        input.maps.iter().all(|v| v.is_finite()),
        "map values must be finite"
    );
    match input.goal {
        Some(g) => ensure!(g.0 < h && g.1 < w, "goal outside the grid"),
        None => ensure!(
            input.border.is_some(),
            "goal beyond the grid needs a border"
        ),
    }
    if let Some(b) = input.border {
        ensure!(
            b.len() == 2 * (h + w) + 4,
            "border has {} values, expected {}",
            b.len(),
            2 * (h + w) + 4
        );
        ensure!(
            b.iter().all(|v| v.is_finite()),
            "border values must be finite"
        );
    }
    ensure!(
        input.start.0 < h && input.start.1 < w,
        "start outside the grid"
    );
    Ok(())
}

/// The planning parameters, converted once (Q16.16: f32_to_q16, each conversion may
/// saturate): gamma, beta, l_a, then the border values.
struct Params<N> {
    gamma: N,
    beta: N,
    l: Vec<N>,
    border: Option<Border<N>>,
}

/// Runs the whole contract: reward net, k updates, Q_k, greedy policy, rollout.
pub fn run<A: Arith>(model: &RefModel, input: &RefInput, ar: &mut A) -> Result<PlanRecord> {
    check_input(model, input)?;
    let (h, w) = (input.height, input.width);
    let gamma = ar.param(model.gamma);
    let beta = ar.param(model.beta);
    let l = model.step_weights.iter().map(|&x| ar.param(x)).collect();
    let border = input.border.map(|b| Border::new(b, h, w, ar));
    let params = Params {
        gamma,
        beta,
        l,
        border,
    };
    let reward = reward_net(model, input, ar)?;
    let v = match ar.soft_scale(params.beta).filter(|_| !model.hard) {
        // Contract v4: the f32 soft backup runs on l_a, B scaled by C (beta 1), V_k / C after.
        Some(c) => {
            let scaled = Params {
                gamma: params.gamma,
                beta: A::one(),
                l: params.l.iter().map(|&l| ar.mul(c, l)).collect(),
                border: params.border.as_ref().map(|b| b.scaled(c, ar)),
            };
            let v = value_iteration(model, &scaled, &reward, h, w, ar)?;
            v.iter().map(|&x| ar.div(x, c)).collect()
        }
        None => value_iteration(model, &params, &reward, h, w, ar)?,
    };
    let (q_all, policy) = greedy(&params, &reward, &v, h, w, ar)?;
    let (path, outcome) = rollout(&policy, h, w, input.goal, input.start, input.max_rollout);
    Ok(PlanRecord {
        backend: A::BACKEND,
        height: h,
        width: w,
        reward: reward.iter().map(|&x| A::bits(x)).collect(),
        value: v.iter().map(|&x| A::bits(x)).collect(),
        q: q_all,
        policy,
        path,
        outcome,
        saturations: ar.saturations(),
    })
}

/// The reward map: map layers in order, then the goal layer (exactly 0 / 1, not
/// converted), through the int8 layers.
fn reward_net<A: Arith>(model: &RefModel, input: &RefInput, ar: &mut A) -> Result<Vec<A::N>> {
    let (h, w) = (input.height, input.width);
    let mut x: Vec<A::N> = input.maps.iter().map(|&v| ar.param(v)).collect();
    for cell in 0..h * w {
        let is_goal = input.goal.is_some_and(|g| cell == g.0 * w + g.1);
        x.push(if is_goal { A::one() } else { A::zero() });
    }
    for layer in &model.layers {
        x = conv_layer(layer, &x, h, w, ar);
    }
    if !x.iter().all(|&v| A::is_finite(v)) {
        bail!("reward map is not finite");
    }
    Ok(x)
}

/// One convolution layer over the whole grid, stride 1, "same" size, taps outside the grid
/// skipped, accumulation ci -> ky -> kx, then scale, bias and activation.
fn conv_layer<A: Arith>(layer: &RefLayer, x: &[A::N], h: usize, w: usize, ar: &mut A) -> Vec<A::N> {
    let k = layer.k;
    let p = k / 2;
    let mut out = Vec::with_capacity(layer.cout * h * w);
    for co in 0..layer.cout {
        let scale = ar.scale(layer.scales[co]);
        let bias = ar.param(layer.biases[co]);
        for y in 0..h {
            for xx in 0..w {
                let mut acc = A::acc_zero();
                for ci in 0..layer.cin {
                    for ky in 0..k {
                        for kx in 0..k {
                            let iy = y as i64 + ky as i64 - p as i64;
                            let ix = xx as i64 + kx as i64 - p as i64;
                            if iy < 0 || ix < 0 || iy >= h as i64 || ix >= w as i64 {
                                continue; // outside the grid: skipped, not a zero product
                            }
                            let wt = layer.weights[((co * layer.cin + ci) * k + ky) * k + kx];
                            let xin = x[(ci * h + iy as usize) * w + ix as usize];
                            acc = A::mac(acc, wt, xin);
                        }
                    }
                }
                let mut y_out = ar.finish(acc, scale, bias);
                if layer.relu {
                    y_out = A::relu(y_out);
                }
                out.push(y_out);
            }
        }
    }
    out
}

/// Runs the f32 backend.
pub fn run_f32(model: &RefModel, input: &RefInput) -> Result<PlanRecord> {
    run(model, input, &mut F32Arith).context("reference f32 backend")
}

/// Runs the Q16.16 backend.
pub fn run_q16(model: &RefModel, input: &RefInput) -> Result<PlanRecord> {
    run(model, input, &mut Q16Arith::default()).context("reference Q16.16 backend")
}

/// Runs one backend by name.
pub fn run_backend(backend: Backend, model: &RefModel, input: &RefInput) -> Result<PlanRecord> {
    match backend {
        Backend::F32 => run_f32(model, input),
        Backend::Q16 => run_q16(model, input),
    }
}
