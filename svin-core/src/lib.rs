//! svin-core: the onboard Soft Value Iteration Network planner.
//!
//! `#![no_std]`, no heap, no `unsafe`, no recursion, every loop bounded. A reward network
//! (int8 convolutions) turns map layers plus a one-hot goal layer into a reward map R; k
//! Bellman updates (soft = SVIN, or hard = VIN) over a 9-action grid MDP give V_k and Q_k;
//! the greedy policy and a bounded rollout come from Q_k. Two backends run the same model:
//! `f32` and Q16.16 (`fixed::types::I16F16`, feature `fixed`), both through [`Scalar`].
//!
//! # Use
//!
//! ```
//! use svin_core::model::*;
//! use svin_core::{Cell, MapInput, Model, PlanOptions, RolloutOutcome, Workspace};
//!
//! // A 1x1 net on one obstacle layer: reward = 2*goal - 1*obstacle - 0.5 (identity output).
//! let file = ModelFile {
//!     magic: MODEL_MAGIC,
//!     version: MODEL_FORMAT_VERSION,
//!     config: ModelConfig {
//!         grid_height: 4,
//!         grid_width: 4,
//!         map_channels: heapless::Vec::from_slice(&[MapChannel::Obstacle]).unwrap(),
//!         gamma: 1.0,
//!         iterations: 8,
//!         beta: 1.0,
//!         step_weights: [1.0; 9],
//!         update: UpdateRule::Hard,
//!         action_model: ActionModel::KingWithStay,
//!         units: InputUnits::ABSTRACT,
//!     },
//!     layers: heapless::Vec::from_slice(&[LayerSpec {
//!         in_channels: 2,
//!         out_channels: 1,
//!         kernel: 1,
//!         activation: Activation::Identity,
//!         weights: &[(-2i8) as u8, 4],
//!         scales: heapless::Vec::from_slice(&[0.5]).unwrap(),
//!         biases: heapless::Vec::from_slice(&[-0.5]).unwrap(),
//!     }])
//!     .unwrap(),
//! };
//! // Encoded without a heap (postcard body and CRC-32 trailer), then parsed back.
//! let mut buf = [0u8; 256];
//! let len = file.encode_to_slice(&mut buf).unwrap();
//! let model = Model::parse(&buf[..len]).unwrap();
//!
//! // 4x4 grid, no obstacles; workspace for up to 8x8 grids and 8 line rows (about 1.4 KB:
//! // on the stack here, a `static` for the flight sizes).
//! let map = [0.0f32; 16];
//! let mut ws = Workspace::<f32, 8, 8, 8>::new();
//! let goal = Cell::new(3, 3);
//! let report = ws.plan(&model, &MapInput::new(4, 4, &map), goal, &PlanOptions::default()).unwrap();
//! assert_eq!(report.iterations, 8);
//! assert_eq!(ws.reward(goal).unwrap(), 1.5);
//!
//! let mut path: heapless::Vec<Cell, 16> = heapless::Vec::new();
//! let outcome = ws.policy().rollout(Cell::new(0, 0), 16, &mut path).unwrap();
//! assert_eq!(outcome, RolloutOutcome::Reached);
//! assert_eq!(path.as_slice(), &[Cell::new(0, 0), Cell::new(1, 1), Cell::new(2, 2), goal]);
//! ```
//!
//! The main entry points, each with an example: [`Model::parse`] (below), [`Workspace`] and
//! [`Workspace::new`], [`Workspace::plan`], [`MapInput::new`] and [`MapInput::with_border`],
//! [`PlanOptions`], [`PolicyView::rollout`], [`Workspace::q_values`],
//! [`Workspace::copy_value_map`] and [`PlanView`]. Their examples take a model file from the
//! dev-only test kit (`svin_testkit::synthetic_model`, `direct_reward_model`), which returns
//! the bytes in a `Vec`; everything the planner itself touches is on the stack.
//!
//! # Loading a model
//!
//! [`Model::parse`] checks a `.svin` file (magic, version, CRC-32, then every field) and
//! borrows its weights, so the bytes can stay in flash. It never panics on bad bytes.
//!
//! ```
//! use svin_core::{Model, ModelError, Workspace};
//!
//! // On the rover: `static MODEL: &[u8] = include_bytes!("terrain-svin.svin");`
//! let bytes = svin_testkit::synthetic_model(8, 16);
//! let model = Model::parse(&bytes)?;
//! assert_eq!(model.config().iterations, 16);
//! assert_eq!(model.map_channels(), 1); // the orbital image; the goal layer is implicit
//! assert_eq!(model.line_rows(), 2); // one 1x1 layer over 2 input layers
//! Model::parse_for(&bytes, Workspace::<f32, 8, 8, 2>::CAPACITY)?;
//!
//! // A flipped bit is refused by the CRC check, a truncated file by its length.
//! let mut bad = [0u8; 128];
//! let bad = &mut bad[..bytes.len()];
//! bad.copy_from_slice(&bytes);
//! bad[12] ^= 1;
//! assert!(matches!(Model::parse(bad), Err(ModelError::BadCrc { .. })));
//! assert!(Model::parse(&bytes[..3]).is_err());
//! # Ok::<(), ModelError>(())
//! ```
//!
//! # Arithmetic contract, version 4 ([`CONTRACT_VERSION`]; `docs/DESIGN.md` section 7)
//!
//! This section is the specification a bit-exact reimplementation follows. "f32 op" means
//! one IEEE-754 binary32 operation, round to nearest-even, no fused multiply-add, no
//! reassociation, no flush-to-zero assumptions (all intermediate values of the shipped
//! models are normal or zero). Q16.16 numbers are `i32` bits b with value b / 65536; the
//! Q16.16 primitives are the functions of [`arith`] (exact formulas there), and every
//! Q16.16 operation below saturates (clamps to `[i32::MIN, i32::MAX]`) instead of wrapping,
//! counting one saturation in [`PlanReport::saturations`] each time it clamps.
//!
//! ## Inputs and parameters
//! - Input channel order: the map layers in [`model::ModelConfig::map_channels`] order, then
//!   the goal layer (exactly 1 at the goal cell, 0 elsewhere). Map values must be finite.
//! - f32: used as given. Q16.16: each map value, gamma, beta, every l_a, every bias and the
//!   early-stop tolerance is converted once by [`arith::f32_to_q16`]: `x * 65536` (exact),
//!   rounded to nearest with ties to even, saturated. Goal-layer values are exactly 0 and
//!   65536.
//! - Q16.16 scales: [`arith::scale_to_q32`], `round_ties_even(scale * 2^32)` as i64 (Q32.32).
//!
//! ## Reward network (each layer, each output channel co, each output cell (y, x))
//! - Weights are int8 (two's complement bytes), layout `[co][ci][ky][kx]`. Stride 1, zero
//!   "same" padding with p = kernel / 2: taps at input row `y + ky - p`, column `x + kx - p`
//!   that fall outside the runtime grid are **skipped** (not added as zero products).
//! - Accumulation order: `acc = 0`; `for ci in 0..in { for ky in 0..k { for kx in 0..k {
//!   acc = acc + w * x } } }` (ci outermost, kx innermost, increasing).
//!   - f32: `acc = acc + (w as f32) * x`, two f32 ops per tap, starting from `+0.0`.
//!   - Q16.16: `acc` is an i64 sum of `w * x_bits` (exact, never overflows).
//! - Scale and bias, once per output value, after the sum:
//!   - f32: `y = (acc * scale) + bias` (two f32 ops, [`arith::apply_scale_f32`]).
//!   - Q16.16: `y = add_q16(apply_scale_q16(acc, scale_q32), bias_q16)`, where
//!     [`arith::apply_scale_q16`] is `(acc * scale_q32 + 2^31) >> 32` on the exact i128
//!     product (round to nearest, ties toward +inf), saturated.
//! - Activation: ReLU is `y if y > 0 else +0` ([`arith::relu_f32`]); Identity keeps y.
//! - The last layer's single channel is R. The f32 backend refuses (error) an R with inf/NaN.
//!
//! ## Value iteration (`docs/DESIGN.md` section 3)
//! - Runtime grid h x w. Actions a = 0..9 in [`ACTIONS`] order; an action whose target is
//!   outside the grid is invalid and skipped everywhere (stay is always valid), unless the
//!   plan has border values (below).
//! - `V_0 = 0` (`min B` with border values). Each update n reads V_n and writes V_{n+1} (two buffers, Jacobi), visiting
//!   cells in row-major order (order does not affect results).
//! - `Q_n(s, a) = (l_a * R(s)) + (gamma * V_n(s + d_a))`: f32 = mul, mul, add (products
//!   rounded separately); Q16.16 = `add_q16(mul_q16(l_a, R), mul_q16(gamma, V))`.
//! - `m` = max over valid actions scanned in increasing a, starting from Q(s, 0), replacing
//!   only on strictly greater.
//! - Hard: `V_{n+1}(s) = m`.
//! - Soft: `se = 0; sq = 0; for valid a increasing { d = d(s,a); e = exp(beta * d);
//!   se = se + e; sq = sq + (e * d) }; V_{n+1}(s) = m + (sq / se)`, where
//!   `d(s,a) = Q(s,a) - m` in Q16.16 and, since contract v3,
//!   `d(s,a) = (gamma * V_n(s + d_a)) - (m - (l_a * R(s)))` in f32 (the two products are the
//!   ones of Q; the same value in real arithmetic, but one f32 subtraction per action once
//!   `m - l_a R` is formed per group of equal l_a). Q16.16: `d = sub_q16`,
//!   `beta * d = mul_q16(beta, d)`, `exp = exp_q16`, `se = add_q16`, `e * d = mul_q16(e, d)`,
//!   `sq = add_q16`, `sq / se = div_q16` (round to nearest, ties toward +inf), final
//!   `add_q16`. f32: single f32 ops in the scaled domain below. In Q16.16 `se >= 1`
//!   because the arg-max action contributes `exp(0) = 1` exactly; in f32 the arg-max's `d` is
//!   0 up to rounding (a few units in the last place of `m`, either sign), so `se` is 1 up
//!   to rounding.
//! - **f32 soft: the scaled domain (since contract v4).** With `C = beta * 12102203` (one
//!   f32 product; 12102203 = log2(e) * 2^23 rounded, [`arith::EXP_F32_SCALE`]), the f32 soft
//!   value iteration runs every formula above on scaled inputs and writes scaled values:
//!   step weights `C * l_a` (one product each), border values `C * B` (one product each, so
//!   `V_0 = min (C * B)`), tolerance `C * tol`, beta 1, and `exp = `[`arith::exp_f32_scaled`]
//!   (`2^(trunc(x) / 2^23)` from the table, whose argument is already scaled). So
//!   `Q~(s, a) = ((C * l_a) * R(s)) + (gamma * V~_n(s + d_a))`, and `d~`, `m~`, `se`, `sq~`
//!   and `V~_{n+1}` follow as written. After the last update each `V_k(s) = V~_k(s) / C`
//!   (one f32 division). R, the reward output, is not scaled; Q_k, the policy and the
//!   queries read `V_k`, `l_a` and `B` unscaled (see "Outputs"). In real arithmetic
//!   `V~ = C * V`; the scaling only moves where f32 rounds. Why: the exp's `t` is then one
//!   truncation of `d~`, not a product per action. A value whose scaled form overflows
//!   (|V| above about 2.8e31 at beta 1) is refused as non-finite, and so, well before that,
//!   is a backup whose scaled values reach about 2^53 (|V| about 7e8 / beta): there the
//!   arg-max's `d~`, a few units in the last place of `m~`, can exceed 2^30 and its exp
//!   overflow to inf (measured with beta 32 on a map scaled by 1e5: `lab/README.md`,
//!   section "SVIN against VIN on terrain").
//! - Exactly k updates (model `iterations`) unless [`PlanOptions::early_stop_tol`] is set:
//!   then after update n, if `max_s |V_n(s) - V_{n-1}(s)| <= tol` (backend arithmetic;
//!   Q16.16 `|.|` saturates) the loop stops; [`PlanReport::iterations`] says how many ran.
//! - The f32 backend refuses (error) any V or final Q that is inf/NaN.
//!
//! ## Border values (optional input, [`MapInput::with_border`])
//! A tile cut from a larger map can plan toward values that a global plan gave the cells
//! just outside it (the long-range design of `docs/DESIGN.md`):
//! - Input: `2 * (h + w) + 4` finite f32 values B ([`border_len`]): row -1 from column -1 to
//!   w, row h from column -1 to w, column -1 for rows 0..h, column w for rows 0..h. Q16.16:
//!   each converted once by [`arith::f32_to_q16`] in that order, after the tolerance and
//!   before the map values (saturations counted there).
//! - Every action from a grid cell to a ring cell is valid, with
//!   `Q_n(s, a) = (l_a * R(s)) + (gamma * B(s + d_a))` (the same operations as inside; B
//!   does not change between updates). Actions inside the grid are unchanged.
//! - `V_0(s) = min B` for every grid cell (instead of 0): a plan that has not left the grid
//!   after n updates is valued as if it left through the worst border cell, so with k at
//!   least the length of the best route to the border, V_k orders cells by that route.
//! - [`Goal::Beyond`]: the goal layer is all 0 (the goal is outside the grid); border values
//!   are then required. A [`Goal::Cell`] may be combined with border values.
//! - The greedy policy may choose an action leaving the grid; a rollout then ends with
//!   [`RolloutOutcome::Exited`].
//! - Added on 2026-12-15 within contract version 2: every output of a plan without border
//!   values is unchanged.
//!
//! ## Outputs
//! - Q_k from V_k with the Q formula above; greedy action = argmax over valid actions, scan
//!   in increasing a from a = 0 replacing only on strictly greater (lowest index wins ties;
//!   stay wins every tie it is part of).
//! - Rollout: see [`PolicyView::rollout`] (`ws.policy().rollout(..)`). "Blocked" means the
//!   greedy action at a non-goal cell is stay; "Loop" means the next greedy cell is already on
//!   the path.
//!
//! ## exp (contract v2; the soft f32 form since v3)
//! Both exps are table-driven so that the soft backup needs a few integer operations per
//! action on a 32-bit core (contract v1, before 2026-12-15, used a Cephes polynomial in f32
//! and a degree-9 Horner series in Q16.16). The tables are integers fixed by their formula
//! (computed at compile time, checked entry by entry against f64 by the crate's tests).
//! - f32: [`arith::exp_f32`]: `2^(t / 2^23)` with `t = trunc(x * 12102203)` (f32 product;
//!   12102203 = log2(e) * 2^23 rounded), the power-of-two fraction interpolated linearly
//!   between 512 knots `round(2^(k/512) * 2^23)`, the exponent placed from `t >> 23`.
//!   Returns 0 below about -87.3, +inf from about 88.7; exactly 1 at 0; monotone. Relative
//!   error against f64 `exp`: at most 3.3e-7 + |x| * 7.5e-8 (1.04e-6 worst on [-12, 12];
//!   test `exp_f32_error_bound`).
//! - f32 soft backup (since v3; on the scaled argument since v4): [`arith::exp_f32_scaled`]
//!   of `y = x * 12102203`, the same formula on `t = trunc(y)` without the range tests,
//!   negative bit patterns cleared to +0: exactly [`arith::exp_f32`] of x for x from about
//!   -87.34 to 88.7 (the soft backup's `d~` exceeds 0 only by rounding), +0 below about
//!   -88.03, a subnormal below 2^-126 in the one exponent band between, and a stated
//!   wrapping result above 88.7 (inf/NaN bits for one exponent step, then +0); NaN gives 1.
//! - Q16.16: [`arith::exp_q16`]: for x <= 0, with `u = -x`, 0 when `u > 12 * 2^16`, else
//!   `(((HI[u >> 10] * LO[u & 1023]) >> 32) + 2^13) >> 14` with
//!   `HI[a] = round(e^(-a/64) * 2^31)`, `LO[b] = round(e^(-b/65536) * 2^31)`. At most
//!   0.500008 LSB from the exact value over **every** input in [-12, 0] (test
//!   `exp_q16_error_bound`). x > 0 is never passed by the planner (beta > 0, d <= 0); it
//!   returns 1.0, counted as a saturation.
//!
//! ## Q16.16 against f32
//! The two backends differ by rounding; see the README's "Backend error bound" section for the
//! derived bound and the test `q16_vs_f32_within_bound` that checks it on realistic maps.
//!
//! # Memory
//! All working memory is one [`Workspace`]
//! (`size_of = 4 * W * (LINES + 3 * H) + W * H + 8 * (H + W) + 640` bytes on 64-bit hosts;
//! `8 * (H + W)` holds the border values, the 640 the last plan's state and a sliced plan's
//! cursor), measured by the test `workspace_sizes`:
//!
//! | `Workspace<S, H, W, LINES>` | line rows | size_of |
//! |---|---|---|
//! | 32x32, the shipped grid-world nets | 18 | 16 768 B |
//! | 64x64, the shipped terrain nets | 119 | 85 376 B (the flight configuration: <= 128 KiB) |
//! | 64x64, a 32-channel net (the host's widest) | 224 | 112 256 B |
//!
//! The shipped configurations are named in `svin-ffi` (`svin_ffi::kinds`), which the C API and
//! the firmware use.
//!
//! [`Model`] itself is 2 456 bytes (it holds the scales and biases, the weights stay borrowed).
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod arith;
mod border;
mod bound;
mod clock;
mod error;
mod kernels;
pub mod model;
mod net;
mod plan;
mod rollout;
pub mod scalar;
mod slice;
mod types;
mod validate;
mod vi;
mod view;
mod workspace;

