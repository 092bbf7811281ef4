//! Streaming reward-net inference: the map rows are fed one at a time through every layer's
//! ring of line buffers, so no layer's whole activation map is ever held.

use crate::error::PlanError;
use crate::kernels::conv::{conv_channel_row, layer_weight_bound, ConvRows, Epilogue, LastChannel};
use crate::model::{LayerSpec, MAX_LAYERS};
use crate::scalar::Scalar;
use crate::types::{Cell, MapInput};
use crate::workspace::Workspace;

/// Where the streaming reward net stands between two row steps (see [`Workspace::net_step`]).
///
/// Layer l keeps a ring of its last `k_l` input rows (all `c_l` channels) in the line pool,
/// slot `base_l + (y mod k_l) * c_l + ci` for input row y, channel ci. Schedule: each step
/// produces one output row of the deepest layer that can, else feeds the next map row to
/// layer 0. Layer l can produce output row o once it has input rows up to
/// min(o + k_l/2, h - 1). Deepest-first guarantees a ring slot is overwritten only after
/// every output row that reads it was produced. Bound: exactly `h` feeds plus `h` outputs
/// per layer, so `(layers + 1) * h` steps (checked).
#[derive(Debug, Clone, Copy)]
pub(crate) struct NetCursor {
    /// Per layer: its ring's first line, and (Q16.16 only: f32 needs no bound) the largest
    /// sum |w| of its channels, for the choice of accumulator.
    base: [(usize, u64); MAX_LAYERS],
    /// Input rows fed to each layer.
    received: [usize; MAX_LAYERS],
    /// Output rows each layer produced.
    produced: [usize; MAX_LAYERS],
    /// Steps taken.
    steps: usize,
}

impl NetCursor {
    /// No layer started.
    pub(crate) const IDLE: Self = Self {
        base: [(0, 0); MAX_LAYERS],
        received: [0; MAX_LAYERS],
        produced: [0; MAX_LAYERS],
        steps: 0,
    };

