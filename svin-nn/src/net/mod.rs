//! The reward network f_R (DESIGN.md section 4): forward and hand-written
//! backward of a stack of stride-1, zero-"same"-padded convolutions.
//!
//! Parameters live in one flat `Vec<f32>` (per layer: weights `[out][in][ky][kx]`,
//! then biases) so the optimizer and the gradient reduction see one array.
//! Maps are channel-major, `index = (ch * H + row) * W + col`.
//! K x K layers use im2col and the `gemm` crate (single-threaded; the caller
//! parallelizes across the batch); 1 x 1 layers use direct loops.

mod conv;
pub mod presets;

use crate::model::{FloatLayer, FloatModel};
use anyhow::{bail, ensure, Result};
use svin_core::model::Activation;

/// Shape of one layer and where its parameters sit in the flat vector.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerShape {
    /// Input channels.
    pub cin: usize,
    /// Output channels.
    pub cout: usize,
    /// Odd kernel side.
    pub kernel: usize,
    /// ReLU after the bias (else identity).
    pub relu: bool,
    /// Offset of the weights in the flat parameters.
    pub w_off: usize,
    /// Offset of the biases in the flat parameters.
    pub b_off: usize,
}

impl LayerShape {
    fn n_weights(&self) -> usize {
        self.cout * self.cin * self.kernel * self.kernel
    }
}

/// A network architecture (no weights).
#[derive(Debug, Clone, PartialEq)]
pub struct Net {
    /// Layers, first to last.
    pub layers: Vec<LayerShape>,
    /// Total parameter count.
    pub n_params: usize,
}

impl Net {
    /// Builds and checks an architecture from `(in, out, kernel, activation)`.
    pub fn new(specs: &[(usize, usize, usize, Activation)]) -> Result<Self> {
        ensure!(!specs.is_empty(), "a reward net needs at least one layer");
        let mut layers = Vec::new();
        let mut off = 0;
        for (i, &(cin, cout, kernel, act)) in specs.iter().enumerate() {
            ensure!(cin >= 1 && cout >= 1, "layer {i}: zero channels");
            ensure!(
                kernel % 2 == 1 && kernel <= 7,
                "layer {i}: kernel {kernel} is not odd and <= 7"
            );
            if i > 0 {
                ensure!(
                    specs[i - 1].1 == cin,
                    "layer {i}: takes {cin} channels but layer {} gives {}",
                    i - 1,
                    specs[i - 1].1
                );
            }
            let mut l = LayerShape {
                cin,
                cout,
                kernel,
                relu: act == Activation::Relu,
                w_off: off,
                b_off: 0,
            };
            off += l.n_weights();
            l.b_off = off;
            off += cout;
            layers.push(l);
        }
        ensure!(
            layers.last().map(|l| l.cout) == Some(1),
            "the last layer must have one output channel"
        );
        Ok(Net {
            layers,
            n_params: off,
        })
    }

    /// A float model's layers as `(in, out, kernel, activation)`, the specs of [`Net::new`].
    pub fn specs_of(m: &FloatModel) -> Vec<(usize, usize, usize, Activation)> {
        m.layers
            .iter()
            .map(|l| (l.in_channels, l.out_channels, l.kernel, l.activation))
            .collect()
    }

    /// Architecture of a float model, checking its weights' sizes and values.
    pub fn from_model(m: &FloatModel) -> Result<Self> {
        let net = Net::new(&Net::specs_of(m))?;
        ensure!(
            net.layers[0].cin == m.map_channels.len() + 1,
            "first layer takes {} channels but the model has {} map layers + goal",
            net.layers[0].cin,
            m.map_channels.len()
        );
        for (i, (l, s)) in m.layers.iter().zip(&net.layers).enumerate() {
            if l.weights.len() != s.n_weights() || l.biases.len() != s.cout {
                bail!("layer {i}: weight or bias count does not match its shape");
            }
            if !l.weights.iter().chain(&l.biases).all(|v| v.is_finite()) {
                bail!("layer {i}: non-finite weight or bias");
            }
        }
        Ok(net)
    }

    /// The model's parameters as one flat vector.
    pub fn params_of(&self, m: &FloatModel) -> Vec<f32> {
        let mut p = Vec::with_capacity(self.n_params);
        for l in &m.layers {
            p.extend_from_slice(&l.weights);
            p.extend_from_slice(&l.biases);
        }
        p
    }

    /// Writes flat parameters back into the model's layers.
    pub fn store(&self, params: &[f32], m: &mut FloatModel) {
        for (l, s) in m.layers.iter_mut().zip(&self.layers) {
            l.weights.copy_from_slice(&params[s.w_off..s.b_off]);
            l.biases.copy_from_slice(&params[s.b_off..s.b_off + s.cout]);
        }
    }

    /// Float layers with the given flat parameters.
    pub fn float_layers(&self, params: &[f32]) -> Vec<FloatLayer> {
        self.layers
            .iter()
            .map(|s| FloatLayer {
                in_channels: s.cin,
                out_channels: s.cout,
                kernel: s.kernel,
                activation: if s.relu {
                    Activation::Relu
                } else {
                    Activation::Identity
                },
                weights: params[s.w_off..s.b_off].to_vec(),
                biases: params[s.b_off..s.b_off + s.cout].to_vec(),
            })
            .collect()
    }

    /// Input channels of the first layer.
    pub fn in_channels(&self) -> usize {
        self.layers[0].cin
    }

