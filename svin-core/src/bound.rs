//! The worst case of a plan for every input: loop trip counts from the kernels' structure
//! (exact: they depend only on the model's shape, k and the grid, never on the values), and
//! an instruction bound from them and per-trip costs measured on a target.

use crate::kernels::conv::{row_columns, tile_columns, tiled};
use crate::model::Model;
use crate::scalar::Scalar;

/// Trip counts of one plan of a model on an `height x width` grid: the most work any input
/// can cause ([`Model::plan_bound`]). Every loop of the planner is bounded by one of them;
/// only value iteration can stop early (early stop, or a saturated fixpoint), which does less.
///
/// Each kind of step has two work units: one that grows with the width of a row or the area
/// of the grid ("bulk": multiply-adds, cells) and one that does not ("edge": the taps of a
/// row, whose loops are set up once per row whatever its width, and the cells on the grid's
/// edge, which take the slower bounds-checked path). A reward-net row too narrow for the
/// backend's column tiles (a tile plus the kernel's margins) goes column by column, several
/// times slower per multiply-add: those multiply-adds are counted apart as well.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlanBound {
    /// Map values plus border values that [`crate::Workspace::plan_begin`] checks and converts.
    pub input_values: u64,
    /// Reward-net row steps, `(layers + 1) * height`: each map row fed, each layer's rows.
    pub net_steps: u64,
    /// Reward-net taps: `height * (sum(cin * cout * k * k) + map channels + 1)`, the taps of
    /// every row of every layer (a feed's values counted as taps).
    pub net_taps: u64,
    /// Reward-net multiply-adds: each row's taps times the columns it computes (the grid's
    /// width, or a whole number of tiles, overlapping ones counted in full; taps outside the
    /// grid counted too).
    pub net_values: u64,
    /// The part of `net_values` in rows computed column by column (too narrow for a tile).
    pub net_column_values: u64,
    /// The most taps one net step has: the largest `cin * cout * k * k` of a layer (or of a
    /// feed, `map channels + 1`).
    pub net_step_taps: u64,
    /// The most multiply-adds one net step has (that of a layer or of a feed).
    pub net_step_values: u64,
    /// The most multiply-adds one net step computes column by column.
    pub net_step_column_values: u64,
    /// Grid cells, `height * width`: the bulk unit of preparing value iteration, of a sweep
    /// (9 actions each) and of the policy map.
    pub cells: u64,
    /// `2 * (height + width)`: the edge unit of those steps.
    pub edge: u64,
    /// Value-iteration sweeps, k.
    pub sweeps: u64,
    /// Steps of a sliced plan, `net_steps + k + 2` ([`crate::PlanProgress::steps_max`]).
    pub steps: u64,
    /// Grid width.
    pub width: u64,
}

/// Per-trip costs of the steps of a plan on one target, backend and model, in thousandths
/// of an instruction (or of a cycle): `(per step, per edge unit, per bulk unit)` of each kind
/// of step, the units being those [`PlanBound`] names (begin: its input values are the bulk;
/// net: taps and multiply-adds, and on top [`StepCosts::net_column`]; the others: edge and
/// cells). Two sets describe a target: the
/// costs of whole plans ([`PlanBound::plan_cost`]) and those of the slowest single steps
/// ([`PlanBound::step_costs`], [`PlanBound::slice_cost`]; a saturated Q16.16 map makes each
/// step slower but ends value iteration early). `firmware-sim -- qemu` measures both on the
/// Cortex-M4F.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepCosts {
    /// `plan_begin`.
    pub begin: (u64, u64, u64),
    /// A reward-net step.
    pub net: (u64, u64, u64),
    /// Each multiply-add of a net row computed column by column, on top of `net`'s.
    pub net_column: u64,
    /// Preparing value iteration.
    pub prepare: (u64, u64, u64),
    /// A sweep.
    pub sweep: (u64, u64, u64),
    /// The policy map.
    pub policy: (u64, u64, u64),
}

/// `n * a + e * b + u * c` for costs `(a, b, c)`.
const fn cost(n: u64, e: u64, u: u64, c: (u64, u64, u64)) -> u64 {
    n * c.0 + e * c.1 + u * c.2
}

impl PlanBound {
    /// Trip counts of a net of `layers` (in, out channels and kernel side of each, first to
    /// last) on `map_channels` map layers, with k = `iterations`, on an `height x width`
    /// grid, with border values or not, on a backend whose net rows go `tile` columns at a
    /// time ([`Model::plan_bound`] gives the backend's).
    pub const fn new(
        layers: &[(u8, u8, u8)],
        map_channels: usize,
        iterations: u16,
        (height, width): (usize, usize),
        border: bool,
        tile: usize,
    ) -> Self {
        let (h, w) = (height as u64, width as u64);
        let feed = map_channels as u64 + 1;
        let (mut taps, mut values, mut column) = (feed, feed * w, 0u64);
        let (mut step_taps, mut step_values, mut step_column) = (feed, feed * w, 0u64);
        let mut i = 0usize;
        while i < layers.len() {
            let (cin, cout, k) = layers[i];
            let t = cin as u64 * cout as u64 * k as u64 * k as u64;
            let v = t * row_columns(width, k as usize, tile) as u64;
            taps += t;
            values += v;
            if t > step_taps {
                step_taps = t;
            }
            if v > step_values {
                step_values = v;
            }
            if !tiled(width, k as usize, tile) {
                column += v;
                if v > step_column {
                    step_column = v;
                }
            }
            i += 1;
        }
        let net_steps = (layers.len() as u64 + 1) * h;
        let k = iterations as u64;
        let border_values = if border { 2 * (h + w) + 4 } else { 0 };
        Self {
            input_values: h * w * map_channels as u64 + border_values,
            net_steps,
            net_taps: h * taps,
            net_values: h * values,
            net_column_values: h * column,
            net_step_taps: step_taps,
            net_step_values: step_values,
            net_step_column_values: step_column,
            cells: h * w,
            edge: 2 * (h + w),
            sweeps: k,
            steps: net_steps + k + 2,
            width: w,
        }
    }

