//! The caller-owned workspace and the planner: streaming reward-net inference, value
//! iteration, Q values, policy and rollout. Every algorithm is written once over [`Scalar`].

use crate::kernels::vi_fast;
use crate::kernels::vi_reference::{q_of, ViParams};
use crate::model::{Capacity, LayerSpec, Model, ModelError};
use crate::scalar::Scalar;
use crate::ACTIONS;

/// A grid cell; row 0 is the top row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Cell {
    /// Row, 0 at the top.
    pub row: u16,
    /// Column, 0 at the left.
    pub col: u16,
}

impl Cell {
    /// The cell at (`row`, `col`).
    pub const fn new(row: u16, col: u16) -> Self {
        Self { row, col }
    }
}

/// Map layers for one plan: `layers[(ch * height + row) * width + col]`, the channels in the
/// model's [`crate::model::ModelConfig::map_channels`] order, the goal layer not included (the
/// planner builds it from the goal cell).
#[derive(Debug, Clone, Copy)]
pub struct MapInput<'m> {
    /// Grid rows (1..=workspace capacity).
    pub height: usize,
    /// Grid columns (1..=workspace capacity).
    pub width: usize,
    /// Channel-major, then row-major values; every value must be finite.
    pub layers: &'m [f32],
}

impl<'m> MapInput<'m> {
    /// Bundles a grid size and its layers (checked by [`Workspace::plan`]).
    pub const fn new(height: usize, width: usize, layers: &'m [f32]) -> Self {
        Self {
            height,
            width,
            layers,
        }
    }
}

/// Options of one plan. The default runs exactly the model's k iterations (as in training).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PlanOptions {
    /// Stop after the first iteration n (1-based) whose `max |V_n - V_{n-1}|` over the grid is
    /// `<= tol` (compared in the backend's arithmetic, `tol` converted like an input). Never
    /// more than k iterations. Must be finite and >= 0.
    pub early_stop_tol: Option<f32>,
}

/// What a successful plan did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PlanReport {
    /// Value-iteration updates performed (k unless early stop triggered).
    pub iterations: u16,
    /// True when early stop ended value iteration before k updates.
    pub early_stopped: bool,
    /// Q16.16: how many primitive operations saturated (clamped) during the plan, counted as
    /// executed in the documented order (conversions, conv, VI, policy). Always 0 for f32.
    pub saturations: u32,
}

/// Where a numeric overflow surfaced in the f32 backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Stage {
    /// Reward-net output.
    Reward,
    /// A value-iteration update.
    ValueIteration,
    /// Q values of the final value map (policy).
    Policy,
}

/// Why a plan, query or rollout was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum PlanError {
    /// The model does not fit this workspace.
    Model(ModelError),
    /// Height or width is 0.
    EmptyGrid,
    /// The map grid exceeds the workspace capacity.
    GridTooLarge {
        /// Map rows.
        height: usize,
        /// Map columns.
        width: usize,
        /// Workspace row capacity.
        cap_height: usize,
        /// Workspace column capacity.
        cap_width: usize,
    },
    /// `layers.len() != map_channels * height * width`.
    MapSize {
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A map value is NaN or infinite.
    NonFiniteInput {
        /// Index into `layers`.
        index: usize,
    },
    /// The goal cell is outside the map grid.
    GoalOutOfBounds(Cell),
    /// The start (or queried) cell is outside the map grid.
    CellOutOfBounds(Cell),
    /// The early-stop tolerance is NaN, infinite or negative.
    BadTolerance,
    /// f32 backend: a value overflowed to infinity or NaN (inputs or weights too large).
    NonFinite {
        /// Where.
        stage: Stage,
    },
    /// No successful plan is held by the workspace (none yet, or the last one failed).
    NotPlanned,
    /// The caller's output slice has the wrong length.
    OutputSize {
        /// Expected length (height * width).
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// An internal invariant failed; unreachable after validation (kept instead of a panic).
    Internal,
}

impl From<ModelError> for PlanError {
    fn from(e: ModelError) -> Self {
        PlanError::Model(e)
    }
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use PlanError::*;
        match *self {
            Model(e) => write!(f, "model does not fit the workspace: {e}"),
            EmptyGrid => write!(f, "map grid has zero rows or columns"),
            GridTooLarge {
                height,
                width,
                cap_height,
                cap_width,
            } => write!(
                f,
                "map grid {height}x{width} exceeds workspace capacity {cap_height}x{cap_width}"
            ),
            MapSize { expected, found } => {
                write!(f, "map layers hold {found} values, expected {expected}")
            }
            NonFiniteInput { index } => write!(f, "map value {index} is NaN or infinite"),
            GoalOutOfBounds(c) => write!(f, "goal ({}, {}) is outside the map", c.row, c.col),
            CellOutOfBounds(c) => write!(f, "cell ({}, {}) is outside the map", c.row, c.col),
            BadTolerance => write!(f, "early-stop tolerance is not finite and >= 0"),
            NonFinite { stage } => write!(f, "f32 overflow to inf/NaN in {stage:?}"),
            NotPlanned => write!(f, "no successful plan in this workspace"),
            OutputSize { expected, found } => {
                write!(f, "output slice holds {found} values, expected {expected}")
            }
            Internal => write!(f, "internal invariant failed (please report)"),
        }
    }
}

