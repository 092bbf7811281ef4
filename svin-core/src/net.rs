//! Streaming reward-net inference: the map rows are fed one at a time through every layer's
//! ring of line buffers, so no layer's whole activation map is ever held.

use crate::error::PlanError;
use crate::kernels::conv::{conv_channel_row, layer_weight_bound, ConvRows, Epilogue, LastChannel};
use crate::model::{LayerSpec, MAX_LAYERS};
use crate::scalar::Scalar;
use crate::types::{Cell, MapInput};
use crate::workspace::Workspace;

impl<S: Scalar, const H: usize, const W: usize, const LINES: usize> Workspace<S, H, W, LINES> {
    /// Streams the reward net over the map rows into `self.reward`.
    ///
    /// Layer l keeps a ring of its last `k_l` input rows (all `c_l` channels) in the line pool,
    /// slot `base_l + (y mod k_l) * c_l + ci` for input row y, channel ci. Schedule: repeat
    /// { produce one output row of the deepest layer that can, else feed the next map row to
    /// layer 0 }. Layer l can produce output row o once it has input rows up to
    /// min(o + k_l/2, h - 1). Deepest-first guarantees a ring slot is overwritten only after
    /// every output row that reads it was produced. Bound: exactly `h` feeds plus `h` outputs
    /// per layer, so at most `(layers + 1) * h` steps (checked).
    pub(crate) fn infer(
        &mut self,
        layers: &[LayerSpec<'_>],
        map: &MapInput<'_>,
        goal: Option<Cell>,
        sat: &mut u32,
    ) -> Result<(), PlanError> {
        let (h, w) = (map.height, map.width);
        let n = layers.len();
        // Per layer: its ring's first line, and (Q16.16 only: f32 needs no bound) the largest
        // sum |w| of its channels, for the choice of accumulator.
        let mut base = [(0usize, 0u64); MAX_LAYERS];
        let mut acc = 0usize;
        for (b, l) in base.iter_mut().zip(layers.iter()) {
            let (k, cin) = (usize::from(l.kernel), usize::from(l.in_channels));
            let sum_w = match S::NARROW_LIMIT {
                Some(_) => layer_weight_bound(l.weights, cin * k * k),
                None => 0,
            };
            *b = (acc, sum_w);
            acc += k * cin;
        }
        // received[l]: input rows fed to layer l; produced[l]: output rows it produced.
        let mut received = [0usize; MAX_LAYERS];
        let mut produced = [0usize; MAX_LAYERS];
        let max_steps = (n + 1) * h;
        let mut steps = 0usize;
        loop {
            if steps > max_steps {
                return Err(PlanError::Internal);
            }
            steps += 1;
            match deepest_ready(layers, &produced, &received, h)? {
                Some(l) => {
                    let o = produced.get(l).copied().ok_or(PlanError::Internal)?;
                    self.conv_row(layers, &base, (l, o), goal, (h, w), sat)?;
                    if let Some(p) = produced.get_mut(l) {
                        *p += 1;
                    }
                    if let Some(r) = received.get_mut(l + 1) {
                        *r += 1;
                    }
                }
                None => {
                    let t = received.first().copied().ok_or(PlanError::Internal)?;
                    if t >= h {
                        break; // every layer is done: all outputs produced, all inputs fed
                    }
                    self.feed_row(layers, map, goal, t, sat)?;
                    if let Some(r) = received.first_mut() {
                        *r += 1;
                    }
                }
            }
        }
        if produced.get(n.wrapping_sub(1)).copied() != Some(h) {
            return Err(PlanError::Internal);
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

/// The deepest layer that can produce its next output row (see [`Workspace::infer`]), or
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