    /// The most instructions (or cycles: the unit of `c`) one whole plan takes: over the
    /// kinds of step, `steps * per step + edge units * per edge unit + bulk units * per bulk
    /// unit`, rounded up.
    pub const fn plan_cost(&self, c: &StepCosts) -> u64 {
        self.plan_milli(c).div_ceil(1000)
    }

    /// [`PlanBound::plan_cost`] in thousandths.
    const fn plan_milli(&self, c: &StepCosts) -> u64 {
        let (e, n) = (self.edge, self.cells);
        cost(1, 1, self.input_values, c.begin)
            + cost(self.net_steps, self.net_taps, self.net_values, c.net)
            + self.net_column_values * c.net_column
            + cost(1, e, n, c.prepare)
            + cost(self.sweeps, self.sweeps * e, self.sweeps * n, c.sweep)
            + cost(1, e, n, c.policy)
    }

    /// The most one step of each kind takes, rounded up: begin, net step, prepare, sweep,
    /// policy. A net step is charged the most taps, multiply-adds and column multiply-adds
    /// of any one step, which may be those of different layers.
    pub const fn step_costs(&self, c: &StepCosts) -> [u64; 5] {
        let (e, n, t) = (self.edge, self.cells, self.net_step_taps);
        let column = self.net_step_column_values * c.net_column;
        [
            cost(1, 1, self.input_values, c.begin).div_ceil(1000),
            (cost(1, t, self.net_step_values, c.net) + column).div_ceil(1000),
            cost(1, e, n, c.prepare).div_ceil(1000),
            cost(1, e, n, c.sweep).div_ceil(1000),
            cost(1, e, n, c.policy).div_ceil(1000),
        ]
    }

    /// The most a [`crate::Workspace::plan_advance`] of `budget` steps takes: `budget`
    /// times the largest step (the begin apart), never more than all steps of a plan.
    pub const fn slice_cost(&self, c: &StepCosts, budget: u64) -> u64 {
        let s = self.step_costs(c);
        let (mut max, mut i) = (0u64, 1usize);
        while i < s.len() {
            if s[i] > max {
                max = s[i];
            }
            i += 1;
        }
        let begin = cost(1, 1, self.input_values, c.begin);
        let whole = (self.plan_milli(c) - begin).div_ceil(1000);
        let b = if budget < self.steps {
            budget
        } else {
            self.steps
        };
        let slice = b * max;
        if slice < whole {
            slice
        } else {
            whole
        }
    }
}

impl Model<'_> {
    /// Trip counts of a plan of this model on an `height x width` grid on backend `S`
    /// ([`PlanBound::new`]; the backends differ only in which net rows go column by column).
    ///
    /// ```
    /// use svin_core::Model;
    ///
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    /// let b = model.plan_bound::<f32>(8, 8, false);
    /// // One 1x1 layer on one map layer plus the goal layer: 2 taps and 2 values fed per
    /// // row and cell; (1 + 1) * 8 net steps, one to prepare, 16 sweeps, the policy.
    /// assert_eq!((b.net_steps, b.net_taps, b.net_values), (16, 8 * 4, 64 * 4));
    /// assert_eq!((b.sweeps, b.steps, b.cells, b.edge), (16, 34, 64, 32));
    /// // 8 columns are too few for an f32 tile (16): the layer's rows go column by column.
    /// assert_eq!(b.net_column_values, 8 * 8 * 2);
    /// # Ok::<(), svin_core::ModelError>(())
    /// ```
    pub fn plan_bound<S: Scalar>(&self, height: usize, width: usize, border: bool) -> PlanBound {
        let mut shape = [(0u8, 0u8, 0u8); crate::model::MAX_LAYERS];
        let layers = self.layers();
        for (s, l) in shape.iter_mut().zip(layers) {
            *s = (l.in_channels, l.out_channels, l.kernel);
        }
        let n = layers.len().min(shape.len());
        let cfg = self.config();
        let grid = (height, width);
        let shape = shape.get(..n).unwrap_or(&[]);
        let (channels, tile) = (self.map_channels(), tile_columns::<S>());
        PlanBound::new(shape, channels, cfg.iterations, grid, border, tile)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn net_rows_count_whole_tiles_and_narrow_rows_column_by_column() {
        // 64 = 4 tiles of 16; 49 = tiles at 0, 16, 31 and 33; 20 = tiles at 0 and 4.
        assert_eq!(row_columns(64, 5, 16), 64);
        assert_eq!(row_columns(49, 5, 16), 64);
        assert_eq!(row_columns(20, 5, 16), 32);
        // Too narrow for a tile and the kernel's margins: each column once.
        assert_eq!((row_columns(19, 5, 16), row_columns(8, 1, 16)), (19, 8));
        assert_eq!(row_columns(8, 1, 8), 8);
        let b = PlanBound::new(&[(3, 16, 5), (16, 1, 1)], 2, 10, (8, 8), false, 8);
        // Q16.16 tiles of 8: the 5x5 layer (8 < 8 + 4) goes column by column, the 1x1 not.
        assert_eq!(b.net_values, 8 * (3 * 8 + 1200 * 8 + 16 * 8));
        assert_eq!(b.net_column_values, 8 * 1200 * 8);
        assert_eq!((b.net_step_values, b.net_step_column_values), (9600, 9600));
        assert_eq!((b.net_steps, b.steps), (24, 36));
    }
}