/// How a rollout ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum RolloutOutcome {
    /// The last cell of the path is the goal.
    Reached,
    /// The greedy action at the last cell leads to a cell already on the path: the greedy
    /// policy is deterministic, so it would cycle forever.
    Loop,
    /// The greedy action at the last cell (not the goal) is "stay": the policy will not move.
    Blocked,
    /// The path reached its maximum length without reaching the goal.
    MaxLength,
}

/// Q_k(s, .) of one cell, in action order; `valid[a]` is false where the action leaves the grid
/// (its `q[a]` is zero and takes no part in anything).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QValues<S> {
    /// Q values (zero for invalid actions).
    pub q: [S; 9],
    /// Which actions stay on the grid.
    pub valid: [bool; 9],
    /// Saturations while computing these Q values (Q16.16).
    pub saturations: u32,
}

impl<S: Scalar> QValues<S> {
    /// Q of action `a`, `None` if invalid or `a >= 9`.
    pub fn get(&self, a: usize) -> Option<S> {
        match (self.valid.get(a), self.q.get(a)) {
            (Some(true), Some(&q)) => Some(q),
            _ => None,
        }
    }

    /// argmax over valid actions, lowest index on ties (strict `>` scan in action order).
    /// Action 0 (stay) is always valid, so there is always an answer.
    pub fn greedy(&self) -> u8 {
        let mut best = 0u8;
        let mut best_q = self.q[0];
        for a in 1..9u8 {
            if let Some(q) = self.get(usize::from(a)) {
                if q > best_q {
                    best = a;
                    best_q = q;
                }
            }
        }
        best
    }
}

#[derive(Debug, Clone, Copy)]
struct State<S> {
    planned: bool,
    height: usize,
    width: usize,
    goal: Cell,
    /// Which of the two value buffers holds V_k.
    cur: usize,
    gamma: S,
    step: [S; 9],
}

/// All working memory of the planner: line buffers for the reward net, the reward map, two
/// value maps (Jacobi) and the policy map. Caller-owned; `const fn new()` so it can be a
/// `static`. Holds the results of the last successful [`Workspace::plan`].
///
/// - `S`: backend ([`f32`] or `fixed::types::I16F16`).
/// - `H`, `W`: grid capacity; a plan may use any grid up to `H x W`.
/// - `LINES`: line-buffer rows, the reward-net channel capacity: a model needs
///   `sum over layers of kernel * in_channels` ([`Model::line_rows`]); each row holds `W`
///   values.
///
/// Size: `size_of = 4 * W * (LINES + 3 * H) + W * H + small`, see the crate docs for the
/// shipped instantiations.
pub struct Workspace<S: Scalar, const H: usize, const W: usize, const LINES: usize> {
    lines: [[S; W]; LINES],
    reward: [[S; W]; H],
    value: [[[S; W]; H]; 2],
    policy: [[u8; W]; H],
    state: State<S>,
}