    /// The cursor before the first step of the net `layers` on backend `S`.
    pub(crate) fn new<S: Scalar>(layers: &[LayerSpec<'_>]) -> Self {
        let mut cur = Self::IDLE;
        let mut acc = 0usize;
        for (b, l) in cur.base.iter_mut().zip(layers.iter()) {
            let (k, cin) = (usize::from(l.kernel), usize::from(l.in_channels));
            let sum_w = match S::NARROW_LIMIT {
                Some(_) => layer_weight_bound(l.weights, cin * k * k),
                None => 0,
            };
            *b = (acc, sum_w);
            acc += k * cin;
        }
        cur
    }

    /// Every layer has produced all `h` of its output rows (the last layer's are the reward
    /// map; it can only finish after every layer before it did).
    pub(crate) fn finished(&self, layers: usize, h: usize) -> bool {
        layers
            .checked_sub(1)
            .and_then(|l| self.produced.get(l))
            .is_some_and(|&p| p >= h)
    }
}

impl<S: Scalar, const H: usize, const W: usize, const LINES: usize> Workspace<S, H, W, LINES> {
    /// One step of the streaming reward net into `self.reward` (see [`NetCursor`]): one output
    /// row of the deepest layer that can produce one, else map row `received[0]` into layer
    /// 0's ring. [`PlanError::Internal`] past the `(layers + 1) * h` steps of a whole net.
    pub(crate) fn net_step(
        &mut self,
        cur: &mut NetCursor,
        layers: &[LayerSpec<'_>],
        map: &MapInput<'_>,
        goal: Option<Cell>,
        sat: &mut u32,
    ) -> Result<(), PlanError> {
        let (h, w) = (map.height, map.width);
        if cur.steps >= (layers.len() + 1) * h {
            return Err(PlanError::Internal);
        }
        cur.steps += 1;
        match deepest_ready(layers, &cur.produced, &cur.received, h)? {
            Some(l) => {
                let o = cur.produced.get(l).copied().ok_or(PlanError::Internal)?;
                self.conv_row(layers, &cur.base, (l, o), goal, (h, w), sat)?;
                if let Some(p) = cur.produced.get_mut(l) {
                    *p += 1;
                }
                if let Some(r) = cur.received.get_mut(l + 1) {
                    *r += 1;
                }
            }
            None => {
                let t = cur.received.first().copied().ok_or(PlanError::Internal)?;
                if t >= h {
                    return Err(PlanError::Internal); // a finished net takes no step
                }
                self.feed_row(layers, map, goal, t, sat)?;
                if let Some(r) = cur.received.first_mut() {
                    *r += 1;
                }
            }
        }
        Ok(())
    }

    /// Writes map row `t` (every map channel, then the one-hot goal channel, all 0 for a goal
    /// beyond the grid) into layer 0's ring, converting each value with [`Scalar::from_f32`].
    fn feed_row(
        &mut self,
        layers: &[LayerSpec<'_>],
        map: &MapInput<'_>,
        goal: Option<Cell>,
        t: usize,
        sat: &mut u32,
    ) -> Result<(), PlanError> {
        let (h, w) = (map.height, map.width);
        let first = layers.first().ok_or(PlanError::Internal)?;
        let k = usize::from(first.kernel);
        let c = usize::from(first.in_channels);
        let slot = t.checked_rem(k).ok_or(PlanError::Internal)? * c;
        for ci in 0..c {
            let dst = self.lines.get_mut(slot + ci).ok_or(PlanError::Internal)?;
            if ci + 1 == c {
                for (col, d) in dst.iter_mut().take(w).enumerate() {
                    let on =
                        goal.is_some_and(|g| usize::from(g.row) == t && usize::from(g.col) == col);
                    *d = if on { S::ONE } else { S::ZERO };
                }
            } else {
                let start = (ci * h + t) * w;
                let src = map
                    .layers
                    .get(start..start + w)
                    .ok_or(PlanError::Internal)?;
                for (d, &x) in dst.iter_mut().zip(src.iter()) {
                    *d = S::from_f32(x, sat);
                }
            }
        }
        Ok(())
    }

    /// Computes output row `o` of layer `l` into layer l+1's ring (or the reward map).
    ///
    /// For each output channel co, column x: `acc = ACC_ZERO`; for ci in 0..in, ky in 0..k,
    /// kx in 0..k (that nesting, innermost last), skipping taps outside the grid:
    /// `acc = mac(acc, w[co][ci][ky][kx], in[ci][o+ky-p][x+kx-p])`; then
    /// `y = finish(acc, scale[co], bias[co])`, then ReLU if the layer has it. Layer 0's last
    /// input channel is the goal layer, one-hot at `goal` ([`LastChannel::OneHot`]).
    fn conv_row(
        &mut self,
        layers: &[LayerSpec<'_>],
        base: &[(usize, u64); MAX_LAYERS],
        (l, o): (usize, usize),
        goal: Option<Cell>,
        (h, w): (usize, usize),
        sat: &mut u32,
    ) -> Result<(), PlanError> {
        let layer = layers.get(l).ok_or(PlanError::Internal)?;
        let cout = usize::from(layer.out_channels);
        let (my_base, sum_w) = base.get(l).copied().ok_or(PlanError::Internal)?;
        // Destination: next layer's ring slot rows, or the reward row.
        let next = layers.get(l + 1);
        let (src_pool, dst_pool) = match next {
            Some(_) => {
                let (nb, _) = base.get(l + 1).copied().ok_or(PlanError::Internal)?;
                let (a, b) = self
                    .lines
                    .split_at_mut_checked(nb)
                    .ok_or(PlanError::Internal)?;
                (&*a, Some(b))
            }
            None => (&self.lines[..], None),
        };
        let src = src_pool.get(my_base..).ok_or(PlanError::Internal)?;
        let mut reward_row = None;
        let mut dst_rows = None;
        match (next, dst_pool) {
            (Some(nl), Some(pool)) => {
                let nk = usize::from(nl.kernel);
                let nc = usize::from(nl.in_channels);
                let slot = o.checked_rem(nk).ok_or(PlanError::Internal)? * nc;
                dst_rows = Some(pool.get_mut(slot..slot + nc).ok_or(PlanError::Internal)?);
            }
            _ => reward_row = Some(self.reward.get_mut(o).ok_or(PlanError::Internal)?),
        }
        let rows = ConvRows {
            pool: src,
            in_channels: usize::from(layer.in_channels),
            kernel: usize::from(layer.kernel),
            out_row: o,
            height: h,
            width: w,
            last: match l {
                0 => LastChannel::OneHot(goal.map(|g| (usize::from(g.row), usize::from(g.col)))),
                _ => LastChannel::Dense,
            },
        };
        let narrow = rows.fits_narrow(sum_w);
        for co in 0..cout {
            let dst: &mut [S; W] = match (&mut dst_rows, &mut reward_row) {
                (Some(rows), _) => rows.get_mut(co).ok_or(PlanError::Internal)?,
                (None, Some(r)) if co == 0 => r,
                _ => return Err(PlanError::Internal),
            };
            conv_channel(layer, &rows, co, narrow, dst, sat)?;
        }
        Ok(())
    }
}

/// The deepest layer that can produce its next output row (see [`NetCursor`]), or
/// `None` when none can and layer 0 needs the next map row.
fn deepest_ready(
    layers: &[LayerSpec<'_>],
    produced: &[usize; MAX_LAYERS],
    received: &[usize; MAX_LAYERS],
    h: usize,
) -> Result<Option<usize>, PlanError> {
    for l in (0..layers.len()).rev() {
        let (Some(layer), Some(&o), Some(&got)) = (layers.get(l), produced.get(l), received.get(l))
        else {
            return Err(PlanError::Internal);
        };
        let p = usize::from(layer.kernel / 2);
        if o < h && (got >= h || got > o + p) {
            return Ok(Some(l));
        }
    }
    Ok(None)
}

/// Output channel `co` of the output row of `rows` into `dst` (the sum, scale, bias and
/// activation of [`Workspace::conv_row`]); `narrow` is [`ConvRows::fits_narrow`].
fn conv_channel<S: Scalar, const W: usize>(
    layer: &LayerSpec<'_>,
    rows: &ConvRows<'_, S, W>,
    co: usize,
    narrow: bool,
    dst: &mut [S; W],
    sat: &mut u32,
) -> Result<(), PlanError> {
    let kk = rows.kernel * rows.kernel;
    let cin = rows.in_channels;
    let scale = layer.scales.get(co).copied().ok_or(PlanError::Internal)?;
    let scale = S::scale_from_f32(scale, sat);
    let bias = layer.biases.get(co).copied().ok_or(PlanError::Internal)?;
    let bias = S::from_f32(bias, sat);
    let wco = layer
        .weights
        .get(co * cin * kk..(co + 1) * cin * kk)
        .ok_or(PlanError::Internal)?;
    let epilogue = Epilogue {
        scale,
        bias,
        activation: layer.activation,
    };
    conv_channel_row(rows, wco, &epilogue, narrow, dst, sat)
}