    /// Forward pass on `input` (`cin * h * w`), keeping what backward needs in
    /// `ws`. Returns the reward map (`h * w`).
    pub fn forward<'a>(
        &self,
        params: &[f32],
        input: &[f32],
        h: usize,
        w: usize,
        ws: &'a mut NetWorkspace,
    ) -> &'a [f32] {
        let hw = h * w;
        assert_eq!(input.len(), self.in_channels() * hw, "input size");
        let n = self.layers.len();
        ws.acts.resize_with(n + 1, Vec::new);
        ws.cols.resize_with(n, Vec::new);
        ws.acts[0].clear();
        ws.acts[0].extend_from_slice(input);
        for (i, l) in self.layers.iter().enumerate() {
            let (done, rest) = ws.acts.split_at_mut(i + 1);
            let x = &done[i];
            let y = &mut rest[0];
            y.resize(l.cout * hw, 0.0);
            let wts = &params[l.w_off..l.b_off];
            let b = &params[l.b_off..l.b_off + l.cout];
            if l.kernel == 1 {
                conv::conv1x1_forward(l.cin, l.cout, hw, wts, b, x, y);
            } else {
                let col = &mut ws.cols[i];
                conv::im2col(x, l.cin, h, w, l.kernel, col);
                let kk = l.cin * l.kernel * l.kernel;
                conv::matmul(l.cout, hw, kk, wts, kk, 1, col, hw, 1, y, false);
                for (o, yo) in y.chunks_exact_mut(hw).enumerate() {
                    let bo = b[o];
                    yo.iter_mut().for_each(|v| *v += bo);
                }
            }
            if l.relu {
                y.iter_mut().for_each(|v| *v = v.max(0.0));
            }
        }
        &ws.acts[n]
    }

    /// Backward pass of the last [`Net::forward`] on `ws`: adds dL/dparams to
    /// `grad` given `grad_out` = dL/d(reward map).
    pub fn backward(
        &self,
        params: &[f32],
        h: usize,
        w: usize,
        ws: &mut NetWorkspace,
        grad_out: &[f32],
        grad: &mut [f32],
    ) {
        let hw = h * w;
        assert_eq!(grad_out.len(), hw, "gradient size");
        ws.g.clear();
        ws.g.extend_from_slice(grad_out);
        for (i, l) in self.layers.iter().enumerate().rev() {
            let y = &ws.acts[i + 1];
            let g = &mut ws.g;
            if l.relu {
                // Branch-free so that it vectorizes.
                for (gv, &yv) in g.iter_mut().zip(y) {
                    *gv = if yv > 0.0 { *gv } else { 0.0 };
                }
            }
            let (gw, gb) = grad[l.w_off..l.b_off + l.cout].split_at_mut(l.b_off - l.w_off);
            for (o, go) in g.chunks_exact(hw).enumerate() {
                gb[o] += conv::sum(go);
            }
            let wts = &params[l.w_off..l.b_off];
            let x = &ws.acts[i];
            let need_input_grad = i > 0;
            ws.g2.resize(l.cin * hw, 0.0);
            if l.kernel == 1 {
                conv::conv1x1_backward(
                    l.cin,
                    l.cout,
                    hw,
                    wts,
                    x,
                    g,
                    gw,
                    &mut ws.g2,
                    need_input_grad,
                );
            } else {
                let kk = l.cin * l.kernel * l.kernel;
                let col = &ws.cols[i];
                // dW^T (kk x cout) = col (kk x hw) . g^T (hw x cout), then
                // dW += its transpose: 2-3x faster than dW = g . col^T
                // (measured on the bench net), for which gemm repacks all of
                // the long im2col operand.
                ws.gwt.resize(kk * l.cout, 0.0);
                conv::matmul(kk, l.cout, hw, col, hw, 1, g, 1, hw, &mut ws.gwt, false);
                for (o, gwo) in gw.chunks_exact_mut(kk).enumerate() {
                    for (j, v) in gwo.iter_mut().enumerate() {
                        *v += ws.gwt[j * l.cout + o];
                    }
                }
                if need_input_grad {
                    ws.dcol.resize(kk * hw, 0.0);
                    // dcol = W^T (kk x cout) . g (cout x hw)
                    conv::matmul(kk, hw, l.cout, wts, 1, kk, g, hw, 1, &mut ws.dcol, false);
                    conv::col2im(&ws.dcol, l.cin, h, w, l.kernel, &mut ws.g2);
                }
            }
            std::mem::swap(&mut ws.g, &mut ws.g2);
        }
    }
}

/// Buffers of one forward/backward; keep one per thread and reuse it.
#[derive(Default, Debug)]
pub struct NetWorkspace {
    acts: Vec<Vec<f32>>,
    cols: Vec<Vec<f32>>,
    g: Vec<f32>,
    g2: Vec<f32>,
    dcol: Vec<f32>,
    gwt: Vec<f32>,
}

impl NetWorkspace {
    /// Output of layer `i` (after its activation) in the last [`Net::forward`].
    pub fn layer_output(&self, i: usize) -> &[f32] {
        self.acts.get(i + 1).map_or(&[], |a| &a[..])
    }
}

/// Network input: the map layers followed by the one-hot goal layer (all zero
/// for `None`: the global mosaic, whose goal is the value map's terminal).
pub fn make_input(
    layers: &[f32],
    h: usize,
    w: usize,
    goal: Option<(usize, usize)>,
    out: &mut Vec<f32>,
) {
    out.clear();
    out.extend_from_slice(layers);
    let start = out.len();
    out.resize(start + h * w, 0.0);
    if let Some(goal) = goal {
        out[start + goal.0 * w + goal.1] = 1.0;
    }
}