impl<S: Scalar, const H: usize, const W: usize, const LINES: usize> Default
    for Workspace<S, H, W, LINES>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<S: Scalar, const H: usize, const W: usize, const LINES: usize> Workspace<S, H, W, LINES> {
    /// Grid and line capacity of this workspace type.
    pub const CAPACITY: Capacity = Capacity {
        height: H,
        width: W,
        lines: LINES,
    };

    /// A zeroed workspace holding no plan. `const`, so it can initialise a `static`.
    pub const fn new() -> Self {
        Self {
            lines: [[S::ZERO; W]; LINES],
            reward: [[S::ZERO; W]; H],
            value: [[[S::ZERO; W]; H]; 2],
            policy: [[0; W]; H],
            state: State {
                planned: false,
                height: 0,
                width: 0,
                goal: Cell { row: 0, col: 0 },
                cur: 0,
                gamma: S::ZERO,
                step: [S::ZERO; 9],
            },
        }
    }

    /// Runs the reward net on `map` with the one-hot goal layer, then k value-iteration
    /// updates, then the greedy policy map. On error the workspace holds no plan.
    ///
    /// Checks, in order: model capacity, grid size, map length, finite map values, goal in
    /// bounds, tolerance. Bounded: at most `(layers + 1) * height` row steps for the net and
    /// k <= [`crate::MAX_ITERATIONS`] sweeps of `height * width * 9` actions.
    pub fn plan(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: Cell,
        opts: &PlanOptions,
    ) -> Result<PlanReport, PlanError> {
        self.state.planned = false;
        model.check_capacity(Self::CAPACITY)?;
        let (h, w) = (map.height, map.width);
        if h == 0 || w == 0 {
            return Err(PlanError::EmptyGrid);
        }
        if h > H || w > W || h > usize::from(u16::MAX) || w > usize::from(u16::MAX) {
            return Err(PlanError::GridTooLarge {
                height: h,
                width: w,
                cap_height: H,
                cap_width: W,
            });
        }
        // h <= H, w <= W and channels <= 8: no overflow for any array that fits in memory.
        let expected = model
            .map_channels()
            .checked_mul(h)
            .and_then(|x| x.checked_mul(w))
            .ok_or(PlanError::Internal)?;
        if map.layers.len() != expected {
            return Err(PlanError::MapSize {
                expected,
                found: map.layers.len(),
            });
        }
        if let Some(index) = map.layers.iter().position(|x| !x.is_finite()) {
            return Err(PlanError::NonFiniteInput { index });
        }
        if usize::from(goal.row) >= h || usize::from(goal.col) >= w {
            return Err(PlanError::GoalOutOfBounds(goal));
        }
        if let Some(t) = opts.early_stop_tol {
            if !(t.is_finite() && t >= 0.0) {
                return Err(PlanError::BadTolerance);
            }
        }

        let mut sat = 0u32;
        let cfg = model.config();
        let gamma = S::from_f32(cfg.gamma, &mut sat);
        let beta = S::from_f32(cfg.beta, &mut sat);
        let mut step = [S::ZERO; 9];
        for (s, &l) in step.iter_mut().zip(cfg.step_weights.iter()) {
            *s = S::from_f32(l, &mut sat);
        }
        let tol = opts.early_stop_tol.map(|t| S::from_f32(t, &mut sat));

        self.infer(model.layers(), map, goal, &mut sat)?;
        for row in self.reward.iter().take(h) {
            if row.iter().take(w).any(|x| !x.is_finite()) {
                return Err(PlanError::NonFinite {
                    stage: Stage::Reward,
                });
            }
        }

        let params = ViParams {
            height: h,
            width: w,
            gamma,
            beta,
            step,
            rule: cfg.update,
            iterations: cfg.iterations,
            tol,
        };
        let vi = vi_fast::value_iteration(
            &params,
            &self.reward,
            &mut self.value,
            &mut self.lines,
            &mut sat,
        )?;
        let (cur, done, early) = (vi.cur, vi.done, vi.early);
        let vk = self.value.get(cur).ok_or(PlanError::Internal)?;
        vi_fast::policy_map(
            &params,
            &self.reward,
            vk,
            &mut self.policy,
            &mut self.lines,
            &mut sat,
        )?;

        self.state = State {
            planned: true,
            height: h,
            width: w,
            goal,
            cur,
            gamma,
            step,
        };
        Ok(PlanReport {
            iterations: done,
            early_stopped: early,
            saturations: sat,
        })
    }

    /// Streams the reward net over the map rows into `self.reward`.
    ///
    /// Layer l keeps a ring of its last `k_l` input rows (all `c_l` channels) in the line pool,
    /// slot `base_l + (y mod k_l) * c_l + ci` for input row y, channel ci. Schedule: repeat
    /// { produce one output row of the deepest layer that can, else feed the next map row to
    /// layer 0 }. Layer l can produce output row o once it has input rows up to
    /// min(o + k_l/2, h - 1). Deepest-first guarantees a ring slot is overwritten only after
    /// every output row that reads it was produced. Bound: exactly `h` feeds plus `h` outputs
    /// per layer, so at most `(layers + 1) * h` steps (checked).
    fn infer(
        &mut self,
        layers: &[LayerSpec<'_>],
        map: &MapInput<'_>,
        goal: Cell,
        sat: &mut u32,
    ) -> Result<(), PlanError> {
        let (h, w) = (map.height, map.width);
        let n = layers.len();
        let mut base = [0usize; crate::model::MAX_LAYERS];
        let mut acc = 0usize;
        for (b, l) in base.iter_mut().zip(layers.iter()) {
            *b = acc;
            acc += usize::from(l.kernel) * usize::from(l.in_channels);
        }
        // received[l]: input rows fed to layer l; produced[l]: output rows it produced.
        let mut received = [0usize; crate::model::MAX_LAYERS];
        let mut produced = [0usize; crate::model::MAX_LAYERS];
        let max_steps = (n + 1) * h;
        let mut steps = 0usize;
        loop {
            if steps > max_steps {
                return Err(PlanError::Internal);
            }
            steps += 1;
            // Deepest layer that can produce.
            let mut chosen = None;
            for l in (0..n).rev() {
                let (Some(layer), Some(&o), Some(&got)) =
                    (layers.get(l), produced.get(l), received.get(l))
                else {
                    return Err(PlanError::Internal);
                };
                let p = usize::from(layer.kernel / 2);
                if o < h && (got >= h || got > o + p) {
                    chosen = Some(l);
                    break;
                }
            }
            match chosen {
                Some(l) => {
                    let o = produced.get(l).copied().ok_or(PlanError::Internal)?;
                    self.conv_row(layers, &base, l, o, h, w, sat)?;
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

    /// Writes map row `t` (every map channel, then the one-hot goal channel) into layer 0's
    /// ring, converting each value with [`Scalar::from_f32`].
    fn feed_row(
        &mut self,
        layers: &[LayerSpec<'_>],
        map: &MapInput<'_>,
        goal: Cell,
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
                    let on = usize::from(goal.row) == t && usize::from(goal.col) == col;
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
    /// `y = finish(acc, scale[co], bias[co])`, then ReLU if the layer has it.
    #[allow(clippy::too_many_arguments)]
    fn conv_row(
        &mut self,
        layers: &[LayerSpec<'_>],
        base: &[usize; crate::model::MAX_LAYERS],
        l: usize,
        o: usize,
        h: usize,
        w: usize,
        sat: &mut u32,
    ) -> Result<(), PlanError> {
        let layer = layers.get(l).ok_or(PlanError::Internal)?;
        let k = usize::from(layer.kernel);
        let p = k / 2;
        let cin = usize::from(layer.in_channels);
        let cout = usize::from(layer.out_channels);
        let kk = k * k;
        let my_base = base.get(l).copied().ok_or(PlanError::Internal)?;
        // Destination: next layer's ring slot rows, or the reward row.
        let next = layers.get(l + 1);
        let (src_pool, dst_pool) = match next {
            Some(_) => {
                let nb = base.get(l + 1).copied().ok_or(PlanError::Internal)?;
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
        for co in 0..cout {
            let dst: &mut [S; W] = match (&mut dst_rows, &mut reward_row) {
                (Some(rows), _) => rows.get_mut(co).ok_or(PlanError::Internal)?,
                (None, Some(r)) if co == 0 => r,
                _ => return Err(PlanError::Internal),
            };
            let scale = layer.scales.get(co).copied().ok_or(PlanError::Internal)?;
            let scale = S::scale_from_f32(scale, sat);
            let bias = layer.biases.get(co).copied().ok_or(PlanError::Internal)?;
            let bias = S::from_f32(bias, sat);
            let wco = layer
                .weights
                .get(co * cin * kk..(co + 1) * cin * kk)
                .ok_or(PlanError::Internal)?;
            for (x, d) in dst.iter_mut().take(w).enumerate() {
                let mut acc = S::ACC_ZERO;
                for (ci, wci) in wco.chunks_exact(kk.max(1)).enumerate() {
                    for (ky, wrow) in wci.chunks_exact(k.max(1)).enumerate() {
                        let yy = (o + ky).wrapping_sub(p);
                        if yy >= h {
                            continue;
                        }
                        let slot = yy.checked_rem(k).ok_or(PlanError::Internal)? * cin + ci;
                        let srow = src.get(slot).ok_or(PlanError::Internal)?;
                        for (kx, &wb) in wrow.iter().enumerate() {
                            let xx = (x + kx).wrapping_sub(p);
                            if xx >= w {
                                continue;
                            }
                            if let Some(&v) = srow.get(xx) {
                                acc = S::mac(acc, wb as i8, v);
                            }
                        }
                    }
                }
                let y = S::finish(acc, scale, bias, sat);
                *d = match layer.activation {
                    crate::model::Activation::Relu => y.relu(),
                    crate::model::Activation::Identity => y,
                };
            }
        }
        Ok(())
    }

    fn planned(&self) -> Result<&State<S>, PlanError> {
        if self.state.planned {
            Ok(&self.state)
        } else {
            Err(PlanError::NotPlanned)
        }
    }

    fn check_cell(&self, c: Cell) -> Result<(usize, usize), PlanError> {
        let st = self.planned()?;
        let (r, col) = (usize::from(c.row), usize::from(c.col));
        if r >= st.height || col >= st.width {
            return Err(PlanError::CellOutOfBounds(c));
        }
        Ok((r, col))
    }

    /// (height, width) of the last successful plan.
    pub fn grid(&self) -> Result<(usize, usize), PlanError> {
        self.planned().map(|s| (s.height, s.width))
    }

    /// Goal of the last successful plan.
    pub fn goal(&self) -> Result<Cell, PlanError> {
        self.planned().map(|s| s.goal)
    }

    /// R(s) of the last plan.
    pub fn reward(&self, c: Cell) -> Result<S, PlanError> {
        let (r, col) = self.check_cell(c)?;
        self.reward
            .get(r)
            .and_then(|x| x.get(col))
            .copied()
            .ok_or(PlanError::Internal)
    }

    /// V_k(s) of the last plan.
    pub fn value(&self, c: Cell) -> Result<S, PlanError> {
        let (r, col) = self.check_cell(c)?;
        let v = self.value.get(self.state.cur).ok_or(PlanError::Internal)?;
        v.get(r)
            .and_then(|x| x.get(col))
            .copied()
            .ok_or(PlanError::Internal)
    }

    /// Q_k(s, .) of the last plan (Q from V_k, as in training).
    pub fn q_values(&self, c: Cell) -> Result<QValues<S>, PlanError> {
        let (r, col) = self.check_cell(c)?;
        let st = &self.state;
        let v = self.value.get(st.cur).ok_or(PlanError::Internal)?;
        let r_s = self
            .reward
            .get(r)
            .and_then(|x| x.get(col))
            .copied()
            .ok_or(PlanError::Internal)?;
        let mut sat = 0;
        let (q, valid) = q_of(
            &v[..],
            st.height,
            st.width,
            r,
            col,
            r_s,
            st.gamma,
            &st.step,
            &mut sat,
        );
        Ok(QValues {
            q,
            valid,
            saturations: sat,
        })
    }

    /// Greedy action at `c` (argmax_a Q_k, lowest index on ties), from the policy map.
    pub fn greedy_action(&self, c: Cell) -> Result<u8, PlanError> {
        let (r, col) = self.check_cell(c)?;
        self.policy
            .get(r)
            .and_then(|x| x.get(col))
            .copied()
            .ok_or(PlanError::Internal)
    }

    fn copy_map<T: Copy>(&self, grid: &[[T; W]; H], out: &mut [T]) -> Result<(), PlanError> {
        let st = self.planned()?;
        let expected = st.height * st.width;
        if out.len() != expected {
            return Err(PlanError::OutputSize {
                expected,
                found: out.len(),
            });
        }
        for (dst, src) in out.chunks_exact_mut(st.width).zip(grid.iter()) {
            for (d, s) in dst.iter_mut().zip(src.iter()) {
                *d = *s;
            }
        }
        Ok(())
    }

    /// Copies the reward map (row-major, `height * width`) into `out`.
    pub fn copy_reward_map(&self, out: &mut [S]) -> Result<(), PlanError> {
        self.copy_map(&self.reward, out)
    }

    /// Copies V_k (row-major, `height * width`) into `out`.
    pub fn copy_value_map(&self, out: &mut [S]) -> Result<(), PlanError> {
        let v = self.value.get(self.state.cur).ok_or(PlanError::Internal)?;
        self.copy_map(v, out)
    }

    /// Copies the greedy policy map (action indices, row-major) into `out`.
    pub fn copy_policy_map(&self, out: &mut [u8]) -> Result<(), PlanError> {
        self.copy_map(&self.policy, out)
    }

    /// Follows the greedy policy from `start`, writing the visited cells (start first) into
    /// `path`, at most `min(max_len, N)` cells. At each cell, in this order: goal ->
    /// [`RolloutOutcome::Reached`]; greedy action stay -> `Blocked`; next cell already on the
    /// path -> `Loop`; path full -> `MaxLength`; else step. `max_len == 0` gives an empty path
    /// and `MaxLength`. Bound: at most `min(max_len, N)` steps, each scanning the path once.
    pub fn rollout<const N: usize>(
        &self,
        start: Cell,
        max_len: usize,
        path: &mut heapless::Vec<Cell, N>,
    ) -> Result<RolloutOutcome, PlanError> {
        path.clear();
        self.check_cell(start)?;
        let st = &self.state;
        let limit = max_len.min(N);
        if limit == 0 {
            return Ok(RolloutOutcome::MaxLength);
        }
        let mut cur = start;
        if path.push(cur).is_err() {
            return Ok(RolloutOutcome::MaxLength);
        }
        for _ in 0..limit {
            if cur == st.goal {
                return Ok(RolloutOutcome::Reached);
            }
            let a = self.greedy_action(cur)?;
            if a == 0 {
                return Ok(RolloutOutcome::Blocked);
            }
            let &(dr, dc) = ACTIONS.get(usize::from(a)).ok_or(PlanError::Internal)?;
            let nr = cur.row.wrapping_add_signed(i16::from(dr));
            let nc = cur.col.wrapping_add_signed(i16::from(dc));
            let next = Cell::new(nr, nc);
            self.check_cell(next).map_err(|_| PlanError::Internal)?;
            if path.contains(&next) {
                return Ok(RolloutOutcome::Loop);
            }
            if path.len() >= limit || path.push(next).is_err() {
                return Ok(RolloutOutcome::MaxLength);
            }
            cur = next;
        }
        // limit cells pushed and the last is not the goal (checked above for all earlier ones).
        Ok(if cur == st.goal {
            RolloutOutcome::Reached
        } else {
            RolloutOutcome::MaxLength
        })
    }
}