pub use bound::{PlanBound, StepCosts};
pub use clock::{NoClock, PlanStage, StageClock};
pub use error::{PlanError, Stage};
pub use model::{Model, ModelError};
pub use scalar::Scalar;
pub use slice::PlanProgress;
pub use types::{
    border_len, Cell, Goal, MapInput, PlanOptions, PlanReport, QValues, RolloutOutcome,
};
pub use view::{PlanView, PolicyView};
pub use workspace::Workspace;

/// Q16.16 number type of the fixed-point backend (re-exported from the `fixed` crate).
#[cfg(feature = "fixed")]
pub use fixed::types::I16F16;

/// Version of the arithmetic contract (crate docs) this build implements. Golden vectors and
/// model cards name the version that made them; a change of any deployed bit bumps it.
/// 1: the first contract (polynomial exps). 2 (2026-12-15): table-driven exps. 3
/// (2026-12-22): the soft f32 backup's `d = W - (m - l_a R)` instead of `Q - m`, with
/// `exp_f32_soft` (since v4 [`arith::exp_f32_scaled`]), whose underflow is one BIC (one f32 addition and two integer
/// instructions fewer per action: M4F soft f32 232.9 -> 205.9 instructions per
/// cell-iteration); Q16.16 and the hard backup are unchanged. 4 (2026-12-22): the f32 soft
/// value iteration runs scaled by `C = beta * 12102203` ([`arith::exp_f32_scaled`] truncates
/// its argument directly: one VMUL fewer per action; M4F soft f32 205.9 -> 189.6 with the
/// loop changes of the same day); Q16.16 and the hard backup are unchanged.
pub const CONTRACT_VERSION: u32 = 4;

/// Most value-iteration updates a model may ask for.
pub const MAX_ITERATIONS: u16 = 1024;

/// Action offsets (d_row, d_col) in `docs/DESIGN.md` section 5 order:
/// stay, N, NE, E, SE, S, SW, W, NW.
pub const ACTIONS: [(i8, i8); 9] = [
    (0, 0),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
];
